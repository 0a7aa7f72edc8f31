"""Checkpoints of a running study: finished chunks appended to a side file.

While a study runs, its output path is left alone (it holds the previous result, or
nothing); the finished chunks go to ``OUT.h5.partial`` beside it. That file is a
log: a header (the study's digest and record, the package version, the chunk count),
written whole and renamed into place, then one record per finished chunk, appended
once and fsynced (its index, its size, the SHA-256 of its bytes, then the raw
per-member arrays as an ``.npz``). Writing a chunk costs its own size, whatever the
number of chunks before it.

A process killed at any moment leaves at most a torn last record, which a resume
cuts off and recomputes; a record whose bytes fail their checksum (damaged or edited)
is recomputed too, never carried into the result. A resume is refused when the
study's digest, the package version or the chunk count differ from the header's.
"""

from __future__ import annotations

import io
import json
import logging
import os
import pathlib

import numpy as np

from .._params.errors import InputError
from .._version import __version__
from .integrity import bytes_digest

__all__ = ["Checkpoint", "CheckpointError", "PARTIAL_SCHEMA", "PARTIAL_MAGIC", "partial_path", "read_partial", "fsync_folder",
           "write_whole"]

#: Schema of the HDF5 partial files earlier versions left at the output path.
PARTIAL_SCHEMA = "dualrotor-jax/partial/1"
#: First line of a checkpoint side file.
PARTIAL_MAGIC = b"dualrotor-jax checkpoint/2\n"
_RECORD = b"chunk "

LOG = logging.getLogger(__name__)


class CheckpointError(InputError):
    """A checkpoint cannot be resumed (other study, other version, damaged header)."""


def partial_path(output) -> pathlib.Path:
    """``OUT.h5.partial`` beside ``OUT.h5``."""
    p = pathlib.Path(output)
    return p.with_name(p.name + ".partial")


def fsync_folder(folder) -> None:
    """Make a rename or an unlink in ``folder`` durable."""
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_whole(path, data: bytes, flags: int) -> None:
    """Open ``path`` with ``flags`` (never through a link), write all of ``data``,
    fsync and close it."""
    fd = os.open(path, flags | os.O_WRONLY | os.O_NOFOLLOW | os.O_CLOEXEC, 0o666)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view) :]
        os.fsync(fd)
    finally:
        os.close(fd)


def _header(digest: str, n_chunks: int, definition: dict) -> bytes:
    body = {"study_digest": digest, "dualrotor_jax_version": __version__, "n_chunks": int(n_chunks), "study": definition}
    text = json.dumps(body, sort_keys=True)
    return PARTIAL_MAGIC + json.dumps({**body, "header_sha256": bytes_digest(text.encode())}).encode() + b"\n"


def _record(index: int, arrays: dict) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **{k: np.asarray(v) for k, v in arrays.items()})
    payload = buf.getvalue()
    meta = {"index": int(index), "nbytes": len(payload), "sha256": bytes_digest(payload)}
    return _RECORD + json.dumps(meta).encode() + b"\n" + payload + b"\n"


def _parse_header(data: bytes, path) -> tuple[dict, int]:
    if not data.startswith(PARTIAL_MAGIC):
        raise CheckpointError(f"{path}: not a dualrotor-jax checkpoint.")
    end = data.find(b"\n", len(PARTIAL_MAGIC))
    try:
        header = json.loads(data[len(PARTIAL_MAGIC) : end])
        stored = header.pop("header_sha256")
        ok = end > 0 and bytes_digest(json.dumps(header, sort_keys=True).encode()) == stored
    except (ValueError, KeyError, AttributeError, TypeError):
        ok = False
    if not ok:
        raise CheckpointError(f"{path}: the checkpoint's header is damaged.")
    return header, end + 1


def _parse_record(data: bytes, at: int):
    """``(meta, payload, next offset)`` of the record at ``at``, or ``None`` where the
    log is torn (a record cut short by a kill, or garbage)."""
    if not data.startswith(_RECORD, at):
        return None
    eol = data.find(b"\n", at)
    if eol < 0:
        return None
    try:
        meta = json.loads(data[at + len(_RECORD) : eol])
        n, index = int(meta["nbytes"]), int(meta["index"])
    except (ValueError, KeyError, TypeError):
        return None
    start, stop = eol + 1, eol + 1 + n
    if n < 0 or stop + 1 > len(data) or data[stop : stop + 1] != b"\n":
        return None
    return {**meta, "index": index}, data[start:stop], stop + 1


