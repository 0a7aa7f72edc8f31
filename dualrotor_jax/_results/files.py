"""Result files: HDF5 through xarray's ``h5netcdf`` engine, written atomically, verified.

A file is built in memory, written to a temporary name beside its destination
(created with the mode the umask gives, as any new file), fsynced, read back and
verified, and only then renamed over the destination, and the folder fsynced: the
destination holds either its previous content or the complete new result, whenever
the process dies; a full disk or a file-size limit is one clear line.
Every file carries ``dualrotor_schema``, the package version, HDF5's fletcher32
checksum on every array and the SHA-256 of the whole result
(:mod:`~dualrotor_jax._results.integrity`); :func:`load` verifies both and refuses
missing, truncated, foreign, unverifiable (no digest) and damaged files with one
clear line.
"""

from __future__ import annotations

import glob
import io
import logging
import os
import pathlib
import re
import secrets
from typing import TYPE_CHECKING

from .._params.errors import InputError
from .._version import __version__
from .cf import with_conventions
from .checkpoint import PARTIAL_MAGIC, PARTIAL_SCHEMA, fsync_folder, write_whole
from .integrity import DIGEST_ATTR, result_digest, verify_digest

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["save", "load", "SCHEMA", "ResultFileError", "check_output_path", "result_attrs", "result_kind",
           "write_atomically", "remove_leftovers", "WriteError"]

#: Version of the layout of result files (attrs, dims, variable names).
SCHEMA = "dualrotor-jax/1"


LOG = logging.getLogger(__name__)


class ResultFileError(InputError):
    """A file is not a readable, intact dualrotor-jax result."""


class WriteError(OSError):
    """A file could not be written (a full disk, a file-size limit); its destination
    is untouched. ``str()`` is one line naming the file and the cause."""

    def __str__(self) -> str:
        return str(self.strerror)


def _encoding(ds: xr.Dataset) -> dict:
    enc = {}
    for name, var in ds.variables.items():
        if var.dtype.kind in "fiub" and var.ndim > 0:
            enc[name] = {"zlib": True, "complevel": 4, "shuffle": True, "fletcher32": True}
    return enc


def _stamp(ds: xr.Dataset) -> xr.Dataset:
    ds = with_conventions(ds)
    ds.attrs.setdefault("dualrotor_jax_version", __version__)
    ds.attrs["dualrotor_schema"] = SCHEMA
    return ds


#: Bytes the side files add to an output's name: ``.OUT.h5.partial.<pid>.tmp`` is the
#: longest (``.lock``, ``.partial`` and ``.OUT.h5.<hex>.tmp`` are shorter).
SIDE_NAME_BYTES = len(".") + len(".partial") + len(".4194304") + len(".tmp")


def _name_max(folder: pathlib.Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):  # pragma: no cover - file systems without the query
        return 255


def _check_side_file(side: pathlib.Path) -> None:
    """A side file (``.lock``, ``.partial``) is absent or a plain file, never a link."""
    if side.is_symlink():
        raise InputError(f"{side} is a symbolic link; a side file is never written through a link: remove it "
                         "(or choose another output).")
    if side.exists() and not side.is_file():
        raise InputError(f"{side} exists and is not a plain file; remove it (or choose another output).")


def check_output_path(path, *, side_files: bool = False) -> pathlib.Path:
    """Resolve ``path`` and check, before any work, that it can be written: a file
    name (not empty, not a folder) in a writable folder, short enough for its
    temporary and side files; with ``side_files``, its lock and checkpoint
    (``.lock``, ``.partial``) are absent or plain files."""
    text = str(os.fspath(path))
    if not text.strip():
        raise InputError("output path is empty; give a file name (-o OUT.h5).")
    if text.endswith(("/", os.sep, "/.", "/..")) or text in (".", ".."):
        raise InputError(f"output {text!r} names a folder; give a file name in it (e.g. -o {text.rstrip('/')}/OUT.h5).")
    p = pathlib.Path(text).expanduser().resolve()
    if p.exists() and p.is_dir():
        raise InputError(f"output {str(p)!r} is a directory, not a file path; give a file name in it.")
    if not p.parent.is_dir():
        raise InputError(f"output folder {str(p.parent)!r} does not exist; create it first (mkdir -p).")
    if not os.access(p.parent, os.W_OK):
        raise InputError(f"output folder {str(p.parent)!r} is not writable.")
    size, most = len(os.fsencode(p.name)), _name_max(p.parent)
    if size + SIDE_NAME_BYTES > most:
        raise InputError(f"output file name {p.name[:40]!r}... is {size} bytes; with its side files (.partial, .lock, "
                         f"temporary files: {SIDE_NAME_BYTES} bytes more) it exceeds the {most} bytes this folder "
                         "allows; choose a shorter name.")
    if side_files:
        for suffix in (".lock", ".partial"):
            _check_side_file(p.with_name(p.name + suffix))
    return p


