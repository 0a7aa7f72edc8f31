"""The axes of a study: which parameters it varies, over which values (SI units).

A study axis is one parameter (by field name or paper symbol) and its list of
values, validated here once: names resolved, units converted, values finite, flat and
distinct. Parameters of the thermal group enter only Eqs. (4)-(15), so an axis over
one of them never causes an integration (:attr:`StudyAxis.thermal_only`).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .._params.errors import InputError
from .._params.groups import resolve_name
from .._params.spec import ParamMeta
from .._params.units import to_unit

__all__ = ["MODES", "StudyAxis", "build_axes", "axis_points", "check_zip_points"]

#: How a study combines its axes: outer product, paired lists, or one at a time.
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


def build_axes(grid: Mapping[str, Sequence], mode: str = "product") -> list[StudyAxis]:
    """Validate a grid ``{name: values}`` (names by field or paper symbol, values SI
    numbers or unit strings) into :class:`StudyAxis` objects, in order.

    An axis of a product or one-at-a-time study lists distinct values (a repeated
    value would label two grid points alike). In a zip study a value may repeat
    along one axis (``delta0 = [5, 5]`` with ``e1 = [3, 4]`` are two points); only a
    repeated whole point is refused (:func:`check_zip_points`, on the whole grid)."""
    if not isinstance(grid, Mapping):
        raise TypeError(f"grid: expected a mapping of parameter names to value lists, got {type(grid).__name__}.")
    axes: list[StudyAxis] = []
    seen: dict[str, str] = {}
    for key, values in grid.items():
        meta = resolve_name(key)
        if meta.name in seen:
            raise InputError(f"grid: {key!r} and {seen[meta.name]!r} both name the parameter {meta.name!r}.")
        seen[meta.name] = key
        if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
            raise InputError(f"grid.{key}: expected a list of values, got {values!r}.")
        vals = [to_unit(v, meta.unit, name=f"grid.{key}[{i}]") for i, v in enumerate(values)]
        if not vals:
            raise InputError(f"grid.{key}: empty list of values.")
        try:
            arr = np.asarray(vals, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(f"grid.{key}: values must be numbers or strings with units, got {values!r}.") from None
        if arr.ndim != 1:
            raise InputError(f"grid.{key}: expected a flat list of values.")
        if not np.all(np.isfinite(arr)):
            raise InputError(f"grid.{key}: every value must be finite, got {values!r}.")
        if mode != "zip" and len(np.unique(arr)) != len(arr):
            dup = [v for v in arr if np.sum(arr == v) > 1][0]
            raise InputError(f"grid.{key}: duplicate value {float(dup):g}{'' if meta.unit == '1' else ' ' + meta.unit}; list each value once.")
        if meta.name == "Nb":
            if not np.all(arr == np.round(arr)):
                raise InputError(f"grid.{key}: roller numbers must be integers, got {values!r}.")
            vals = tuple(int(v) for v in arr)
        else:
            vals = tuple(float(v) for v in arr)
        axes.append(StudyAxis(meta=meta, values=vals))
    return axes


def check_zip_points(axes: Sequence[StudyAxis]) -> None:
    """Refuse a zip grid that lists one point twice (lists of unequal lengths are
    refused with the mode)."""
    if len({len(a.values) for a in axes}) != 1:
        return
    seen: dict[tuple, int] = {}
    for i, point in enumerate(zip(*[a.values for a in axes])):
        if point in seen:
            shown = ", ".join(f"{a.name} = {v:g}" for a, v in zip(axes, point))
            raise InputError(f"grid: zip points {seen[point]} and {i} are the same point ({shown}); list each point once.")
        seen[point] = i


def axis_points(axes: Sequence[StudyAxis]) -> list[dict]:
    """Every combination of the axes' values (their outer product), as overrides
    ``{name: value}``; one empty point without axes."""
    combos = list(itertools.product(*[a.values for a in axes])) if axes else [()]
    return [dict(zip([a.name for a in axes], c)) for c in combos]
