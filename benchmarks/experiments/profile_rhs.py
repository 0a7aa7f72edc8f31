"""Where a right-hand-side evaluation's time goes, at one batch size.

1. Counts the transcendental and divide ops of one vmapped ``rotor_rhs`` evaluation
   in XLA's optimized HLO (per member: elements per op / batch).
2. Times, each in a ``fori_loop`` with a data dependency (so nothing is hoisted),
   the pieces of one evaluation for the whole batch: the Hertz power over the padded
   rollers (``x ** (10/9)`` as the engine writes it, ``exp(10/9 log x)``, and the
   division-free Newton ``rsqrt9``), the three sin/cos pairs of the phases, and the
   full vmapped ``rotor_rhs``.
3. Prints the floor this implies in member-evaluations/s and member-steps/s
   (4 evaluations per RK4 step) beside what numba's scalar loop reaches.

    .venv/bin/python benchmarks/experiments/profile_rhs.py --batch 512
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "baselines"))
jax.config.update("jax_enable_x64", True)

import _common  # noqa: E402
import _variants as V  # noqa: E402

from dualrotor_jax._physics.rotor import rotor_rhs, speed_case  # noqa: E402


def _time(fn, *a, reps=5):
    exe = jax.jit(fn).lower(*a).compile()
    jax.block_until_ready(exe(*a))
    best = float("inf")
    for _ in range(reps):
        t = time.perf_counter()
        jax.block_until_ready(exe(*a))
        best = min(best, time.perf_counter() - t)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--batch", type=int, default=512)
    ap.add_argument("--iters", type=int, default=2000)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    B, N = args.batch, args.iters
    batch = _common.make_batch(B)
    y0 = _common.start_states(batch)
    n_max = 24

    def one_eval(p, y):
        case = speed_case(p, 850.0, jnp.zeros(3), n_max)
        return rotor_rhs(0.0, y, case)[0]

    hlo = jax.jit(jax.vmap(one_eval)).lower(batch, y0).compile().as_text()
    counts = {}
    for op in ("power", "exponential", "log", "sine", "cosine", "divide", "sqrt"):
        shapes = re.findall(r"= f64\[([^\]]*)\]\{?[^ ]* " + op + r"\(", hlo)
        elems = sum(int(np.prod([int(d) for d in s.split(",") if d])) if s else 1 for s in shapes)
        counts[op] = elems / B
    # the roller geometry (cos/sin of 2 pi k / Nb) is built once per speed, not per step
    print(f"ops per member per evaluation (optimized HLO of one vmapped rotor_rhs, incl. the "
          f"once-per-speed roller table: {n_max} sin + {n_max} cos):")
    for k, v in counts.items():
        print(f"   {k:12s} {v:6.1f}")

    x = jnp.asarray(np.random.default_rng(0).uniform(1e-9, 5e-6, (n_max, B)))
    tiny = 1e-30

    def loop_pow(fpow):
        def f(x):
            def body(i, acc):
                return acc + fpow(x + acc * tiny)
            return jax.lax.fori_loop(0, N, body, jnp.zeros_like(x))
        return f

    ph = jnp.asarray(np.random.default_rng(1).uniform(0, 6, (3, B)))

    def loop_trig(ph):
        def body(i, acc):
            a = ph + acc * tiny
            return acc + jnp.cos(a) + jnp.sin(a)
        return jax.lax.fori_loop(0, N, body, jnp.zeros_like(ph))

    def loop_rhs(p, y):
        def member(p, y):
            case = speed_case(p, 850.0, jnp.zeros(3), n_max)

            def body(i, acc):
                return acc + rotor_rhs(i * 1e-6, y + acc * tiny, case)[0]
            return jax.lax.fori_loop(0, N, body, jnp.zeros_like(y))
        return jax.vmap(member)(p, y)

    t = {
        "pow_engine_x**(10/9)": _time(loop_pow(V.pow_pow), x),
        "exp(10/9*log x)": _time(loop_pow(V.pow_explog), x),
        "rsqrt9 (Newton, no division)": _time(loop_pow(V.pow_rsqrt9), x),
        "3 sin + 3 cos": _time(loop_trig, ph),
        "full vmapped rotor_rhs": _time(loop_rhs, batch, y0),
    }
    print(f"\nbatch {B}: seconds per batched evaluation (best of 5, {N} iterations each), ns per member-evaluation:")
    per = {k: v / N for k, v in t.items()}
    for k, v in per.items():
        print(f"   {k:30s} {v * 1e6:8.2f} us   {v / B * 1e9:7.1f} ns/member")
    rest = per["full vmapped rotor_rhs"] - per["pow_engine_x**(10/9)"] - per["3 sin + 3 cos"]
    floor_evals = B / per["full vmapped rotor_rhs"]
    best_evals = B / (per["rsqrt9 (Newton, no division)"] + per["3 sin + 3 cos"] + max(rest, 0) * 0.5)
    print(f"\n   share of the Hertz power in one evaluation: {per['pow_engine_x**(10/9)'] / per['full vmapped rotor_rhs']:.0%}; "
          f"sin/cos: {per['3 sin + 3 cos'] / per['full vmapped rotor_rhs']:.0%}; rest (FMAs, sums, selects, divides): {max(rest, 0) / per['full vmapped rotor_rhs']:.0%}")
    print(f"   full evaluation: {floor_evals:.3e} member-evals/s = {floor_evals / 4:.3e} member-steps/s (before any loop overhead)")
    print(f"   with the rsqrt9 power (rest halved): "
          f"~{best_evals:.3e} member-evals/s = ~{best_evals / 4:.3e} member-steps/s")
    res = {"machine": _common.machine_info(), "batch": B, "ops_per_member_eval": counts,
           "seconds_per_batched_eval": per, "floor_member_evals_per_s": floor_evals,
           "estimate_best_member_evals_per_s": best_evals}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1)


if __name__ == "__main__":
    main()
