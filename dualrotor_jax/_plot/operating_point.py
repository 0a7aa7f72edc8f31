"""Figures of one operating point, like the paper's Figs. 5-8, from the dataset of
:func:`~dualrotor_jax.analyze_point`: time histories, the LP, HP and relative bearing
orbits (the last with the clearance circle, Eq. 2), Poincare sections, and spectra on
a log amplitude scale whose line labels never overlap.

Figures are built on :class:`matplotlib.figure.Figure` directly (no ``pyplot``), so
they render with the Agg canvas and never touch the caller's backend or open a
window; axes label themselves from the variables' ``long_name`` and ``units``.
"""

from __future__ import annotations

import json
import os
import textwrap

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .._physics.rotor import bearing_displacement
from .._results.dataset import params_from_dataset
from .._results.display import display_unit
from .line_labels import place_line_labels

__all__ = ["plot_response", "plot_orbits", "plot_bearing_forces", "plot_branches", "save_point_figures"]

_ROTORS = {"lp": ("x1", "y1", "LP"), "hp": ("x2", "y2", "HP")}
_STATE = ("x1", "y1", "theta_x", "theta_y", "x2", "y2", "phi_x", "phi_y")
_UM, _UM_TEXT = display_unit("m")[1], display_unit("m")[0]


def _new_figure(size) -> Figure:
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _one_branch(ds: xr.Dataset, branch: str | None) -> xr.Dataset:
    if "branch" in ds.dims:
        if branch is None:
            raise ValueError("the dataset holds both branches: pass branch='up' or 'down'.")
        return ds.sel(branch=branch)
    if branch is not None and str(ds["branch"].values) != branch:
        raise ValueError(f"the dataset holds branch {str(ds['branch'].values)!r}, not {branch!r}.")
    return ds


def _span(ds: xr.Dataset, revolutions: float | None) -> xr.Dataset:
    if revolutions is None:
        return ds
    T = revolutions * 2 * np.pi / float(ds["speed"])
    return ds.sel(time=slice(None, T))


def _title(ds: xr.Dataset) -> str:
    return (
        f"omega_1 = {float(ds['speed']):g} rad/s, {str(ds['branch'].values)}: "
        f"{str(ds['response_type'].values)}"
    )


def _time_history(ax, ds, name, revolutions, color="C0"):
    d = _span(ds, revolutions)
    v = d[name]
    unit, scale = display_unit(v.attrs["units"])
    ax.plot(d["time"].values, v.values * scale, lw=0.7, color=color)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{name} ({unit})")
    ax.set_title(textwrap.fill(v.attrs["long_name"], 48), fontsize="small")


def _orbit(ax, ds, rotor, revolutions):
    x, y, label = _ROTORS[rotor]
    d = _span(ds, revolutions)
    ax.plot(d[y].values * _UM, d[x].values * _UM, lw=0.5)
    ax.set_xlabel(f"{y} ({_UM_TEXT})")
    ax.set_ylabel(f"{x} ({_UM_TEXT})")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{label} orbit", fontsize="small")


def _relative_orbit(ax, ds, revolutions):
    """The LP journal against the HP seat at the bearing, ``(X, Y)`` of Eq. (2), and
    the clearance circle ``|(X, Y)| = delta0``: outside it rollers are loaded."""
    d = _span(ds, revolutions)
    params = params_from_dataset(ds)
    X, Y = bearing_displacement(np.stack([d[n].values for n in _STATE]), params.rotor)
    delta0 = float(params.bearing.delta0)
    ring = np.linspace(0.0, 2 * np.pi, 361)
    ax.plot(np.asarray(Y) * _UM, np.asarray(X) * _UM, lw=0.5, color="C2")
    ax.plot(delta0 * np.sin(ring) * _UM, delta0 * np.cos(ring) * _UM, "k--", lw=0.8,
            label=f"clearance delta0 = {delta0 * _UM:g} {_UM_TEXT}")
    ax.set_xlabel(f"Y (horizontal, {_UM_TEXT})")
    ax.set_ylabel(f"X (vertical, {_UM_TEXT})")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("relative orbit at the bearing (LP journal - HP seat)", fontsize="small")
    ax.legend(fontsize="x-small", loc="upper right")


