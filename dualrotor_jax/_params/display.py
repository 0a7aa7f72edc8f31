"""Parameters for people: values with their units, and the parameter table.

A parameter set prints its values (``RotorParams(m1=128.5 kg, ...)``) instead of the
shapes of its arrays; :func:`parameter_frame` lists every parameter with its value,
unit, physical bounds, paper symbol and source as a :class:`pandas.DataFrame`, and
:func:`format_parameter_frame` as text. Values are SI inside the package; the
micrometre-sized lengths (clearance, unbalances) and the oil's kinematic viscosity are
shown in the units the paper states them in (µm, mm²/s), temperatures in °C, everything
else in SI.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import jax
import numpy as np

from .bounds import BOUNDS
from .spec import group_meta

if TYPE_CHECKING:
    import pandas

__all__ = ["shown_unit", "value_text", "group_text", "parameter_frame", "format_parameter_frame"]

#: ``{parameter: (display unit, factor from SI)}``; the others are shown in SI.
_SHOWN = {
    "delta0": ("µm", 1e6),
    "e1": ("µm", 1e6),
    "e2": ("µm", 1e6),
    "nu": ("mm²/s", 1e6),
    "T_inf": ("°C", 1.0),
}
#: Values of a batch printed in full up to this many members.
_FULL = 6


def shown_unit(name: str, unit: str) -> tuple[str, float]:
    """``(unit text, factor)`` in which parameter ``name`` (SI unit ``unit``) is shown;
    ``""`` for a dimensionless one."""
    if name in _SHOWN:
        return _SHOWN[name]
    return ("" if unit in ("1", "-") else unit), 1.0


def _number(x: float) -> str:
    return f"{x:.6g}"


def value_text(name: str, unit: str, value) -> str:
    """``"10 µm"``, ``"24"``, ``"[3 4] µm"`` (a batch), ``"f64[512] 3..4 µm"`` (a large
    batch: its range), or the array's type where the value is traced."""
    if isinstance(value, jax.core.Tracer):
        return f"{value.dtype}{list(value.shape)} (traced)"
    shown, scale = shown_unit(name, unit)
    a = np.asarray(value)
    if a.ndim == 0:
        text = _number(float(a) * scale) if a.dtype.kind == "f" else str(a.item())
    elif a.size <= _FULL:
        text = "[" + " ".join(_number(float(v) * scale) if a.dtype.kind == "f" else str(v) for v in a.ravel()) + "]"
    else:
        lo, hi = float(np.nanmin(a)) * scale, float(np.nanmax(a)) * scale
        text = f"{a.dtype.kind}{a.dtype.itemsize * 8}{list(a.shape)} {_number(lo)}..{_number(hi)}"
    return f"{text} {shown}" if shown else text


def group_text(group, indent: str = "") -> str:
    """A parameter group as ``Name(field=value unit, ...)``, one field a line."""
    inner = indent + "  "
    lines = [f"{inner}{name}={value_text(name, meta.unit, getattr(group, name))}"
             for name, meta in group_meta(type(group)).items()]
    options = [f"{inner}{f}={getattr(group, f)}" for f in ("allow_any_lam",) if hasattr(group, f)]
    return f"{type(group).__name__}(\n" + ",\n".join(lines + options) + f"\n{indent})"


def parameter_frame(params, groups: dict, defaults) -> "pandas.DataFrame":
    """One row per parameter of ``params`` (index: its name), in group order: group,
    paper symbol, value and unit (display units, see the module), the physical bounds
    ``low``/``high`` (same unit), the source of the value (``"given"``, with the
    default and its source, where it differs from ``defaults``) and a description. A
    batch's value is the list of its members' values."""
    import pandas as pd

    rows = []
    for gname in groups:
        group = getattr(params, gname)
        for name, meta in group_meta(type(group)).items():
            shown, scale = shown_unit(name, meta.unit)
            a = np.asarray(getattr(group, name))
            value = a.item() * scale if a.ndim == 0 else (a * scale).tolist()
            if a.ndim == 0 and a.dtype.kind in "iu":
                value = int(a)
            bound = BOUNDS[name]
            default = getattr(getattr(defaults, gname), name)
            source = meta.source
            if a.shape != np.shape(default) or np.any(a != np.asarray(default)):
                source = f"given (default {value_text(name, meta.unit, default)}: {meta.source})"
            rows.append(dict(name=name, group=gname, symbol=meta.symbol, value=value, unit=shown,
                             low=bound.low * scale, high=bound.high * scale, source=source,
                             description=meta.description))
    return pd.DataFrame(rows).set_index("name")


def _value_cell(v) -> str:
    if isinstance(v, list):
        return value_text("", "1", np.asarray(v))
    return str(v) if isinstance(v, (int, np.integer)) else _number(float(v))


def format_parameter_frame(frame, *, width: int = 60) -> str:
    """Text of a :func:`parameter_frame`: name, symbol, value, unit, bounds and source
    (cut to ``width`` characters), one parameter a line, values with six significant
    digits."""
    text = frame.reset_index()[["name", "group", "symbol", "value", "unit", "low", "high", "source"]].copy()
    text["value"] = [_value_cell(v) for v in text["value"]]
    text["bounds"] = [f"{_number(lo)} to {_number(hi)}" for lo, hi in zip(text["low"], text["high"])]
    text["source"] = [s if len(s) <= width else s[: width - 3] + "..." for s in text["source"]]
    columns = ["name", "group", "symbol", "value", "unit", "bounds", "source"]
    cells = [[str(v) for v in text[c]] for c in columns]
    widths = [max(len(c), *(len(v) for v in col)) for c, col in zip(columns, cells)]
    right = {"value", "bounds"}  # numbers line up on the right, words on the left

    def line(values):
        return "  ".join((v.rjust(w) if c in right else v.ljust(w)) for c, v, w in zip(columns, values, widths)).rstrip()

    return "\n".join([line(columns)] + [line(row) for row in zip(*cells)])
