"""How people name and read result variables: the paper's symbols and display units.

Results are SI (temperatures in degC); figures and tables show the field's habits:
micrometres for displacements, degrees Celsius with a real degree sign. The mapping
takes the ``units`` attribute of a variable, so it holds for any result.
"""

from __future__ import annotations

import difflib

__all__ = ["RESULT_SYMBOLS", "DEFAULT_PLOT_VARIABLES", "display_unit", "resolve_variable"]

#: ``{symbol: variable}``: the paper's symbols of the result variables (Eqs. 3-8).
RESULT_SYMBOLS: dict[str, str] = {
    "F_b": "dynamic_load",
    "Fb": "dynamic_load",
    "Q_l": "heat_load",
    "Q_v": "heat_viscous",
    "Q": "heat_total",
    "n_b": "stressed_rollers",
    "nb": "stressed_rollers",
    "A_LP": "amplitude_lp",
    "A_HP": "amplitude_hp",
    "F_x": "mean_force_x",
    "F_y": "mean_force_y",
}

#: What a figure of a sweep shows when nothing else is asked: the paper's Figs. 9, 4
#: and 10 (dynamic load, LP amplitude, roller temperature).
DEFAULT_PLOT_VARIABLES = ("dynamic_load", "amplitude_lp", "T_r")

#: ``{SI units: (display units, factor)}``; others are shown as they are.
_DISPLAY: dict[str, tuple[str, float]] = {
    "m": ("µm", 1e6),
    "m/s": ("mm/s", 1e3),
    "m^2/s": ("mm²/s", 1e6),
    "degC": ("°C", 1.0),
    "K": ("K", 1.0),
    "1": ("", 1.0),
    "-": ("", 1.0),
}


def display_unit(units: str | None) -> tuple[str, float]:
    """``(text, factor)``: a value in ``units`` times ``factor`` reads in ``text``
    (``""`` for a dimensionless or unit-less value).

    >>> display_unit("m")
    ('µm', 1000000.0)
    """
    if units is None:
        return "", 1.0
    return _DISPLAY.get(units, (units, 1.0))


def resolve_variable(name: str, available) -> str:
    """The result variable ``name`` means, by variable name or paper symbol
    (``F_b`` -> ``dynamic_load``); ``ValueError`` naming the known ones otherwise."""
    available = list(available)
    if name in available:
        return name
    target = RESULT_SYMBOLS.get(name)
    if target is not None and target in available:
        return target
    choices = sorted(available)
    close = difflib.get_close_matches(name, choices + list(RESULT_SYMBOLS), n=1, cutoff=0.6)
    hint = f" Did you mean {close[0]!r}?" if close else ""
    symbols = ", ".join(f"{s} ({v})" for s, v in RESULT_SYMBOLS.items() if v in available)
    raise ValueError(
        f"no variable {name!r} in this result.{hint} Plottable: {', '.join(choices)}"
        + (f"; paper symbols: {symbols}." if symbols else ".")
    )
