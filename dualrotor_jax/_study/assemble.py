"""From integrated members to labelled study datasets.

The members' sweep dataset (dim ``member``) is cut into each view of the study; the
thermal network is evaluated on it for every combination of the view's thermal-only
values (which become dims of their own); the dynamic axes become dims (product) or a
``point`` dim (zip); every axis is labelled with its unit; the view's member table
(:mod:`~dualrotor_jax._results.members`: each grid point's parameter set), the study's
record and its base parameters go into the result.
"""

from __future__ import annotations

import dataclasses
import json

import jax
import numpy as np
import xarray as xr

from .._params.batch import take_members
from .._params.groups import Params
from .._results.members import drop_member_table, with_member_table
from .._thermal.response import thermal_dataset
from .axes import axis_points
from .definition import StudyDefinition
from .plan import StudyView

__all__ = ["view_dataset", "study_attrs"]


def _members(ds: xr.Dataset, index) -> xr.Dataset:
    """The members ``index`` of the members' dataset (its table and record are the
    view's to write)."""
    return ds.isel(member=[int(i) for i in np.atleast_1d(index)])


def _with_thermal(ds: xr.Dataset, params: Params, view: StudyView, method: str) -> xr.Dataset:
    """The thermal network for every combination of thermal-only values, broadcast
    over the members; thermal axes become dims."""
    if not view.thermal_axes:
        return thermal_dataset(ds, params, view.thermal[0], method=method, record=False)
    pieces = []
    for point, thermal in zip(axis_points(view.thermal_axes), view.thermal):
        piece = thermal_dataset(ds, params, thermal, method=method, record=False)
        pieces.append(piece.expand_dims({k: [v] for k, v in point.items()}))
    merged = xr.combine_by_coords(pieces, combine_attrs="override", data_vars="all", join="outer")
    # dynamic variables were broadcast along the thermal axes: keep one copy
    for name in ds.data_vars:
        if name in merged and name != "status":
            merged[name] = ds[name]
    return merged


def _label_axes(ds: xr.Dataset, axes) -> xr.Dataset:
    for a in axes:
        if a.name in ds.coords:
            ds[a.name].attrs.update(units=a.meta.unit, long_name=a.meta.description, source=a.meta.source)
    return ds


def _order_dims(ds: xr.Dataset, leading: list[str]) -> xr.Dataset:
    tail = [d for d in ("direction", "speed") if d in ds.dims]
    lead = [d for d in leading if d in ds.dims]
    rest = [d for d in ds.dims if d not in lead and d not in tail]
    return ds.transpose(*lead, *rest, *tail)


def _zip_dataset(members_ds: xr.Dataset, members: Params, view: StudyView, method: str) -> xr.Dataset:
    """Zip mode: grid point i is member ``view.members[i]`` with the i-th thermal values."""
    pieces = []
    for m, thermal in zip(view.members, view.thermal):
        params = take_members(members, [m])
        pieces.append(thermal_dataset(_members(members_ds, [m]), params, thermal, method=method, record=False))
    ds = xr.concat(pieces, dim="member", combine_attrs="override", data_vars="all")
    ds = ds.drop_vars([c for c in ds.coords if ds[c].dims == ("member",)])
    ds = ds.rename({"member": "point"}).assign_coords(point=np.arange(len(view.members)))
    ds = ds.assign_coords({a.name: ("point", np.asarray(a.values)) for a in view.axes})
    ds["point"].attrs["long_name"] = "study point (zip mode)"
    index = xr.DataArray(np.arange(len(view.members)), dims="point")
    return _order_dims(_label_axes(ds, view.axes), ["point"]), index


def _product_index(view: StudyView) -> tuple[xr.DataArray, list[tuple[int, int]]]:
    """The parameter set of each product grid point (over the view's axes, labelled
    by their values) and the sets, ``(member, thermal set)`` pairs."""
    dyn, thermal = view.dynamic_axes, view.thermal_axes
    shape = [len(a.values) for a in dyn] + [len(a.values) for a in thermal]
    pairs: dict[tuple[int, int], int] = {}
    index = np.empty(shape, dtype=np.int64)
    n_thermal = len(view.thermal)
    for flat, idx in enumerate(np.ndindex(*shape)):
        pair = (view.members[flat // n_thermal], flat % n_thermal)
        index[idx] = pairs.setdefault(pair, len(pairs))
    axes = dyn + thermal
    coords = {a.name: np.asarray(a.values) for a in axes}
    return xr.DataArray(index, dims=[a.name for a in axes], coords=coords), list(pairs)


def _product_dataset(members_ds: xr.Dataset, members: Params, view: StudyView, method: str) -> xr.Dataset:
    """Product mode: the view's members are the outer product of its dynamic axes, in order."""
    dyn = view.dynamic_axes
    params = take_members(members, list(view.members))
    ds = _with_thermal(_members(members_ds, view.members), params, view, method)
    ds = ds.drop_vars([c for c in ds.coords if ds[c].dims == ("member",) and c not in [a.name for a in dyn]], errors="ignore")
    if dyn:
        for a in dyn:
            if a.name not in ds.coords:  # the axis has a single value: not a member coord
                ds = ds.assign_coords({a.name: ("member", np.full(ds.sizes["member"], a.values[0]))})
        if len(dyn) == 1:
            ds = ds.swap_dims(member=dyn[0].name)
        else:
            ds = ds.set_index(member=[a.name for a in dyn]).unstack("member")
    else:
        ds = ds.isel(member=0, drop=True)
    ds = _order_dims(_label_axes(ds, view.axes), [a.name for a in view.axes])
    index, pairs = _product_index(view)
    index = index.sel({d: ds[d].values for d in index.dims}).drop_vars(list(index.dims))
    return ds, index, pairs


def _sets(members: Params, view: StudyView, pairs: list[tuple[int, int]]) -> Params:
    """The parameter sets ``(member, thermal set)`` as one batch."""
    dynamic = take_members(members, [m for m, _ in pairs])
    thermal = jax.tree.map(lambda *xs: np.stack([np.asarray(x) for x in xs]), *[view.thermal[t] for _, t in pairs])
    return dataclasses.replace(dynamic, thermal=thermal)


def view_dataset(members_ds: xr.Dataset, members: Params, study: StudyDefinition, view: StudyView) -> xr.Dataset:
    """The labelled dataset of one view, with its thermal axes evaluated and its member
    table (each grid point's parameter set)."""
    members_ds = drop_member_table(members_ds)
    if study.mode == "zip":
        ds, index = _zip_dataset(members_ds, members, view, study.thermal_method)
        pairs = [(m, i) for i, m in enumerate(view.members)]
    else:
        ds, index, pairs = _product_dataset(members_ds, members, view, study.thermal_method)
    return with_member_table(ds, _sets(members, view, pairs), index)


def study_attrs(ds: xr.Dataset, study: StudyDefinition, view: StudyView) -> xr.Dataset:
    """The study's record (the view's own grid) and its base parameters, the varied
    ones marked, in the attrs."""
    record = {**study.to_record(), "grid": {a.name: list(a.values) for a in view.axes}}
    pdict = {k: dict(e) for k, e in study.base_record.items()}
    for a in view.axes:
        pdict[a.name]["varied"] = True
    ds.attrs["parameters"] = json.dumps(pdict)
    ds.attrs["study"] = json.dumps(record)
    ds.attrs["integrated_members"] = len(set(view.members))
    ds.attrs["title"] = f"dualrotor-jax study {study.name}".strip()
    return ds
