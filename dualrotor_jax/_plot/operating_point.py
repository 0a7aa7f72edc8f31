"""Figures of one operating point, like the paper's Figs. 5-8, from the dataset of
:func:`~dualrotor_jax.analyze_point`.

Figures are built on :class:`matplotlib.figure.Figure` directly (no ``pyplot``), so
they render with the Agg canvas and never touch the caller's backend or open a
window; axes label themselves from the variables' ``long_name`` and ``units``.
"""

from __future__ import annotations

import os

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["plot_response", "plot_bearing_forces", "plot_branches", "save_point_figures"]

_ROTORS = {"lp": ("x1", "y1", "LP"), "hp": ("x2", "y2", "HP")}
_UM = 1e6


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
    scale, unit = (_UM, "um") if v.attrs["units"] == "m" else (1.0, v.attrs["units"])
    ax.plot(d["time"].values, v.values * scale, lw=0.7, color=color)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{name} ({unit})")
    ax.set_title(v.attrs["long_name"], fontsize="small")


def _orbit(ax, ds, rotor, revolutions):
    x, y, label = _ROTORS[rotor]
    d = _span(ds, revolutions)
    ax.plot(d[y].values * _UM, d[x].values * _UM, lw=0.5)
    ax.set_xlabel(f"{y} (um)")
    ax.set_ylabel(f"{x} (um)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{label} orbit", fontsize="small")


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
    ax.set_xlabel(f"{y} (um)")
    ax.set_ylabel(f"{x} (um)")
    ax.set_title(
        f"{label} Poincare section ({int(ds['poincare_points_lp'])} / {int(ds['poincare_points_hp'])} "
        "points per LP / HP rev.)",
        fontsize="small",
    )
    ax.legend(fontsize="x-small", loc="best")


def _spectrum(ax, ds, name, n_labels=8):
    spec = ds[f"spectrum_{name}"]
    lines = ds["line_frequency"].values
    finite = np.isfinite(lines)
    f_H = float(ds.attrs["f_H_Hz"])
    shown = lines[finite & (lines < 8 * f_H)]
    f_top = max(3.2 * f_H, 1.1 * np.max(shown, initial=0.0))
    f = ds["frequency"].values
    keep = f <= f_top
    scale, unit = (_UM, "um") if spec.attrs["units"] == "m" else (1.0, spec.attrs["units"])
    ax.plot(f[keep], spec.values[keep] * scale, lw=0.8)
    amps = ds[f"line_amplitude_{name}"].values * scale
    labels = ds["line_label"].values
    order = [k for k in np.argsort(-np.nan_to_num(amps)) if finite[k] and lines[k] <= f_top][:n_labels]
    for k in order:
        ax.annotate(str(labels[k]), (lines[k], amps[k]), textcoords="offset points", xytext=(0, 4),
                    ha="center", fontsize="x-small")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"amplitude of {name} ({unit})")
    ax.set_title(f"spectrum of {name} (f_L = {float(ds.attrs['f_L_Hz']):.2f} Hz, "
                 f"f_H = {float(ds.attrs['f_H_Hz']):.2f} Hz)", fontsize="small")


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
    _spectrum(fig.add_subplot(gs[1, 1:]), ds, x)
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
    for row, b in zip(axs, branches):
        d = ds.sel(branch=b)
        _time_history(row[0], d, x, revolutions)
        _orbit(row[1], d, rotor, revolutions)
        _poincare(row[2], d, rotor)
        _spectrum(row[3], d, x)
        _time_history(row[4], d, "Fx", revolutions, color="C1")
        row[0].set_title(
            f"{b}: {str(d['response_type'].values)}, LP {float(d['amplitude_lp']) * _UM:.2f} um, "
            f"HP {float(d['amplitude_hp']) * _UM:.2f} um RMS, F_b {float(d['dynamic_load']):.0f} N",
            fontsize="small",
        )
    for k in (0, 4):  # shared value scales make the branches comparable
        lo = min(a.get_ylim()[0] for a in axs[:, k])
        hi = max(a.get_ylim()[1] for a in axs[:, k])
        for a in axs[:, k]:
            a.set_ylim(lo, hi)
    fig.suptitle(f"omega_1 = {float(ds['speed']):g} rad/s: run-up vs run-down")
    return fig


def save_point_figures(ds: xr.Dataset, directory, *, rotor: str = "lp", dpi: int = 120) -> list[str]:
    """Write the response and force figures of each branch (and the branch comparison
    where the dataset holds both) as PNG files in ``directory``; returns the paths."""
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
        save(plot_bearing_forces(ds, branch=b), f"point_{speed}_{b}_forces.png")
    if "branch" in ds.dims:
        save(plot_branches(ds, rotor=rotor), f"point_{speed}_branches.png")
    return paths
