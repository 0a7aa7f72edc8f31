"""``dualrotor export``: a result file as one flat table for spreadsheet users.

    dualrotor export OUT.h5 --csv OUT.csv
    dualrotor export OUT.h5 --parquet OUT.parquet     # pip install "dualrotor-jax[export]" (pyarrow)

One row per (grid point, direction, speed), one column per coordinate and variable,
headed with its SI units (``dynamic_load [N]``, ``T_r [degC]``; none for a
dimensionless one; values exactly as stored, bit fields as integers). A one-at-a-time study (a DataTree) becomes one table
with a ``study_axis`` column naming the varied parameter of each row; the other axes'
columns are empty there.
"""

from __future__ import annotations

import argparse
import importlib.util
import io
from typing import TYPE_CHECKING

from .._params.errors import InputError
from .._results.files import load, result_kind, write_atomically
from .._results.output_file import check_new_output, claimed_output

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["add_parser", "result_frame", "run_export"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``export`` subcommand; returns its parser."""
    p = subparsers.add_parser("export", help="write a result file as a CSV or Parquet table")
    p.add_argument("file", help="a result file (dualrotor run / dj.save)")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--csv", metavar="OUT.csv", help="write a CSV table")
    where.add_argument("--parquet", metavar="OUT.parquet", help='write a Parquet table (needs pyarrow: pip install "dualrotor-jax[export]")')
    p.add_argument("--force", action="store_true", help="replace an existing table (once the new one is complete)")
    p.set_defaults(func=run_export)
    return p


def _header(ds: xr.Dataset, name: str) -> str:
    units = ds[name].attrs.get("units")
    return f"{name} [{units}]" if units and units != "1" else name


def _orders_as_columns(ds: xr.Dataset) -> xr.Dataset:
    """Each order variable as one variable per order (``order_amplitude_lp_1xLP``), so
    that the table keeps one row per (grid point, direction, speed)."""
    if "order" not in ds.dims:
        return ds
    out = ds.drop_dims("order")
    for name in ds.data_vars:
        if "order" in ds[name].dims:
            for label in ds.order.values:
                out[f"{name}_{label}"] = ds[name].sel(order=label, drop=True)
    return out


def _dataset_frame(ds: xr.Dataset):
    ds = _orders_as_columns(ds)
    # end_state (the continuation state) and the member table (parameter_set, whose values
    # are the grid's columns already) are not rows of the table
    dims = [d for d in ds.dims if d not in ("state", "parameter_set")]
    names = [v for v in ds.data_vars if set(ds[v].dims) <= set(dims) and ds[v].dims]
    frame = ds[names].to_dataframe(dim_order=dims).reset_index()
    renames = {c: _header(ds, c) for c in frame.columns if c in ds.variables}
    return frame.rename(columns=renames)


def result_frame(result):
    """A result (Dataset or DataTree of them) as one flat :class:`pandas.DataFrame`."""
    import pandas as pd
    import xarray as xr

    if isinstance(result, xr.DataTree):
        frames = []
        for node in result.children.values():
            frame = _dataset_frame(node.to_dataset())
            frame.insert(0, "study_axis", node.name)
            frames.append(frame)
        return pd.concat(frames, ignore_index=True, sort=False)
    return _dataset_frame(result)


def _parquet_engine() -> str:
    for engine in ("pyarrow", "fastparquet"):
        if importlib.util.find_spec(engine) is not None:
            return engine
    raise ValueError(
        "--parquet: needs pyarrow or fastparquet, and neither is installed "
        '(pip install "dualrotor-jax[export]"); --csv needs nothing more.'
    )


def _table_bytes(frame, engine: str | None) -> bytes:
    """The table as the bytes of its file (built in memory, written atomically)."""
    if engine is None:
        return frame.to_csv(index=False).encode()
    buf = io.BytesIO()
    frame.to_parquet(buf, index=False, engine=engine)
    return buf.getvalue()


def run_export(args) -> int:
    """Run the ``export`` subcommand from a parsed namespace; returns the exit status.
    The table follows ``run``'s rules: an existing file is refused without ``--force``,
    the input is never overwritten, and the table replaces the old one only whole."""
    target = args.csv if args.csv is not None else args.parquet
    engine = _parquet_engine() if args.parquet is not None else None  # before any work
    out = check_new_output(target, force=args.force, inputs=[args.file])
    result = load(args.file)
    kind = result_kind(result)
    if kind == "point":
        raise InputError(f"{args.file}: an operating point holds signals over time, frequency and lines, not one "
                         "table; open it with dualrotor_jax.load (xarray) instead.")
    frame = result_frame(result)
    with claimed_output(out):
        write_atomically(out, _table_bytes(frame, engine))
    print(f"wrote {out} ({len(frame)} rows, {len(frame.columns)} columns)")
    return 0
