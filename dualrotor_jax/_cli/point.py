"""``dualrotor point``: one operating point in depth (the paper's Figs. 5-8).

    dualrotor point --speed 675 --branch both --plot figs/ -o point675.h5 --param e2="4 um"

:func:`add_parser` registers the subcommand on an ``argparse`` subparsers object; the
parsed namespace's ``func`` runs it and returns the exit status (0; 1 where a
branch's status is not ok; 2 for invalid input). Results are written with the
package's atomic :func:`~dualrotor_jax.save` (compressed, schema-stamped).
"""

from __future__ import annotations

import argparse
import json
import tomllib

import numpy as np

from .._params.errors import InputError
from .._params.limits import speed_range
from .._params.units import angular_speed
from .._results.output_file import check_new_output, claimed_output
from .errors import report_error

__all__ = ["add_parser", "run_point", "point_summary", "parse_speeds"]

_UM = 1e6


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``point`` subcommand; returns its parser."""
    p = subparsers.add_parser(
        "point",
        help="analyse one operating point on the run-up or run-down branch (Figs. 5-8)",
        description=(
            "Follow the run-up (or run-up then run-down) continuation to one LP speed "
            "with the sweep's schedule, record a window there and analyse it: time "
            "histories, orbit, Poincare sections, spectrum with combination lines "
            "p f_L + q f_H, bearing forces, dynamic load and a response type."
        ),
    )
    p.add_argument("--speed", required=True,
                   help="LP speed omega_1: rad/s, or with a unit ('675 rad/s', '6446 rpm', '107.4 Hz')")
    p.add_argument("--branch", choices=("up", "down", "both"), default="up",
                   help="run-up branch, run-down branch, or both (default: up)")
    p.add_argument("--speeds", metavar="START:STOP:STEP", default=None,
                   help="the continuation's speed grid in rad/s (or each with a unit), STOP included "
                        "(default 400:1400:10, with --speed added if it is not on it)")
    length = p.add_mutually_exclusive_group()
    length.add_argument("--revolutions", type=int, default=None,
                        help="recorded window in LP revolutions (default 100)")
    length.add_argument("--duration", type=float, default=None, help="recorded window (s)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help='override a parameter, e.g. --param e2="4 um" --param lam=1.25 (repeatable)')
    p.add_argument("--plot", metavar="DIR", default=None, help="write the figures (PNG) into DIR")
    p.add_argument("-o", "--output", metavar="OUT.h5", default=None, help="write the dataset (HDF5/netCDF)")
    p.add_argument("--force", action="store_true", help="replace an existing -o file (once the new one is complete)")
    p.add_argument("--lines", type=int, default=6, help="spectral lines listed in the summary (default 6)")
    p.set_defaults(func=run_point)
    return p


def _parse_value(text: str):
    """A TOML value (``1.25``, ``16``, ``true``, ``"4 um"``) or, failing that, the text
    itself (``4 um``: a string with a unit): ``true`` is a boolean, never the number 1."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _parse_params(items):
    from .._params.groups import default_params

    return default_params(**param_overrides(items))


def param_overrides(items) -> dict:
    """``{name: value}`` of ``--param NAME=VALUE`` items (values as :func:`_parse_value`)."""
    overrides = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InputError(f"--param {item!r}: expected NAME=VALUE.")
        overrides[name.strip()] = _parse_value(value.strip())
    return overrides


def parse_speeds(text):
    """``--speeds START:STOP:STEP`` (rad/s, or each with a unit), STOP included."""
    if text is None:
        return None
    parts = text.split(":")
    if len(parts) != 3:
        raise InputError(f"--speeds {text!r}: expected START:STOP:STEP (rad/s).")
    start, stop, step = (_speed(x, f"--speeds {text!r}") for x in parts)
    return speed_range(start, stop, step, f"--speeds {text!r}")


