"""Result files: HDF5 through xarray's ``h5netcdf`` engine, written atomically, verified.

A file is written to a temporary name beside its destination (created with the
mode the umask gives, as any new file), fsynced, read back and verified, and only
then renamed over the destination, and the folder fsynced: the destination holds
either its previous content or the complete new result, whenever the process dies.
Every file carries ``dualrotor_schema``, the package version, HDF5's fletcher32
checksum on every array and the SHA-256 of the whole result
(:mod:`~dualrotor_jax._results.integrity`); :func:`load` verifies both and refuses
missing, truncated, foreign and damaged files with one clear line.
"""

from __future__ import annotations

import logging
import os
import pathlib
import secrets
from typing import TYPE_CHECKING

from .._params.errors import InputError
from .._version import __version__
from .cf import with_conventions
from .checkpoint import PARTIAL_MAGIC, PARTIAL_SCHEMA, fsync_folder
from .integrity import DIGEST_ATTR, result_digest, verify_digest

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["save", "load", "SCHEMA", "ResultFileError", "check_output_path", "result_attrs"]

#: Version of the layout of result files (attrs, dims, variable names).
SCHEMA = "dualrotor-jax/1"


LOG = logging.getLogger(__name__)


class ResultFileError(InputError):
    """A file is not a readable, intact dualrotor-jax result."""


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


def check_output_path(path) -> pathlib.Path:
    """Resolve ``path`` and check, before any work, that it can be written."""
    p = pathlib.Path(path).expanduser().resolve()
    if p.exists() and p.is_dir():
        raise InputError(f"output {str(p)!r} is a directory, not a file path.")
    if not p.parent.is_dir():
        raise InputError(f"output folder {str(p.parent)!r} does not exist.")
    if not os.access(p.parent, os.W_OK):
        raise InputError(f"output folder {str(p.parent)!r} is not writable.")
    return p


def _write(result, tmp: pathlib.Path) -> None:
    """The stamped result, its digest in the root attrs, into ``tmp`` (fsynced)."""
    import xarray as xr

    if isinstance(result, xr.DataTree):
        tree = with_conventions(result.copy())
        tree.attrs["dualrotor_schema"] = SCHEMA
        tree.attrs.setdefault("dualrotor_jax_version", __version__)
        tree.attrs[DIGEST_ATTR] = result_digest(tree)
        encoding = {node.path: _encoding(node.to_dataset(inherit=False)) for node in tree.subtree if node.has_data}
        tree.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)
    elif isinstance(result, xr.Dataset):
        ds = _stamp(result)
        ds.attrs[DIGEST_ATTR] = result_digest(ds)
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=_encoding(ds))
    else:
        raise TypeError(f"save: expected an xarray Dataset or DataTree, got {type(result).__name__}.")
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def save(result, path) -> pathlib.Path:
    """Write a sweep/study ``Dataset`` (or a ``DataTree`` of them) to HDF5, atomically.

    Variables are compressed (zlib, shuffle) and checksummed (fletcher32); the
    CF-1.10 attributes (:mod:`~dualrotor_jax._results.cf`) are brought up to date with
    the result's ``parameters``; the result's SHA-256 goes into
    ``attrs["dualrotor_sha256"]``. The file is verified by reading it back before it
    replaces ``path``. Returns the resolved path.
    """
    dest = check_output_path(path)
    tmp = dest.with_name(f".{dest.name}.{secrets.token_hex(4)}.tmp")
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))  # the umask decides the mode
    try:
        _write(result, tmp)
        load(tmp)  # read back whole: checksums and digest
        os.replace(tmp, dest)
        fsync_folder(dest.parent)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    LOG.info("wrote %s (%.1f MB)", dest, dest.stat().st_size / 1e6)
    return dest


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
    one-at-a-time study. Refuses missing, empty, truncated and foreign files, and,
    with ``verify`` (the default), files whose checksums or SHA-256 do not match
    their data (damaged or edited)."""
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
    if verify and verify_digest(result) is False:
        raise ResultFileError(
            f"{str(p)!r}: damaged or edited: its data do not match the SHA-256 stored when it was written; "
            "recompute it (or load(path, verify=False) to inspect it)."
        )
    return result