def result_kind(result) -> str | None:
    """What a result holds: ``"study"`` (a DataTree of one-at-a-time views),
    ``"sweep"`` (a sweep or a study: ``direction`` and ``speed`` dims), ``"jumps"``
    (the jump table of :func:`~dualrotor_jax.find_jumps` or
    :func:`~dualrotor_jax.refine_jumps`, or a DataTree of them), ``"point"`` (an
    operating point), ``"campbell"`` (a Campbell diagram); None for anything else."""
    import xarray as xr

    if isinstance(result, xr.DataTree):
        kinds = {result_kind(n.to_dataset()) for n in result.subtree if n.has_data}
        return {"sweep": "study", "jumps": "jumps"}.get(kinds.pop()) if len(kinds) == 1 else None
    if not isinstance(result, xr.Dataset):
        return None
    if {"omega_up", "omega_down"} <= set(result.data_vars) and "region" in result.dims:
        return "jumps"
    if "response_type" in result.data_vars:
        return "point"
    if "natural_frequency" in result.data_vars and "mode" in result.dims:
        return "campbell"
    if {"direction", "speed"} <= set(result.dims):
        return "sweep"
    return None


def _netcdf_bytes(result) -> bytes:
    """The stamped result, its digest in the root attrs, as the bytes of an HDF5 file
    (built in memory, so that a full disk meets a plain write, never HDF5's)."""
    import xarray as xr

    buf = io.BytesIO()
    if isinstance(result, xr.DataTree):
        tree = with_conventions(result.copy())
        tree.attrs["dualrotor_schema"] = SCHEMA
        tree.attrs.setdefault("dualrotor_jax_version", __version__)
        tree.attrs[DIGEST_ATTR] = result_digest(tree)
        encoding = {node.path: _encoding(node.to_dataset(inherit=False)) for node in tree.subtree if node.has_data}
        tree.to_netcdf(buf, engine="h5netcdf", encoding=encoding)
    else:
        ds = _stamp(result)
        ds.attrs[DIGEST_ATTR] = result_digest(ds)
        ds.to_netcdf(buf, engine="h5netcdf", encoding=_encoding(ds))
    return buf.getvalue()


def write_atomically(dest: pathlib.Path, data: bytes, check=None) -> pathlib.Path:
    """Write ``data`` to a temporary file beside ``dest`` (the umask decides its mode),
    fsync it, ``check(tmp)`` it, rename it over ``dest`` and fsync the folder: ``dest``
    holds its previous content or ``data``, whenever the process dies. A full disk or
    a file-size limit is one :class:`WriteError` line, ``dest`` untouched."""
    tmp = dest.with_name(f".{dest.name}.{secrets.token_hex(4)}.tmp")
    try:
        write_whole(tmp, data, os.O_CREAT | os.O_EXCL)
        if check is not None:
            check(tmp)
        os.replace(tmp, dest)
        fsync_folder(dest.parent)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        kept = "its previous content is untouched" if dest.exists() else "nothing was written"
        raise WriteError(exc.errno, f"{dest}: could not be written ({exc.strerror or exc}; a full disk or a "
                         f"file-size limit?); {kept}.") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return dest


def save(result, path) -> pathlib.Path:
    """Write a sweep/study ``Dataset`` (or a ``DataTree`` of them), a jump table, an
    operating point or a Campbell diagram to HDF5, atomically (:func:`write_atomically`).

    Variables are compressed (zlib, shuffle) and checksummed (fletcher32); the
    CF-1.10 attributes (:mod:`~dualrotor_jax._results.cf`) are brought up to date with
    the result's ``parameters``; the result's SHA-256 goes into
    ``attrs["dualrotor_sha256"]``. The file is verified by reading it back before it
    replaces ``path``. Anything else (:func:`result_kind` None) is refused. Returns
    the resolved path.
    """
    import xarray as xr

    if not isinstance(result, (xr.Dataset, xr.DataTree)):
        raise TypeError(f"save: expected an xarray Dataset or DataTree, got {type(result).__name__}.")
    if result_kind(result) is None:
        raise InputError("save: not a dualrotor-jax result (a sweep, a study, a jump table, an operating point or a "
                         "Campbell diagram); write other data with xarray's to_netcdf.")
    dest = check_output_path(path)
    write_atomically(dest, _netcdf_bytes(result), check=load)  # read back whole: checksums and digest
    LOG.info("wrote %s (%.1f MB)", dest, dest.stat().st_size / 1e6)
    return dest


