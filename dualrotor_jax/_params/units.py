"""Unit-bearing input at the boundary: ``"3 um"``, ``"5 mm^2/s"``, ``"20 degC"``, ``"100 Hz"``.

Everything inside the package is SI (temperatures in degC, as the paper states them).
Strings are parsed once, here, with :mod:`pint`; numbers are taken as already being in
the parameter's SI unit. The boundary is strict: a boolean is never a number (``True``
is not 1 m), and anything but a number or a string (``None``, a date, a table) is
refused, each with one line naming the input.

Angular speeds (rad/s) need care because pint treats the radian as 1: it would read
``"100 Hz"`` as 100 rad/s. Here ``rad/s``, ``deg/s``, ``rpm``, ``rps``, ``turn/s`` and
``Hz`` (cycles per second: x 2 pi) are read as what they say, and a bare ``"1/s"``
(radians or cycles?) is refused as ambiguous.
"""

from __future__ import annotations

import functools
import math
import re
from numbers import Integral, Real

import numpy as np

from .errors import InputError

__all__ = ["to_unit", "angular_speed", "UnitError", "ANGULAR_SPEED_HELP"]

#: What an angular speed may be written as (for messages).
ANGULAR_SPEED_HELP = "a number in rad/s or a string such as '650 rad/s', '6000 rpm' or '100 Hz' (cycles/s)"

# pint units counted in cycles (one cycle = 2 pi rad); 'hertz' is 1/s to pint.
_CYCLE_UNITS = {"hertz", "turn", "revolutions_per_minute", "revolutions_per_second"}


class UnitError(InputError):
    """A value's unit is unknown or of the wrong dimension, or the value is not a
    quantity at all (a boolean, ``None``, a date, ...)."""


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


def _expected(unit: str) -> str:
    if unit == "rad/s":
        return ANGULAR_SPEED_HELP
    if _pint_unit_text(unit) == "dimensionless":
        return "a number (dimensionless)"
    return f"a number in {unit} or a string with a unit"


def _number(value, unit: str, name: str):
    """``value`` if it is a real number or a numeric array; refuse everything else."""
    if isinstance(value, (bool, np.bool_)):
        raise UnitError(f"{name} = {value!r}: a boolean is not a quantity; expected {_expected(unit)}.")
    if isinstance(value, Integral) and not -(2**63) <= value < 2**63:
        raise UnitError(f"{name} = {value!r}: too large a number.")
    if isinstance(value, Real):
        return value
    kind = getattr(getattr(value, "dtype", None), "kind", None)
    if kind in ("f", "i", "u"):  # numpy and JAX arrays (a batch's values, tracers)
        return value
    if kind == "b":
        raise UnitError(f"{name}: an array of booleans is not a quantity; expected {_expected(unit)}.")
    raise UnitError(f"{name} = {value!r}: expected {_expected(unit)}, got a {type(value).__name__}.")


def _parse(value: str, name: str):
    text = value.strip().replace("^", "**")
    # pint reads "1e8 N/m^(10/9)" fine once ^ is **; fractional powers need parentheses.
    text = re.sub(r"(?<=\d)\s*µ", " u", text).replace("µ", "u")
    if not text:
        raise UnitError(f"{name} = {value!r}: an empty string is not a quantity.")
    try:
        q = _registry().Quantity(text)
    except Exception as exc:  # pint raises several unrelated types
        raise UnitError(f"{name}: cannot read {value!r} as a quantity ({exc})") from None
    if not isinstance(q.magnitude, Real) or isinstance(q.magnitude, bool):
        raise UnitError(f"{name}: cannot read {value!r} as one quantity.")
    return q


def _rounded(x, name: str, value) -> float:
    # Round to 15 significant digits: the conversion factor's roundoff (10 * 1e-6 is
    # 9.999999999999999e-06) would otherwise make "10 um" differ from 1e-05.
    try:
        return float(f"{float(x):.15g}")
    except OverflowError:
        raise UnitError(f"{name} = {value!r}: too large a number.") from None


def to_unit(value, unit: str, *, name: str = "value") -> float:
    """Return ``value`` as a float in ``unit``.

    ``value`` is a number (taken as already in ``unit``; never a boolean) or a string
    with a unit, e.g. ``to_unit("5 cSt", "m^2/s") == 5e-6``; numeric arrays pass
    unchanged. For ``unit="rad/s"`` see :func:`angular_speed`. Raises
    :class:`UnitError` naming ``name`` when the string cannot be parsed or has the
    wrong dimension, or when ``value`` is neither a number nor a string.
    """
    if unit == "rad/s":
        return angular_speed(value, name=name)
    if not isinstance(value, str):
        return _number(value, unit, name)
    q = _parse(value, name)
    try:
        out = q.to(_pint_unit_text(unit)).magnitude
    except Exception:
        raise UnitError(
            f"{name}: {value!r} cannot be converted to {unit} (wrong dimension)"
        ) from None
    return _rounded(out, name, value)


def _is_cycle_unit(unit_name: str) -> bool:
    return any(base in _CYCLE_UNITS for _, base, _ in _registry().parse_unit_name(unit_name))


def _counts_cycles(q) -> bool:
    """Whether the angle in ``q`` (a quantity reducing to rad/s) is counted in cycles
    (rpm, rps, turn): every unit of it that carries an angle is a cycle unit."""
    ureg = _registry()
    angular = [u for u in q._units if "radian" in ureg.Quantity(1, u).to_root_units()._units]
    return bool(angular) and all(_is_cycle_unit(u) for u in angular)


def angular_speed(value, *, name: str = "speed") -> float:
    """An angular speed in rad/s.

    Numbers are rad/s. Strings may be in radians per time (``"650 rad/s"``,
    ``"30 deg/s"``), in cycles per time (``"6000 rpm"``, ``"100 rps"``,
    ``"2 turn/s"``, ``"100 Hz"``: one cycle is 2 pi rad) or a mixture pint can reduce
    to rad/s. A bare inverse time (``"100 1/s"``, ``"100 /min"``) is refused: pint
    counts the radian as 1, so it could be radians or cycles per second.
    """
    if not isinstance(value, str):
        return _number(value, "rad/s", name)
    q = _parse(value, name)
    root = q.to_root_units()
    units = dict(root._units)
    if units == {"radian": 1, "second": -1}:
        if _counts_cycles(q):  # count the cycles, then 2 pi rad per cycle
            return 2 * math.pi * _rounded(q.to("turn/second").magnitude, name, value)
        return _rounded(root.magnitude, name, value)
    if units == {"second": -1}:
        if len(q._units) == 1 and _is_cycle_unit(next(iter(q._units))) and next(iter(q._units.values())) == 1:
            return 2 * math.pi * _rounded(q.to("hertz").magnitude, name, value)  # Hz counts cycles: 2 pi rad each
        raise UnitError(
            f"{name} = {value!r}: ambiguous for an angular speed (pint counts the radian as 1, so "
            "an inverse time could be radians or cycles per second); write rad/s, rpm or Hz (cycles/s)."
        )
    raise UnitError(f"{name} = {value!r}: not an angular speed; expected {ANGULAR_SPEED_HELP}.")
