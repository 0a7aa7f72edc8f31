"""The Hertz powers of the rollers that can be loaded, and no others: an exact roller
window, measured against the package's all-roller sum and against no power at all.

With a clearance (``delta0 >= 0``) roller ``k`` is loaded only where
``r cos(psi_k - theta) > delta0 >= 0``, ``(r, theta)`` the displacement in the cage
frame: within 90 degrees of ``theta``. The roller ``kc`` nearest ``theta`` is within half
a pitch of it, so every loaded roller is within ``90 deg + pitch / 2`` of ``kc``: among
the ``2 J + 1`` rollers ``kc - J .. kc + J`` with ``J = min(floor(Nb / 4 + 1/2), (Nb - 1) // 2)``
(13 of 24; 7 of 12). The window is exact, with no fallback, whatever the displacement;
``kc`` needs ``theta`` only to a quarter pitch. Each evaluation then takes one ``atan2``,
and rotates by ``phi_c + kc pitch`` (one sin/cos pair, as the package's rotation by
``phi_c``), so the window's rollers are the fixed angles ``j pitch``, ``j = -J .. J``.

``variant``: ``package`` (all ``n_max`` rollers), ``window`` (the window above), ``no-power``
(the power replaced by ``x * x``: a bound on what any saving in the powers can give,
wrong physics). Each runs in a process of its own, one settle window of ``--steps``
steps at 700 rad/s, members about the defaults, as in ``step_kernels.py``. First the
window's force is checked against the package's on random displacements, cage angles
and roller numbers.

    taskset -c 0 .venv/bin/python benchmarks/experiments/roller_window.py [--steps 2000]

"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "baselines"))
sys.path.insert(0, HERE)

VARIANTS = ("package", "window", "no-power")


def window_half_width(Nb):
    """``J``: the window holds rollers ``kc - J .. kc + J`` (``2 J + 1 <= Nb`` distinct ones)."""
    import jax.numpy as jnp

    return jnp.minimum(jnp.floor(Nb / 4 + 0.5), jnp.floor((Nb - 1) / 2))


def window_force(X, Y, cage_angle, Kb, delta0, rollers):
    """:func:`dualrotor_jax._physics.bearing.bearing_force` over the exact roller window (one
    member: scalar ``X``, ``Y``; vmapped for a batch)."""
    import jax
    import jax.numpy as jnp

    from dualrotor_jax._physics import bearing
    from dualrotor_jax._physics.trig import sincos

    n_max = rollers.cos.shape[0]
    Nb = jnp.sum(rollers.active, axis=0).astype(X.dtype)
    pitch = 2.0 * jnp.pi / Nb
    j_max = min((n_max + 2) // 4, (n_max - 1) // 2)  # J at n_max, static
    j = jnp.arange(-j_max, j_max + 1)
    # the window's roller angles j pitch: cos is even, sin odd (static rows of the geometry)
    cj = jnp.concatenate([rollers.cos[j_max:0:-1], rollers.cos[: j_max + 1]])
    sj = jnp.concatenate([-rollers.sin[j_max:0:-1], rollers.sin[: j_max + 1]])
    active = jnp.abs(j) <= window_half_width(Nb)
    # nearest roller to the displacement direction in the cage frame (a quarter pitch is enough)
    theta = jax.lax.stop_gradient(_rough_atan2(Y, X) - cage_angle)
    kc = jnp.mod(jnp.round(theta / pitch), Nb)
    s, c = sincos(cage_angle + kc * pitch)
    u = X * c + Y * s  # (X, Y) in the frame of roller kc
    v = Y * c - X * s
    p, contact = bearing.hertz_contact(u * cj + v * sj - delta0, active)
    fu, fv = jnp.sum(jnp.stack([p * cj, p * sj], axis=1), axis=0)
    fu, fv = Kb * fu, Kb * fv
    return fu * c - fv * s, fu * s + fv * c, jnp.sum(contact, axis=0, dtype=fu.dtype)


def _rough_atan2(y, x):
    """``atan2(y, x)`` to ~1.5e-3 rad (elementwise arithmetic only; XLA:CPU's float64
    ``atan2`` does not vectorise): ``atan a ~ pi/4 a - a (a - 1)(0.2447 + 0.0663 a)``
    on the first octant, then the octant's symmetries."""
    import jax.numpy as jnp

    ax, ay = jnp.abs(x), jnp.abs(y)
    hi, lo = jnp.maximum(ax, ay), jnp.minimum(ax, ay)
    a = lo / jnp.where(hi > 0, hi, 1.0)
    t = 0.25 * jnp.pi * a - a * (a - 1.0) * (0.2447 + 0.0663 * a)
    t = jnp.where(ay > ax, 0.5 * jnp.pi - t, t)
    t = jnp.where(x < 0, jnp.pi - t, t)
    return jnp.where(y < 0, -t, t)


def check(n: int = 20000) -> None:
    """The window's force against the package's on random states (rel. to the largest)."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    jax.config.update("jax_enable_x64", True)
    from dualrotor_jax._physics import bearing

    rng = np.random.default_rng(0)
    for Nb in (1, 2, 3, 5, 12, 16, 20, 22, 23, 24):
        rollers = bearing.roller_geometry(float(Nb), 24)
        delta0 = 10e-6 * rng.uniform(0, 1, n)
        delta0[: n // 10] = 0.0  # no clearance
        r = 10e-6 * rng.uniform(0, 4, n)
        a = rng.uniform(-np.pi, np.pi, n)
        X, Y, phic = r * np.cos(a), r * np.sin(a), rng.uniform(0, 2e3, n)
        full = jax.jit(jax.vmap(lambda X, Y, p, d: bearing.bearing_force(X, Y, p, 1e8, d, rollers)))(X, Y, phic, delta0)
        win = jax.jit(jax.vmap(lambda X, Y, p, d: window_force(X, Y, p, 1e8, d, rollers)))(X, Y, phic, delta0)
        scale = float(np.max(np.abs(np.asarray(full[0])))) or 1.0
        err = max(float(np.max(np.abs(np.asarray(w) - np.asarray(f)))) for w, f in zip(win[:2], full[:2])) / scale
        same_count = bool(np.array_equal(np.asarray(win[2]), np.asarray(full[2])))
        print(f"Nb {Nb:2d}: window force - all-roller force, max {err:.2e} of the largest force; "
              f"loaded rollers the same: {same_count}", flush=True)


def measure(variant: str, steps: int) -> None:
    from step_kernels import measure as step_measure

    from dualrotor_jax._physics import bearing, rotor

    if variant == "window":
        rotor.bearing_force = window_force
    elif variant == "no-power":
        bearing.hertz_power = lambda x: x * x
    step_measure("package", steps, label=variant)  # the package's harness, the force patched above


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--variant", help=argparse.SUPPRESS)
    parser.add_argument("--check-only", action="store_true")
    args = parser.parse_args(argv)
    if args.variant:
        return measure(args.variant, args.steps)
    check()
    if args.check_only:
        return
    for variant in VARIANTS:
        subprocess.run([sys.executable, __file__, "--variant", variant, "--steps", str(args.steps)], check=True)


if __name__ == "__main__":
    main()
