"""Cost of order tracking: sweep run time with the always-on orders (1xLP, 1xHP), with
two extra user orders, and without order tracking (the private seam
``integrate_batch(..., orders=())``, the program as it was before order tracking).

    .venv/bin/python benchmarks/bench_orders.py             # batches 1 and 64
    .venv/bin/python benchmarks/bench_orders.py --quick     # batch 64 only, fewer repeats

Two window settings: the package defaults (settle 0.35 s, 20 LP revolutions: what a
study pays) and a record-heavy one (settle 0.02 s, 4 revolutions, as in
``bench_sweep.py``), where the record window, the only one with order states, is
most of the steps: the worst case. Run time only (each program compiled before
timing, ``block_until_ready``); the variants run round-robin and the best of the
repeats is kept, so that a shared machine's load spreads over all of them alike.
Target (issue 14): at most 15 % over the program without order tracking.
"""

from __future__ import annotations

import argparse
import importlib
import json
import pathlib
import sys
import time

import numpy as np

import dualrotor_jax as dj
from dualrotor_jax._engine.batched import integrate_batch
from dualrotor_jax._engine.orders import tracked_orders
from dualrotor_jax._engine.schedule import make_schedule
from dualrotor_jax._params.batch import as_batch

SPEEDS = np.array([500.0, 700.0, 900.0])
CONFIGS = {
    "defaults": dj.SweepConfig(),
    "record-heavy": dj.SweepConfig(settle_time=0.02, record_revolutions=4),
}
VARIANTS = {"no orders": (), "1xLP, 1xHP": tracked_orders(), "+2 user orders": tracked_orders(((-1, 2), (2, 0)))}


def _batch(n: int):
    rng = np.random.default_rng(0)
    base = dj.default_params()
    members = [base.replace(e1=float(base.operating.e1) * rng.uniform(0.8, 1.2),
                            e2=float(base.operating.e2) * rng.uniform(0.8, 1.2),
                            delta0=rng.uniform(8e-6, 12e-6)) for _ in range(n)]
    return as_batch(members)[0]


def _time(batch, schedule, config, orders) -> float:
    t = time.perf_counter()
    integrate_batch(batch, schedule, config, orders=orders, threads=1)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--out", default="benchmarks/results/orders.json")
    args = ap.parse_args()
    sizes = [64] if args.quick else [1, 64]
    repeats = args.repeats or (2 if args.quick else 3)
    rows = []
    with _x64():
        for config_name, config in CONFIGS.items():
            for n in sizes:
                batch = _batch(n)
                schedule = make_schedule(batch, SPEEDS, config)
                steps = 2 * int(np.sum(schedule["n_settle"] + schedule["n_record"]))  # per member, summed
                record = float(np.sum(schedule["n_record"]) / np.sum(schedule["n_settle"] + schedule["n_record"]))
                for orders in VARIANTS.values():
                    integrate_batch(batch, schedule, config, orders=orders, threads=1)  # compile (and warm)
                best = {name: np.inf for name in VARIANTS}
                for _ in range(repeats):
                    for name, orders in VARIANTS.items():
                        best[name] = min(best[name], _time(batch, schedule, config, orders))
                base = best["no orders"]
                for name in VARIANTS:
                    rows.append({"config": config_name, "members": n, "variant": name, "seconds": best[name],
                                 "member_steps_per_s": steps / best[name], "overhead": best[name] / base - 1.0,
                                 "record_fraction_of_steps": record})
                    print(f"{config_name:13s} batch {n:4d}  {name:15s} {best[name]:8.3f} s  "
                          f"{steps / best[name]:10.3g} member-steps/s  overhead {100 * (best[name] / base - 1):+6.1f} %"
                          f"  (record window {100 * record:.0f} % of the steps)")
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": _machine(), "speeds": SPEEDS.tolist(), "repeats": repeats, "rows": rows},
                              indent=1))
    print(f"wrote {out}")


def _machine() -> dict:
    """The machine, as every benchmark records it (``baselines/_common.machine_info``)."""
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent / "baselines"))
    return importlib.import_module("_common").machine_info()


def _x64():
    import jax

    return jax.enable_x64(True)


if __name__ == "__main__":
    main()
