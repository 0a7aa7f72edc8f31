"""``dualrotor campbell``: the Campbell diagram and critical speeds of one parameter set.

    dualrotor campbell [STUDY.toml] [--param NAME=VALUE ...] [--bearing open|static|VALUE]
                       [--speeds START:STOP:STEP] [--roller-passing] [--plot DIR] [-o OUT.h5]

The parameters are the defaults, or a study file's ``[params]`` (its grid is not
applied: one diagram is one parameter set), with ``--param`` overrides on top. Prints
what was linearised and the critical speeds; ``--plot`` writes the figure, ``-o`` the
dataset. Invalid input is one ``dualrotor: error: ...`` line, exit status 2, before
anything is compiled; an internal error keeps its traceback (:mod:`~dualrotor_jax._cli.errors`).
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from .._params.units import to_unit
from .._results.output_file import check_new_output, claimed_output
from .errors import report_error
from .point import _parse_value, parse_speeds

__all__ = ["add_parser", "run_campbell"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``campbell`` subcommand; returns its parser."""
    p = subparsers.add_parser(
        "campbell",
        help="Campbell diagram and critical speeds of Eq. (1) linearised about the gravity equilibrium",
        description=(
            "Natural frequencies, damping ratios and whirl of the dual rotor against LP speed, "
            "with the excitation lines 1xLP (omega_1), 1xHP (omega_2 = lam omega_1) and the "
            "critical speeds where they meet the modes."
        ),
    )
    p.add_argument("study", nargs="?", help="study TOML file whose [params] to use (default: the defaults)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help='override a parameter, e.g. --param lam=1.25 --param Kb=2e8 (repeatable)')
    p.add_argument("--bearing", default="static", metavar="open|static|VALUE",
                   help="open (no contact), static (Hertz contact at the static state, default) or an "
                        "isotropic stiffness, e.g. 3e7 or '30 MN/m'")
    p.add_argument("--speeds", metavar="START:STOP:STEP", default=None,
                   help="LP speeds in rad/s, STOP included (default 0:STOP:10, STOP the study's "
                        "last speed or 1400)")
    p.add_argument("--roller-passing", action="store_true", help="also the roller passing line Nb omega_c")
    p.add_argument("--plot", metavar="DIR", default=None, help="write the figure (PNG) into DIR")
    p.add_argument("-o", "--output", metavar="OUT.h5", default=None, help="write the dataset (HDF5/netCDF)")
    p.add_argument("--force", action="store_true", help="replace an existing -o file (once the new one is complete)")
    p.set_defaults(func=run_campbell)
    return p


def _bearing(text: str):
    if text in ("open", "static"):
        return text
    try:
        return float(text)
    except ValueError:
        pass
    try:
        return to_unit(text, "N/m", name="bearing")
    except (ValueError, TypeError) as exc:
        raise ValueError(f"--bearing {text!r}: expected open, static or a stiffness in N/m ({exc}).") from None


def _inputs(args):
    """``(params, speeds, bearing, name)`` from the parsed arguments."""
    from .._params.groups import default_params
    from .._study.study_file import read_study

    study = read_study(args.study) if args.study else None
    pairs = [item.partition("=") for item in args.param]
    bad = [a + s + b for a, s, b in pairs if not s or not a.strip()]
    if bad:
        raise ValueError(f"--param {bad[0]!r}: expected NAME=VALUE.")
    overrides = {a.strip(): _parse_value(b.strip()) for a, _, b in pairs}
    params = default_params(**{**(study.overrides if study else {}), **overrides})
    stop = float(study.speeds[-1]) if study else 1400.0
    speeds = parse_speeds(args.speeds) if args.speeds else np.arange(0.0, stop + 5.0, 10.0)
    return params, speeds, _bearing(args.bearing), (study.name if study else "defaults")


def critical_table(crit) -> str:
    """The critical speeds as plain text, one line each."""
    lines = [f"{'speed [rad/s]':>14}  {'frequency [rad/s]':>17}  {'mode':>4}  {'excitation':>14}  "
             f"{'whirl':>8}  {'damping ratio':>13}"]
    for i in range(crit.sizes["critical"]):
        c = crit.isel(critical=i)
        lines.append(f"{float(c['speed']):14.1f}  {float(c['frequency']):17.1f}  {int(c['mode']):4d}  "
                     f"{str(c['excitation'].values):>14}  {str(c['whirl'].values):>8}  "
                     f"{float(c['damping_ratio']):13.4f}")
    return "\n".join(lines)


def run_campbell(args) -> int:
    """Run the ``campbell`` subcommand from a parsed namespace; returns the exit status."""
    from .._analysis.campbell import campbell, critical_speeds
    from .._plot.campbell import plot_campbell
    from .._results.files import save

    try:
        out = None if args.output is None else check_new_output(args.output, force=args.force, inputs=[args.study])
        params, speeds, bearing, name = _inputs(args)
        ds = campbell(params, speeds, bearing=bearing)
    except Exception as exc:  # a refusal in one line, a bug with its traceback (_cli.errors)
        return report_error(exc, debug=getattr(args, "debug", False))
    crit = critical_speeds(ds, roller_passing=args.roller_passing)
    print(f"Campbell diagram, {ds.sizes['speed']} speeds {speeds[0]:g}..{speeds[-1]:g} rad/s: {ds.attrs['bearing_note']}")
    if args.study:
        print(f"parameters: the [params] of {args.study} (its grid is not applied)")
    print(critical_table(crit))
    if out is not None:
        with claimed_output(out):
            print(f"wrote {save(ds, out)}")
    if args.plot:
        path = pathlib.Path(args.plot) / f"{name}_campbell.png"
        plot_campbell(ds, path, roller_passing=args.roller_passing)
        print(f"wrote {path}")
    return 0
