"""Throughput of the ensembles against the engine's own large-batch sweep, in one run.

    PYTHONPATH=. python benchmarks/bench_ensembles.py [--quick] [--out benchmarks/results/ensembles.json]

Three measurements, each a member-step rate (member-steps of the RK4 scheme per second
of wall time, compile excluded where a second call is timed):

- ``sweep``: ``dj.sweep`` of a batch of ``--sweep-members`` default members over
  ``--speeds`` speeds (the engine's large-batch rate, the reference);
- ``basin``: ``dj.basin_stability`` of ``--samples`` samples at ``--speeds`` speeds
  of the defaults (its reference sweep's steps counted too); cold (with compiles)
  and warm;
- ``refine``: ``dj.refine_jumps(main, "1 rad/s", replicas=--replicas)`` of the main
  job (the default sweep over 400-1400 rad/s, whose own time is reported apart); cold
  and warm.

The ratios ``basin / sweep`` and ``refine / sweep`` are what the targets speak of
(within 10 % on the CPU); the wall times are those of the targets (32 replicas of the
main job's four jumps in <= 3 min, 256 samples at 8 speeds in <= 90 s, on 2 idle
cores). ``--quick`` is a smoke run with small counts and short windows.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "baselines"))

import dualrotor_jax as dj  # noqa: E402
from dualrotor_jax._analysis import refine as _refine  # noqa: E402
from dualrotor_jax._engine.schedule import make_schedule  # noqa: E402
from dualrotor_jax._params.batch import stack_params  # noqa: E402

#: The eight basin speeds, a sweep's 10 rad/s apart across region A of the defaults
#: (bistable at 670 and 680 rad/s, one branch either side), so that the reference
#: sweep follows each branch into the loop.
BASIN_SPEEDS = [650.0, 660.0, 670.0, 680.0, 690.0, 700.0, 710.0, 720.0]


def _timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def _sweep_steps(ds) -> int:
    per = np.asarray(ds.steps_per_speed.values)  # (members, speeds) or (speeds,)
    return int(2 * per.sum())


def bench_sweep(members: int, speeds, config) -> dict:
    batch = [dj.default_params(e1=f"{3 + 0.01 * i} um") for i in range(members)]
    run = lambda: dj.sweep(batch, speeds, config=config, thermal=False)  # noqa: E731
    ds, cold = _timed(run)
    _, warm = _timed(run)
    steps = _sweep_steps(ds)
    return {"members": members, "speeds": len(speeds), "member_steps": steps, "cold_s": cold, "warm_s": warm,
            "member_steps_per_s": steps / warm}


def bench_basin(samples: int, speeds, config) -> dict:
    run = lambda: dj.basin_stability(dj.default_params(), speeds, samples=samples, seed=0, config=config)  # noqa: E731
    ds, cold = _timed(run)
    _, warm = _timed(run)
    steps = int(ds.steps_per_speed.values.sum()) * samples + 2 * int(ds.steps_per_speed.values.sum())
    return {"samples": samples, "speeds": len(speeds), "member_steps": steps, "cold_s": cold, "warm_s": warm,
            "member_steps_per_s": steps / warm, "target_s": 90.0 if (samples, len(speeds)) == (256, 8) else None,
            "p_upper": [round(float(x), 3) for x in ds.probability.sel(basin="upper").values]}


def _refine_steps(ds, replicas: int, config) -> int:
    plan = _refine._plan(ds, 1.0, "dynamic_load", config, {})
    total = 0
    for job in plan["jobs"]:
        member = stack_params([plan["members"][job["member"]]])
        sched = make_schedule(member, np.sort(job["speeds"]), config)
        total += int((sched["n_settle"] + sched["n_record"]).sum())
    return total * replicas


def bench_refine(replicas: int, speeds, config) -> dict:
    main, main_s = _timed(lambda: dj.sweep(dj.default_params(), speeds, config=config, thermal=False))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        ds, cold = _timed(lambda: dj.refine_jumps(main, "1 rad/s", replicas=replicas))
        _, warm = _timed(lambda: dj.refine_jumps(main, "1 rad/s", replicas=replicas))
    steps = _refine_steps(main, replicas, config)
    jumps = json.loads(ds.attrs["jump_refinement"])["jumps"]
    return {"replicas": replicas, "jumps": jumps, "main_sweep_s": main_s, "member_steps": steps, "cold_s": cold,
            "warm_s": warm, "member_steps_per_s": steps / warm,
            "target_s": 180.0 if replicas == 32 and jumps == 4 else None,
            "omega_down_median": [round(float(x), 2) for x in np.atleast_1d(ds.omega_down_median.values)]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smoke run: small counts, short windows")
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--replicas", type=int, default=32)
    ap.add_argument("--sweep-members", type=int, default=256)
    ap.add_argument("--skip-refine", action="store_true", help="leave out the (long) refinement of the main job")
    ap.add_argument("--only-refine", action="store_true", help="the sweep reference and the refinement, no basin run")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "ensembles.json"))
    args = ap.parse_args(argv)
    import _common

    config = dj.SweepConfig(settle_time=0.02, record_revolutions=4) if args.quick else dj.SweepConfig()
    samples, replicas, members = (8, 2, 16) if args.quick else (args.samples, args.replicas, args.sweep_members)
    basin_speeds = BASIN_SPEEDS[:3] if args.quick else BASIN_SPEEDS
    main_speeds = np.arange(640.0, 921.0, 10.0) if args.quick else np.arange(400.0, 1401.0, 10.0)
    info = _common.machine_info()
    res = {"machine": {**info, "loadavg_1min_start": os.getloadavg()[0]}, "quick": args.quick,
           "config": config.to_dict()}
    print(f"machine: {info['nproc']} CPUs ({info['cpu_model']}), load {os.getloadavg()[0]:.1f}", flush=True)
    res["sweep"] = bench_sweep(members, basin_speeds, config)
    print("sweep", res["sweep"], flush=True)
    if not args.only_refine:
        res["basin"] = bench_basin(samples, basin_speeds, config)
        res["basin"]["ratio_to_sweep"] = res["basin"]["member_steps_per_s"] / res["sweep"]["member_steps_per_s"]
        print("basin", res["basin"], flush=True)
    if not args.skip_refine:
        res["refine"] = bench_refine(replicas, main_speeds, config)
        res["refine"]["ratio_to_sweep"] = res["refine"]["member_steps_per_s"] / res["sweep"]["member_steps_per_s"]
        print("refine", res["refine"], flush=True)
    write_result(res, args.out)
    return 0


def write_result(res: dict, out: str) -> None:
    """``res`` as JSON into ``out`` (its folder made), with the load at the end."""
    res["machine"]["loadavg_1min_end"] = os.getloadavg()[0]
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out, "w") as f:
        json.dump(res, f, indent=1)
    print(f"wrote {out}")


if __name__ == "__main__":
    raise SystemExit(main())
