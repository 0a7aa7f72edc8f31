"""``dualrotor basin``: the basin stability of a study's bistable intervals.

    dualrotor basin STUDY.toml [--speeds START:STOP:STEP] [--samples N] [--seed S] [-o OUT.h5] [--plot DIR]

Runs :func:`~dualrotor_jax.basin_stability` over the study's base (or its product
grid) at the study's speeds (or ``--speeds``), prints the probability of the upper
branch per speed with its 95 % Wilson interval, writes the dataset with the
package's atomic :func:`~dualrotor_jax.save` and, with ``--plot``, the figures.
"""

from __future__ import annotations


import argparse
import pathlib

import numpy as np

from .._results.files import check_output_path, save
from .._study.study_file import default_study, read_study
from .._params.limits import DEFAULT_SAMPLES
from .point import parse_speeds


__all__ = ["add_parser", "run_basin", "basin_lines"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``basin`` subcommand; returns its parser."""
    p = subparsers.add_parser(
        "basin", help="basin stability: how likely each branch of a bistable interval is",
        description=("Integrate many start states (uniform in a box about the gravity equilibrium) at each speed "
                     "through the sweep's windows and classify them onto the run-up / run-down branches."),
    )
    p.add_argument("study", nargs="?", help="study TOML file or shipped study name (default: the default study)")
    p.add_argument("--speeds", metavar="START:STOP:STEP", help="LP speeds (rad/s, STOP included) instead of the study's")
    p.add_argument("--samples", type=int, default=DEFAULT_SAMPLES, metavar="N",
                   help=f"start states per speed and grid point (default {DEFAULT_SAMPLES})")
    p.add_argument("--seed", type=int, default=0, help="seed of the start states' draws (default 0)")
    p.add_argument("-o", "--output", metavar="OUT.h5", help="write the dataset (HDF5)")
    p.add_argument("--plot", metavar="DIR", help="write the figures (PNG) into DIR")
    p.set_defaults(func=run_basin)
    return p


def basin_lines(ds) -> list[str]:
    """Per grid point and speed: P(upper), P(lower) with their 95 % Wilson intervals."""
    grid = [d for d in ds["probability"].dims if d not in ("speed", "basin")]
    flat = ds.stack(_point=grid) if grid else ds.expand_dims(_point=[0])
    lines = [f"basin stability over {ds.sizes['sample']} samples per speed (probability [95 % Wilson interval]):"]
    for i in range(flat.sizes["_point"]):
        one = flat.isel(_point=i)
        if grid:
            lines.append("  " + ", ".join(f"{d} = {one[d].item():g}" for d in grid))
        for speed in one["speed"].values:
            at = one.sel(speed=speed)
            cells = []
            for outcome in ("upper", "lower", "single", "neither"):
                o = at.sel(basin=outcome)
                cells.append(f"{outcome} {float(o.probability):.2f} [{float(o.probability_lo):.2f}, "
                             f"{float(o.probability_hi):.2f}]")
            lines.append(f"    {speed:8.1f} rad/s  " + "  ".join(cells))
    return lines


def run_basin(args) -> int:
    """Run the ``basin`` subcommand from a parsed namespace; returns the exit status
    (refusals are reported by the caller, :func:`~dualrotor_jax._cli.main.main`)."""
    from .._plot.basin import save_basin_figures
    from .._study.basin import basin_stability

    study = read_study(args.study) if args.study else default_study()
    if args.output:
        check_output_path(args.output)  # before the run, not after it
    speeds = study.speeds if args.speeds is None else parse_speeds(args.speeds)
    params = study if study.axes else study.base
    ds = basin_stability(params, speeds, samples=args.samples, seed=args.seed, config=study.config,
                         progress=not getattr(args, "quiet", False))
    for line in basin_lines(ds):
        print(line)
    if args.output:
        print(f"wrote {save(ds, args.output)}")
    if args.plot:
        for path in save_basin_figures(ds, args.plot, stem=pathlib.Path(args.output or "basin").stem):
            print(f"plot {path}")
    return 0 if not np.any(ds["status"].values) else 1
