"""Unit-bearing input at the boundary: ``"3 um"``, ``"5 mm^2/s"``, ``"20 degC"``.

Everything inside the package is SI (temperatures in degC, as the paper states them).
Strings are parsed once, here, with :mod:`pint`; numbers are taken as already being in
the parameter's SI unit.
"""

from __future__ import annotations

import functools
import re

__all__ = ["to_unit", "UnitError"]


class UnitError(ValueError):
    """A value's unit is unknown or of the wrong dimension."""


@functools.lru_cache(maxsize=1)
def _registry():
    import pint

    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    ureg.define("cSt = mm**2 / s = centistokes")
    return ureg


def _pint_unit_text(unit: str) -> str:
    # "N/m^(10/9)" -> "N/m**(10/9)"; "kg m^2" -> "kg m**2"; "-" -> dimensionless
    text = unit.strip()
    if text in ("-", "", "1"):
        return "dimensionless"
    return text.replace("^", "**")


def to_unit(value, unit: str, *, name: str = "value") -> float:
    """Return ``value`` as a float in ``unit``.

    ``value`` is a number (taken as already in ``unit``) or a string with a unit,
    e.g. ``to_unit("5 cSt", "m^2/s") == 5e-6``. Raises :class:`UnitError` naming
    ``name`` when the string cannot be parsed or has the wrong dimension.
    """
    if not isinstance(value, str):
        return value
    ureg = _registry()
    text = value.strip()
    # pint reads "1e8 N/m^(10/9)" fine once ^ is **; fractional powers need parentheses.
    text = text.replace("^", "**")
    text = re.sub(r"(?<=\d)\s*µ", " u", text).replace("µ", "u")
    try:
        q = ureg.Quantity(text)
    except Exception as exc:  # pint raises several unrelated types
        raise UnitError(f"{name}: cannot read {value!r} as a quantity ({exc})") from None
    target = _pint_unit_text(unit)
    try:
        if target == "dimensionless":
            out = q.to("dimensionless").magnitude
        else:
            out = q.to(target).magnitude
    except Exception:
        raise UnitError(
            f"{name}: {value!r} cannot be converted to {unit} (wrong dimension)"
        ) from None
    # Round to 15 significant digits: the conversion factor's roundoff (10 * 1e-6 is
    # 9.999999999999999e-06) would otherwise make "10 um" differ from 1e-05.
    return float(f"{float(out):.15g}")
