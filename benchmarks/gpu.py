"""Batch scaling of the ensembles' engine path on an accelerator (or the CPU).

    PYTHONPATH=. python benchmarks/gpu.py [--max-batch 65536] [--out benchmarks/results/gpu.json]
    PYTHONPATH=. python benchmarks/gpu.py --max-batch 16      # a smoke check on the CPU

For batches of 1, 4, 16, ... up to ``--max-batch`` branches (powers of 4, and the
maximum), the branches of a basin-stability call (the defaults at 680 rad/s, start
states about the gravity equilibrium perturbed as ``basin_stability`` perturbs them)
are continued through one speed's settle and record windows with
``continue_branches``: the compile time of the shape, then the best of
``--repeats`` timed calls, as member-steps per second. The result names the device
(``jax.devices()``) and the backend.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import jax
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "baselines"))

import dualrotor_jax as dj  # noqa: E402
from dualrotor_jax._analysis.ensemble import perturbed_starts  # noqa: E402
from dualrotor_jax._engine.branches import continue_branches  # noqa: E402
from dualrotor_jax._engine.schedule import WINDOWS, make_schedule  # noqa: E402
from dualrotor_jax._params.batch import as_batch, take_members  # noqa: E402
from bench_ensembles import write_result  # noqa: E402  (benchmarks/bench_ensembles.py)

SPEED = 680.0


def batches(max_batch: int) -> list[int]:
    sizes = [4 ** k for k in range(0, 20) if 4 ** k < max_batch]
    return sizes + [max_batch]


def _inputs(n: int, config, state: np.ndarray):
    batch, _ = as_batch(dj.default_params())
    params = take_members(batch, [0] * n)
    sched = make_schedule(batch, np.array([SPEED]), config)
    schedules = {"speeds": np.full((n, 1), SPEED), **{k: np.full((n, 1), float(np.asarray(sched[k])[0, 0])) for k in WINDOWS}}
    starts = perturbed_starts(state, 1e-5, SPEED, n, (0,))
    return params, schedules, starts, int(sched["n_settle"][0, 0] + sched["n_record"][0, 0])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-batch", type=int, default=65536)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--settle-time", type=float, default=0.02, help="settle window (s; default 0.02: short, for scaling)")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "gpu.json"))
    args = ap.parse_args(argv)
    import _common

    config = dj.SweepConfig(settle_time=args.settle_time, record_revolutions=4)
    with jax.enable_x64(True):
        eq = np.asarray(dj.gravity_equilibrium(dj.default_params(), 24)[0])
    state = np.concatenate([eq, np.zeros(3)])
    res = {"machine": _common.machine_info(), "backend": jax.default_backend(),
           "devices": [str(d) for d in jax.devices()], "config": config.to_dict(), "speed_rad_s": SPEED, "runs": []}
    print(f"backend {res['backend']}: {', '.join(res['devices'])}", flush=True)
    for n in batches(args.max_batch):
        params, schedules, starts, steps = _inputs(n, config, state)
        t = time.perf_counter()
        continue_branches(params, schedules, starts, config)
        first = time.perf_counter() - t
        times = []
        for _ in range(args.repeats):
            t = time.perf_counter()
            continue_branches(params, schedules, starts, config)
            times.append(time.perf_counter() - t)
        best = min(times)
        row = {"batch": n, "first_call_s": first, "run_s": best, "member_steps": n * steps,
               "member_steps_per_s": n * steps / best}
        res["runs"].append(row)
        print(row, flush=True)
    write_result(res, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
