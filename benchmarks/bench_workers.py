"""Wall time of a study on 1 and on 2 Dask worker processes (and in-process).

    python benchmarks/bench_workers.py                       # studies/paper.toml
    python benchmarks/bench_workers.py --speed-step 40       # a coarser, quicker version

The study's chunk size is set to ceil(members / 2), so that two workers each get one
chunk; the same chunk size is used for every executor, which makes the results
bitwise identical (checked). Results go to benchmarks/results/workers.json.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import pathlib
import sys
import time

import numpy as np

import dualrotor_jax as dj
from dualrotor_jax._study.executor import resolve_executor


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default="studies/paper.toml")
    ap.add_argument("--speed-step", type=float, default=None, help="override the study's speed step (rad/s)")
    ap.add_argument("--out", default="benchmarks/results/workers.json")
    ap.add_argument("--save", default="", help="also save the study's result (HDF5) there")
    args = ap.parse_args()
    study = dj.read_study(args.study)
    speeds = study.speeds
    if args.speed_step:
        speeds = np.arange(speeds[0], speeds[-1] + args.speed_step / 2, args.speed_step)
    axes = study.axes
    n_members = 1 + sum(len(a.values) - 1 for a in axes if not a.thermal_only)
    chunk = math.ceil(n_members / 2)
    results = {}
    reference = None
    for label, workers in (("1 worker", 1), ("2 workers", 2)):
        ex = resolve_executor(workers=workers)
        try:
            t0 = time.perf_counter()
            res = dj.run_study(study.replace(speeds=speeds, chunk_size=chunk), executor=ex, progress=False)
            results[label] = time.perf_counter() - t0
        finally:
            ex.close()
        leaf = res[next(iter(res.children))].to_dataset() if hasattr(res, "children") else res
        if reference is None:
            reference = leaf
        else:
            assert all(leaf[v].values.tobytes() == reference[v].values.tobytes() for v in leaf.data_vars)
        print(f"{label}: {results[label]:.1f} s", flush=True)
        if args.save:
            dj.save(res, args.save)
    report = {
        "study": args.study,
        "speeds": [float(speeds[0]), float(speeds[-1]), int(speeds.size)],
        "dynamic_members": n_members,
        "chunk_size": chunk,
        "wall_s": results,
        "speedup_2_vs_1": results["1 worker"] / results["2 workers"],
        "machine": _machine(),
        "note": "each worker compiles once; the times include worker start and compilation",
    }
    pathlib.Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(args.out).write_text(json.dumps(report, indent=1))
    print(json.dumps(report, indent=1))


def _machine() -> dict:
    """The machine, as every benchmark records it (``baselines/_common.machine_info``)."""
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent / "baselines"))
    return importlib.import_module("_common").machine_info()


if __name__ == "__main__":
    main()
