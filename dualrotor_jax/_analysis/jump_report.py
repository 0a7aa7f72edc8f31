"""Jump tables for people: :func:`~dualrotor_jax.find_jumps`'s result as a
:class:`pandas.DataFrame` in display units (µm, °C), and as text with one precision
per column.

``jump_frame(jumps)`` gives one row per grid point and resonance region; its columns
name their display units (``"delta0 [µm]"``, ``"omega_up [rad/s]"``,
``"jump_up [N]"``), so the frame goes straight to a spreadsheet, ``to_markdown()``
or a notebook. :func:`format_jump_frame` prints every measured column with the same
number of decimals (enough for four significant digits of its largest value), and
grid values as given.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from .._results.display import display_unit

if TYPE_CHECKING:
    import pandas

__all__ = ["jump_frame", "format_jump_frame", "JUMP_COLUMNS"]

#: The measured columns of a jump table, in order (see ``find_jumps``).
JUMP_COLUMNS = ("omega_down", "omega_up", "bistable_width", "bistable_lo", "bistable_hi", "jump_up", "jump_down")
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
    """A :class:`pandas.DataFrame` of a ``find_jumps`` result in display units: the
    grid coordinates, ``region``, the jump speeds and interval (rad/s) and the jump
    amplitudes (the analysed variable's display unit), and for a result of
    ``refine_jumps`` the uncertainties of the jump speeds (rad/s); NaN where a value
    is absent.
    With ``skip_empty``, regions with neither jump are left out."""
    import pandas as pd

    if not isinstance(jumps, xr.Dataset) or "omega_up" not in jumps:
        raise ValueError("jump_frame: expected the dataset of dualrotor_jax.find_jumps.")
    grid_dims = [d for d in jumps["omega_up"].dims if d != "region"]
    order = grid_dims + ["region"]
    table = {}
    for c in _grid_coords(jumps, grid_dims):
        head, scale = _head(c, jumps[c].attrs.get("units"))
        values = jumps[c].broadcast_like(jumps["omega_up"]).transpose(*order).values.ravel()
        table[head] = values * scale if values.dtype.kind in "fiu" else values
    table["region"] = jumps["region"].broadcast_like(jumps["omega_up"]).transpose(*order).values.ravel()
    measured = JUMP_COLUMNS + tuple(k for k in UNCERTAINTY_COLUMNS if k in jumps)
    for k in measured:
        head, scale = _head(k, jumps[k].attrs.get("units"))
        table[head] = jumps[k].transpose(*order).values.ravel() * scale
    frame = pd.DataFrame(table)
    if skip_empty:
        up, down = _head("omega_up", jumps["omega_up"].attrs.get("units"))[0], _head(
            "omega_down", jumps["omega_down"].attrs.get("units"))[0]
        frame = frame[frame[up].notna() | frame[down].notna()].reset_index(drop=True)
    frame.attrs["measured"] = [c for c in frame.columns if c.split(" [")[0] in measured]
    return frame


def _decimals(values: np.ndarray) -> int:
    finite = np.abs(values[np.isfinite(values)])
    if not finite.size or finite.max() == 0:
        return 1
    return max(0, _SIGNIFICANT - 1 - int(math.floor(math.log10(finite.max()))))


def _number(v, spec: str) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def format_jump_frame(frame) -> str:
    """Text of a :func:`jump_frame`: each measured column with one number of decimals
    (four significant digits of its largest value), grid values with ``%g``, ``-``
    for NaN, columns right-aligned."""
    measured = set(frame.attrs.get("measured", []))
    formatters = {}
    for col in frame.columns:
        if col in measured:
            spec = f".{_decimals(frame[col].to_numpy(dtype=float))}f"
        elif frame[col].dtype.kind == "f":
            spec = "g"
        else:
            continue
        formatters[col] = functools.partial(_number, spec=spec)
    if frame.empty:
        return "  ".join(frame.columns) + "\n(no jumps found)"
    return frame.to_string(index=False, formatters=formatters)
