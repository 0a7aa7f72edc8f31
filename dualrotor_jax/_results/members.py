"""The member table of a result: which parameter set each grid point was computed with.

Every result stores its parameter sets as data, beside the JSON record of
``attrs["parameters"]`` (which is provenance for people):

- dim ``parameter_set``: the distinct parameter sets of the result;
- ``parameter_<name>`` (a coordinate along ``parameter_set``, with ``units``,
  ``long_name``, ``symbol`` and ``source``): the value of every parameter in each set;
- ``parameter_set_index`` (a coordinate over the grid dims, the dims of the result
  other than ``direction``, ``speed``, ``order`` and ``state``): the set each grid
  point was computed with; its attrs ``allow_any_lam`` and ``allow_out_of_bounds``
  (0 or 1) are the options the sets were built with.

:func:`result_members` reads the table back as a :class:`Params` batch and the index.
A result without a table is read from its JSON record and its grid coordinates.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import json

import numpy as np

from .._params.batch import stack_params, take_members
from .._params.groups import BearingParams, OperatingParams, Params, RotorParams, ThermalParams, default_params
from .._params.spec import group_meta


if TYPE_CHECKING:
    import xarray as xr

__all__ = ["SET_DIM", "INDEX", "member_table", "with_member_table", "drop_member_table", "result_members", "grid_params"]

#: The dim of the distinct parameter sets.
SET_DIM = "parameter_set"
#: The coordinate (over the grid dims) naming each grid point's parameter set.
INDEX = "parameter_set_index"
_PREFIX = "parameter_"
_GROUPS = {"rotor": RotorParams, "bearing": BearingParams, "operating": OperatingParams, "thermal": ThermalParams}
_OPTIONS = ("allow_any_lam", "allow_out_of_bounds")
#: Dims of a result that are not grid dims.
_NOT_GRID = ("direction", "speed", "order", "state", SET_DIM)


def _variable(name: str) -> str:
    return f"{_PREFIX}{name}"


def member_table(params: Params, index) -> dict:
    """The coordinates of the table of ``params`` (one set, or a batch of sets; leaves
    that are scalars are the same in every set) and ``index`` (an int DataArray over
    the grid dims, or an int for a result without grid dims)."""
    import xarray as xr

    shape = params.batch_shape or (1,)
    coords = {}
    for gname in _GROUPS:
        group = getattr(params, gname)
        for name, meta in group_meta(type(group)).items():
            values = np.broadcast_to(np.asarray(getattr(group, name)), shape)
            attrs = {"units": meta.unit, "long_name": meta.description, "symbol": meta.symbol, "source": meta.source}
            coords[_variable(name)] = xr.Variable((SET_DIM,), np.array(values), attrs)
    index = index if isinstance(index, xr.DataArray) else xr.DataArray(np.int64(index))
    options = {"allow_any_lam": np.int8(params.operating.allow_any_lam),
               "allow_out_of_bounds": np.int8(params.allow_out_of_bounds)}
    attrs = {"long_name": f"parameter set of each grid point (index along {SET_DIM})", "units": "1", **options}
    coords[INDEX] = xr.Variable(index.dims, np.asarray(index.values, dtype=np.int64), attrs)
    return coords


def drop_member_table(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` without its member table."""
    names = [n for n in ds.variables if n == INDEX or SET_DIM in ds[n].dims]
    return ds.drop_vars(names)


def with_member_table(ds: xr.Dataset, params: Params, index) -> xr.Dataset:
    """``ds`` with the member table of ``params`` and ``index`` (:func:`member_table`),
    replacing any it had."""
    return drop_member_table(ds).assign_coords(member_table(params, index))


