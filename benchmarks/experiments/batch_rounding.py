"""Is a member's result independent of the batch it is integrated in? 

Integrates one target member at different positions of batches of different sizes,
beside companions with other speed ratios and roller numbers (so other steps), in
the vmapped layout, and says which results agree bitwise with the target alone through
``dj.sweep``. Then times what the invariance costs: a lone member with
``batch_invariant=False`` against the default (the same program but for the compiler
options), and a 512-member shard with and without
XLA's YNNPACK fusions. Short windows; a few
minutes on 2 cores.

    .venv/bin/python benchmarks/experiments/batch_rounding.py

The causes of batch-dependent rounding it checks, and what the engine does about each:

1. Step times. Diffrax's ``ConstantStepSize`` forms step ends as fractions of the
   window (``t1 k / n``), off whole numbers by an ulp depending on ``n``; a member
   held after its own steps inside a longer window would see other times than alone.
   ``UnitSteps`` steps ``t + 1``, exact.
2. YNNPACK. Above ~200 members XLA:CPU hands the roller sums to YNNPACK, which
   rounds differently from XLA's own loops (by ~1e-12). Turned off in
   ``CPU_COMPILER_OPTIONS``.
3. The roller pitch. XLA rewrites ``2 pi k / Nb`` differently where ``Nb`` is a
   broadcast of one member (~1e-12); the pitch is computed behind an optimization
   barrier (``_physics/bearing.py``): a vmap of one is bitwise any batch.

With all four, every case below agrees bitwise.
"""

from __future__ import annotations

import time

import jax
import numpy as np

import dualrotor_jax as dj
from dualrotor_jax._engine import batched, programs
from dualrotor_jax._engine.schedule import make_schedule

CONFIG = dj.SweepConfig(settle_time=0.02, record_revolutions=4)
SPEEDS = np.arange(600.0, 700.0, 20.0)


def _companions(n: int, rng) -> list:
    return [dj.default_params(e1=float(rng.uniform(2e-6, 6e-6)), lam=float(rng.choice([1.1, 1.2, 1.25])),
                              Nb=int(rng.choice([16, 20, 24]))) for _ in range(n)]


def _run(batch, **options):
    batch = dj.stack_params(batch)
    return batched.integrate_batch(batch, make_schedule(batch, SPEEDS, CONFIG), CONFIG, n_max=24, **options)


def _best(fn, repeat: int = 3) -> float:
    fn()  # compile
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def invariance() -> None:
    target = dj.default_params(e1=4e-6)
    alone = dj.sweep(target, SPEEDS, config=CONFIG, thermal=False)
    rng = np.random.default_rng(1)
    for n, pos, threads in ((2, 1, 1), (5, 0, 1), (8, 7, 1), (9, 8, 1), (16, 3, 1), (64, 40, 2), (256, 0, 1),
                            (512, 300, 1)):
        batch = _companions(n, rng)
        batch[pos] = target
        out = _run(batch, threads=threads)
        same = all(np.array_equal(out[k][pos], alone[k].values) for k in ("dynamic_load", "amplitude_lp", "end_state"))
        print(f"batch {n:3d} at {pos:3d}, {threads} thread(s): bitwise equal to the member alone: {same}")
    fast = dj.sweep(target, SPEEDS, config=CONFIG, thermal=False, batch_invariant=False)
    rel = float(np.max(np.abs(fast.dynamic_load - alone.dynamic_load) / alone.dynamic_load))
    print(f"batch_invariant=False: max relative difference in F_b {rel:.2g}")


def cost() -> None:
    one = [dj.default_params()]
    steps = int(2 * (make_schedule(dj.stack_params(one), SPEEDS, CONFIG)["n_settle"][:, 0]
                     + make_schedule(dj.stack_params(one), SPEEDS, CONFIG)["n_record"][:, 0]).sum())
    fast = _best(lambda: _run(one, batch_invariant=False, threads=1))
    pair = _best(lambda: _run(one, threads=1))
    print(f"one member: batch_invariant=False {steps / fast:.3g}, default {steps / pair:.3g} member-steps/s "
          f"({pair / fast:.2f}x the time)")
    members = [dj.default_params(e1=e) for e in np.linspace(3e-6, 6e-6, 512)]
    options = dict(programs.CPU_COMPILER_OPTIONS)
    rates = {}
    for label, opts in (("without YNNPACK", options),
                        ("with YNNPACK", {k: v for k, v in options.items() if "ynn" not in k})):
        programs.CPU_COMPILER_OPTIONS = opts
        programs.PROGRAMS = programs.ProgramRegistry()
        rates[label] = 512 * steps / _best(lambda: _run(members, threads=1), repeat=2)
    programs.CPU_COMPILER_OPTIONS = options
    programs.PROGRAMS = programs.ProgramRegistry()
    print("512 members, one thread: " + ", ".join(f"{k} {v:.3g} member-steps/s" for k, v in rates.items()))


def main() -> None:
    with jax.enable_x64(True):
        invariance()
        cost()


if __name__ == "__main__":
    main()
