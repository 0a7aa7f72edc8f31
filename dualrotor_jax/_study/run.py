"""Whole parametric studies in one call: ``run_study``.

A study varies any parameters over value lists (a grid) and runs the run-up /
run-down of every grid point. Parameters that enter only the thermal model (nu,
T_inf, f_l, ...) never cause an integration: the dynamics are integrated once per
*dynamic* grid point and the thermal network is evaluated on them for every thermal
value (broadcasting). The dynamic members are flattened into a batch and integrated
in chunks of ``chunk_size`` (bounded memory), every chunk through the same compiled
program (the last chunk is padded), with a step schedule common to the whole study.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from .._engine.config import SweepConfig
from .._params.spec import ParamMeta
from .._params.batch import stack_params
from .._params.groups import Params, default_params, resolve_name
from .._results.dataset import select_members, sweep_dataset
from .._engine.schedule import check_physics, check_speeds, make_schedule
from .._params.units import to_unit
from .._engine.x64 import float64

from .._results.checkpoint import Checkpoint
from .._results.files import check_output_path, save
from .._thermal.response import thermal_response
from .._version import __version__
from .executor import LocalExecutor, resolve_executor

__all__ = ["run_study", "StudyAxis", "build_axes", "MODES"]

MODES = ("product", "zip", "one-at-a-time")

_THERMAL_GROUP = "thermal"


@dataclass(frozen=True)
class StudyAxis:
    """One varied parameter: its metadata and its values in SI units."""

    meta: ParamMeta
    values: tuple

    @property
    def name(self) -> str:
        return self.meta.name

    @property
    def thermal_only(self) -> bool:
        return self.meta.group == _THERMAL_GROUP


def build_axes(grid: Mapping[str, Sequence]) -> list[StudyAxis]:
    """Validate a grid ``{name: values}`` (names by field or paper symbol, values SI
    numbers or unit strings) into :class:`StudyAxis` objects, in order."""
    if not isinstance(grid, Mapping):
        raise TypeError(f"grid: expected a mapping of parameter names to value lists, got {type(grid).__name__}.")
    axes: list[StudyAxis] = []
    seen: dict[str, str] = {}
    for key, values in grid.items():
        meta = resolve_name(key)
        if meta.name in seen:
            raise ValueError(f"grid: {key!r} and {seen[meta.name]!r} both name the parameter {meta.name!r}.")
        seen[meta.name] = key
        if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
            raise ValueError(f"grid.{key}: expected a list of values, got {values!r}.")
        vals = [to_unit(v, meta.unit, name=f"grid.{key}") for v in values]
        if not vals:
            raise ValueError(f"grid.{key}: empty list of values.")
        try:
            arr = np.asarray(vals, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"grid.{key}: values must be numbers or strings with units, got {values!r}.") from None
        if arr.ndim != 1:
            raise ValueError(f"grid.{key}: expected a flat list of values.")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"grid.{key}: every value must be finite, got {values!r}.")
        if len(np.unique(arr)) != len(arr):
            dup = [v for v in arr if np.sum(arr == v) > 1][0]
            raise ValueError(f"grid.{key}: duplicate value {dup!r} ({meta.unit}).")
        if meta.name == "Nb":
            if not np.all(arr == np.round(arr)):
                raise ValueError(f"grid.{key}: roller numbers must be integers, got {values!r}.")
            vals = tuple(int(v) for v in arr)
        else:
            vals = tuple(float(v) for v in arr)
        axes.append(StudyAxis(meta=meta, values=vals))
    return axes


def _check_points(base: Params, points: list[dict]) -> list[Params]:
    """Every grid point as a validated parameter set (errors name the point)."""
    out = []
    for ov in points:
        try:
            out.append(base.replace(**ov) if ov else base)
        except ValueError as exc:
            raise ValueError(f"grid point {ov}: {exc}") from None
    return out


def _progress(total: int, enabled: bool | None, desc: str):
    from tqdm.auto import tqdm

    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, disable=not enabled or total <= 1, desc=desc, unit="chunk", file=sys.stderr)


def n_chunks(n_members: int, chunk_size: int) -> int:
    return (n_members + min(chunk_size, n_members) - 1) // min(chunk_size, n_members)


def integrate_members(
    members: list[Params],
    speeds: np.ndarray,
    config: SweepConfig,
    *,
    chunk_size: int,
    progress: bool | None = None,
    checkpoint=None,
    executor=None,
) -> xr.Dataset:
    """Dynamics of a list of members, chunked: a sweep dataset with a ``member`` dim.

    All chunks share one step schedule (that of the whole member list) and one
    roller padding, hence one compiled program; the last chunk is padded with
    copies of its last member, which are dropped. With a
    :class:`~dualrotor_jax._checkpoint.Checkpoint`, chunks it already holds are
    taken from it and every new chunk is written to it as soon as it is done. The
    chunks run on ``executor`` (see :mod:`dualrotor_jax._executor`).
    """

    everyone = stack_params(members)
    check_physics(everyone)
    schedule = make_schedule(everyone, speeds, config)
    n_max = int(np.max(everyone.bearing.Nb))
    n = len(members)
    size = min(chunk_size, n)
    outs: dict[int, dict] = {}
    tasks = {}
    for index, start in enumerate(range(0, n, size)):
        chunk = members[start : start + size]
        stored = checkpoint.done(index) if checkpoint is not None else None
        if stored is not None:
            outs[index] = stored
        else:
            batch = stack_params(chunk + [chunk[-1]] * (size - len(chunk)))
            tasks[index] = (batch, schedule, config, n_max)
    lengths = {i: len(members[i * size : (i + 1) * size]) for i in range(n_chunks(n, chunk_size))}
    executor = LocalExecutor() if executor is None else executor

    with _progress(len(lengths), progress, "dynamics") as bar:
        bar.update(len(outs))

        def done(index, out):
            stored = {k: v[: lengths[index]] for k, v in out.items()}
            outs[index] = stored
            if checkpoint is not None:
                checkpoint.write(index, stored)
            bar.update(1)

        executor.run(tasks, done)
    out = {k: np.concatenate([outs[i][k] for i in sorted(outs)]) for k in outs[0]}
    return sweep_dataset(out, schedule, everyone, config, batched=True)


def _thermal_points(base: Params, axes: list[StudyAxis]):
    combos = list(itertools.product(*[a.values for a in axes])) if axes else [()]
    return [dict(zip([a.name for a in axes], c)) for c in combos]


def _with_thermal(ds_members: xr.Dataset, base: Params, thermal_axes: list[StudyAxis], method: str) -> xr.Dataset:
    """Evaluate the thermal network for every combination of thermal-only values,
    broadcasting over the members; thermal axes become dims."""

    if not thermal_axes:
        return thermal_response(ds_members, base.thermal, method=method)
    pieces = []
    for point in _thermal_points(base, thermal_axes):
        thermal = base.replace(**point).thermal
        pieces.append(thermal_response(ds_members, thermal, method=method).expand_dims({k: [v] for k, v in point.items()}))
    merged = xr.combine_by_coords(pieces, combine_attrs="override", data_vars="all", join="outer")
    # dynamic variables were broadcast along the thermal axes: keep one copy
    for name in ds_members.data_vars:
        if name in merged and name != "status":
            merged[name] = ds_members[name]
    return merged


def _label_axes(ds: xr.Dataset, axes: list[StudyAxis]) -> xr.Dataset:
    for a in axes:
        if a.name in ds.coords:
            ds[a.name].attrs.update(units=a.meta.unit, long_name=a.meta.description, source=a.meta.source)
    return ds


def _order_dims(ds: xr.Dataset, leading: list[str]) -> xr.Dataset:
    tail = [d for d in ("direction", "speed") if d in ds.dims]
    lead = [d for d in leading if d in ds.dims]
    rest = [d for d in ds.dims if d not in lead and d not in tail]
    return ds.transpose(*lead, *rest, *tail)


def _grid_dataset(ds_members, member_index, base, axes, mode, method) -> xr.Dataset:
    """Select the members of one grid, evaluate its thermal axes and give it dims."""
    dyn = [a for a in axes if not a.thermal_only]
    therm = [a for a in axes if a.thermal_only]
    if mode == "zip":
        pieces = []
        for i, m in enumerate(member_index):
            point = {a.name: a.values[i] for a in therm}
            thermal = base.replace(**point).thermal if point else base.thermal
            pieces.append(thermal_response(select_members(ds_members, [m]), thermal, method=method))
        ds = xr.concat(pieces, dim="member", combine_attrs="override", data_vars="all")
        ds = ds.drop_vars([c for c in ds.coords if ds[c].dims == ("member",)])
        ds = ds.rename({"member": "point"}).assign_coords(point=np.arange(len(member_index)))
        ds = ds.assign_coords({a.name: ("point", np.asarray(a.values)) for a in axes})
        ds["point"].attrs["long_name"] = "study point (zip mode)"
        return _order_dims(_label_axes(ds, axes), ["point"])
    # product: members are the outer product of the dynamic axes, in order
    ds = _with_thermal(select_members(ds_members, member_index), base, therm, method)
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
    return _order_dims(_label_axes(ds, axes), [a.name for a in axes])


def _study_attrs(ds: xr.Dataset, definition: dict, base: Params, n_members: int) -> xr.Dataset:
    pdict = base.to_dict()
    for name in definition["grid"]:
        meta = resolve_name(name)
        pdict[meta.name]["varied"] = True
    ds.attrs["parameters"] = json.dumps(pdict)
    ds.attrs["study"] = json.dumps(definition)
    ds.attrs["integrated_members"] = int(n_members)
    ds.attrs["title"] = f"dualrotor-jax study {definition.get('name', '')}".strip()
    return ds


def study_digest(definition: dict, base: Params) -> str:
    """Hash of everything that determines a study's result, and the package version."""


    payload = {k: v for k, v in definition.items() if k != "name"}
    payload["base_parameters"] = {k: e["value"] for k, e in base.to_dict().items()}
    payload["version"] = __version__
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]


