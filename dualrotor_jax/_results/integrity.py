"""Checksums of results and of checkpoint chunks: nothing damaged is ever carried on.

A result file carries two layers. HDF5's fletcher32 filter on every array catches a
damaged storage chunk when it is read; the SHA-256 digest of the whole result
(:func:`result_digest`, stored in ``attrs["dualrotor_sha256"]``) catches everything
else, including an edit that rewrote the filter's checksum (h5py recomputes it on
every write). :func:`~dualrotor_jax._results.files.load`, ``dualrotor info`` and a
resume verify it. A checkpoint chunk carries the SHA-256 of its bytes
(:func:`bytes_digest`).

The digest is of what a user reads back: every variable and coordinate (name, dims,
dtype, shape and values, NaNs made canonical because netCDF's fill value turns every
NaN into the same one) and every attribute but the digest itself, node by node for a
DataTree.
"""

from __future__ import annotations

import hashlib
import json
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["DIGEST_ATTR", "result_digest", "bytes_digest", "verify_digest"]

#: The root attribute holding a result's SHA-256 (hex).
DIGEST_ATTR = "dualrotor_sha256"


def bytes_digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _attr_value(v):
    """An attribute as JSON, the same before writing and after reading back."""
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, (np.ndarray, list, tuple)):
        return [_attr_value(x) for x in np.asarray(v).ravel().tolist()]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, float):
        return repr(v)
    return v


def _update_array(h, name: str, var: xr.Variable) -> None:
    a = np.asarray(var.values)
    h.update(json.dumps([name, list(var.dims), list(a.shape), a.dtype.kind]).encode())
    if a.dtype.kind in "fc":
        a = np.where(np.isnan(a), np.nan, a)  # one NaN, as the fill value reads back
        h.update(np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("<")).tobytes())
    elif a.dtype.kind in "iub":
        h.update(np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("<")).tobytes())
    else:  # strings (the direction coordinate) and objects
        h.update("\x1f".join(str(x) for x in a.ravel()).encode())
    h.update(json.dumps({k: _attr_value(v) for k, v in sorted(var.attrs.items())}, sort_keys=True).encode())


def _update_dataset(h, ds: xr.Dataset, attrs: dict) -> None:
    for name in sorted(ds.variables, key=str):
        _update_array(h, str(name), ds.variables[name])
    shown = {k: _attr_value(v) for k, v in attrs.items() if k != DIGEST_ATTR}
    h.update(json.dumps(shown, sort_keys=True).encode())


def result_digest(result) -> str:
    """SHA-256 (hex) of a result ``Dataset`` or ``DataTree``, as stored and as read back."""
    import xarray as xr

    h = hashlib.sha256()
    if isinstance(result, xr.DataTree):
        for node in sorted(result.subtree, key=lambda n: n.path):
            h.update(node.path.encode())
            _update_dataset(h, node.to_dataset(inherit=False), dict(node.attrs))
    elif isinstance(result, xr.Dataset):
        _update_dataset(h, result, dict(result.attrs))
    else:
        raise TypeError(f"result_digest: expected an xarray Dataset or DataTree, got {type(result).__name__}.")
    return h.hexdigest()


def verify_digest(result) -> bool | None:
    """Whether ``result``'s stored digest matches its content; ``None`` if it has none
    (a file written before digests were stored)."""
    stored = result.attrs.get(DIGEST_ATTR)
    if stored is None:
        return None
    return result_digest(result) == str(stored)
