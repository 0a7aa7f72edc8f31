"""Figures of sweeps and studies, as an engineer puts them in a report.

One curve per direction and grid point against LP speed: with one grid point the
run-up is blue and solid, the run-down vermillion and dashed; with several, each grid
point has a colour of a colour-blind-safe palette (:mod:`.style`) and the direction is
the line style, the two legends outside the axes. Each resonance region's bi-stable
interval is shaded and named and each jump speed marked (:mod:`.jump_marks`). Titles
and axis labels are the variables' names in words with display units (µm, °C) taken
from the data's attrs.

Figures are :class:`matplotlib.figure.Figure` objects built without ``pyplot``, so
nothing here changes the caller's backend: in Jupyter (``%matplotlib inline``) a
returned figure shows inline; :func:`plot_sweep` and :func:`plot_result` write PNGs.
Bit fields (``status``, ``thermal_flags``: CF flag variables with ``flag_masks``) are
drawn as categories, one row per bit, never as a line of float codes.
"""

from __future__ import annotations

import itertools
import json
import pathlib

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .._results.display import DEFAULT_PLOT_VARIABLES, display_unit, resolve_variable
from .jump_marks import JUMP_HANDLES, mark_jumps
from .style import DIRECTION, DIRECTION_LINE, colour, marker

__all__ = ["sweep_figure", "plot_sweep", "plot_result", "figure_path", "figure_stem", "recorded_plot_variables"]


def _label(da: xr.DataArray, name: str) -> tuple[str, float]:
    shown, scale = display_unit(da.attrs.get("units"))
    long_name = da.attrs.get("long_name", name)
    return (f"{long_name} [{shown}]" if shown else long_name), scale


def _value_text(ds: xr.Dataset, dim: str, value) -> str:
    if ds[dim].dtype.kind in "US":  # a label (the order of order tracking)
        return f"{dim} {value}"
    shown, scale = display_unit(ds[dim].attrs.get("units"))
    text = f"{float(value) * scale:g}"
    return f"{dim} = {text} {shown}" if shown else f"{dim} = {text}"


def _plottable(ds: xr.Dataset) -> list[str]:
    # end_state (dim "state") is what a branch continues from, not a curve
    return [v for v in ds.data_vars if {"speed", "direction"} <= set(ds[v].dims) and "state" not in ds[v].dims]


def _combos(ds: xr.Dataset, da: xr.DataArray):
    """``[(label, selection)]``: one curve per combination of the grid dims."""
    other = [d for d in da.dims if d not in ("speed", "direction")]
    out = []
    for combo in itertools.product(*[range(da.sizes[d]) for d in other]):
        sel = dict(zip(other, combo))
        label = ", ".join(_value_text(ds, d, ds[d].values[i]) if d in ds.coords else f"{d} {i}" for d, i in sel.items())
        out.append((label, sel))
    return out


def _curves(ax, ds, da, scale) -> tuple[list, list]:
    """The curves of ``da``; returns the legend entries ``[(handle, label)]`` of the
    grid points and the directions, and the ``[(selection, colour)]`` drawn."""
    combos = _combos(ds, da)
    drawn, handles = [], []
    if len(combos) == 1:
        (_, sel), = combos
        for direction, style in DIRECTION.items():
            (line,) = ax.plot(ds.speed, da.isel(sel).sel(direction=direction) * scale, **style)
            handles.append((line, style["label"]))
        return handles, [(sel, DIRECTION["up"]["color"])]
    for i, (label, sel) in enumerate(combos):
        line = da.isel(sel)
        style = dict(color=colour(i), marker=marker(i), ms=3.5, lw=1.5)
        ax.plot(ds.speed, line.sel(direction="up") * scale, ls=DIRECTION_LINE["up"], **style)
        ax.plot(ds.speed, line.sel(direction="down") * scale, ls=DIRECTION_LINE["down"], **style)
        handles.append((Line2D([], [], **style), label))
        drawn.append((sel, colour(i)))
    for direction, ls in DIRECTION_LINE.items():
        handles.append((Line2D([], [], color="0.2", ls=ls, lw=1.5), DIRECTION[direction]["label"]))
    return handles, drawn


def _bit_rows(ax, ds, da) -> int:
    """A bit field as categories: row 0 "ok" (value 0), then one row per flag bit;
    a marker where a (grid point, direction) has that bit set at that speed."""
    masks = [int(m) for m in np.atleast_1d(da.attrs["flag_masks"])]
    words = da.attrs.get("flag_meanings", "").split() or [f"bit {m}" for m in masks]
    combos = _combos(ds, da)
    offsets = np.linspace(-0.25, 0.25, 2 * len(combos)) if len(combos) > 1 else np.array([-0.1, 0.1])
    speed = ds.speed.values
    k = 0
    for i, (label, sel) in enumerate(combos):
        hue = colour(i)
        for direction, shape in (("up", "o"), ("down", "s")):
            v = da.isel(sel).sel(direction=direction).values.astype(np.int64)
            rows = [(0, v == 0)] + [(j + 1, (v & m) != 0) for j, m in enumerate(masks)]
            ys = np.concatenate([np.full(int(hit.sum()), row + offsets[k]) for row, hit in rows])
            xs = np.concatenate([speed[hit] for _, hit in rows])
            face = hue if direction == "up" else "none"
            text = (f"{label} ({direction})" if label else f"run-{direction}")
            ax.scatter(xs, ys, marker=shape, s=16, facecolors=face, edgecolors=hue, label=text)
            k += 1
    ax.set_yticks(range(len(masks) + 1), ["ok"] + words)
    ax.set_ylim(-0.6, len(masks) + 0.6)
    return len(combos)