#: Bytes of results per (member, thermal combination, speed, direction): about 40
#: float64 variables.
_BYTES_PER_POINT = 40 * 8


def estimate_memory(n_members: int, n_thermal: int, n_speeds: int, *, limit: float | None = None) -> int:
    """Refuse a study whose results would not fit in memory (before running)."""
    need = n_members * n_thermal * n_speeds * 2 * _BYTES_PER_POINT
    if limit is None:
        try:
            limit = 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError, AttributeError):  # pragma: no cover
            limit = 8e9
    if need > limit:
        raise ValueError(
            f"the study's results would take about {need / 1e9:.1f} GB "
            f"({n_members} dynamic members x {n_thermal} thermal combinations x {n_speeds} speeds x 2 directions), "
            f"more than the {limit / 1e9:.1f} GB allowed (half this machine's memory); split the grid."
        )
    return need


@float64
def run_study(
    grid: Mapping[str, Sequence],
    speeds,
    *,
    params: Params | None = None,
    mode: str = "product",
    config: SweepConfig | None = None,
    chunk_size: int = 64,
    progress: bool | None = None,
    thermal_method: str = "direct",
    name: str = "",
    description: str = "",
    output=None,
    resume: bool = False,
    overwrite: bool = False,
    executor=None,
    threads: int | None = None,
):
    """Run a whole parametric study in one call.

    Parameters
    ----------
    grid : mapping
        ``{parameter: values}``; names are field names or the paper's symbols
        (``lam``, ``e1``, ``e2``, ``delta0``, ``Kb``, ``Nb``, ``nu``, ``T_inf``, ...),
        values SI numbers or strings with units (``["3 um", "5 um"]``).
    speeds : array-like (rad/s)
        LP speeds of the run-up, strictly increasing; the run-down visits them back.
    params : Params, optional
        The base set the grid varies (default: :func:`default_params`).
    mode : {"product", "zip", "one-at-a-time"}
        ``product``: outer product of the grid, one dim per parameter; ``zip``: the
        lists are paired (equal lengths), dim ``point``; ``one-at-a-time``: each
        parameter varied alone about the base (the paper's Figs. 12-19), returned
        as an ``xarray.DataTree`` with one dataset per parameter.
    config : SweepConfig, optional
        Step rule and windows.
    chunk_size : int
        Members integrated per compiled call (bounds memory).
    progress : bool, optional
        Progress bar over chunks; default: on when stderr is a terminal.
    thermal_method : {"direct", "gauss-seidel"}
        Solver of the thermal network.
    name : str
        The study's name, recorded in the result.
    output : path-like, optional
        Write the result there (HDF5, atomically), and checkpoint every finished
        chunk there while running, so that an interrupted run can be resumed.
    resume : bool
        With ``output``: reuse the chunks of an interrupted run of the same study
        (refused if the study definition or the package version differ).
    overwrite : bool
        With ``output``: replace an existing file (never done silently).
    executor : optional
        Where the chunks run: ``None`` (this process), a ``distributed.Client``, a
        Dask scheduler address, or a number of local worker processes. Results are
        bitwise those of a single-process run with the same ``chunk_size``.
    threads : int, optional
        In this process: threads each chunk is split over (default 1, or
        ``$DUALROTOR_THREADS``); results do not depend on it. Dask workers run one.

    Returns
    -------
    xarray.Dataset or xarray.DataTree
        Grid dims (with units) beside ``direction`` and ``speed``; attrs
        ``study`` (the definition, JSON), ``integrated_members`` and the provenance
        of :func:`sweep`.
    """
    if mode not in MODES:
        raise ValueError(f"mode: {mode!r} is not one of {', '.join(MODES)}.")
    if not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise ValueError(f"chunk_size: must be an integer >= 1, got {chunk_size!r}.")
    if thermal_method not in ("direct", "gauss-seidel"):
        raise ValueError(f"thermal_method: {thermal_method!r} is not 'direct' or 'gauss-seidel'.")
    config = SweepConfig() if config is None else config
    speeds = check_speeds(speeds)
    base = default_params() if params is None else params
    if not isinstance(base, Params) or base.batch_shape != ():
        raise TypeError("params: expected one Params set (the base of the study).")
    axes = build_axes(grid)
    if mode == "zip" and axes:
        lengths = {a.name: len(a.values) for a in axes}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"grid: zip mode needs lists of equal length, got {lengths}.")

    # -- the dynamic members every view needs, deduplicated ------------------------
    views: list[tuple[str, list[StudyAxis], list[dict]]] = []
    if mode == "one-at-a-time":
        if not axes:
            raise ValueError("grid: one-at-a-time mode needs at least one parameter.")
        for a in axes:
            dyn_points = [{a.name: v} for v in a.values] if not a.thermal_only else [{}]
            views.append((a.name, [a], dyn_points))
    else:
        dyn = [a for a in axes if not a.thermal_only]
        if mode == "product":
            dyn_points = [dict(zip([a.name for a in dyn], c)) for c in itertools.product(*[a.values for a in dyn])] if dyn else [{}]
        else:
            n_points = len(axes[0].values) if axes else 1
            dyn_points = [{a.name: a.values[i] for a in dyn} for i in range(n_points)]
        views.append(("", axes, dyn_points))

    keys: dict[str, int] = {}
    members: list[dict] = []
    view_index = []
    for _, _, points in views:
        idx = []
        for p in points:
            # a point equal to the base set (e.g. e1 = 3 um in an e1 axis) is the base
            p = {k: v for k, v in p.items() if np.asarray(base.get(k)) != v}
            key = json.dumps(sorted(p.items()))
            if key not in keys:
                keys[key] = len(members)
                members.append(p)
            idx.append(keys[key])
        view_index.append(idx)
    n_thermal = max(int(np.prod([len(a.values) for a in v[1] if a.thermal_only])) for v in views)
    estimate_memory(len(members), n_thermal, speeds.size)
    member_params = _check_points(base, members)
    # thermal values are validated too, before anything is compiled
    for _, vaxes, _ in views:
        _check_points(base, _thermal_points(base, [a for a in vaxes if a.thermal_only]))

    definition = {
        "name": name,
        "description": description,
        "mode": mode,
        "grid": {a.name: list(a.values) for a in axes},
        "units": {a.name: a.meta.unit for a in axes},
        "speeds_rad_s": speeds.tolist(),
        "params": {},
        "solver": config.to_dict(),
        "chunk_size": int(chunk_size),
        "thermal_method": thermal_method,
    }
    checkpoint = None
    if output is not None:
        output = check_output_path(output)
        if output.exists() and not (resume or overwrite):
            raise ValueError(f"{output} exists; pass overwrite=True (--force) to replace it or resume=True (--resume).")
        checkpoint = Checkpoint(
            output, study_digest(definition, base), n_chunks(len(members), chunk_size),
            definition=definition, resume=resume,
        )

    runner = resolve_executor(executor, threads=threads)
    try:
        ds_members = integrate_members(
            member_params, speeds, config, chunk_size=chunk_size, progress=progress,
            checkpoint=checkpoint, executor=runner,
        )
    finally:
        if runner is not executor:
            runner.close()

    results = []
    for (vname, vaxes, _), idx in zip(views, view_index):
        ds = _grid_dataset(ds_members, idx, base, vaxes, "zip" if mode == "zip" else "product", thermal_method)
        ds = _study_attrs(ds, {**definition, "grid": {a.name: list(a.values) for a in vaxes}}, base, len(set(idx)))
        results.append((vname, ds))
    digest = study_digest(definition, base)
    if mode != "one-at-a-time":
        result = results[0][1]
        result.attrs["integrated_members"] = len(members)
    else:
        result = xr.DataTree.from_dict({f"/{vname}": ds for vname, ds in results})
        result.attrs.update(
            {
                "title": f"dualrotor-jax one-at-a-time study {name}".strip(),
                "study": json.dumps(definition),
                "integrated_members": len(members),
                "parameters": json.dumps(base.to_dict()),
                "dualrotor_jax_version": ds_members.attrs["dualrotor_jax_version"],
            }
        )
    result.attrs["study_digest"] = digest
    if output is not None:
        save(result, output)
    return result