def _from_table(ds: xr.Dataset) -> tuple[Params, xr.DataArray]:
    index = ds[INDEX]
    allow_out = bool(index.attrs.get("allow_out_of_bounds", 0))
    groups = {}
    for gname, cls in _GROUPS.items():
        fields = {}
        for name in group_meta(cls):
            if _variable(name) not in ds.variables:
                raise ValueError(f"the result's member table lacks {_variable(name)!r}; it is not a complete "
                                 "dualrotor-jax result.")
            fields[name] = np.asarray(ds[_variable(name)].values)
        if gname == "operating":
            fields["allow_any_lam"] = bool(index.attrs.get("allow_any_lam", 0))
        groups[gname] = cls(**fields)
    # the sets as recorded, with the options they were built with: bounds the result
    # allowed are not checked again
    return Params(**groups, allow_out_of_bounds=allow_out), index.drop_vars(list(index.coords))


def _grid_dims(ds: xr.Dataset) -> tuple:
    """The grid dims of a sweep-shaped result (its dynamic load's dims but direction and
    speed); of any other dataset (an operating point), ``member`` where it has one."""
    like = ds.get("dynamic_load")
    if like is not None and {"direction", "speed"} <= set(like.dims):
        return tuple(d for d in like.dims if d not in _NOT_GRID)
    return ("member",) if "member" in ds.dims else ()


def _from_record(ds: xr.Dataset, dims: tuple) -> tuple[Params, xr.DataArray]:
    """A result without a member table: one set per point of the grid dims ``dims``,
    from the JSON record (lists over ``member`` in a batch) and the coordinates of
    varied parameters."""
    import xarray as xr

    if "parameters" not in ds.attrs:
        raise ValueError("the result records no parameters (no member table, no attrs['parameters']); "
                         "it is not a dualrotor-jax result, or pass its parameters explicitly.")
    pdict = json.loads(ds.attrs["parameters"])
    shape = tuple(ds.sizes[d] for d in dims)
    sets = []
    for idx in np.ndindex(*shape):
        point = dict(zip(dims, idx))
        values = {}
        for name, entry in pdict.items():
            if name in ds.coords and ds[name].ndim and set(ds[name].dims) <= set(dims):
                values[name] = ds[name].isel({d: point[d] for d in ds[name].dims}).item()
            elif isinstance(entry["value"], list):
                values[name] = entry["value"][point["member"]]
            else:
                values[name] = entry["value"]
        sets.append(default_params(**values))
    index = xr.DataArray(np.arange(len(sets), dtype=np.int64).reshape(shape), dims=dims)
    return stack_params(sets), index


def result_members(ds: xr.Dataset) -> tuple[Params, xr.DataArray]:
    """``(sets, index)``: the parameter sets of a result (a :class:`Params` batch along
    the ``parameter_set`` dim) and ``index``, an int DataArray over the result's grid
    dims giving each grid point's set (``take_members(sets, index.values)`` are the
    grid points' parameters). Read from the member table; bounds that the result was
    allowed to exceed (``allow_out_of_bounds``) and ``|lam| <= 1`` where it allowed
    it are not refused. A result without a table (an older file, a dataset built by
    hand) is read from ``attrs["parameters"]`` and its grid coordinates."""
    import xarray as xr

    if not isinstance(ds, xr.Dataset):
        raise TypeError(f"expected the xarray Dataset of a result, got {type(ds).__name__}.")
    if INDEX in ds.variables:
        return _from_table(ds)
    return _from_record(ds, _grid_dims(ds))


def grid_params(ds: xr.Dataset, grid_dims: tuple) -> Params:
    """The parameter set of every point of the grid dims ``grid_dims`` of a variable of
    ``ds`` (a batch, flattened in C order): dims of the grid the sets do not vary along
    are broadcast; along dims of the sets the variable does not vary along (the thermal
    axes of a study, for a dynamic variable) the first set is taken."""
    sets, index = _from_table(ds) if INDEX in ds.variables else _from_record(ds, tuple(grid_dims))
    index = index.isel({d: 0 for d in index.dims if d not in grid_dims})
    index = index.expand_dims({d: ds.sizes[d] for d in grid_dims if d not in index.dims}).transpose(*grid_dims)
    return take_members(sets, np.asarray(index.values).reshape(-1))
