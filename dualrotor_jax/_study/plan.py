"""What a study integrates: its views and the deduplicated dynamic members they need.

A view is one dataset of the result (the whole grid, or one parameter of a
one-at-a-time study) with its axes, for each of its dynamic grid points the index of
the member that integrates it, and the thermal parameter sets it evaluates. Thermal-only
axes need no member of their own, and a grid point equal to the base (e.g. e1 = 3 um on
an e1 axis whose base is 3 um) or to a point of another view is integrated once.
:func:`build_plan` validates every grid point once, as it builds its parameters;
:func:`~dualrotor_jax._study.definition.define_study` calls it and the definition
carries the plan.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

import numpy as np

from .._params.errors import InputError
from .._params.groups import Params, ThermalParams, resolve_name
from .._params.spec import group_meta
from .axes import StudyAxis, axis_points

__all__ = ["StudyView", "StudyPlan", "build_plan", "plan_study", "chunk_lengths"]


@dataclass(frozen=True)
class StudyView:
    """One dataset of the result: its name ('' for the whole grid), its axes, the
    member integrating each of its dynamic grid points and its thermal sets (one per
    combination of its thermal-only values, in :func:`~.axes.axis_points` order; in
    zip mode one per point)."""

    name: str
    axes: tuple
    members: tuple
    thermal: tuple = ()

    @property
    def dynamic_axes(self) -> list[StudyAxis]:
        return [a for a in self.axes if not a.thermal_only]

    @property
    def thermal_axes(self) -> list[StudyAxis]:
        return [a for a in self.axes if a.thermal_only]


@dataclass(frozen=True)
class StudyPlan:
    """The views of a study and the batch of distinct dynamic members they need."""

    views: tuple
    members: Params  # a batch: every distinct dynamic grid point, in first-use order

    @property
    def n_members(self) -> int:
        return self.members.batch_shape[0]


def chunk_lengths(n_members: int, chunk_size: int) -> dict[int, int]:
    """``{chunk index: members}`` of ``n_members`` integrated ``chunk_size`` at a time."""
    size = min(chunk_size, n_members)
    return {i: min(size, n_members - start) for i, start in enumerate(range(0, n_members, size))}


def _view_points(mode: str, axes: tuple) -> list[tuple[str, tuple, list[dict], list[dict]]]:
    """``(name, axes, dynamic points, thermal points)`` of every view."""
    if mode == "one-at-a-time":
        return [(a.name, (a,), [{}] if a.thermal_only else [{a.name: v} for v in a.values],
                 [{a.name: v} for v in a.values] if a.thermal_only else [{}]) for a in axes]
    dyn = [a for a in axes if not a.thermal_only]
    thermal = [a for a in axes if a.thermal_only]
    if mode == "product":
        return [("", axes, axis_points(dyn), axis_points(thermal))]
    n_points = len(axes[0].values) if axes else 1  # zip: the i-th values of every axis form point i
    return [("", axes, [{a.name: a.values[i] for a in dyn} for i in range(n_points)],
             [{a.name: a.values[i] for a in thermal} for i in range(n_points)])]


def _stacked(base: Params, points: list[dict]) -> Params:
    """Every point (overrides by field name, SI) about ``base`` as one batch, validated
    at once; where it is refused, the first refused point is named."""
    n = len(points)
    names = sorted({k for p in points for k in p})
    changes: dict[str, dict] = {}
    for name in names:
        meta = resolve_name(name)
        values = [p.get(name, np.asarray(base.get(name)).item()) for p in points]
        changes.setdefault(meta.group, {})[meta.name] = np.asarray(values)
    groups = {}
    for gname in ("rotor", "bearing", "operating", "thermal"):
        group = getattr(base, gname)
        repeated = {name: np.repeat(np.asarray(value)[None], n, axis=0) for name, value in _leaves(group).items()}
        groups[gname] = dataclasses.replace(group, **{**repeated, **changes.get(gname, {})})
    try:
        return Params(**groups, allow_out_of_bounds=base.allow_out_of_bounds)
    except InputError:
        for ov in points:  # the point that is refused, by itself
            try:
                base.replace(**ov)
            except InputError as exc:
                raise InputError(f"grid point {ov}: {exc}") from None
        raise


def build_plan(mode: str, axes: tuple, base: Params) -> StudyPlan:
    """The views and distinct members of a study (``mode``, ``axes`` about ``base``),
    every member and every thermal set validated as it is built (the results' size was
    checked from the axis lengths before). Raises :class:`InputError` naming the first
    refused grid point."""
    keys: dict[str, int] = {}
    points: list[dict] = []
    views = []
    for name, view_axes, dyn_points, thermal_points in _view_points(mode, axes):
        index = []
        for p in dyn_points:
            p = {k: v for k, v in p.items() if np.asarray(base.get(k)) != v}  # the base itself
            key = json.dumps(sorted(p.items()))
            if key not in keys:
                keys[key] = len(points)
                points.append(p)
            index.append(keys[key])
        thermal = _stacked(base, thermal_points).thermal
        sets = tuple(ThermalParams(**{k: np.asarray(v)[i] for k, v in _leaves(thermal).items()})
                     for i in range(len(thermal_points)))
        views.append(StudyView(name=name, axes=tuple(view_axes), members=tuple(index), thermal=sets))
    return StudyPlan(views=tuple(views), members=_stacked(base, points))


def _leaves(group) -> dict:
    """``{field: value}`` of a parameter group's parameters (not its options)."""
    return {name: getattr(group, name) for name in group_meta(type(group))}


def plan_study(study) -> StudyPlan:
    """The plan of a :class:`~dualrotor_jax.StudyDefinition` (built and validated
    when the study was defined)."""
    return study.plan if study.plan is not None else build_plan(study.mode, study.axes, study.base)