def remove_leftovers(dest: pathlib.Path) -> list[pathlib.Path]:
    """Remove the temporary files a killed writer of ``dest`` (or of its checkpoint)
    left beside it; call it only while holding ``dest``'s lock. Returns them."""
    # exactly the names write_atomically and Checkpoint.start give, no other output's
    ours = re.compile(rf"\.{re.escape(dest.name)}\.([0-9a-f]{{8}}|partial\.[0-9]+)\.tmp")
    found = []
    for tmp in dest.parent.glob(f".{glob.escape(dest.name)}.*.tmp"):
        if ours.fullmatch(tmp.name) and tmp.is_file() and not tmp.is_symlink():
            tmp.unlink(missing_ok=True)
            found.append(tmp)
    return found


def result_attrs(path) -> tuple[dict, bool]:
    """Root attrs of an HDF5 file, and whether it has groups (a DataTree)."""
    import h5py

    with h5py.File(path, "r") as f:
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        return attrs, any(isinstance(v, h5py.Group) for v in f.values())


def _is_checkpoint(p: pathlib.Path) -> bool:
    with open(p, "rb") as f:
        return f.read(len(PARTIAL_MAGIC)) == PARTIAL_MAGIC


def _open(p: pathlib.Path, groups: bool):
    import xarray as xr

    if groups:
        return xr.open_datatree(p, engine="h5netcdf", phony_dims="sort").load()
    with xr.open_dataset(p, engine="h5netcdf", phony_dims="sort") as ds:
        return ds.load()


def load(path, *, verify: bool = True) -> xr.Dataset | xr.DataTree:
    """Read a result written by :func:`save`: a ``Dataset``, or a ``DataTree`` for a
    one-at-a-time study, a jump table, an operating point or a Campbell diagram. Refuses missing,
    empty, truncated and foreign files (other HDF5, or no result of this package),
    and, with ``verify`` (the default), files whose SHA-256 is missing or does not
    match their data (damaged or edited); ``verify=False`` reads them for
    inspection. HDF5's fletcher32 checksums are always checked."""
    p = pathlib.Path(path).expanduser()
    if not p.is_file():
        raise ResultFileError(f"{str(p)!r}: no such file.")
    if p.stat().st_size == 0:
        raise ResultFileError(f"{str(p)!r}: empty file, not a dualrotor-jax result.")
    if _is_checkpoint(p):
        raise ResultFileError(
            f"{str(p)!r}: the checkpoint of an interrupted run, not a result; complete it with "
            f"`dualrotor run STUDY.toml -o {p.name.removesuffix('.partial')} --resume`."
        )
    try:
        root, groups = result_attrs(p)
    except Exception as exc:
        raise ResultFileError(
            f"{str(p)!r}: cannot be read as HDF5/netCDF (truncated or not HDF5?): {exc}"
        ) from None
    schema = root.get("dualrotor_schema")
    if schema == PARTIAL_SCHEMA:
        raise ResultFileError(
            f"{str(p)!r}: the partial file of an interrupted run of an earlier version ({root.get('completed_chunks')} "
            f"of {root.get('n_chunks')} chunks), not a result."
        )
    if schema is None:
        raise ResultFileError(f"{str(p)!r}: not a dualrotor-jax result (no 'dualrotor_schema' attribute).")
    if schema != SCHEMA:
        raise ResultFileError(f"{str(p)!r}: result schema {schema!r}; this version reads {SCHEMA!r}.")
    try:
        result = _open(p, groups)
    except Exception as exc:  # fletcher32 failures surface here, as h5py OSErrors
        raise ResultFileError(f"{str(p)!r}: cannot be read as a dualrotor-jax result (damaged?): {' '.join(str(exc).split())}") from None
    if result_kind(result) is None:
        raise ResultFileError(f"{str(p)!r}: carries the dualrotor-jax schema but holds no result of it (no sweep, "
                              "study, jump table, operating point or Campbell diagram); open it with xarray.")
    verified = verify_digest(result) if verify else True
    if verified is None:
        raise ResultFileError(
            f"{str(p)!r}: has no SHA-256 digest ({DIGEST_ATTR!r}), so it cannot be verified (written by other "
            "software, or edited); load(path, verify=False) (dualrotor info --no-verify) inspects it."
        )
    if verified is False:
        raise ResultFileError(
            f"{str(p)!r}: damaged or edited: its data do not match the SHA-256 stored when it was written; "
            "recompute it (or load(path, verify=False) to inspect it)."
        )
    return result
