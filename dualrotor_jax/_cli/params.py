"""``dualrotor params``: every parameter with its value, unit, bounds and source.

    dualrotor params [STUDY.toml] [--param NAME=VALUE ...] [--csv OUT.csv]

The parameters are the defaults, or a study file's ``[params]`` (its grid is not
applied), with ``--param`` overrides on top; the table is
:func:`~dualrotor_jax.parameter_table` (display units: µm, mm²/s, °C). ``--csv``
writes it with SI values instead (a file keeps SI), the unit in its own column.
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from .._params.groups import default_params, format_parameter_table, parameter_metadata
from .._results.files import check_output_path
from .._study.study_file import read_study
from .point import param_overrides

__all__ = ["add_parser", "run_params"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``params`` subcommand; returns its parser."""
    p = subparsers.add_parser(
        "params", help="list every parameter: value, unit, physical bounds, paper symbol and source",
        description="Every parameter of the model, one a line: its group, the paper's symbol, the value "
                    "(display units: um for the clearance and unbalances, mm^2/s for the oil's viscosity, "
                    "SI otherwise), the physical bounds a value must lie in, and where the value comes from "
                    "(the paper, a calibration, an assumption, or 'given' where a study or --param sets it).",
    )
    p.add_argument("study", nargs="?", help="study TOML file whose [params] to use (default: the defaults)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help='override a parameter, e.g. --param delta0="6 um" (repeatable)')
    p.add_argument("--csv", metavar="OUT.csv", help="also write the table as CSV (SI values, the unit in a column)")
    p.set_defaults(func=run_params)
    return p


def _si_frame(params):
    """The parameters in SI, one row each: name, group, symbol, value, unit, bounds
    ``low``/``high`` and source."""
    import pandas as pd

    rows = []
    for meta in parameter_metadata():
        a = np.asarray(params.get(meta.name))
        rows.append({"name": meta.name, "group": meta.group, "symbol": meta.symbol,
                     "value": a.item() if a.ndim == 0 else a.tolist(), "unit": meta.unit,
                     "low": meta.bounds.low, "high": meta.bounds.high, "source": meta.source})
    return pd.DataFrame(rows)


def run_params(args) -> int:
    """Run the ``params`` subcommand from a parsed namespace; returns the exit status."""
    study = read_study(args.study) if args.study else None
    params = default_params(**{**(study.overrides if study else {}), **param_overrides(args.param)})
    out = check_output_path(pathlib.Path(args.csv)) if args.csv else None
    print(format_parameter_table(params))
    if out is not None:
        _si_frame(params).to_csv(out, index=False)
        print(f"wrote {out}")
    return 0
