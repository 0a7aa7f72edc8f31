"""Checkpoints of a running study: each finished chunk lands in the output file.

While a study runs, its output path holds a *partial* file: the raw per-member
dynamic outputs of every finished chunk, the study's digest and the package version.
Each chunk rewrites that file whole, to a temporary name then renamed over it, so a
process killed at any moment (SIGKILL included) leaves either the previous or the
new partial file, always readable, never a half-written one. When the study
completes, the final result replaces the partial file the same way. A resume
recomputes only the chunks the partial file lacks, and is refused when the study's
digest or the package version differ from the file's.
"""

from __future__ import annotations

import json
import os
import pathlib
import tempfile

import numpy as np

from .._version import __version__

__all__ = ["Checkpoint", "CheckpointError", "PARTIAL_SCHEMA", "read_partial"]

PARTIAL_SCHEMA = "dualrotor-jax/partial/1"


class CheckpointError(ValueError):
    """A partial file cannot be resumed (other study, other version, damaged)."""


def read_partial(path) -> dict | None:
    """The attrs and finished chunks of a partial file, or ``None`` if ``path`` is
    not one (a final result, or not a dualrotor-jax file)."""
    import h5py

    p = pathlib.Path(path)
    try:
        with h5py.File(p, "r") as f:
            if f.attrs.get("dualrotor_schema") != PARTIAL_SCHEMA:
                return None
            attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
            chunks = {}
            for name, group in f["chunks"].items():
                chunks[int(name)] = {k: np.asarray(v) for k, v in group.items()}
    except OSError as exc:
        raise CheckpointError(f"{p}: cannot be read ({exc}).") from None
    return {"attrs": attrs, "chunks": chunks}


class Checkpoint:
    """The partial output file of one study run.

    Parameters
    ----------
    path : path-like
        The study's output file.
    digest : str
        Hash of the study definition; a resume must match it.
    n_chunks : int
        Number of chunks of the study.
    resume : bool
        Reuse the chunks an existing partial file holds (after checking it belongs
        to this study and this package version).
    """

    def __init__(self, path, digest: str, n_chunks: int, *, definition: dict, resume: bool = False):
        self.path = pathlib.Path(path)
        self.digest = digest
        self.n_chunks = int(n_chunks)
        self.definition = definition
        self.version = __version__
        self.chunks: dict[int, dict] = {}
        if resume and self.path.exists():
            partial = read_partial(self.path)
            if partial is None:
                raise CheckpointError(
                    f"{self.path}: not the partial file of an interrupted run (a finished "
                    "result or a foreign file); nothing to resume."
                )
            attrs = partial["attrs"]
            if attrs.get("study_digest") != digest:
                raise CheckpointError(
                    f"{self.path}: was written by a different study definition "
                    f"(digest {attrs.get('study_digest')} != {digest}); refusing to resume. "
                    "Use --force to start over."
                )
            if attrs.get("dualrotor_jax_version") != self.version:
                raise CheckpointError(
                    f"{self.path}: was written by dualrotor-jax {attrs.get('dualrotor_jax_version')}, "
                    f"this is {self.version}; refusing to resume. Use --force to start over."
                )
            if int(attrs.get("n_chunks", -1)) != self.n_chunks:
                raise CheckpointError(f"{self.path}: chunk count differs; refusing to resume.")
            self.chunks = partial["chunks"]

    def done(self, index: int) -> dict | None:
        return self.chunks.get(index)

    def write(self, index: int, arrays: dict) -> None:
        """Add a finished chunk and rewrite the partial file atomically."""
        import h5py

        self.chunks[index] = {k: np.asarray(v) for k, v in arrays.items()}
        fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".part", dir=self.path.parent)
        os.close(fd)
        try:
            with h5py.File(tmp, "w") as f:
                f.attrs["dualrotor_schema"] = PARTIAL_SCHEMA
                f.attrs["study_digest"] = self.digest
                f.attrs["dualrotor_jax_version"] = self.version
                f.attrs["n_chunks"] = self.n_chunks
                f.attrs["completed_chunks"] = len(self.chunks)
                f.attrs["study"] = json.dumps(self.definition)
                g = f.create_group("chunks")
                for i, arrs in sorted(self.chunks.items()):
                    c = g.create_group(str(i))
                    for k, v in arrs.items():
                        c.create_dataset(k, data=v)
                f.flush()
                os.fsync(f.id.get_vfd_handle())
            os.replace(tmp, self.path)
        except BaseException:
            pathlib.Path(tmp).unlink(missing_ok=True)
            raise
