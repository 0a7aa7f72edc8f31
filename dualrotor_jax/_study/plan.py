"""What a study integrates: its views and the deduplicated dynamic members they need.

A view is one dataset of the result (the whole grid, or one parameter of a
one-at-a-time study) with its axes and, for each of its dynamic grid points, the
index of the member that integrates it. Thermal-only axes need no member of their
own, and a grid point equal to the base (e.g. e1 = 3 um on an e1 axis whose base is
3 um) or to a point of another view is integrated once.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass

import numpy as np

from .._params.batch import stack_params
from .._params.groups import Params
from .axes import StudyAxis, axis_points
from .definition import StudyDefinition

__all__ = ["StudyView", "StudyPlan", "plan_study", "estimate_memory"]


@dataclass(frozen=True)
class StudyView:
    """One dataset of the result: its name ('' for the whole grid), its axes and the
    member integrating each of its dynamic grid points."""

    name: str
    axes: tuple
    members: tuple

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


def _dynamic_points(study: StudyDefinition) -> list[tuple[str, tuple, list[dict]]]:
    axes = study.axes
    if study.mode == "one-at-a-time":
        return [(a.name, (a,), [{a.name: v} for v in a.values] if not a.thermal_only else [{}]) for a in axes]
    dyn = [a for a in axes if not a.thermal_only]
    if study.mode == "product":
        points = axis_points(dyn)
    else:  # zip: the i-th values of every axis form point i
        n_points = len(axes[0].values) if axes else 1
        points = [{a.name: a.values[i] for a in dyn} for i in range(n_points)]
    return [("", axes, points)]


def _member_params(base: Params, points: list[dict]) -> list[Params]:
    """Every grid point as a validated parameter set (errors name the point)."""
    out = []
    for ov in points:
        try:
            out.append(base.replace(**ov) if ov else base)
        except ValueError as exc:
            raise ValueError(f"grid point {ov}: {exc}") from None
    return out


def plan_study(study: StudyDefinition) -> StudyPlan:
    """The views and distinct members of ``study``, every member and every thermal
    combination validated, the results' size checked: before anything is compiled."""
    base = study.base
    keys: dict[str, int] = {}
    points: list[dict] = []
    views = []
    for name, axes, dyn_points in _dynamic_points(study):
        index = []
        for p in dyn_points:
            p = {k: v for k, v in p.items() if np.asarray(base.get(k)) != v}  # the base itself
            key = json.dumps(sorted(p.items()))
            if key not in keys:
                keys[key] = len(points)
                points.append(p)
            index.append(keys[key])
        views.append(StudyView(name=name, axes=tuple(axes), members=tuple(index)))
    n_thermal = max(int(np.prod([len(a.values) for a in v.thermal_axes])) for v in views)
    estimate_memory(len(points), n_thermal, study.speeds.size)
    members = _member_params(base, points)
    for view in views:  # thermal values are validated too
        _member_params(base, axis_points(view.thermal_axes))
    return StudyPlan(views=tuple(views), members=stack_params(members))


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
