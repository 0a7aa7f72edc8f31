"""Jump tables for people: :func:`~dualrotor_jax.find_jumps`'s result as a
:class:`pandas.DataFrame` in display units (µm, °C), and as text with one precision
per column.

``jump_frame(jumps)`` gives one row per grid point and resonance region, indexed by
the grid coordinates and ``region`` (so that rounding the table never merges two grid
points); its columns name their display units (``"omega_up [rad/s]"``,
``"jump_up [N]"``), so the frame goes straight to a spreadsheet, ``to_markdown()``
or a notebook. :func:`format_jump_frame` prints every measured column with the same
number of decimals (enough for four significant digits of its largest value), and
grid values as given. :data:`COLUMN_HELP` says what each column means.
"""

from __future__ import annotations

import functools
import math
import textwrap
from typing import TYPE_CHECKING

import numpy as np

from .._results.display import display_unit

if TYPE_CHECKING:
    import pandas
    import xarray as xr

__all__ = ["jump_frame", "format_jump_frame", "JUMP_COLUMNS", "COLUMN_HELP", "column_help"]

#: The measured columns of a jump table, in order (see ``find_jumps``).
JUMP_COLUMNS = ("omega_down", "omega_up", "bistable_width", "differ_lo", "differ_hi", "jump_up", "jump_down")
#: What each column of a jump table means (the CLI's help prints it).
COLUMN_HELP = {
    "region": "A: the loop the HP unbalance drives (1xHP through the contact mode), B: the LP unbalance's "
              "(1xLP); A, B, ... in order of speed where the parameters are not recorded",
    "omega_down": "speed at which the run-down jumps up onto the large-amplitude branch",
    "omega_up": "speed at which the run-up jumps down off the large-amplitude branch",
    "bistable_width": "omega_up - omega_down: the width of the bi-stable interval [omega_down, omega_up] "
                      "where both branches exist",
    "differ_lo": "first grid speed at which run-up and run-down differ, inside the interval (for a "
                 "one-step jump, omega_down = differ_lo - step/2)",
    "differ_hi": "last grid speed at which they differ (for a one-step jump, omega_up = differ_hi + step/2)",
    "jump_up": "size of the run-up's drop (the analysed variable's unit, N for the dynamic load)",
    "jump_down": "size of the run-down's rise",
    "*_uncertainty": "refined tables (--refine-jumps): half the interval that brackets the jump",
}
#: Columns of a refined jump table (:func:`~dualrotor_jax.refine_jumps`), where present.
UNCERTAINTY_COLUMNS = ("omega_down_uncertainty", "omega_up_uncertainty", "bistable_width_uncertainty")
_SIGNIFICANT = 4


def _head(name: str, units: str | None) -> tuple[str, float]:
    shown, scale = display_unit(units)
    return (f"{name} [{shown}]" if shown else name), scale


def _grid_coords(jumps: xr.Dataset, grid_dims: list[str]) -> list[str]:
    """Dimension coords and 1-D coords along a grid dim (a parameter varied over
    ``member``) that label a grid point."""
    return [
        c for c in jumps.coords
        if c != "region" and jumps.coords[c].ndim == 1 and jumps.coords[c].dims[0] in grid_dims
    ]


def jump_frame(jumps: xr.Dataset, *, skip_empty: bool = False) -> "pandas.DataFrame":
    """A :class:`pandas.DataFrame` of a ``find_jumps`` result in display units, one
    row per grid point and region: the index is the grid coordinates (display units)
    and ``region``; the columns are the jump speeds, the bi-stable width and the
    speeds where the branches differ (rad/s), the jump amplitudes (the analysed
    variable's display unit), and for a result of ``refine_jumps`` the uncertainties
    of the jump speeds (rad/s); NaN where a value is absent (:data:`COLUMN_HELP`).
    With ``skip_empty``, regions with neither jump are left out."""
    import pandas as pd
    import xarray as xr

    if not isinstance(jumps, xr.Dataset) or "omega_up" not in jumps:
        raise ValueError("jump_frame: expected the dataset of dualrotor_jax.find_jumps.")
    grid_dims = [d for d in jumps["omega_up"].dims if d != "region"]
    order = grid_dims + ["region"]
    coords = [c for c in _grid_coords(jumps, grid_dims)]
    coords = [d for d in grid_dims if d not in coords] + coords  # a dim without coords: its index
    index = {}
    for c in coords:
        head, scale = _head(c, jumps[c].attrs.get("units") if c in jumps.variables else None)
        values = (jumps[c] if c in jumps.variables else xr.DataArray(np.arange(jumps.sizes[c]), dims=c))
        values = values.broadcast_like(jumps["omega_up"]).transpose(*order).values.ravel()
        index[head] = values * scale if values.dtype.kind in "fiu" and scale != 1.0 else values
    index["region"] = jumps["region"].broadcast_like(jumps["omega_up"]).transpose(*order).values.ravel()
    table = {}
    measured = JUMP_COLUMNS + tuple(k for k in UNCERTAINTY_COLUMNS if k in jumps)
    for k in measured:
        head, scale = _head(k, jumps[k].attrs.get("units"))
        table[head] = jumps[k].transpose(*order).values.ravel() * scale
    frame = pd.DataFrame(table, index=pd.MultiIndex.from_arrays(list(index.values()), names=list(index)))
    if skip_empty:
        up, down = (_head(k, jumps[k].attrs.get("units"))[0] for k in ("omega_up", "omega_down"))
        frame = frame[frame[up].notna() | frame[down].notna()]
    frame.attrs["measured"] = list(frame.columns)
    return frame


def column_help() -> str:
    """The columns of a jump table, one entry each (wrapped to 79 characters), for help texts."""
    return "\n".join(textwrap.fill(f"{name}: {text}", 79, initial_indent="  ", subsequent_indent="      ")
                     for name, text in COLUMN_HELP.items())


def _decimals(values: np.ndarray) -> int:
    finite = np.abs(values[np.isfinite(values)])
    if not finite.size or finite.max() == 0:
        return 1
    return max(0, _SIGNIFICANT - 1 - int(math.floor(math.log10(finite.max()))))


def _number(v, spec: str) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def format_jump_frame(frame) -> str:
    """Text of a :func:`jump_frame`: the index (grid values with ``%g``, the region)
    as the first columns, each measured column with one number of decimals (four
    significant digits of its largest value), ``-`` for NaN, columns right-aligned."""
    measured = set(frame.attrs.get("measured", []))
    flat = frame.reset_index()
    formatters = {}
    for col in flat.columns:
        if col in measured:
            spec = f".{_decimals(flat[col].to_numpy(dtype=float))}f"
        elif flat[col].dtype.kind == "f":
            spec = "g"
        else:
            continue
        formatters[col] = functools.partial(_number, spec=spec)
    if flat.empty:
        return "  ".join(flat.columns) + "\n(no jumps found)"
    return flat.to_string(index=False, formatters=formatters, na_rep="-")