def _title(ds: xr.Dataset, da: xr.DataArray, var: str) -> str:
    """``"Bearing dynamic load F_b (Eq. 3)"`` and the study's name where recorded."""
    words = str(da.attrs.get("long_name", var))
    name = _study(ds).get("name")
    return f"{words[:1].upper()}{words[1:]}" + (f" (study {name})" if name else "")


def sweep_figure(ds: xr.Dataset, var: str, *, title: str | None = None) -> Figure:
    """One figure of ``var`` (a variable name or a paper symbol such as ``F_b``)
    against LP speed: run-up solid, run-down dashed (with one grid point also blue and
    vermillion), one colour per combination of the other dims, legends outside the
    axes; each bi-stable interval shaded and named, each jump speed marked; a bit
    field as one row of markers per bit. ``title`` defaults to the variable's name in
    words and the study's name."""
    var = resolve_variable(var, _plottable(ds))
    da = ds[var]
    fig = Figure(figsize=(8.5, 4.8), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    if "flag_masks" in da.attrs:
        _bit_rows(ax, ds, da)
        ax.set_ylabel(da.attrs.get("long_name", var))
        fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper", fontsize=7)
    else:
        ylabel, scale = _label(da, var)
        handles, drawn = _curves(ax, ds, da, scale)
        if mark_jumps(ax, ds, var, drawn, scale):
            handles += [(h, h.get_label()) for h in JUMP_HANDLES]
        ax.set_ylabel(ylabel)
        fig.legend(*zip(*handles), loc="outside right upper", fontsize=7)
    ax.set_xlabel(_label(ds["speed"], "speed")[0])
    ax.grid(alpha=0.3)
    ax.set_title(title or _title(ds, da, var), fontsize="medium")
    return fig


def plot_sweep(ds: xr.Dataset, var: str, path, *, title: str | None = None, dpi: int = 120) -> pathlib.Path:
    """:func:`sweep_figure` written to ``path`` (PNG)."""
    path = pathlib.Path(path)
    sweep_figure(ds, var, title=title).savefig(path, dpi=dpi)
    return path


def _study(result) -> dict:
    try:
        return json.loads(result.attrs.get("study", "") or "{}")
    except ValueError:
        return {}


def recorded_plot_variables(result) -> list[str]:
    """The variables a result's study file asked for (``[plot] vars``, recorded in
    ``attrs["study"]``), else the paper's defaults (F_b, LP amplitude, T_r)."""
    return list(_study(result).get("plot_vars") or DEFAULT_PLOT_VARIABLES)


def figure_stem(result, fallback: str = "") -> str:
    """The stem of a result's figure files: its study's name, else ``fallback``."""
    return str(_study(result).get("name") or fallback)


def figure_path(outdir, stem: str, group: str, var: str) -> pathlib.Path:
    """The one naming rule of figure files: ``<stem>_<group>_<variable>.png`` (empty
    parts left out), ``var`` the variable's name (never a symbol or an alias)."""
    return pathlib.Path(outdir) / ("_".join(p for p in (stem, group, var) if p) + ".png")


def plot_result(result, variables=None, outdir=".", *, stem: str | None = None) -> list[pathlib.Path]:
    """Figures of ``variables`` (names or paper symbols; default
    :func:`recorded_plot_variables`) of a Dataset, or of each dataset of a DataTree,
    written into ``outdir`` under :func:`figure_path`. ``stem`` defaults to
    :func:`figure_stem`. Unknown variables are refused before any file is written."""
    outdir = pathlib.Path(outdir)
    stem = figure_stem(result) if stem is None else stem
    variables = recorded_plot_variables(result) if not variables else list(variables)
    if isinstance(result, xr.DataTree):
        items = [(node.name, node.to_dataset()) for node in result.children.values()]
    else:
        items = [("", result)]
    jobs = []
    for name, ds in items:
        for var in variables:
            var = resolve_variable(var, _plottable(ds))
            title = _title(ds, ds[var], var) + (f", {name} varied" if name else "")
            jobs.append((ds, var, figure_path(outdir, stem, name, var), title))
    outdir.mkdir(parents=True, exist_ok=True)
    return [plot_sweep(ds, var, path, title=title) for ds, var, path, title in jobs]
