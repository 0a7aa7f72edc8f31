"""What a sweep figure is about: its jumps and bi-stable intervals, marked.

Each region of :func:`~dualrotor_jax.find_jumps` (of the dynamic load, the paper's
measure, where the result has it) is shaded over its bi-stable interval
``[omega_down, omega_up]`` and named at the top of the axes; each jump speed is a
marker on its curve: a down-pointing triangle where the run-up drops, an up-pointing
one where the run-down rises. With one curve per direction the shading is that
curve's interval and its label gives the interval in rad/s; with several grid points
the shading spans the intervals of all of them.
"""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr
from matplotlib.lines import Line2D
from matplotlib.transforms import blended_transform_factory

from .._analysis.jumps import find_jumps

__all__ = ["jumps_of", "mark_jumps", "JUMP_HANDLES"]

#: Legend entries of the jump markers.
JUMP_HANDLES = (
    Line2D([], [], ls="none", marker="v", color="0.25", label="run-up jump (omega_up)"),
    Line2D([], [], ls="none", marker="^", mfc="white", color="0.25", label="run-down jump (omega_down)"),
)


def jumps_of(ds: xr.Dataset, var: str) -> xr.Dataset | None:
    """:func:`find_jumps` of the dynamic load where ``ds`` has it (with the grid of
    ``var``), else of ``var``; None where there are none or they cannot be found
    (a bit field, a single speed)."""
    source = "dynamic_load" if "dynamic_load" in ds and set(ds["dynamic_load"].dims) == set(ds[var].dims) else var
    if "flag_masks" in ds[source].attrs or ds.sizes.get("speed", 0) < 3:
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            jumps = find_jumps(ds, source)
    except (ValueError, KeyError):
        return None
    has = np.isfinite(jumps["omega_up"].values) | np.isfinite(jumps["omega_down"].values)
    return jumps if has.any() else None


def _interval(jumps: xr.Dataset, region: str) -> tuple[float, float] | None:
    r = jumps.sel(region=region)
    lo = np.fmin(r["omega_down"].values, r["differ_lo"].values)  # a missing jump: where the branches differ
    hi = np.fmax(r["omega_up"].values, r["differ_hi"].values)
    lo, hi = lo[np.isfinite(lo)], hi[np.isfinite(hi)]
    if not (lo.size and hi.size) or not (np.isfinite(r["omega_up"].values).any() or np.isfinite(r["omega_down"].values).any()):
        return None
    return float(lo.min()), float(hi.max())


def _value_at(speed: np.ndarray, curve: np.ndarray, at: float, side: str) -> float:
    """The curve's value at the grid speed beside ``at``: below it (``"below"``) or above."""
    k = np.searchsorted(speed, at) - (1 if side == "below" else 0)
    return float(curve[int(np.clip(k, 0, speed.size - 1))])


def mark_jumps(ax, ds: xr.Dataset, var: str, curves, scale: float) -> bool:
    """Shade and name each region's bi-stable interval and mark each jump on its curve.
    ``curves``: ``[(selection, colour)]``, one per grid point drawn (``selection`` an
    ``isel`` of the grid dims); ``scale``: the display factor of ``var``. Returns
    whether anything was marked."""
    jumps = jumps_of(ds, var)
    if jumps is None:
        return False
    speed = ds["speed"].values
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + 0.12 * (hi - lo))  # room for the region names above the curves
    top = blended_transform_factory(ax.transData, ax.transAxes)
    for region in [str(r) for r in jumps["region"].values]:
        span = _interval(jumps, region)
        if span is None:
            continue
        ax.axvspan(*span, color="0.55", alpha=0.14, lw=0, zorder=0)
        text = f"{region}: {span[0]:.0f}-{span[1]:.0f} rad/s" if len(curves) == 1 else f"region {region}"
        ax.text(0.5 * (span[0] + span[1]), 0.98, text, transform=top, ha="center", va="top", fontsize=7,
                color="0.2", bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8))
        for sel, colour in curves:
            point = jumps.sel(region=region).isel({d: i for d, i in sel.items() if d in jumps.dims})
            line = ds[var].isel(sel)
            for direction, key, side, shape, face in (("up", "omega_up", "below", "v", colour),
                                                      ("down", "omega_down", "above", "^", "white")):
                at = float(point[key])
                if np.isfinite(at):
                    y = _value_at(speed, line.sel(direction=direction).values, at, side) * scale
                    ax.plot([at], [y], ls="none", marker=shape, ms=7, mfc=face, mec=colour, mew=1.2, zorder=4)
    return True