def _arrays(payload: bytes) -> dict:
    with np.load(io.BytesIO(payload), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def read_partial(path, lengths: dict | None = None) -> dict:
    """A checkpoint's header, its verified chunks ``{index: arrays}``, the indices of
    damaged records and the byte offset where the intact log ends.

    ``lengths`` (``{index: members}``) also checks each chunk's member count.
    """
    data = pathlib.Path(path).read_bytes()
    header, at = _parse_header(data, path)
    chunks, damaged = {}, []
    while at < len(data):
        parsed = _parse_record(data, at)
        if parsed is None:
            break
        meta, payload, nxt = parsed
        try:
            ok = bytes_digest(payload) == meta.get("sha256")
            arrays = _arrays(payload) if ok else None
        except (ValueError, OSError, KeyError):
            ok, arrays = False, None
        i = meta["index"]
        if ok and lengths is not None:
            ok = i in lengths and all(np.shape(a)[:1] == (lengths[i],) for a in arrays.values())
        if ok:
            chunks[i] = arrays
        else:
            damaged.append(i)
        at = nxt
    return {"header": header, "chunks": chunks, "damaged": sorted(set(damaged) - set(chunks)), "end": at, "size": len(data)}


class Checkpoint:
    """The checkpoint side file of one study run; :meth:`start` or :meth:`resume` it.

    Parameters
    ----------
    path : path-like
        The side file (:func:`partial_path` of the output).
    digest : str
        Hash of the study definition; a resume must match it.
    n_chunks : int
        Number of chunks of the study.
    definition : dict
        The study's record (kept in the header, for people).
    lengths : dict, optional
        ``{chunk index: members}``, to check the chunks a resume reads.
    """

    def __init__(self, path, digest: str, n_chunks: int, *, definition: dict, lengths: dict | None = None):
        self.path = pathlib.Path(path)
        self.digest = digest
        self.n_chunks = int(n_chunks)
        self.definition = definition
        self.lengths = lengths
        self.chunks: dict[int, dict] = {}
        self.damaged: list[int] = []
        #: every chunk this checkpoint holds (resumed or written), to rebuild it if deleted
        self.written: dict[int, dict] = {}

    def start(self) -> Checkpoint:
        """A new, empty checkpoint replacing any old one (atomically)."""
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        tmp.unlink(missing_ok=True)
        write_whole(tmp, _header(self.digest, self.n_chunks, self.definition), os.O_CREAT | os.O_EXCL)
        os.replace(tmp, self.path)
        fsync_folder(self.path.parent)
        return self

    def resume(self) -> Checkpoint:
        """The existing checkpoint, its verified chunks loaded and a torn tail cut off;
        refused if it belongs to another study, version or chunking."""
        log = read_partial(self.path, self.lengths)
        header = log["header"]
        if header.get("study_digest") != self.digest:
            raise CheckpointError(
                f"{self.path}: was written by a different study definition "
                f"(digest {header.get('study_digest')} != {self.digest}); refusing to resume."
            )
        if header.get("dualrotor_jax_version") != __version__:
            raise CheckpointError(
                f"{self.path}: was written by dualrotor-jax {header.get('dualrotor_jax_version')}, "
                f"this is {__version__}; refusing to resume."
            )
        if int(header.get("n_chunks", -1)) != self.n_chunks:
            raise CheckpointError(f"{self.path}: chunk count differs ({header.get('n_chunks')} != {self.n_chunks}); refusing to resume.")
        self.chunks, self.damaged = log["chunks"], log["damaged"]
        self.written = dict(self.chunks)
        if log["end"] < log["size"]:  # a torn last record: cut it off before appending
            os.truncate(self.path, log["end"])
        return self

    def done(self, index: int) -> dict | None:
        return self.chunks.get(index)

    def write(self, index: int, arrays: dict) -> None:
        """Append a finished chunk (one record, fsynced); earlier records are untouched.
        A side file deleted meanwhile is written again whole (header and every chunk
        so far): no finished chunk is lost."""
        self.written[index] = arrays
        try:
            self._append(_record(index, arrays))
        except FileNotFoundError:
            LOG.warning("%s was deleted during the run: writing it again with the %d finished chunk(s).",
                        self.path, len(self.written))
            self.start()
            for i, done in sorted(self.written.items()):
                self._append(_record(i, done))

    def _append(self, record: bytes) -> None:
        write_whole(self.path, record, os.O_APPEND)

    def remove(self) -> None:
        """Delete the side file (once the final result is in place)."""
        self.path.unlink(missing_ok=True)
        fsync_folder(self.path.parent)
