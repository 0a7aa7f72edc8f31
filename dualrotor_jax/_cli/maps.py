"""``dualrotor plot FILE --map VAR --x P --y Q [--region A|B]``: a map over two
parameters of a study result (:func:`~dualrotor_jax._plot.maps.plot_map`).

``VAR`` is a variable of :func:`~dualrotor_jax.find_jumps` (``omega_up``,
``omega_down``, ``bistable_width``, ``jump_up``, ...; found on ``--jump-var``, default
``dynamic_load``) or a variable of the result itself, shown as its largest value over
speed and direction (e.g. ``--map T_r``).
"""

from __future__ import annotations

import pathlib

__all__ = ["add_map_arguments", "plot_maps"]


def add_map_arguments(parser) -> None:
    """The ``--map`` options of the ``plot`` subcommand."""
    parser.add_argument("--map", metavar="VAR", action="append", default=[],
                        help="map VAR over --x and --y: a find_jumps variable (omega_up, jump_up, "
                             "bistable_width, ...) or a result variable, maximised over speed (repeatable)")
    parser.add_argument("--x", metavar="PARAM", help="the map's horizontal parameter (a grid dim)")
    parser.add_argument("--y", metavar="PARAM", help="the map's vertical parameter (a grid dim)")
    parser.add_argument("--region", metavar="A|B", help="the region of a find_jumps variable (A or B)")
    parser.add_argument("--jump-var", default="dynamic_load", help="variable find_jumps analyses (default dynamic_load)")


def plot_maps(result, args, outdir: pathlib.Path, stem: str) -> list[pathlib.Path]:
    """Write one map per ``--map`` of ``args``; returns the paths."""
    import xarray as xr

    from .._analysis.jumps import find_jumps
    from .._plot.maps import plot_map

    if not args.map:
        return []
    if isinstance(result, xr.DataTree):
        raise ValueError("--map needs a product study over two parameters; this file is a one-at-a-time tree.")
    if not args.x or not args.y:
        raise ValueError("--map needs --x and --y (two grid parameters).")
    jumps = None
    paths = []
    for var in args.map:
        if var in result.data_vars and {"direction", "speed"} <= set(result[var].dims):
            data = result[var].max(["direction", "speed"], keep_attrs=True)
            data.attrs["long_name"] = f"largest {result[var].attrs.get('long_name', var)} over speed and direction"
            fig_region = None
        else:
            jumps = find_jumps(result, args.jump_var) if jumps is None else jumps
            if var not in jumps.data_vars:
                raise ValueError(f"--map {var!r}: not a variable of find_jumps ({sorted(jumps.data_vars)}) "
                                 "nor of the result.")
            data, fig_region = jumps[var], args.region
        suffix = f"_{fig_region}" if fig_region else ""
        path = outdir / f"{stem}_map_{var}{suffix}.png"
        plot_map(data, x=args.x, y=args.y, region=fig_region, path=path)
        paths.append(path)
    return paths
