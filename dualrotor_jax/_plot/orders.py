"""Figures of order tracking: Bode and polar plots of one order, and the order map.

The sweep's ``order_amplitude_*`` / ``order_phase_*`` variables (docs/model.md
section 3) are what an engine test bench draws from a run-up: the Bode plot
(amplitude and phase lag of one order against speed, run-up and run-down), the
polar plot (the same as the complex response ``A exp(-i lag)`` traced over speed)
and the order map (the amplitude of every tracked order against speed: the
waterfall of the run-up reduced to its order lines).

Built on :class:`matplotlib.figure.Figure` with the Agg canvas (no ``pyplot``), like
the other figures of the package.
"""

from __future__ import annotations

import pathlib

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from .._results.display import display_unit
from .line_labels import place_free
from .operating_point import _new_figure
from .style import DIRECTION, colour

__all__ = ["plot_bode", "plot_polar", "plot_order_map"]

_ROTORS = {"lp": "LP rotor", "hp": "HP rotor", "force": "bearing force"}
_DIRECTION_STYLE = {d: dict(ls=s["ls"], marker=".", color=s["color"]) for d, s in DIRECTION.items()}


def _checked(ds, rotor: str, order: str | None = None) -> xr.Dataset:
    if not isinstance(ds, xr.Dataset) or f"order_amplitude_{rotor}" not in ds:
        if rotor not in _ROTORS:
            raise ValueError(f"rotor={rotor!r}: expected one of {', '.join(_ROTORS)}.")
        raise TypeError("expected the Dataset of a sweep or study view with order tracking (order_amplitude_* variables).")
    extra = [d for d in ds[f"order_amplitude_{rotor}"].dims if d not in ("order", "direction", "speed")]
    if extra:
        raise ValueError(f"the result has dims {extra} besides order, direction and speed: select one point first, "
                         f"e.g. ds.isel({', '.join(f'{d}=0' for d in extra)}).")
    if order is not None and order not in list(ds.order.values):
        raise ValueError(f"order={order!r}: not tracked in this result (tracked: {', '.join(map(str, ds.order.values))}).")
    return ds


def _directions(ds, direction):
    return list(ds.direction.values) if direction is None else [direction]


def _save(fig: Figure, path) -> Figure:
    if path is not None:
        path = pathlib.Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    return fig


def _amplitude(ds, rotor: str, order: str, direction: str):
    var = ds[f"order_amplitude_{rotor}"]
    unit, factor = display_unit(var.attrs.get("units"))
    return var.sel(order=order, direction=direction).values * factor, unit


def plot_bode(ds: xr.Dataset, order: str = "1xLP", rotor: str = "lp", path=None, *, direction: str | None = None,
              unwrap: bool = True, title: str | None = None) -> Figure:
    """Bode plot of one order: amplitude (top) and phase lag (bottom) against LP speed,
    run-up solid and run-down dashed; returns the Figure and, with ``path``, writes a PNG.

    ``order``: a label of the result's ``order`` coordinate (``"1xLP"``, ``"1xHP"``, ...);
    ``rotor``: ``"lp"``, ``"hp"`` or ``"force"``; ``direction``: ``"up"``, ``"down"`` or
    both (default). The phase is the lag (degrees) of x behind the order angle,
    unwrapped along speed where ``unwrap`` (so a resonance reads as one rise through 90).
    """
    ds = _checked(ds, rotor, order)
    fig = _new_figure((7.5, 6))
    top, bottom = fig.subplots(2, 1, sharex=True)
    for d in _directions(ds, direction):
        w = ds.speed.values
        amp, unit = _amplitude(ds, rotor, order, d)
        phase = ds[f"order_phase_{rotor}"].sel(order=order, direction=d).values
        if unwrap:
            finite = np.isfinite(phase)
            phase = phase.copy()
            phase[finite] = np.unwrap(phase[finite], period=360.0)
            if np.any(finite):  # start in (-180, 180]: a small lead reads as one
                phase -= 360.0 * np.ceil(phase[finite][0] / 360.0 - 0.5)
        top.plot(w, amp, label=f"run-{d}", **_DIRECTION_STYLE[d])
        bottom.plot(w, phase, **_DIRECTION_STYLE[d])
    top.set_ylabel(f"{order} amplitude [{unit}]")
    bottom.set_ylabel(f"{order} phase lag [deg]")
    bottom.set_xlabel("LP speed omega_1 [rad/s]")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    fig.legend(loc="outside right upper", fontsize=8)
    top.set_title(title or f"Bode plot: {_ROTORS[rotor]}, order {order}", fontsize="small")
    return _save(fig, path)


