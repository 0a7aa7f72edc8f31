"""One settle window (400 RK4 steps at 850 rad/s) of a batch, timed in the layouts and
thread splits compared in ``benchmarks/README.md`` (session 2):

  vmap        bare RK4 ``fori_loop`` on the package's ``rotor_rhs``, vmapped (members first)
  ml          the same loop members last: one ODE of state (16, B), no vmap
  ml-diffrax  the engine's own window (``speed_scan.solve_window``), members last
  ml-split2   ``ml`` with the batch split in two halves inside one jit
  ml-threads  ``ml`` compiled once for B/2 members, the halves run from two threads

Each with and without ``--vector-width 512`` (``jax.jit(compiler_options=...)``).
Run pinned (``taskset -c 0``) for one core, unpinned for two:

    taskset -c 0 .venv/bin/python benchmarks/experiments/members_last_window.py --batch 512
    .venv/bin/python benchmarks/experiments/members_last_window.py --batch 512 --vector-width 512
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ThreadPoolExecutor

import jax
import jax.numpy as jnp
import numpy as np

import dualrotor_jax as dj
from dualrotor_jax._engine.speed_scan import solve_window, start_state, state_field
from dualrotor_jax._physics.rotor import rotor_rhs, speed_case

N_MAX, OMEGA, STEPS = 24, 850.0, 400


def _rk4_loop(case, y, dt):
    f = lambda t, y: dt * rotor_rhs(t * dt, y, case)[0]  # noqa: E731  (time in steps)

    def body(i, y):
        t = i * 1.0
        k1 = f(t, y)
        k2 = f(t + 0.5, y + 0.5 * k1)
        k3 = f(t + 0.5, y + 0.5 * k2)
        k4 = f(t + 1.0, y + k3)
        return y + (k1 + 2 * k2 + 2 * k3 + k4) / 6

    return jax.lax.fori_loop(0, STEPS, body, y)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--batch", type=int, default=512)
    ap.add_argument("--vector-width", type=int, default=None)
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args(argv)
    B = args.batch
    jax.config.update("jax_enable_x64", True)
    base = dj.default_params()
    rng = np.random.default_rng(0)
    batch = dj.stack_params([
        base.replace(e1=float(base.operating.e1) * rng.uniform(0.8, 1.2), delta0=rng.uniform(8e-6, 12e-6))
        for _ in range(B)
    ])
    dt = 2 * np.pi / (16 * 24 * OMEGA * 0.6)
    y0, _, _ = jax.jit(lambda p: start_state(p, N_MAX))(batch)
    opts = {"xla_cpu_prefer_vector_width": args.vector_width} if args.vector_width else None

    def ml(p, y):
        return _rk4_loop(speed_case(p, OMEGA, jnp.ones((3,) + y.shape[1:]), N_MAX), y, dt)

    def ml_diffrax(p, y):
        case = speed_case(p, OMEGA, jnp.ones((3,) + y.shape[1:]), N_MAX)
        return solve_window(state_field, y, float(STEPS), dt, case).ys[-1]

    def vmapped(p, y):
        one = lambda p, y: _rk4_loop(speed_case(p, OMEGA, jnp.ones(3), N_MAX), y, dt)  # noqa: E731
        return jax.vmap(one, in_axes=(0, 1), out_axes=1)(p, y)

    half = lambda tree, i: jax.tree.map(lambda x: x[..., i * B // 2:(i + 1) * B // 2] if np.ndim(x) == 2 else x[i * B // 2:(i + 1) * B // 2], tree)  # noqa: E731

    def split2(p, y):
        return jnp.concatenate([ml(half(p, i), y[:, i * B // 2:(i + 1) * B // 2]) for i in range(2)], axis=1)

    jit = lambda f: jax.jit(f, compiler_options=opts)  # noqa: E731
    f_ml = jit(ml)
    halves = [(half(batch, i), y0[:, i * B // 2:(i + 1) * B // 2]) for i in range(2)]
    pool = ThreadPoolExecutor(2)

    def threaded():
        def run(a):
            with jax.enable_x64(True):
                return f_ml(*a).block_until_ready()
        return list(pool.map(run, halves))

    calls = {
        "vmap": lambda f=jit(vmapped): f(batch, y0).block_until_ready(),
        "ml": lambda: f_ml(batch, y0).block_until_ready(),
        "ml-diffrax": lambda f=jit(ml_diffrax): f(batch, y0).block_until_ready(),
        "ml-split2": lambda f=jit(split2): f(batch, y0).block_until_ready(),
        "ml-threads": threaded,
    }
    print(f"batch {B}, {STEPS} RK4 steps at {OMEGA} rad/s, vector width {args.vector_width or 'default'}")
    for name, call in calls.items():
        call()
        best = min(_timed(call) for _ in range(args.reps))
        print(f"  {name:11s} {B * STEPS / best:.3e} member-steps/s", flush=True)


def _timed(call):
    t = time.perf_counter()
    call()
    return time.perf_counter() - t


if __name__ == "__main__":
    main()
