"""How the roller sum of Eq. (2) is written decides how fast XLA:CPU steps (#16 item 2).

The bearing force needs two sums over the rollers of the Hertz powers,
``sum_k p_k cos theta_k`` and ``sum_k p_k sin theta_k``. Written as two reductions,
XLA:CPU fuses the whole Hertz chain (the inverse ninth root's Newton steps) into
*each* of them, so every stage evaluates each roller's power twice (the optimized HLO
has 8 power chains per RK4 step instead of 4). Stacked into one array and reduced once
(the package's way, :func:`dualrotor_jax._physics.bearing.bearing_force`), the power
is evaluated once per roller. This script times one settle window (2000 steps at
700 rad/s, default parameters) per formulation and batch (vmapped), one thread, all in one process, and checks
that each formulation gives every member bitwise the same state in every batch
size (the engine's batch invariance).

    .venv/bin/python benchmarks/experiments/roller_sum.py [--steps 2000]

Formulations: ``two-sums``, ``stacked`` (the package's), ``einsum`` (a batched dot
over the rollers).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

import dualrotor_jax as dj
from dualrotor_jax._engine.programs import CPU_COMPILER_OPTIONS
from dualrotor_jax._engine.speed_scan import settle_window, start_state
from dualrotor_jax._physics import bearing, rotor
from dualrotor_jax._physics.trig import sincos

PACKAGE_FORCE = bearing.bearing_force


def _force(formulation):
    def force(X, Y, cage_angle, Kb, delta0, rollers):
        s, c = sincos(cage_angle)
        u, v = X * c + Y * s, Y * c - X * s
        rc, rs, active = (bearing._lead(a, u) for a in (rollers.cos, rollers.sin, rollers.active))
        p, contact = bearing.hertz_contact(u * rc + v * rs - delta0, active)
        if formulation == "two-sums":
            fu, fv = jnp.sum(p * rc, axis=0), jnp.sum(p * rs, axis=0)
        elif formulation == "stacked":
            fu, fv = jnp.sum(jnp.stack([p * rc, p * rs], axis=1), axis=0)
        else:  # einsum: a batched dot over the rollers
            fu, fv = jnp.einsum("k...,jk...->j...", p, jnp.stack(jnp.broadcast_arrays(rc, rs)))
        fu, fv = Kb * fu, Kb * fv
        return fu * c - fv * s, fu * s + fv * c, jnp.sum(contact, axis=0, dtype=fu.dtype)

    return force


def _window():
    def one(params, y, phase, n, dt):
        case = rotor.speed_case(params, 700.0, phase, 24)
        return settle_window(case, y, phase, n, dt)[0]

    def vmapped(params, y, phase, n, dt):
        return jax.vmap(one)(params, y, phase, n, dt)

    return {"vmap": vmapped}


def _args(layout, b, p, y0, ph0, n_steps):
    pb = jax.tree.map(lambda x: jnp.broadcast_to(x, (b,) + jnp.shape(x)), p)
    n, dt = jnp.full((b,), float(n_steps)), jnp.full((b,), 2e-5)
    return pb, jnp.broadcast_to(y0, (b, 16)), jnp.broadcast_to(ph0, (b, 3)), n, dt


def measure(formulation, steps):
    """Time every case of one formulation (in a process of its own: diffrax's traced
    programs are cached by function, so a second formulation in the same process
    would reuse the first one's trace)."""
    jax.config.update("jax_enable_x64", True)
    p = dj.default_params()
    y0, ph0, _ = jax.jit(lambda pp: start_state(pp, 24))(p)
    cases = [("vmap", 2), ("vmap", 16), ("vmap", 64), ("vmap", 512)]
    rotor.bearing_force = _force(formulation)
    ends = []
    for layout, b in cases:
        fn = _window()[layout]
        a = _args(layout, b, p, y0, ph0, steps)
        exe = jax.jit(fn, compiler_options=CPU_COMPILER_OPTIONS).lower(*a).compile()
        out = np.asarray(jax.block_until_ready(exe(*a)))
        ends.append(out)
        best = float("inf")
        for _ in range(3):
            t = time.perf_counter()
            jax.block_until_ready(exe(*a))
            best = min(best, time.perf_counter() - t)
        print(f"{formulation:9s} {layout:12s} batch {b:4d}: {b * steps / best:.3g} member-steps/s", flush=True)
    same = all(np.array_equal(e, np.broadcast_to(ends[0][0], e.shape)) for e in ends)
    print(f"{formulation:9s} every member, layout and batch bitwise the same end state: {same}", flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=2, help="round-robin repetitions of every formulation")
    parser.add_argument("--formulation", help=argparse.SUPPRESS)  # one worker process
    args = parser.parse_args(argv)
    if args.formulation:
        return measure(args.formulation, args.steps)
    for _ in range(args.rounds):
        for formulation in ("two-sums", "stacked", "einsum"):
            subprocess.run([sys.executable, __file__, "--formulation", formulation, "--steps", str(args.steps)], check=True)


if __name__ == "__main__":
    main()
