"""The 8-DOF dual-rotor equations of motion, Eq. (1a)-(1h), and the gravity
equilibrium a run-up starts from.

State ``y = (q, dq/dt)``, shape ``(16,)`` for one member (the sweep ``vmap``-s
over its members), with ``q = (x1, y1, theta_x, theta_y, x2, y2, phi_x, phi_y)``
(m, m, rad, rad, m, m, rad, rad): index 1 is the LP (inner) rotor, 2 the HP (outer)
rotor. x is vertical; gravity acts as ``-m g`` on x1 and x2. The unbalance and cage
angles are carried as continuous phases (docs/model.md section 1): at local time ``t``
within a window, ``phi = phase0 + omega t``.
"""

from __future__ import annotations

from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp

from .bearing import RollerGeometry, bearing_force, roller_geometry
from .._params.groups import Params
from .trig import sincos

__all__ = [
    "SpeedCase",
    "cage_speed",
    "speed_case",
    "rotor_vector_field",
    "rotor_rhs",
    "bearing_displacement",
    "unbalance_sincos",
    "gravity_equilibrium",
]

N_DOF = 8
N_STATE = 2 * N_DOF


def cage_speed(omega1, omega2, r_i, r_o) -> jax.Array:
    """Cage speed ``omega_c = (omega1 r_i + omega2 r_o) / (r_i + r_o)`` (rad/s), Eq. (2)."""
    return (omega1 * r_i + omega2 * r_o) / (r_i + r_o)


class SpeedCase(eqx.Module):
    """Everything the vector field needs at one LP speed, for one member.

    ``params``: the member's :class:`Params`; ``omega1``, ``omega2``, ``omega_c``
    (rad/s): LP, HP and cage speeds; ``phase0`` (rad, shape ``(3,)``): unbalance
    angles phi1, phi2 and cage angle phi_c at the window's start; ``rollers``:
    padded roller geometry.
    """

    params: Params
    omega1: Any
    omega2: Any
    omega_c: Any
    phase0: Any
    rollers: RollerGeometry


def speed_case(params: Params, omega1, phase0, n_max: int) -> SpeedCase:
    """Build the :class:`SpeedCase` of one member at LP speed ``omega1`` (rad/s)."""
    omega2 = params.operating.lam * omega1
    b = params.bearing
    return SpeedCase(
        params=params,
        omega1=omega1,
        omega2=omega2,
        omega_c=cage_speed(omega1, omega2, b.r_i, b.r_o),
        phase0=phase0,
        rollers=roller_geometry(b.Nb, n_max),
    )


def unbalance_sincos(case: SpeedCase, t):
    """``(sin, cos)`` of the unbalance angles ``phi1, phi2`` at local time ``t`` (s)
    of the window, ``phi = phase0 + omega t`` (docs/model.md section 1): each of
    shape ``(2, *batch)`` (``t`` a scalar or one time per member)."""
    rates = jnp.stack(jnp.broadcast_arrays(case.omega1, case.omega2))
    return sincos(jnp.asarray(case.phase0)[:2] + rates * t)


def bearing_displacement(q, rotor):
    """Relative displacement ``(X, Y)`` (m) of the LP journal against the HP seat at
    the bearing (the bracket terms of Eq. 2's ``delta_k``); ``q`` of shape
    ``(8, *batch)``."""
    x1, y1, tx, ty, x2, y2, px, py = (q[i] for i in range(N_DOF))
    s = rotor.l2 - rotor.l5
    X = x1 + ty * s - x2 - py * rotor.l4
    Y = y1 - tx * s - y2 + px * rotor.l4
    return X, Y