def plot_polar(ds: xr.Dataset, order: str = "1xLP", rotor: str = "lp", path=None, *, direction: str | None = None,
               title: str | None = None) -> Figure:
    """Polar plot of one order: the response ``A exp(-i lag)`` traced over speed
    (radius: amplitude, angle: phase lag, clockwise from the order angle at 0), run-up
    solid and run-down dashed, the run-up's speeds annotated (rad/s) at round values
    about a tenth of the range apart and at the amplitude peak, where a label has room
    (none near the centre, none over another text); returns the Figure and, with
    ``path``, writes a PNG."""
    ds = _checked(ds, rotor, order)
    fig = _new_figure((6.2, 6.2))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("E")
    ax.set_theta_direction(-1)  # lag grows clockwise
    named = []
    for d in _directions(ds, direction):
        w = ds.speed.values
        amp, unit = _amplitude(ds, rotor, order, d)
        lag = np.radians(ds[f"order_phase_{rotor}"].sel(order=order, direction=d).values)
        ax.plot(lag, amp, label=f"run-{d}", **_DIRECTION_STYLE[d])
        if not named and np.any(np.isfinite(amp)):
            named = [(ax, (lag[i], amp[i]), f"{w[i]:.0f}", _POLAR_OFFSETS) for i in _speeds_to_name(w, amp)]
    ax.set_title(title or f"Polar plot: {_ROTORS[rotor]}, order {order} [{unit}; lag clockwise]\n"
                          "labels: LP speed [rad/s]", fontsize="small")
    fig.legend(loc="outside lower center", ncol=2, fontsize=8)
    place_free(fig, named)
    return _save(fig, path)


#: Where a polar plot's speed label may sit (points from its point), tried in order.
_POLAR_OFFSETS = [(0, 4), (12, 2), (-12, 2), (0, -12), (14, -10), (-14, -10)]


def _speeds_to_name(w: np.ndarray, amp: np.ndarray) -> list[int]:
    """Indices of the speeds a polar plot names: the amplitude peak first, then round
    speeds about a tenth of the range apart, then the ends; none whose amplitude is
    under a tenth of the peak (they crowd the centre)."""
    finite = np.isfinite(amp)
    peak = int(np.nanargmax(amp))
    step = 10 ** np.floor(np.log10(max((w[-1] - w[0]) / 10, 1e-9)))
    step *= next(m for m in (1, 2, 5, 10) if (w[-1] - w[0]) / (m * step) <= 10)
    rounds = [int(np.argmin(np.abs(w - v))) for v in np.arange(np.ceil(w[0] / step) * step, w[-1] + 1e-9, step)]
    out = []
    for i in [peak] + rounds + [0, len(w) - 1]:
        if finite[i] and amp[i] >= 0.1 * amp[peak] and i not in out:
            out.append(i)
    return out


def plot_order_map(ds: xr.Dataset, rotor: str = "lp", path=None, *, direction: str | None = "up", log: bool = True,
                   title: str | None = None) -> Figure:
    """Order map: the amplitude of every tracked order against LP speed (one line per
    order: the waterfall of a run-up reduced to its order lines), with the overall RMS
    amplitude (``amplitude_lp``/``amplitude_hp``; ``dynamic_load`` for the force) for
    comparison; ``direction`` ``"up"`` (default), ``"down"`` or ``None`` (both, run-down
    dashed). Returns the Figure and, with ``path``, writes a PNG."""
    ds = _checked(ds, rotor)
    fig = _new_figure((7.5, 4.8))
    ax = fig.add_subplot()
    styles = {"up": "-", "down": "--"}
    overall = {"lp": "amplitude_lp", "hp": "amplitude_hp", "force": "dynamic_load"}[rotor]
    for d in _directions(ds, direction):
        w = ds.speed.values
        for i, order in enumerate(ds.order.values):
            amp, unit = _amplitude(ds, rotor, str(order), d)
            ax.plot(w, amp, ls=styles[d], color=colour(i), label=f"{order}" + (f" (run-{d})" if direction is None else ""))
        if overall in ds:
            factor = display_unit(ds[overall].attrs.get("units"))[1]
            ax.plot(w, ds[overall].sel(direction=d).values * factor, ls=styles[d], color="0.5", lw=2.5, alpha=0.5,
                    label="overall RMS" + (f" (run-{d})" if direction is None else ""))
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("LP speed omega_1 [rad/s]")
    ax.set_ylabel(f"order amplitude [{unit}]")
    ax.grid(alpha=0.3, which="both")
    fig.legend(loc="outside right upper", fontsize=7)
    where = {"up": "run-up", "down": "run-down", None: "run-up and run-down"}[direction]
    ax.set_title(title or f"Order map: {_ROTORS[rotor]}, {where}", fontsize="small")
    return _save(fig, path)