def _poincare(ax, ds, rotor):
    x, y, label = _ROTORS[rotor]
    sections = [
        ("poincare_lp_position", "once per LP revolution", dict(marker=".", s=14, color="C0")),
        ("poincare_hp_position", "once per HP revolution", dict(marker="x", s=14, color="C1")),
        ("poincare_common_position", "once per common period", dict(marker="o", s=40, facecolors="none", edgecolors="C3")),
    ]
    for var, text, style in sections:
        if var in ds:
            pts = ds[var]
            ax.scatter(pts.sel(dof=y).values * _UM, pts.sel(dof=x).values * _UM, label=text, **style)
    ax.set_xlabel(f"{y} ({_UM_TEXT})")
    ax.set_ylabel(f"{x} ({_UM_TEXT})")
    ax.set_title(
        f"{label} Poincare section ({int(ds['poincare_points_lp'])} / {int(ds['poincare_points_hp'])} "
        "points per LP / HP rev.)",
        fontsize="small",
    )
    ax.legend(fontsize="x-small", loc="best")


def _spectrum(ax, ds, name, n_labels=8):
    """The amplitude spectrum of ``name`` on a log scale (five decades below its
    largest line), the ``n_labels`` strongest identified lines marked; returns the
    labels for :func:`~.line_labels.place_line_labels`."""
    spec = ds[f"spectrum_{name}"]
    lines = ds["line_frequency"].values
    finite = np.isfinite(lines)
    f_L, f_H = float(ds["speed"]), float(ds.attrs["hp_speed_rad_s"])  # the lines f_L, f_H (rad/s)
    shown = lines[finite & (lines < 8 * f_H)]
    f_top = max(3.2 * f_H, 1.1 * np.max(shown, initial=0.0))
    f = ds["frequency"].values
    keep = f <= f_top
    unit, scale = display_unit(spec.attrs["units"])
    values = spec.values[keep] * scale
    ax.plot(f[keep], values, lw=0.8)
    amps = ds[f"line_amplitude_{name}"].values * scale
    labels = ds["line_label"].values
    order = [k for k in np.argsort(-np.nan_to_num(amps)) if finite[k] and lines[k] <= f_top and amps[k] > 0][:n_labels]
    ax.set_yscale("log")
    top = max(np.nanmax(values, initial=0.0), np.nanmax(amps[order], initial=0.0))
    if top > 0:
        ax.set_ylim(top * 1e-5, top * 40)  # headroom for the labels
    ax.set_xlabel("angular frequency (rad/s)")
    ax.set_ylabel(f"amplitude of {name} ({unit})")
    ax.set_title(f"spectrum of {name} (f_L = {f_L:.1f}, f_H = {f_H:.1f} rad/s)", fontsize="small")
    named = [k for k in order if str(labels[k]) != "?"]
    others = [k for k in order if str(labels[k]) == "?"]
    if others:  # peaks at no combination p f_L + q f_H of the searched orders
        order_max = json.loads(ds.attrs.get("line_identification", "{}")).get("max_order", 6)
        ax.plot(lines[others], amps[others], ls="none", marker="x", ms=5, color="0.35",
                label=f"peak at no p f_L + q f_H (|p| + |q| <= {order_max})")
        ax.legend(fontsize="x-small", loc="upper right")
    return [(ax, float(lines[k]), float(amps[k]), str(labels[k])) for k in named]


def plot_response(ds: xr.Dataset, *, branch: str | None = None, rotor: str = "lp",
                  revolutions: float | None = 30) -> Figure:
    """Figs. 5/6: vertical and horizontal time histories, orbit, Poincare section and
    spectrum of one rotor (``"lp"`` or ``"hp"``) on one branch. ``revolutions``: LP
    revolutions shown in the time histories and the orbit (None: the whole window)."""
    if rotor not in _ROTORS:
        raise ValueError(f"rotor: expected 'lp' or 'hp', got {rotor!r}.")
    ds = _one_branch(ds, branch)
    x, y, _ = _ROTORS[rotor]
    fig = _new_figure((13, 7.5))
    gs = fig.add_gridspec(2, 3)
    _time_history(fig.add_subplot(gs[0, 0]), ds, x, revolutions)
    _time_history(fig.add_subplot(gs[0, 1]), ds, y, revolutions)
    _orbit(fig.add_subplot(gs[0, 2]), ds, rotor, revolutions)
    _poincare(fig.add_subplot(gs[1, 0]), ds, rotor)
    labels = _spectrum(fig.add_subplot(gs[1, 1:]), ds, x)
    fig.suptitle(_title(ds))
    place_line_labels(fig, labels)
    return fig


