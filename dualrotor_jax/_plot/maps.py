"""Maps over two parameters: a heatmap of one per-point scalar (a jump speed, a jump
amplitude, a bi-stable width of :func:`~dualrotor_jax.find_jumps`, or any scalar per
grid point such as the largest T_r) over a 2-D grid of a study.

One cell per grid point, in grid order (the values need not be evenly spaced), axes
and colour bar in display units (um for lengths in m), each cell annotated with its
value; NaN cells (no loop there) are hatched grey and read "NaN", never coloured, and
a legend below the axes says what NaN means.
"""

from __future__ import annotations

import pathlib

import numpy as np
import xarray as xr
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from .operating_point import _new_figure
from .._results.display import display_unit

__all__ = ["map_data", "plot_map"]


def _on_grid(da: xr.DataArray, x: str, y: str) -> xr.DataArray:
    """``da`` with dims ``(y, x)``: x and y as dims already (a product study), or as
    coordinates along one dim (a batch over ``member``, a zip study's ``point``), unstacked."""
    for name in (x, y):
        if name not in da.coords:
            known = sorted(c for c in da.coords if c not in ("region", "direction", "speed"))
            raise ValueError(f"plot_map: no coordinate {name!r} in the data; it has {known}.")
    if x in da.dims and y in da.dims:
        out = da
    elif da[x].dims == da[y].dims and len(da[x].dims) == 1:
        dim = da[x].dims[0]
        extra = [c for c in da.coords if da[c].dims == (dim,) and c not in (x, y)]
        out = da.drop_vars(extra).set_index({dim: [x, y]}).unstack(dim)
    else:
        raise ValueError(f"plot_map: {x!r} and {y!r} must be grid dims or coordinates along one dim.")
    rest = [d for d in out.dims if d not in (x, y)]
    if any(out.sizes[d] > 1 for d in rest):
        raise ValueError(f"plot_map: the data has further dims {rest} of size > 1; select one value of each.")
    return out.squeeze(rest, drop=True).transpose(y, x)


def map_data(data, var: str | None = None, *, x: str, y: str, region: str | None = None) -> xr.DataArray:
    """The 2-D ``(y, x)`` DataArray :func:`plot_map` draws, from a Dataset and ``var``
    (or a DataArray), with ``region`` selected where the data has that dim."""
    if isinstance(data, xr.Dataset):
        if var not in data.data_vars:
            raise ValueError(f"plot_map: no variable {var!r}; the data has {sorted(data.data_vars)}.")
        da = data[var]
    elif isinstance(data, xr.DataArray):
        da = data
    else:
        raise TypeError(f"plot_map: expected an xarray Dataset or DataArray, got {type(data).__name__}.")
    if "region" in da.dims:
        regions = [str(r) for r in da["region"].values]
        if region not in regions:
            raise ValueError(f"plot_map: region={region!r}; pass one of {regions}.")
        da = da.sel(region=region)
    elif region is not None:
        raise ValueError(f"plot_map: region={region!r} given but the data has no region dim.")
    return _on_grid(da, x, y)


def _display(da: xr.DataArray) -> tuple[str, float]:
    return display_unit(da.attrs.get("units"))


def _axis_labels(ax, grid: xr.DataArray, x: str, y: str) -> None:
    for name, set_ticks, set_labels, set_label in (
        (x, ax.set_xticks, ax.set_xticklabels, ax.set_xlabel),
        (y, ax.set_yticks, ax.set_yticklabels, ax.set_ylabel),
    ):
        unit, scale = _display(grid[name])
        values = np.asarray(grid[name].values, dtype=np.float64) * scale
        set_ticks(np.arange(values.size) + 0.5)  # cell centres
        set_labels([f"{v:g}" for v in values])
        set_label(f"{name} [{unit}]" if unit else name)


def plot_map(data, var: str | None = None, *, x: str, y: str, region: str | None = None,
             path=None, title: str | None = None, cmap: str = "viridis") -> Figure:
    """Heatmap of ``var`` over the grid of ``x`` (columns) and ``y`` (rows).

    Parameters
    ----------
    data : xarray.Dataset or DataArray
        A :func:`~dualrotor_jax.find_jumps` result (``var`` one of its variables:
        ``omega_up``, ``omega_down``, ``bistable_width``, ``jump_up``, ...) or any data
        with one scalar per grid point (``study.T_r.max(["direction", "speed"])``).
    x, y : str
        The two grid parameters (dims of a product study, or coordinates along one dim
        such as a batch's ``member``); other dims must have size 1.
    region : str, optional
        The region to show, where the data has a ``region`` dim ("A" or "B").
    path : path-like, optional
        Write the figure there as a PNG.

    Returns
    -------
    matplotlib.figure.Figure
        Axes and colour bar in display units (um for m); NaN cells hatched, "NaN".
    """
    grid = map_data(data, var, x=x, y=y, region=region)
    unit, scale = _display(grid)
    values = np.asarray(grid.values, dtype=np.float64) * scale
    fig = _new_figure((1.6 + 1.0 * max(values.shape[1], 3), 1.4 + 0.7 * max(values.shape[0], 3)))
    ax = fig.add_subplot()
    finite = values[np.isfinite(values)]
    norm = Normalize(*(finite.min(), finite.max())) if finite.size else Normalize(0, 1)
    ax.set_facecolor("0.85")  # what NaN cells (left transparent) show
    mesh = ax.pcolormesh(np.ma.masked_invalid(values), cmap=cmap, norm=norm, shading="flat",
                         edgecolors="white", linewidth=1.0)
    for (i, j), v in np.ndenumerate(values):
        if np.isfinite(v):
            ax.text(j + 0.5, i + 0.5, f"{v:.4g}", ha="center", va="center", fontsize=7,
                    color="white" if norm(v) < 0.5 else "black")
        else:
            ax.add_patch(_nan_cell(j, i))
            ax.text(j + 0.5, i + 0.5, "NaN", ha="center", va="center", fontsize=7, color="0.3")
    _axis_labels(ax, grid, x, y)
    long_name = str(grid.attrs.get("long_name", var or grid.name or ""))
    long_name = long_name[:1].upper() + long_name[1:]
    fig.colorbar(mesh, ax=ax, label=f"{var or grid.name} [{unit}]" if unit else str(var or grid.name))
    ax.set_title(title or (f"{long_name}, region {region}" if region else long_name), fontsize="small")
    if not np.all(np.isfinite(values)):  # a legend below the axes, placed by the layout
        fig.legend([_nan_cell(0, 0)], ["NaN: no loop there, or the loop lacks this jump"], loc="outside lower left",
                   fontsize=7, frameon=False)
    if path is not None:
        path = pathlib.Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    return fig


def _nan_cell(j: int, i: int):
    from matplotlib.patches import Rectangle

    return Rectangle((j, i), 1, 1, facecolor="0.85", edgecolor="0.55", hatch="//", linewidth=0.0)
