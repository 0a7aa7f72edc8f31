"""Is a member's arithmetic independent of the batch it is integrated in? (#17 item 4)

Integrates the same members in batches of different sizes, members last and vmapped,
and says which agree bitwise with the 8-member batch; also the throughput of one
member in each layout. Short windows; a few minutes on 2 cores.

    .venv/bin/python benchmarks/experiments/batch_rounding.py

Measured 17 Dec 2026 (2-core Xeon, jax 0.10.2): members last, batches of 2, 4 and 8
agree bitwise; 9 and 16 differ from 8, and so does batch 1 (about 1e-10 relative in F_b,
5e-9 in the end state); the thread split (equal shards) changes nothing. One member:
vmap 3.1e5, members last 2.0e5 member-steps/s (one thread).
"""

from __future__ import annotations

import time

import jax
import numpy as np

import dualrotor_jax as dj
from dualrotor_jax._engine import batched
from dualrotor_jax._engine.schedule import make_schedule

CONFIG = dj.SweepConfig(settle_time=0.05, record_revolutions=4)
SPEEDS = np.arange(600.0, 760.0, 20.0)
KEYS = ("dynamic_load", "amplitude_lp", "end_state")


def main() -> None:
    with jax.enable_x64(True):
        members = [dj.default_params(e1=e) for e in np.linspace(3e-6, 6e-6, 16)]
        sched = make_schedule(dj.stack_params(members), SPEEDS, CONFIG)
        runs = {}
        for n, layout in ((1, "vmap"), (1, "members-last"), (2, "members-last"), (4, "members-last"),
                          (8, "members-last"), (9, "members-last"), (16, "members-last")):
            batch = dj.stack_params(members[:n])
            batched.integrate_batch(batch, sched, CONFIG, layout=layout, threads=1)  # compile
            t = time.perf_counter()
            runs[n, layout] = batched.integrate_batch(batch, sched, CONFIG, layout=layout, threads=1)
            dt = time.perf_counter() - t
            steps = int(2 * (sched["n_settle"] + sched["n_record"]).sum()) * n
            print(f"batch {n:2d} {layout:12s} {steps / dt:9.3g} member-steps/s")
    ref = runs[8, "members-last"]
    for (n, layout), out in runs.items():
        same = all(np.array_equal(out[k][0], ref[k][0]) for k in KEYS)
        rel = max(float(np.max(np.abs(out[k][0] - ref[k][0]) / (np.abs(ref[k][0]) + 1e-30))) for k in KEYS)
        print(f"batch {n:2d} {layout:12s} member 0 bitwise equal to batch 8 members last: {same} (max rel. diff {rel:.2g})")


if __name__ == "__main__":
    main()
