"""Result files: HDF5 through xarray's ``h5netcdf`` engine, written atomically.

A file is written to a temporary name beside its destination and renamed over it
only once complete, so a failed or interrupted write never leaves a partial file at
the destination. Every file carries ``dualrotor_schema`` and the package version;
:func:`load` refuses files without them, and truncated or foreign HDF5 files, with a
clear message.
"""

from __future__ import annotations

import logging
import os
import pathlib
import tempfile

import xarray as xr

from .._version import __version__
from .cf import with_conventions
from .checkpoint import PARTIAL_SCHEMA

__all__ = ["save", "load", "SCHEMA", "ResultFileError"]

#: Version of the layout of result files (attrs, dims, variable names).
SCHEMA = "dualrotor-jax/1"


LOG = logging.getLogger(__name__)


class ResultFileError(ValueError):
    """A file is not a readable dualrotor-jax result."""


def _encoding(ds: xr.Dataset) -> dict:
    enc = {}
    for name, var in ds.variables.items():
        if var.dtype.kind in "fiub" and var.ndim > 0:
            enc[name] = {"zlib": True, "complevel": 4, "shuffle": True}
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
        raise ValueError(f"output {str(p)!r} is a directory, not a file path.")
    if not p.parent.is_dir():
        raise ValueError(f"output folder {str(p.parent)!r} does not exist.")
    if not os.access(p.parent, os.W_OK):
        raise ValueError(f"output folder {str(p.parent)!r} is not writable.")
    return p


def save(result, path) -> pathlib.Path:
    """Write a sweep/study ``Dataset`` (or a ``DataTree`` of them) to HDF5, atomically.

    Variables are compressed (zlib, shuffle); the CF-1.10 attributes
    (:mod:`~dualrotor_jax._results.cf`) are brought up to date with the result's
    ``parameters``. Returns the resolved path.
    """
    dest = check_output_path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    os.close(fd)
    try:
        if isinstance(result, xr.DataTree):
            tree = with_conventions(result.copy())
            tree.attrs["dualrotor_schema"] = SCHEMA
            tree.attrs.setdefault("dualrotor_jax_version", __version__)
            encoding = {
                node.path: _encoding(node.to_dataset(inherit=False))
                for node in tree.subtree
                if node.has_data
            }
            tree.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)
        elif isinstance(result, xr.Dataset):
            ds = _stamp(result)
            ds.to_netcdf(tmp, engine="h5netcdf", encoding=_encoding(ds))
        else:
            raise TypeError(f"save: expected an xarray Dataset or DataTree, got {type(result).__name__}.")
        os.replace(tmp, dest)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise
    LOG.info("wrote %s (%.1f MB)", dest, dest.stat().st_size / 1e6)
    return dest


def _root(path: pathlib.Path) -> tuple[dict, bool]:
    """Root attrs of an HDF5 file, and whether it has groups (a DataTree)."""
    import h5py

    with h5py.File(path, "r") as f:
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        return attrs, any(isinstance(v, h5py.Group) for v in f.values())


def load(path) -> xr.Dataset | xr.DataTree:
    """Read a result written by :func:`save`: a ``Dataset``, or a ``DataTree`` for a
    one-at-a-time study. Refuses missing, empty, truncated and foreign files."""
    p = pathlib.Path(path).expanduser()
    if not p.is_file():
        raise ResultFileError(f"{str(p)!r}: no such file.")
    if p.stat().st_size == 0:
        raise ResultFileError(f"{str(p)!r}: empty file, not a dualrotor-jax result.")
    try:
        root, groups = _root(p)
    except Exception as exc:
        raise ResultFileError(
            f"{str(p)!r}: cannot be read as HDF5/netCDF (truncated or not HDF5?): {exc}"
        ) from None
    schema = root.get("dualrotor_schema")

    if schema == PARTIAL_SCHEMA:
        raise ResultFileError(
            f"{str(p)!r}: the partial file of an interrupted run ({root.get('completed_chunks')} of "
            f"{root.get('n_chunks')} chunks); complete it with `dualrotor run STUDY.toml -o {p.name} --resume`."
        )
    if schema is None:
        raise ResultFileError(f"{str(p)!r}: not a dualrotor-jax result (no 'dualrotor_schema' attribute).")
    if schema != SCHEMA:
        raise ResultFileError(f"{str(p)!r}: result schema {schema!r}; this version reads {SCHEMA!r}.")
    try:
        if groups:
            result = xr.open_datatree(p, engine="h5netcdf", phony_dims="sort").load()
        else:
            with xr.open_dataset(p, engine="h5netcdf", phony_dims="sort") as ds:
                result = ds.load()
    except Exception as exc:
        raise ResultFileError(f"{str(p)!r}: cannot be read as a dualrotor-jax result: {exc}") from None
    return result