def rotor_rhs(t, y, case: SpeedCase, trig=None):
    """Eq. (1a)-(1h) solved for the accelerations, with the bearing force of Eq. (2).

    ``y`` has shape ``(16, *batch)``; the leaves of ``case`` broadcast against
    ``batch`` (scalars for one member, ``(members,)`` for a batch). ``trig``
    (optional): :func:`unbalance_sincos` at ``t``, where the caller has it already
    (the sweep's steps carry it from step to step, :class:`~dualrotor_jax._engine.rk4.RK4`).

    Returns ``(dy/dt, Fx, Fy, n_contact)``: the state derivative (shape ``(16, *batch)``),
    the bearing force on the HP rotor (N) and the number of loaded rollers, so that
    window statistics can be integrated alongside the state.
    """
    p = case.params
    r, b, o = p.rotor, p.bearing, p.operating
    q, v = y[:N_DOF], y[N_DOF:]
    x1, y1, tx, ty, x2, y2, px, py = (q[i] for i in range(N_DOF))
    vx1, vy1, vtx, vty, vx2, vy2, vpx, vpy = (v[i] for i in range(N_DOF))
    w1, w2 = case.omega1, case.omega2
    phic = case.phase0[2] + case.omega_c * t
    (sin1, sin2), (cos1, cos2) = unbalance_sincos(case, t) if trig is None else trig

    X, Y = bearing_displacement(q, r)
    Fx, Fy, n_contact = bearing_force(X, Y, phic, b.Kb, b.delta0, case.rollers)
    s = r.l2 - r.l5
    f1 = r.m1 * w1**2 * o.e1
    f2 = r.m2 * w2**2 * o.e2

    # support deflections and velocities (supports 1 and 2 of the LP, 3 of the HP)
    ax1_1, ax1_2 = x1 - ty * r.l1, x1 + ty * r.l2
    vx1_1, vx1_2 = vx1 - vty * r.l1, vx1 + vty * r.l2
    ay1_1, ay1_2 = y1 + tx * r.l1, y1 - tx * r.l2
    vy1_1, vy1_2 = vy1 + vtx * r.l1, vy1 - vtx * r.l2
    ax2_3, vx2_3 = x2 - py * r.l3, vx2 - vpy * r.l3
    ay2_3, vy2_3 = y2 + px * r.l3, vy2 + vpx * r.l3

    # (1a)-(1d): LP rotor
    a_x1 = (
        f1 * cos1 - Fx - r.m1 * r.g
        - r.c1 * vx1_1 - r.c2 * vx1_2 - r.k1 * ax1_1 - r.k2 * ax1_2
    ) / r.m1
    a_y1 = (
        f1 * sin1 - Fy
        - r.c1 * vy1_1 - r.c2 * vy1_2 - r.k1 * ay1_1 - r.k2 * ay1_2
    ) / r.m1
    a_tx = (
        Fy * s - w1 * r.Jp1 * vty
        - r.c1 * r.l1 * vy1_1 + r.c2 * r.l2 * vy1_2
        - r.k1 * r.l1 * ay1_1 + r.k2 * r.l2 * ay1_2
    ) / r.Jd1
    a_ty = (
        -Fx * s + w1 * r.Jp1 * vtx
        + r.c1 * r.l1 * vx1_1 - r.c2 * r.l2 * vx1_2
        + r.k1 * r.l1 * ax1_1 - r.k2 * r.l2 * ax1_2
    ) / r.Jd1
    # (1e)-(1h): HP rotor
    a_x2 = (f2 * cos2 + Fx - r.m2 * r.g - r.c3 * vx2_3 - r.k3 * ax2_3) / r.m2
    a_y2 = (f2 * sin2 + Fy - r.c3 * vy2_3 - r.k3 * ay2_3) / r.m2
    a_px = (
        -Fy * r.l4 - w2 * r.Jp2 * vpy - r.c3 * r.l3 * vy2_3 - r.k3 * r.l3 * ay2_3
    ) / r.Jd2
    a_py = (
        Fx * r.l4 + w2 * r.Jp2 * vpx + r.c3 * r.l3 * vx2_3 + r.k3 * r.l3 * ax2_3
    ) / r.Jd2

    accel = jnp.stack([a_x1, a_y1, a_tx, a_ty, a_x2, a_y2, a_px, a_py])
    return jnp.concatenate([v, accel]), Fx, Fy, n_contact


