"""Figures of sweeps and studies: run-up solid, run-down dotted, one colour per
grid value, axis labels with units taken from the data's attrs."""

from __future__ import annotations

import itertools
import pathlib

import numpy as np
import xarray as xr

__all__ = ["plot_sweep", "plot_result"]

# Display units: SI inside, the field's habits on the axes.
_DISPLAY = {"m": ("um", 1e6), "m^2/s": ("mm^2/s", 1e6)}


def _label(da: xr.DataArray, name: str) -> tuple[str, float]:
    units = da.attrs.get("units", "")
    shown, scale = _DISPLAY.get(units, (units, 1.0))
    long_name = da.attrs.get("long_name", name)
    return (f"{long_name} [{shown}]" if shown and shown != "-" else long_name), scale


def _value_text(ds: xr.Dataset, dim: str, value) -> str:
    units = ds[dim].attrs.get("units", "")
    shown, scale = _DISPLAY.get(units, (units, 1.0))
    v = float(value) * scale
    text = f"{v:g}"
    return f"{dim} = {text} {shown}".rstrip() if shown not in ("", "-") else f"{dim} = {text}"


def plot_sweep(ds: xr.Dataset, var: str, path, *, title: str | None = None) -> pathlib.Path:
    """One figure of ``var`` against LP speed: run-up solid, run-down dotted, one
    colour per combination of the other dims. Writes a PNG to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if var not in ds.data_vars:
        known = ", ".join(sorted(v for v in ds.data_vars if {"speed", "direction"} <= set(ds[v].dims)))
        raise ValueError(f"no variable {var!r} in this result; plottable: {known}.")
    da = ds[var]
    if not {"speed", "direction"} <= set(da.dims):
        raise ValueError(f"{var!r} is not a function of speed and direction.")
    other = [d for d in da.dims if d not in ("speed", "direction")]
    ylabel, scale = _label(da, var)
    xlabel, _ = _label(ds["speed"], "speed")
    fig, ax = plt.subplots(figsize=(8, 4.8), constrained_layout=True)
    combos = list(itertools.product(*[range(da.sizes[d]) for d in other])) or [()]
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(combos))) if len(combos) > 1 else ["tab:red"]
    for combo, colour in zip(combos, colours):
        sel = dict(zip(other, combo))
        line = da.isel(sel)
        label = ", ".join(_value_text(ds, d, ds[d].values[i]) for d, i in sel.items())
        ax.plot(ds.speed, line.sel(direction="up") * scale, "-", color=colour, lw=1.5,
                label=(label + " (up)") if label else "run-up")
        ax.plot(ds.speed, line.sel(direction="down") * scale, ":", color=colour, lw=1.8,
                label=(label + " (down)") if label else "run-down")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.set_title(title or ds.attrs.get("title", ""))
    ax.legend(fontsize=7, ncol=2 if len(combos) > 2 else 1)
    path = pathlib.Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_result(result, variables, outdir, *, stem: str = "") -> list[pathlib.Path]:
    """Figures of several variables of a Dataset or of each dataset of a DataTree."""
    outdir = pathlib.Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    if isinstance(result, xr.DataTree):
        items = [(node.name, node.to_dataset()) for node in result.children.values()]
    else:
        items = [("", result)]
    for name, ds in items:
        for var in variables:
            parts = [p for p in (stem, name, var) if p]
            title = f"{stem} {name}: {var}".strip() if name else f"{stem} {var}".strip()
            paths.append(plot_sweep(ds, var, outdir / ("_".join(parts) + ".png"), title=title))
    return paths
