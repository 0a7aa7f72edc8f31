"""What a study integrates: its views and the deduplicated dynamic members they need.

A view is one dataset of the result (the whole grid, or one parameter of a
one-at-a-time study) with its axes and, for each of its dynamic grid points, the
index of the member that integrates it. Thermal-only axes need no member of their
own, and a grid point equal to the base (e.g. e1 = 3 um on an e1 axis whose base is
3 um) or to a point of another view is integrated once.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from .._params.batch import stack_params
from .._params.errors import InputError
from .._params.groups import Params
from .axes import StudyAxis, axis_points
from .definition import StudyDefinition

__all__ = ["StudyView", "StudyPlan", "plan_study", "chunk_lengths"]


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


def chunk_lengths(n_members: int, chunk_size: int) -> dict[int, int]:
    """``{chunk index: members}`` of ``n_members`` integrated ``chunk_size`` at a time."""
    size = min(chunk_size, n_members)
    return {i: min(size, n_members - start) for i, start in enumerate(range(0, n_members, size))}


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
        except InputError as exc:
            raise InputError(f"grid point {ov}: {exc}") from None
    return out


def plan_study(study: StudyDefinition) -> StudyPlan:
    """The views and distinct members of ``study``, every member and every thermal
    combination validated, before anything is compiled (the results' size was
    checked from the axis lengths by :func:`~dualrotor_jax._study.definition.define_study`)."""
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
    members = _member_params(base, points)
    for view in views:  # thermal values are validated too
        _member_params(base, axis_points(view.thermal_axes))
    return StudyPlan(views=tuple(views), members=stack_params(members))


