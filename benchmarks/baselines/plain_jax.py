"""The floor: the same fixed-step RK4 as a bare ``lax.fori_loop`` per window inside
a ``lax.scan`` over speeds, ``vmap``ped over members, without diffrax.

It calls the package's own physics (``dualrotor_jax._physics.rotor.rotor_rhs`` and
``speed_case``) and the same schedule, start state, phases and statistics as the
engine, so only the integration layer differs: what the engine's diffrax layer
costs is (engine time) / (this time).

    .venv/bin/python benchmarks/baselines/plain_jax.py --members 64
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _common  # noqa: E402

from dualrotor_jax._physics.rotor import rotor_rhs, speed_case  # noqa: E402

_TWO_PI = 2.0 * np.pi


def _integrand(y, Fx, Fy, nc):
    x1, y1, x2, y2 = y[0], y[1], y[4], y[5]
    return jnp.stack(jnp.broadcast_arrays(Fx, Fy, Fx * Fx, Fy * Fy, x1, y1, x1 * x1, y1 * y1, x2, y2, x2 * x2, y2 * y2, nc))


def _window(y, n, dt, case, record: bool, rhs=rotor_rhs):
    """``n`` classical RK4 steps of ``dt`` from local time 0; with ``record`` also the
    RK4 quadrature of the statistics' integrands (13 sums)."""
    h = 0.5 * dt

    def stage(t, yy):
        dy, Fx, Fy, nc = rhs(t, yy, case)
        return dy, (_integrand(yy, Fx, Fy, nc) if record else None)

    def body(i, carry):
        y, acc = carry
        t = i * dt
        k1, g1 = stage(t, y)
        k2, g2 = stage(t + h, y + h * k1)
        k3, g3 = stage(t + h, y + h * k2)
        k4, g4 = stage(t + dt, y + dt * k3)
        y = y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if record:
            acc = acc + dt / 6.0 * (g1 + 2.0 * g2 + 2.0 * g3 + g4)
        return y, acc

    acc0 = jnp.zeros((13,) + y.shape[1:], y.dtype)
    return jax.lax.fori_loop(0, n, body, (y, acc0))


def _var(msq, m):
    return jnp.maximum(msq - m * m, 0.0)


def member_sweep(params, schedule, n_max: int, y0, rhs=rotor_rhs):
    """Run-up then run-down of one member; outputs ``(2, speeds, 6)``."""

    def step(carry, sched):
        y, phase = carry
        w1, n_s, dt_s, n_r, dt_r = sched
        case = speed_case(params, w1, phase, n_max)
        om = jnp.stack(jnp.broadcast_arrays(case.omega1, case.omega2, case.omega_c))
        y, _ = _window(y, n_s, dt_s, case, False, rhs)
        phase = jnp.mod(phase + om * (n_s * dt_s), _TWO_PI)
        case = speed_case(params, w1, phase, n_max)
        y, acc = _window(y, n_r, dt_r, case, True, rhs)
        T = n_r * dt_r
        m = acc / T
        out = jnp.stack([
            jnp.sqrt(_var(m[6], m[4]) + _var(m[7], m[5])),
            jnp.sqrt(_var(m[10], m[8]) + _var(m[11], m[9])),
            jnp.sqrt(_var(m[2], m[0]) + _var(m[3], m[1])),
            m[0], m[1], m[12],
        ])
        phase = jnp.mod(phase + om * T, _TWO_PI)
        return (y, phase), out

    carry = (y0, jnp.zeros((3,) + y0.shape[1:], y0.dtype))
    carry, up = jax.lax.scan(step, carry, schedule)
    _, down = jax.lax.scan(step, carry, schedule, reverse=True)
    return jnp.stack([up, down])


def compiled(batch, speeds, config, n_max=None, rhs=rotor_rhs):
    """``(fn, args, compile_seconds)``: the AOT-compiled batched sweep and its inputs;
    ``fn(*args)`` returns ``(members, 2, speeds, 6)``."""
    Nb = np.asarray(batch.bearing.Nb)
    n_max = int(Nb.max()) if n_max is None else n_max
    n_s, dt_s, n_r, dt_r = _common.schedule(batch, speeds, config)
    sched = (np.asarray(speeds, np.float64), n_s.astype(np.int64), dt_s, n_r.astype(np.int64), dt_r)
    y0 = _common.start_states(batch, n_max)
    with jax.enable_x64(True):
        fn = jax.jit(jax.vmap(lambda p, y: member_sweep(p, sched, n_max, y, rhs)))
        args = (batch, y0)
        t = time.perf_counter()
        exe = fn.lower(*args).compile()
        tc = time.perf_counter() - t
    return exe, args, tc


def run(batch, speeds, config, n_max=None, rhs=rotor_rhs):
    """``(outputs (members, 2, speeds, 6), compile_s, run_s)``."""
    exe, args, tc = compiled(batch, speeds, config, n_max, rhs)
    with jax.enable_x64(True):
        t = time.perf_counter()
        out = jax.block_until_ready(exe(*args))
        tr = time.perf_counter() - t
    return np.asarray(out), tc, tr


def main(argv=None):
    import dualrotor_jax as dj

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--members", type=int, default=8)
    ap.add_argument("--speeds", type=int, default=6)
    args = ap.parse_args(argv)
    speeds = np.linspace(400.0, 1000.0, args.speeds)
    config = dj.SweepConfig(**_common.BENCH_CONFIG)
    batch = _common.make_batch(args.members)
    out, tc, tr = run(batch, speeds, config)
    steps = _common.member_steps(args.members, _common.schedule(batch, speeds, config))
    print(f"plain JAX: compile {tc:.2f} s, run {tr:.2f} s, {steps / tr:.3e} member-steps/s")
    eng = _common.engine_outputs(dj.sweep(batch, speeds, config=config, thermal=False))
    i = _common.OUTPUTS.index("dynamic_load")
    print("F_b up, first speeds, rel. diff to engine:", (out[:, 0, :2, i] - eng[:, 0, :2, i]).ravel() / eng[:, 0, :2, i].ravel())


if __name__ == "__main__":
    main()
