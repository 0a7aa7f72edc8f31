"""``dualrotor plot FILE --bode 1xLP [--polar 1xHP] [--order-map] [--rotor lp|hp|force]
[--at e1=4e-6]``: the order-tracking figures of a result
(:mod:`~dualrotor_jax._plot.orders`).

A study result has grid dims besides order, direction and speed: ``--at NAME=VALUE``
(repeatable) picks the grid point (nearest value, SI), or ``NAME=#INDEX`` by index.
"""

from __future__ import annotations

import math
import pathlib
from typing import TYPE_CHECKING

from .._params.errors import InputError

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["add_order_arguments", "plot_orders", "wants_orders"]


def add_order_arguments(parser) -> None:
    """The order-tracking options of the ``plot`` subcommand."""
    parser.add_argument("--bode", metavar="ORDER", action="append", default=[],
                        help="Bode plot (amplitude and phase against speed) of ORDER (1xLP, 1xHP, ...; repeatable)")
    parser.add_argument("--polar", metavar="ORDER", action="append", default=[], help="polar plot of ORDER (repeatable)")
    parser.add_argument("--order-map", action="store_true", help="the amplitude of every tracked order against speed")
    parser.add_argument("--rotor", default="lp", choices=("lp", "hp", "force"), help="whose orders (default lp)")
    parser.add_argument("--at", metavar="NAME=VALUE", action="append", default=[],
                        help="grid point of a study result for the order figures (NAME=VALUE nearest, NAME=#INDEX)")


def wants_orders(args) -> bool:
    return bool(args.bode or args.polar or args.order_map)


def _point(result, at: list[str]) -> xr.Dataset:
    import xarray as xr

    if isinstance(result, xr.DataTree):
        raise InputError("--bode/--polar/--order-map need a sweep or a product/zip study; this file is a one-at-a-time tree.")
    ds = result
    for item in at:
        ds = _select(ds, item)
    return ds


def _select(ds: xr.Dataset, item: str) -> xr.Dataset:
    """``--at NAME=VALUE`` (the grid value nearest VALUE) or ``NAME=#I`` (the I-th value)."""
    name, sep, value = item.partition("=")
    dims = [d for d in ds.dims if d not in ("order", "direction", "speed", "state")]
    if not sep or name not in dims:
        raise InputError(f"--at {item!r}: expected NAME=VALUE or NAME=#INDEX with NAME one of the grid dims "
                         f"({', '.join(dims) or 'none: this file has no grid'}).")
    n = ds.sizes[name]
    if value.startswith("#"):
        index = value[1:]
        if not (index.isdigit() and int(index) < n):
            raise InputError(f"--at {item!r}: #INDEX must be a whole number from 0 to {n - 1} ({name} has {n} values).")
        return ds.isel({name: int(index)})
    try:
        number = float(value)
    except ValueError:
        number = float("nan")
    if not math.isfinite(number):
        raise InputError(f"--at {item!r}: VALUE must be a finite number in the unit of {name} "
                         f"({ds[name].attrs.get('units', 'SI')}), or #INDEX.")
    return ds.sel({name: number}, method="nearest")


def plot_orders(result, args, outdir: pathlib.Path, stem: str) -> list[pathlib.Path]:
    """Write the order figures ``args`` asks for; returns the paths."""
    from .._plot.orders import plot_bode, plot_order_map, plot_polar
    from .._plot.sweep import figure_path

    if not wants_orders(args):
        return []
    ds = _point(result, args.at)
    paths = []
    for kind, orders, fn in (("bode", args.bode, plot_bode), ("polar", args.polar, plot_polar)):
        for order in orders:
            path = figure_path(outdir, stem, "", f"{kind}_{order}_{args.rotor}")
            fn(ds, order, args.rotor, path)
            paths.append(path)
    if args.order_map:
        path = figure_path(outdir, stem, "", f"order_map_{args.rotor}")
        plot_order_map(ds, args.rotor, path)
        paths.append(path)
    return paths
