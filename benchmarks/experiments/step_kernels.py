"""What one RK4 step costs, and why: the settle window of the engine against two
other ways of writing it.

XLA:CPU runs a step as a chain of kernels (fusions). Two things made them dearer than
the arithmetic needs:

- ``kb-inside``: the bearing force scaled the stacked roller sum as ``Kb * sum(...)``.
  XLA fused the reduction into the multiply's loop, which evaluates it once per output
  element: every roller's Hertz power twice and the cage angle's sine and cosine
  inside every roller's term. The package scales each sum after the reduction
  (:func:`dualrotor_jax._physics.bearing.bearing_force`).
- ``trig-in-stages``: every stage computed the unbalance angles' sines and cosines
  itself, and XLA recomputed them in each kernel that used them. The package computes
  them once per step and carries them to the next step's stages (:class:`RK4`'s
  ``forcing``, :func:`dualrotor_jax._engine.speed_scan.unbalance_forcing`).

Each variant runs in a process of its own (diffrax caches traces by function), one
settle window of ``--steps`` steps at 700 rad/s, members about the defaults, one thread;
it prints member-steps/s, the kernels of the loop body, and whether a member's end state
is bitwise the same alone and in every batch (the engine's batch invariance).

    taskset -c 0 .venv/bin/python benchmarks/experiments/step_kernels.py [--steps 2000]

"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "baselines"))

VARIANTS = ("package", "kb-inside", "trig-in-stages")
BATCHES = (1, 2, 64, 512)


def _kb_inside():
    """The bearing force with ``Kb`` inside the roller sum (``Kb * sum``)."""
    import jax.numpy as jnp

    from dualrotor_jax._physics import bearing
    from dualrotor_jax._physics.trig import sincos

    def force(X, Y, cage_angle, Kb, delta0, rollers):
        s, c = sincos(cage_angle)
        u, v = X * c + Y * s, Y * c - X * s
        rc, rs, active = (bearing._lead(a, u) for a in (rollers.cos, rollers.sin, rollers.active))
        p, contact = bearing.hertz_contact(u * rc + v * rs - delta0, active)
        fu, fv = Kb * jnp.sum(jnp.stack([p * rc, p * rs], axis=1), axis=0)
        return fu * c - fv * s, fu * s + fv * c, jnp.sum(contact, axis=0, dtype=fu.dtype)

    return force


def _loop_kernels(text: str) -> int:
    """Kernels (fusions and copies) in the body of the compiled program's (first) while loop."""
    comps, cur = {}, None
    for line in text.split("\n"):
        m = re.match(r"^(?:ENTRY )?%(\S+) ", line)
        if m and line.rstrip().endswith("{"):
            cur = m.group(1)
            comps[cur] = []
        elif cur is not None:
            comps[cur].append(line)
    body = re.findall(r"body=%(\S+?)[,\s]", text)[0]
    return sum(1 for line in comps[body] if re.search(r"= \S+ (fusion|copy)\(", line))


def measure(variant: str, steps: int, label: str | None = None):
    label = variant if label is None else label
    import jax
    import jax.numpy as jnp
    import numpy as np

    jax.config.update("jax_enable_x64", True)
    import _common

    from dualrotor_jax._engine import speed_scan
    from dualrotor_jax._engine.programs import CPU_COMPILER_OPTIONS
    from dualrotor_jax._engine.rk4 import RK4
    from dualrotor_jax._physics import rotor

    if variant == "kb-inside":
        rotor.bearing_force = _kb_inside()
    solver = RK4() if variant == "trig-in-stages" else None  # no forcing: each stage its own sines

    def one(p, y, phase, n, dt):
        case = rotor.speed_case(p, 700.0, phase, 24)
        return speed_scan._window(speed_scan.state_field, y, n, dt, case, solver=solver)[0]

    # one set of start states (the first b members of make_batch(n) are those of any
    # larger batch), so that the check below is about the window alone
    start = jax.jit(jax.vmap(lambda p: speed_scan.start_state(p, 24))).lower(_common.make_batch(max(BATCHES))).compile(
        CPU_COMPILER_OPTIONS)
    y_all, ph_all, _ = start(_common.make_batch(max(BATCHES)))
    ends = {}
    for b in BATCHES:
        batch = _common.make_batch(b)
        args = (batch, y_all.T[:b], ph_all.T[:b], jnp.full((b,), float(steps)), jnp.full((b,), 2e-5))
        exe = jax.jit(jax.vmap(one)).lower(*args).compile(CPU_COMPILER_OPTIONS)
        ends[b] = np.asarray(jax.block_until_ready(exe(*args)))
        best = float("inf")
        for _ in range(5):
            t = time.perf_counter()
            jax.block_until_ready(exe(*args))
            best = min(best, time.perf_counter() - t)
        print(f"{label:15s} batch {b:4d}: {b * steps / best:.3g} member-steps/s, "
              f"{best / steps * 1e6:6.2f} us per step, {_loop_kernels(exe.as_text())} kernels per step", flush=True)
    same = all(np.array_equal(ends[b][0], ends[1][0]) for b in BATCHES)
    print(f"{label:15s} member 0 bitwise the same alone and in every batch: {same}", flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--variant", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.variant:
        return measure(args.variant, args.steps)
    for variant in VARIANTS:
        subprocess.run([sys.executable, __file__, "--variant", variant, "--steps", str(args.steps)], check=True)


if __name__ == "__main__":
    main()