def _speed(text: str, where: str) -> float:
    """A speed given on the command line: a number (rad/s) or a string with a unit."""
    return angular_speed(_parse_value(text.strip()), name=where)


def point_summary(ds, n_lines: int = 6) -> str:
    """A few lines of text: amplitudes, dynamic load, response type, top lines."""
    out = []
    ratio = ds.attrs.get("common_period", "")
    out.append(
        f"omega_1 = {float(ds['speed']):g} rad/s (line f_L), HP speed {ds.attrs['hp_speed_rad_s']:.2f} rad/s "
        f"(line f_H); common period: {ratio}"
    )
    branches = [str(b) for b in np.atleast_1d(ds["branch"].values)]
    for b in branches:
        d = ds.sel(branch=b) if "branch" in ds.dims else ds
        period = int(d["period_revolutions"])
        kind = str(d["response_type"].values)
        if period:
            kind += f" (period {period} LP revolution{'s' if period > 1 else ''})"
        out.append(
            f"branch {b}: {kind}; Poincare points per LP / HP revolution: "
            f"{int(d['poincare_points_lp'])} / {int(d['poincare_points_hp'])}; combination lines carry "
            f"{100 * float(d['line_power_fraction']):.1f} % of the displacement variance"
        )
        blocks = d["block_dynamic_load"].values
        R = json.loads(ds.attrs["window"])["record_revolutions"]
        out.append(
            f"  RMS amplitude LP {float(d['amplitude_lp']) * _UM:.3f} um, HP {float(d['amplitude_hp']) * _UM:.3f} um; "
            f"dynamic load F_b {float(d['dynamic_load']):.1f} N "
            f"(blocks of {R} revolutions: {np.nanmin(blocks):.1f}-{np.nanmax(blocks):.1f} N); "
            f"stressed rollers {float(d['stressed_rollers']):.2f}"
        )
        out.append(
            f"  over the sweep's record window (first {R} LP revolutions): "
            f"LP {float(d['record_amplitude_lp']) * _UM:.3f} um, HP {float(d['record_amplitude_hp']) * _UM:.3f} um, "
            f"F_b {float(d['record_dynamic_load']):.1f} N"
        )
        if int(d["status"]):
            out.append(f"  status {int(d['status'])} ({ds.attrs['status_codes']})")
        ok = np.isfinite(d["line_frequency"].values)
        shown = np.nonzero(ok)[0][:n_lines]
        for k in shown:
            line = d.isel(line=k)
            out.append(
                f"    {str(line['line_label'].values):>12s} {float(line['line_frequency']):8.1f} rad/s   "
                f"x1 {float(line['line_amplitude_x1']) * _UM:7.3f} um   x2 {float(line['line_amplitude_x2']) * _UM:7.3f} um   "
                f"Fx {float(line['line_amplitude_Fx']):7.1f} N"
            )
    return "\n".join(out)


def run_point(args) -> int:
    """Run the ``point`` subcommand from a parsed namespace; returns the exit status."""
    from .._analysis.operating_point import analyze_point
    from .._plot.operating_point import save_point_figures
    from .._results.files import save

    try:
        out = None if args.output is None else check_new_output(args.output, force=args.force, inputs=[])  # before the run, not after it
        params = _parse_params(args.param)
        speeds = parse_speeds(args.speeds)
        speed = _speed(str(args.speed), "--speed")
        ds = analyze_point(params, speed, branch=args.branch, speeds=speeds,
                           revolutions=args.revolutions, duration=args.duration, progress=not getattr(args, "quiet", False))
    except Exception as exc:  # a refusal in one line, a bug with its traceback
        return report_error(exc, debug=getattr(args, "debug", False))
    print(point_summary(ds, args.lines))
    if out is not None:
        with claimed_output(out):
            print(f"wrote {save(ds, out)}")
    if args.plot:
        for path in save_point_figures(ds, args.plot):
            print(f"wrote {path}")
    return 0 if not np.any(np.atleast_1d(ds["status"].values)) else 1
