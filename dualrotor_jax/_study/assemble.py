"""From integrated members to labelled study datasets.

The members' sweep dataset (dim ``member``) is cut into each view of the study; the
thermal network is evaluated on it for every combination of the view's thermal-only
values (which become dims of their own); the dynamic axes become dims (product) or a
``point`` dim (zip); every axis is labelled with its unit; the study's record and
base parameters go into the attrs.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from .._params.batch import take_members
from .._params.groups import Params
from .._results.dataset import select_members
from .._thermal.response import thermal_dataset
from .axes import StudyAxis, axis_points
from .definition import StudyDefinition
from .plan import StudyView

__all__ = ["view_dataset", "study_attrs"]


def _with_thermal(ds: xr.Dataset, params: Params, base: Params, thermal_axes: list[StudyAxis], method: str) -> xr.Dataset:
    """The thermal network for every combination of thermal-only values, broadcast
    over the members; thermal axes become dims."""
    if not thermal_axes:
        return thermal_dataset(ds, params, base.thermal, method=method)
    pieces = []
    for point in axis_points(thermal_axes):
        thermal = base.replace(**point).thermal
        pieces.append(thermal_dataset(ds, params, thermal, method=method).expand_dims({k: [v] for k, v in point.items()}))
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


def _zip_dataset(members_ds: xr.Dataset, members: Params, base: Params, view: StudyView, method: str) -> xr.Dataset:
    """Zip mode: grid point i is member ``view.members[i]`` with the i-th thermal values."""
    pieces = []
    for i, m in enumerate(view.members):
        point = {a.name: a.values[i] for a in view.thermal_axes}
        thermal = base.replace(**point).thermal if point else base.thermal
        params = take_members(members, [m])
        pieces.append(thermal_dataset(select_members(members_ds, [m], params), params, thermal, method=method))
    ds = xr.concat(pieces, dim="member", combine_attrs="override", data_vars="all")
    ds = ds.drop_vars([c for c in ds.coords if ds[c].dims == ("member",)])
    ds = ds.rename({"member": "point"}).assign_coords(point=np.arange(len(view.members)))
    ds = ds.assign_coords({a.name: ("point", np.asarray(a.values)) for a in view.axes})
    ds["point"].attrs["long_name"] = "study point (zip mode)"
    return _order_dims(_label_axes(ds, view.axes), ["point"])


def _product_dataset(members_ds: xr.Dataset, members: Params, base: Params, view: StudyView, method: str) -> xr.Dataset:
    """Product mode: the view's members are the outer product of its dynamic axes, in order."""
    dyn = view.dynamic_axes
    params = take_members(members, list(view.members))
    ds = _with_thermal(select_members(members_ds, view.members, params), params, base, view.thermal_axes, method)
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
    return _order_dims(_label_axes(ds, view.axes), [a.name for a in view.axes])


def view_dataset(members_ds: xr.Dataset, members: Params, study: StudyDefinition, view: StudyView) -> xr.Dataset:
    """The labelled dataset of one view, with its thermal axes evaluated."""
    build = _zip_dataset if study.mode == "zip" else _product_dataset
    return build(members_ds, members, study.base, view, study.thermal_method)


def study_attrs(ds: xr.Dataset, study: StudyDefinition, view: StudyView) -> xr.Dataset:
    """The study's record (the view's own grid) and its base parameters, the varied
    ones marked, in the attrs."""
    record = {**study.to_record(), "grid": {a.name: list(a.values) for a in view.axes}}
    pdict = study.base.to_dict()
    for a in view.axes:
        pdict[a.name]["varied"] = True
    ds.attrs["parameters"] = json.dumps(pdict)
    ds.attrs["study"] = json.dumps(record)
    ds.attrs["integrated_members"] = len(set(view.members))
    ds.attrs["title"] = f"dualrotor-jax study {study.name}".strip()
    return ds
