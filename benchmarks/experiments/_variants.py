"""Benchmark-only copies of the engine's right-hand side with one idea changed each.

Physics identical to ``dualrotor_jax._physics.rotor.rotor_rhs`` (Eq. 1) and
``dualrotor_jax._physics.bearing.bearing_force`` (Eq. 2); only how the Hertz power and the
roller sum are computed, or how the batch is laid out, differs. Nothing here is
used by the package.

Hertz power ``delta^(10/9)`` for ``delta > 0``:
- ``pow``: ``safe ** (10/9)`` under ``where`` (the engine; XLA: exp(y log x) per lane)
- ``explog``: ``exp(10/9 * log(safe))`` written out
- ``cbrt``: ``delta * cbrt(cbrt(delta))``
- ``rsqrt9``: division-free Newton for ``s = delta^(-1/9)`` from a bit-trick start
  (error up to ~6 %), then ``delta^(10/9) = delta^2 s^8`` (5 iterations: relative
  error < 2e-14 for delta in 1e-12..1e-4 m)
- ``rsqrt9d``: ``rsqrt9`` with the last step's ``* (1/9)`` written ``/ 9``: XLA then
  treats the chain as expensive and does not duplicate it into both force sums
  (``lax.optimization_barrier`` is stripped by XLA:CPU before fusion)
- ``f32seed``: the same Newton from a float32 ``exp2(-log2(x)/9)`` seed (~1e-7),
  2 iterations (relative error ~1e-15); delta below 1e-30 m is seeded at 1e-30

Roller sum:
- ``all``: every padded roller (the engine)
- ``win<K>``: only the K rollers around the most deflected one (one-hot argmax, no
  gather): deflections are computed for all rollers (two FMAs each), the power only
  for K of them. Loaded rollers are contiguous around the displacement direction;
  the run reports how often a loaded roller fell outside the window (must be 0).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from dualrotor_jax._physics.rotor import N_DOF

HERTZ = 10.0 / 9.0


# -- Hertz power variants (x > 0 where used; callers mask) ----------------------------
def pow_pow(x):
    return x**HERTZ


def pow_explog(x):
    return jnp.exp(HERTZ * jnp.log(x))


def pow_cbrt(x):
    return x * jnp.cbrt(jnp.cbrt(x))


def _inv_root9(x, iterations=5):
    # bit trick: bits(x^(-1/9)) ~ B - (bits(x) - B) / 9, B = bits(1.0); relative error < 0.7 %
    B = 0x3FF0000000000000
    i = jax.lax.bitcast_convert_type(x, jnp.int64)
    j = B - ((i - B).astype(jnp.float64) * (1.0 / 9.0)).astype(jnp.int64)
    s = jax.lax.bitcast_convert_type(j, jnp.float64)
    for _ in range(iterations):
        s2 = s * s
        s4 = s2 * s2
        s9 = s4 * s4 * s
        s = s * (10.0 - x * s9) * (1.0 / 9.0)
    return s


def pow_rsqrt9(x):
    s = _inv_root9(x)
    s2 = s * s
    s4 = s2 * s2
    return (x * x) * (s4 * s4)


def pow_rsqrt9d(x):
    """``rsqrt9`` whose last Newton step divides by 9 instead of multiplying by 1/9:
    XLA counts a divide as expensive and then computes the chain once instead of
    duplicating it into each consumer fusion (the two force sums)."""
    s = _inv_root9(x, 4)
    s2 = s * s
    s4 = s2 * s2
    s = s * (10.0 - x * (s4 * s4 * s)) / 9.0
    s2 = s * s
    s4 = s2 * s2
    return (x * x) * (s4 * s4)


def pow_f32seed(x):
    """Seed ``x^(-1/9)`` in float32 (vectorised exp2/log2), two float64 Newton steps."""
    xf = jnp.maximum(x, 1e-30).astype(jnp.float32)
    s = jnp.exp2(jnp.log2(xf) * np.float32(-1.0 / 9.0)).astype(jnp.float64)
    for _ in range(2):
        s2 = s * s
        s4 = s2 * s2
        s = s * (10.0 - x * (s4 * s4 * s)) * (1.0 / 9.0)
    s2 = s * s
    s4 = s2 * s2
    return (x * x) * (s4 * s4)


POWERS = {"pow": pow_pow, "explog": pow_explog, "cbrt": pow_cbrt, "rsqrt9": pow_rsqrt9, "rsqrt9d": pow_rsqrt9d, "f32seed": pow_f32seed}


#: Materialise the Hertz powers (``lax.optimization_barrier``) so that XLA's fusion
#: does not recompute the power chain once per consumer (the two force sums).
BARRIER = True


def _hertz(delta, contact, power):
    safe = jnp.where(contact, delta, 1.0)
    p = jnp.where(contact, power(safe), 0.0)
    return jax.lax.optimization_barrier(p) if BARRIER else p


# -- bearing force variants (per member, vmapped like the engine) ----------------------
def bearing_all(X, Y, phic, Kb, delta0, rollers, power=pow_pow):
    c, s = jnp.cos(phic), jnp.sin(phic)
    u, v = X * c + Y * s, Y * c - X * s
    delta = u * rollers.cos + v * rollers.sin - delta0
    contact = (delta > 0) & rollers.active
    p = _hertz(delta, contact, power)
    fu, fv = Kb * jnp.sum(p * rollers.cos), Kb * jnp.sum(p * rollers.sin)
    return fu * c - fv * s, fu * s + fv * c, jnp.sum(contact, dtype=X.dtype), jnp.zeros((), X.dtype)


def make_bearing_window(K: int, power=pow_pow):
    """Power only for the ``K`` (odd) rollers centred on the most deflected one."""
    J = K // 2
    offs = np.arange(-J, J + 1)

    def bearing(X, Y, phic, Kb, delta0, rollers, power=power):
        c, s = jnp.cos(phic), jnp.sin(phic)
        u, v = X * c + Y * s, Y * c - X * s
        delta = u * rollers.cos + v * rollers.sin - delta0
        contact_all = (delta > 0) & rollers.active
        k0 = jnp.argmax(jnp.where(rollers.active, delta, -jnp.inf))
        onehot = jnp.arange(delta.shape[-1]) == k0
        c0 = jnp.sum(jnp.where(onehot, rollers.cos, 0.0))
        s0 = jnp.sum(jnp.where(onehot, rollers.sin, 0.0))
        # relative angles 2 pi j / Nb, j = -J..J, from the padded table (no gather)
        cj = jnp.stack([rollers.cos[abs(j)] for j in offs])
        sj = jnp.stack([np.sign(j) * rollers.sin[abs(j)] for j in offs])
        nb = jnp.sum(rollers.active)
        keep = (offs >= -((nb - 1) // 2)) & (offs <= nb // 2)  # no roller twice when Nb < K
        ck = c0 * cj - s0 * sj
        sk = s0 * cj + c0 * sj
        d = u * ck + v * sk - delta0
        contact = (d > 0) & keep
        p = _hertz(d, contact, power)
        fu, fv = Kb * jnp.sum(p * ck), Kb * jnp.sum(p * sk)
        n_in = jnp.sum(contact, dtype=X.dtype)
        missed = jnp.sum(contact_all, dtype=X.dtype) - n_in
        return fu * c - fv * s, fu * s + fv * c, n_in, missed

    return bearing


def make_rhs(bearing):
    """Eq. (1a)-(1h) as in ``dualrotor_jax._physics.rotor.rotor_rhs`` with ``bearing`` for Eq. (2).

    Returns ``(dy, Fx, Fy, n_contact)``; ``bearing`` also returns a 'missed' count,
    stashed in ``MISSED`` via the returned n_contact's companion (see ``rhs_missed``).
    """

    def rhs_full(t, y, case):
        p = case.params
        r, b, o = p.rotor, p.bearing, p.operating
        q, v = y[:N_DOF], y[N_DOF:]
        x1, y1, tx, ty, x2, y2, px, py = (q[i] for i in range(N_DOF))
        vx1, vy1, vtx, vty, vx2, vy2, vpx, vpy = (v[i] for i in range(N_DOF))
        w1, w2 = case.omega1, case.omega2
        phi1 = case.phase0[0] + w1 * t
        phi2 = case.phase0[1] + w2 * t
        phic = case.phase0[2] + case.omega_c * t
        s = r.l2 - r.l5
        X = x1 + ty * s - x2 - py * r.l4
        Y = y1 - tx * s - y2 + px * r.l4
        Fx, Fy, n_contact, missed = bearing(X, Y, phic, b.Kb, b.delta0, case.rollers)
        f1 = r.m1 * w1**2 * o.e1
        f2 = r.m2 * w2**2 * o.e2
        ax1_1, ax1_2 = x1 - ty * r.l1, x1 + ty * r.l2
        vx1_1, vx1_2 = vx1 - vty * r.l1, vx1 + vty * r.l2
        ay1_1, ay1_2 = y1 + tx * r.l1, y1 - tx * r.l2
        vy1_1, vy1_2 = vy1 + vtx * r.l1, vy1 - vtx * r.l2
        ax2_3, vx2_3 = x2 - py * r.l3, vx2 - vpy * r.l3
        ay2_3, vy2_3 = y2 + px * r.l3, vy2 + vpx * r.l3
        a_x1 = (f1 * jnp.cos(phi1) - Fx - r.m1 * r.g - r.c1 * vx1_1 - r.c2 * vx1_2 - r.k1 * ax1_1 - r.k2 * ax1_2) / r.m1
        a_y1 = (f1 * jnp.sin(phi1) - Fy - r.c1 * vy1_1 - r.c2 * vy1_2 - r.k1 * ay1_1 - r.k2 * ay1_2) / r.m1
        a_tx = (Fy * s - w1 * r.Jp1 * vty - r.c1 * r.l1 * vy1_1 + r.c2 * r.l2 * vy1_2 - r.k1 * r.l1 * ay1_1 + r.k2 * r.l2 * ay1_2) / r.Jd1
        a_ty = (-Fx * s + w1 * r.Jp1 * vtx + r.c1 * r.l1 * vx1_1 - r.c2 * r.l2 * vx1_2 + r.k1 * r.l1 * ax1_1 - r.k2 * r.l2 * ax1_2) / r.Jd1
        a_x2 = (f2 * jnp.cos(phi2) + Fx - r.m2 * r.g - r.c3 * vx2_3 - r.k3 * ax2_3) / r.m2
        a_y2 = (f2 * jnp.sin(phi2) + Fy - r.c3 * vy2_3 - r.k3 * ay2_3) / r.m2
        a_px = (-Fy * r.l4 - w2 * r.Jp2 * vpy - r.c3 * r.l3 * vy2_3 - r.k3 * r.l3 * ay2_3) / r.Jd2
        a_py = (Fx * r.l4 + w2 * r.Jp2 * vpx + r.c3 * r.l3 * vx2_3 + r.k3 * r.l3 * ax2_3) / r.Jd2
        accel = jnp.stack([a_x1, a_y1, a_tx, a_ty, a_x2, a_y2, a_px, a_py])
        return jnp.concatenate([v, accel]), Fx, Fy, n_contact, missed

    return rhs_full


def variant_rhs(power: str = "pow", window: int | None = None):
    """A right-hand side ``f(t, y, case) -> (dy, Fx, Fy, n_contact, missed)``."""
    pw = POWERS[power]
    if window is None:
        return make_rhs(lambda *a: bearing_all(*a, power=pw))
    return make_rhs(make_bearing_window(window, pw))
