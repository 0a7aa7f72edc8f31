"""Figures of a basin-stability result (:func:`~dualrotor_jax.basin_stability`): the
probability of the upper branch against speed with its 95 % Wilson band (one line per
grid point), and, over a grid of one parameter, as a map over (speed, parameter).

Built on :class:`matplotlib.figure.Figure` with the Agg canvas (no ``pyplot``).
"""

from __future__ import annotations

import pathlib

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .._results.display import display_unit

__all__ = ["plot_upper_probability", "plot_basin_map", "save_basin_figures"]


def _figure(size=(6.4, 4.0)) -> Figure:
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _grid_dims(ds: xr.Dataset) -> list[str]:
    return [d for d in ds["probability"].dims if d not in ("speed", "basin")]


def _label(ds: xr.Dataset, dim: str, value) -> str:
    unit, scale = display_unit(ds[dim].attrs.get("units")) if dim in ds.coords else ("", 1.0)
    number = value * scale if np.issubdtype(np.asarray(value).dtype, np.number) else value
    return f"{dim} = {number:g} {unit}".strip()


def plot_upper_probability(ds: xr.Dataset) -> Figure:
    """P(upper branch) against the LP speed, with the 95 % Wilson interval as a band;
    one line per grid point."""
    fig = _figure()
    ax = fig.add_subplot()
    grid = _grid_dims(ds)
    upper = ds.sel(basin="upper")
    flat = upper.stack(_point=grid) if grid else upper.expand_dims(_point=[0])
    speed = ds["speed"].values
    for i in range(flat.sizes["_point"]):
        one = flat.isel(_point=i)
        label = ", ".join(_label(ds, d, one[d].item()) for d in grid) or None
        line, = ax.plot(speed, one["probability"].values, marker="o", ms=3, label=label)
        ax.fill_between(speed, one["probability_lo"].values, one["probability_hi"].values, color=line.get_color(),
                        alpha=0.2, lw=0)
    ax.set_xlabel("LP speed omega_1 [rad/s]")
    ax.set_ylabel("P(upper branch)")
    ax.set_ylim(-0.02, 1.02)
    samples = ds.sizes.get("sample", 0)
    ax.set_title(f"basin stability of the upper branch ({samples} samples per speed, 95 % Wilson band)")
    if grid:
        ax.legend(fontsize="small")
    return fig


def plot_basin_map(ds: xr.Dataset) -> Figure:
    """P(upper branch) as a map over (LP speed, the one grid parameter)."""
    grid = _grid_dims(ds)
    if len(grid) != 1:
        raise ValueError(f"plot_basin_map: expected a result over one grid parameter, got {grid or 'none'}.")
    (dim,) = grid
    p = ds["probability"].sel(basin="upper").transpose(dim, "speed")
    unit, scale = display_unit(ds[dim].attrs.get("units")) if dim in ds.coords else ("", 1.0)
    fig = _figure()
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(ds["speed"].values, np.asarray(ds[dim].values) * scale, p.values, vmin=0, vmax=1,
                         shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="P(upper branch)")
    ax.set_xlabel("LP speed omega_1 [rad/s]")
    ax.set_ylabel(f"{dim} [{unit}]" if unit else dim)
    ax.set_title("basin stability of the upper branch")
    return fig


def save_basin_figures(ds: xr.Dataset, folder, stem: str = "basin") -> list[pathlib.Path]:
    """Write the probability curve (and the map, over one grid parameter) as PNG files
    into ``folder``; returns their paths."""
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    figures = {"upper_probability": plot_upper_probability(ds)}
    if len(_grid_dims(ds)) == 1:
        figures["map"] = plot_basin_map(ds)
    paths = []
    for name, fig in figures.items():
        path = folder / f"{stem}_{name}.png"
        fig.savefig(path, dpi=120)
        paths.append(path)
    return paths