def plot_orbits(ds: xr.Dataset, *, branch: str | None = None, revolutions: float | None = 30) -> Figure:
    """The LP, HP and relative bearing orbits (with the clearance circle) over
    ``revolutions`` LP revolutions, and the Poincare sections of both rotors."""
    ds = _one_branch(ds, branch)
    fig = _new_figure((14, 8.5))
    gs = fig.add_gridspec(2, 6)
    _orbit(fig.add_subplot(gs[0, 0:2]), ds, "lp", revolutions)
    _orbit(fig.add_subplot(gs[0, 2:4]), ds, "hp", revolutions)
    _relative_orbit(fig.add_subplot(gs[0, 4:6]), ds, revolutions)
    _poincare(fig.add_subplot(gs[1, 0:3]), ds, "lp")
    _poincare(fig.add_subplot(gs[1, 3:6]), ds, "hp")
    fig.suptitle(_title(ds))
    return fig


def plot_bearing_forces(ds: xr.Dataset, *, branch: str | None = None,
                        revolutions: float | None = 30) -> Figure:
    """Figs. 7/8: the bearing's vertical and horizontal restoring forces (Eq. 2)."""
    ds = _one_branch(ds, branch)
    fig = _new_figure((11, 4))
    axs = fig.subplots(1, 2)
    _time_history(axs[0], ds, "Fx", revolutions)
    _time_history(axs[1], ds, "Fy", revolutions, color="C1")
    fig.suptitle(f"{_title(ds)}; dynamic load F_b = {float(ds['dynamic_load']):.1f} N")
    return fig


def plot_branches(ds: xr.Dataset, *, rotor: str = "lp", revolutions: float | None = 30) -> Figure:
    """The run-up and the run-down branch at one speed side by side: one row per
    branch with the vertical time history, orbit, Poincare section, spectrum and the
    vertical bearing force, on shared axes."""
    if "branch" not in ds.dims:
        raise ValueError("plot_branches needs analyze_point(..., branch='both').")
    x, _, _ = _ROTORS[rotor]
    branches = [str(b) for b in ds["branch"].values]
    fig = _new_figure((20, 3.8 * len(branches)))
    axs = fig.subplots(len(branches), 5, squeeze=False, sharex="col")
    labels = []
    for row, b in zip(axs, branches):
        d = ds.sel(branch=b)
        _time_history(row[0], d, x, revolutions)
        _orbit(row[1], d, rotor, revolutions)
        _poincare(row[2], d, rotor)
        labels += _spectrum(row[3], d, x)
        _time_history(row[4], d, "Fx", revolutions, color="C1")
        row[0].set_title(
            f"{b}: {str(d['response_type'].values)}, LP {float(d['amplitude_lp']) * _UM:.2f} {_UM_TEXT}, "
            f"HP {float(d['amplitude_hp']) * _UM:.2f} {_UM_TEXT} RMS, F_b {float(d['dynamic_load']):.0f} N",
            fontsize="small",
        )
    for k in (0, 3, 4):  # shared value scales make the branches comparable
        lo = min(a.get_ylim()[0] for a in axs[:, k])
        hi = max(a.get_ylim()[1] for a in axs[:, k])
        for a in axs[:, k]:
            a.set_ylim(lo, hi)
    fig.suptitle(f"omega_1 = {float(ds['speed']):g} rad/s: run-up vs run-down")
    place_line_labels(fig, labels)
    return fig


def save_point_figures(ds: xr.Dataset, directory, *, rotor: str = "lp", dpi: int = 120) -> list[str]:
    """Write the response, orbit and force figures of each branch (and the branch
    comparison where the dataset holds both) as PNG files in ``directory``; returns
    the paths."""
    os.makedirs(directory, exist_ok=True)
    speed = f"{float(ds['speed']):g}"
    branches = [str(b) for b in ds["branch"].values.reshape(-1)]
    paths = []

    def save(fig, name):
        path = os.path.join(directory, name)
        fig.savefig(path, dpi=dpi)
        paths.append(path)

    for b in branches:
        save(plot_response(ds, branch=b, rotor=rotor), f"point_{speed}_{b}_response.png")
        save(plot_orbits(ds, branch=b), f"point_{speed}_{b}_orbits.png")
        save(plot_bearing_forces(ds, branch=b), f"point_{speed}_{b}_forces.png")
    if "branch" in ds.dims:
        save(plot_branches(ds, rotor=rotor), f"point_{speed}_branches.png")
    return paths
