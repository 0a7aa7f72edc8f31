"""Machinery shared by the parameter groups: defaults, metadata, validation.

The default values, units, paper symbols and sources live in ``parameters.json``
inside the package (a copy of the project's model specification). Every parameter
group is an immutable :class:`equinox.Module` whose array leaves are float64 (or
int64 for counts), so a group can be vmapped, stacked into a batch and passed
through ``jit``. Validation runs once, at construction, on concrete values.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from typing import Any

import equinox as eqx
import jax
import numpy as np

from .bounds import BOUNDS, Bound, bound_text
from .errors import InputError

__all__ = ["PARAMETER_SPEC", "ParamMeta", "param_field", "check_group", "document_group", "default_speeds"]


def _load_spec() -> dict[str, Any]:
    text = resources.files("dualrotor_jax").joinpath("parameters.json").read_text()
    return json.loads(text)


#: The bundled default parameter set: ``{group: {name: {value, unit, symbol, source,
#: description}}}``. A copy of ``shared/model/parameters.json``.
PARAMETER_SPEC: dict[str, Any] = _load_spec()


@dataclass(frozen=True)
class ParamMeta:
    """What a person needs to know about one parameter."""

    group: str
    name: str
    unit: str
    symbol: str
    source: str
    description: str
    rule: str  # name of the rule of the equations (RULES)
    bounds: Bound  # physical bounds (``_params.bounds``), refused unless opted out

    @property
    def calibrated(self) -> bool:
        return self.source.startswith("calibrated")


def _numeric(x, where: str) -> np.ndarray:
    """``x`` as a NumPy array of numbers; a boolean, a string or an object is refused
    (``np.asarray(True, float)`` would be 1.0: a boolean is never a number)."""
    a = np.asarray(x) if not isinstance(x, str) else None
    if a is None or a.dtype.kind not in "fiu":
        what = "a boolean" if a is not None and a.dtype.kind == "b" else f"{x!r}"
        raise InputError(
            f"{where} = {x!r}: expected a number (or an array of numbers), got {what}; "
            "strings with units go through default_params or Params.replace."
        )
    return a


def _as_float(where: str):
    def convert(x):
        if isinstance(x, jax.Array):  # tracers and device arrays pass through untouched
            return x
        return _numeric(x, where).astype(np.float64)

    return convert


def _as_count(where: str):
    def convert(x):
        if isinstance(x, jax.Array):
            return x
        a = _numeric(x, where)
        if a.dtype.kind == "f" and (not np.all(np.isfinite(a)) or not np.all(a == np.round(a)) or np.any(np.abs(a) > 2**62)):
            raise InputError(f"{where} = {x!r}: expected an integer count.")
        return a.astype(np.int64)

    return convert


# Allowed ranges: name of rule -> (predicate on a numpy array, text for messages).
RULES: dict[str, tuple[Callable[[np.ndarray], np.ndarray], str]] = {
    "positive": (lambda a: a > 0, "a finite number > 0"),
    "nonnegative": (lambda a: a >= 0, "a finite number >= 0"),
    "finite": (lambda a: np.ones_like(a, dtype=bool), "a finite number"),
    "count>=3": (lambda a: a >= 3, "an integer >= 3"),
}


_GROUP_CLASS = {"rotor": "RotorParams", "bearing": "BearingParams", "operating": "OperatingParams", "thermal": "ThermalParams"}


def param_field(group: str, name: str, rule: str, *, count: bool = False):
    """An ``eqx.field`` with the bundled default, a float64 (or int64) converter and
    the metadata (unit, paper symbol, source, allowed range) attached."""
    entry = PARAMETER_SPEC[group][name]
    meta = ParamMeta(
        group=group,
        name=name,
        # "-" in parameters.json; "1" is the unit of a dimensionless quantity for
        # CF, UDUNITS and pint alike, and what results record.
        unit="1" if entry["unit"] == "-" else entry["unit"],
        symbol=entry["symbol"],
        source=entry["source"],
        description=entry["description"],
        rule=rule,
        bounds=BOUNDS[name],
    )
    default = entry["value"]
    return eqx.field(
        default=default,
        converter=(_as_count if count else _as_float)(f"{_GROUP_CLASS[group]}.{name}"),
        metadata={"param": meta},
    )


def group_meta(cls) -> dict[str, ParamMeta]:
    """``{field name: ParamMeta}`` of a parameter group class."""
    import dataclasses

    return {
        f.name: f.metadata["param"]
        for f in dataclasses.fields(cls)
        if "param" in f.metadata
    }


def _is_concrete(x) -> bool:
    return not isinstance(x, jax.core.Tracer)


def check_group(module) -> None:
    """Validate every parameter of ``module`` against its rule; raise ``ValueError``
    naming the field, the value and the allowed range."""
    cls = type(module)
    for name, meta in group_meta(cls).items():
        value = getattr(module, name)
        if not _is_concrete(value):
            continue
        a = np.asarray(value)
        pred, text = RULES[meta.rule]
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(a) & pred(a)
        if not np.all(ok):
            bad = a[~ok] if a.ndim else a
            shown = bad.ravel()[0] if np.ndim(bad) else bad
            unit = "" if meta.unit == "1" else f" {meta.unit}"
            raise InputError(
                f"{cls.__name__}.{name} ({meta.description}) = {float(shown)!r}"
                f"{unit}: must be {text}."
            )


def document_group(cls, intro: str) -> None:
    """Write a numpy-style docstring listing each field's unit, symbol and source."""
    lines = [intro.strip(), "", "Attributes", "----------"]
    for name, meta in group_meta(cls).items():
        lines.append(f"{name} : float ({'dimensionless' if meta.unit == '1' else meta.unit})")
        lines.append(
            f"    {meta.description}. Paper symbol: {meta.symbol}. "
            f"Source: {meta.source}. Allowed: {RULES[meta.rule][1]}; physical bounds "
            f"{bound_text(name, meta.unit)}."
        )
    cls.__doc__ = "\n".join(lines)


def default_speeds() -> np.ndarray:
    """The default LP speed grid omega_1 (rad/s), from ``parameters.json`` section
    ``sweep``: 400-1400 rad/s in 10 rad/s steps (the paper's Figs. 4 and 9-19)."""
    s = PARAMETER_SPEC["sweep"]
    start, stop, step = s["speed_start"]["value"], s["speed_stop"]["value"], s["speed_step"]["value"]
    return start + step * np.arange(int(round((stop - start) / step)) + 1)