def rotor_vector_field(t, y, case: SpeedCase, trig=None) -> jax.Array:
    """``dy/dt = f(t, y, args)`` of Eq. (1) in diffrax's convention (shape ``(16, *batch)``)."""
    return rotor_rhs(t, y, case, trig)[0]


def _generalised_inertia(rotor):
    return jnp.stack(
        [rotor.m1, rotor.m1, rotor.Jd1, rotor.Jd1, rotor.m2, rotor.m2, rotor.Jd2, rotor.Jd2]
    )


def gravity_equilibrium(params: Params, n_max: int, *, iterations: int = 60) -> tuple[jax.Array, jax.Array]:
    """Static equilibrium under gravity at rest (omega = 0, no unbalance force).

    Solves ``K q + F_bearing(q) = F_gravity`` (Eq. 1 with all time derivatives
    zero, cage angle 0) by damped Newton iteration from an affine guess in which
    the bearing is a linear spring past the clearance. The total potential is
    convex once a roller is loaded, so the iteration converges whenever an
    equilibrium exists.

    Returns ``(y0, converged)``: the 16-state at rest (velocities zero) and whether
    the generalised-force residual fell below 1e-11 of the rotors' weight. With
    ``Kb = 0`` and ``g > 0`` the HP rotor (held by k3 alone) has no tilt stiffness
    and no equilibrium: ``converged`` is False.
    """
    r = params.rotor
    zero = jnp.zeros((), dtype=jnp.result_type(float))
    case = speed_case(
        eqx.tree_at(lambda p: (p.operating.e1, p.operating.e2), params, (zero, zero)),
        zero,
        jnp.zeros(3, dtype=zero.dtype),
        n_max,
    )
    inertia = _generalised_inertia(r)

    def residual(q):
        y = jnp.concatenate([q, jnp.zeros_like(q)])
        return inertia * rotor_rhs(zero, y, case)[0][N_DOF:]

    # Affine guess: bearing as a spring k_eq acting past the clearance in x.
    b = params.bearing
    k_eq = 3.0 * b.Kb * jnp.maximum(b.delta0, 1e-6) ** (1.0 / 9.0)
    jac_lin = jax.jacfwd(residual)(jnp.zeros(N_DOF))  # -K (bearing open at q = 0)
    s = r.l2 - r.l5
    gx = jnp.array([1.0, 0, 0, s, -1.0, 0, 0, -r.l4])  # dX/dq
    gy = jnp.array([0, 1.0, -s, 0, 0, -1.0, r.l4, 0])  # dY/dq
    A = jac_lin - k_eq * (jnp.outer(gx, gx) + jnp.outer(gy, gy))
    rhs = -residual(jnp.zeros(N_DOF)) - k_eq * b.delta0 * gx
    q0 = jnp.linalg.solve(A, rhs)
    q0 = jnp.where(jnp.isfinite(q0), q0, 0.0)

    weight = (r.m1 + r.m2) * r.g
    tol = 1e-11 * jnp.maximum(weight, 1.0)

    def newton_step(carry, _):
        q, res = carry
        J = jax.jacfwd(residual)(q)
        dq = jnp.linalg.solve(J, -res)
        dq = jnp.where(jnp.isfinite(dq), dq, 0.0)
        norm0 = jnp.linalg.norm(res)

        def try_step(state):
            alpha, _, _ = state
            q_new = q + alpha * dq
            res_new = residual(q_new)
            return alpha * 0.5, q_new, res_new

        def not_better(state):
            alpha, _, res_new = state
            return (jnp.linalg.norm(res_new) >= norm0) & (alpha > 1e-6) & (norm0 > tol)

        alpha, q_new, res_new = jax.lax.while_loop(
            not_better, try_step, try_step((jnp.ones(()), q, res))
        )
        better = jnp.linalg.norm(res_new) < norm0
        return (jnp.where(better, q_new, q), jnp.where(better, res_new, res)), None

    (q, res), _ = jax.lax.scan(newton_step, (q0, residual(q0)), None, length=iterations)
    converged = jnp.all(jnp.isfinite(q)) & (jnp.linalg.norm(res) <= tol)
    return jnp.concatenate([q, jnp.zeros_like(q)]), converged
