"""The Campbell diagram as a figure: natural frequencies against LP speed, forward
whirl solid, backward dashed, the excitation lines 1xLP (``omega1``), 1xHP
(``omega2 = lam omega1``) and, if asked, roller passing (``Nb omega_c``), and the
critical speeds where they meet, annotated.

Built on :class:`matplotlib.figure.Figure` with the Agg canvas (no ``pyplot``), like
the other figures of the package.
"""

from __future__ import annotations

import pathlib
import textwrap

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from .._analysis.campbell import critical_speeds, excitation_ratios
from .line_labels import place_free
from .operating_point import _new_figure
from .style import PALETTE

__all__ = ["plot_campbell"]

_WHIRL_STYLE = {
    "forward": dict(color=PALETTE[1], ls="-", lw=1.6),
    "backward": dict(color=PALETTE[0], ls="--", lw=1.3),
    "-": dict(color="0.6", ls=":", lw=1.0),
}
_LINE_STYLE = {"1xLP": ("k", "-"), "1xHP": ("k", "-."), "roller passing": ("0.45", ":")}


def _draw_modes(ax, ds: xr.Dataset) -> list:
    """The modes' curves; returns the mode numbers to place at the right end."""
    w = ds["speed"].values
    names = []
    for m in ds["mode"].values:
        f = ds["natural_frequency"].sel(mode=m).values
        whirl = ds["whirl"].sel(mode=m).values
        for kind, style in _WHIRL_STYLE.items():
            on = whirl == kind
            # extend each run by one point so that segments of the two kinds join
            on = on | np.concatenate([[False], on[:-1]])
            if np.any(on):
                ax.plot(w, np.where(on, f, np.nan), **style)
        names.append((ax, (w[-1], f[-1]), f"{m}", [(7, -4), (7, 4), (7, -12), (16, -4), (16, 4)]))
    return names


def _draw_critical(ax, crit: xr.Dataset) -> list:
    """Circles at the critical speeds; returns the speed labels of the forward ones."""
    labels = []
    for i in range(crit.sizes["critical"]):
        c = crit.isel(critical=i)
        forward = str(c["whirl"].values) == "forward"
        ax.plot(float(c["speed"]), float(c["frequency"]), "o", ms=6 if forward else 4,
                mfc="gold" if forward else "none", mec="k", mew=0.8, zorder=5)
        if forward:
            labels.append((ax, (float(c["speed"]), float(c["frequency"])), f"{float(c['speed']):.0f}",
                           [(12, -10), (-12, 4), (12, 4), (-12, -12), (0, 8)]))
    return labels


def plot_campbell(campbell_ds: xr.Dataset, path=None, *, roller_passing: bool = False,
                  title: str | None = None, frequency_max: float | None = None) -> Figure:
    """Figure of a :func:`~dualrotor_jax.campbell` result; returns the Figure and, with
    ``path``, writes it as a PNG there.

    Each mode's natural frequency (rad/s) against LP speed omega1 (rad/s), coloured by
    whirl (forward vermillion solid, backward blue dashed, none grey dotted) and numbered at
    the right; the excitation lines 1xLP and 1xHP (and roller passing); every
    critical speed of :func:`~dualrotor_jax.critical_speeds` as a circle, filled and
    annotated with its speed (rad/s) for forward modes. The frequency axis reaches
    ``frequency_max`` (rad/s; default: the modes', but no higher than 1.25 times the
    steepest excitation line at the last speed, where the lines can meet them).
    """
    if not isinstance(campbell_ds, xr.Dataset) or "natural_frequency" not in campbell_ds:
        raise TypeError("plot_campbell: expected the Dataset of dualrotor_jax.campbell().")
    ds = campbell_ds
    fig = _new_figure((10, 5.6))
    ax = fig.add_subplot()
    names = _draw_modes(ax, ds)
    w = ds["speed"].values
    lines = excitation_ratios(ds, roller_passing=roller_passing)
    fmax = min(1.08 * float(np.nanmax(ds["natural_frequency"].values)), 1.25 * max(lines.values()) * w[-1])
    fmax = fmax if frequency_max is None else float(frequency_max)
    for name, r in lines.items():
        colour, ls = _LINE_STYLE[name]
        label = {"1xLP": "1x LP (omega_1)", "1xHP": f"1x HP (omega_2 = {r:g} omega_1)"}.get(
            name, f"roller passing (Nb omega_c = {r:.3g} omega_1)")
        ax.plot(w, r * w, color=colour, ls=ls, lw=1.0, label=label)
    names += _draw_critical(ax, critical_speeds(ds, roller_passing=roller_passing))
    for kind in ("forward", "backward"):
        ax.plot([], [], **_WHIRL_STYLE[kind], label=f"{kind} whirl")
    ax.plot([], [], "o", mfc="gold", mec="k", label="critical speed, forward mode [rad/s]")
    ax.plot([], [], "o", mfc="none", mec="k", ms=4, label="critical speed, backward mode")
    ax.set_xlim(w[0], w[-1] * 1.04)
    ax.set_ylim(0, fmax)
    ax.set_xlabel("LP speed omega_1 [rad/s]")
    ax.set_ylabel("natural frequency [rad/s]")
    ax.grid(alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper", fontsize=7)
    note = textwrap.fill(ds.attrs.get("bearing_note", ""), 110)
    ax.set_title(title or ("Campbell diagram" + (f"\n{note}" if note else "")), fontsize="small")
    # mode numbers at the right end, those in view and with room (line_labels.place_free)
    place_free(fig, [n for n in names if 0 <= n[1][1] <= fmax and w[0] <= n[1][0] <= w[-1]])
    if path is not None:
        path = pathlib.Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    return fig
