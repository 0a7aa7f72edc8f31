"""``dualrotor export``: a result file as one flat table for spreadsheet users.

    dualrotor export OUT.h5 --csv OUT.csv
    dualrotor export OUT.h5 --parquet OUT.parquet     # needs pyarrow (or fastparquet)

One row per (grid point, direction, speed), one column per coordinate and variable,
headed with its SI units (``dynamic_load [N]``, ``T_r [degC]``; none for a
dimensionless one; values exactly as stored, bit fields as integers). A one-at-a-time study (a DataTree) becomes one table
with a ``study_axis`` column naming the varied parameter of each row; the other axes'
columns are empty there.
"""

from __future__ import annotations

import argparse
import importlib.util
import pathlib
from typing import TYPE_CHECKING

from .._results.files import check_output_path, load

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["add_parser", "result_frame", "run_export"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``export`` subcommand; returns its parser."""
    p = subparsers.add_parser("export", help="write a result file as a CSV or Parquet table")
    p.add_argument("file", help="a result file (dualrotor run / dj.save)")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--csv", metavar="OUT.csv", help="write a CSV table")
    where.add_argument("--parquet", metavar="OUT.parquet", help="write a Parquet table (needs pyarrow or fastparquet)")
    p.add_argument("--force", action="store_true", help="overwrite an existing table")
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
    dims = [d for d in ds.dims if d != "state"]  # end_state: the continuation state, not a table column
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
        "(pip install pyarrow); --csv needs nothing more."
    )


def run_export(args) -> int:
    """Run the ``export`` subcommand from a parsed namespace; returns the exit status."""
    target = args.csv or args.parquet
    engine = _parquet_engine() if args.parquet else None  # before any work
    out = check_output_path(pathlib.Path(target))
    if out.exists() and not args.force:
        raise ValueError(f"{out} exists; pass --force to overwrite it.")
    frame = result_frame(load(args.file))
    if engine is None:
        frame.to_csv(out, index=False)
    else:
        frame.to_parquet(out, index=False, engine=engine)
    print(f"wrote {out} ({len(frame)} rows, {len(frame.columns)} columns)")
    return 0
