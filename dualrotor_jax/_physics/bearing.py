"""The inter-shaft roller bearing's restoring force, Eq. (2).

``(Fx, Fy) = Kb * sum_k delta_k^(10/9) H(delta_k) (cos theta_k, sin theta_k)`` with
``theta_k = 2 pi (k-1)/Nb + phi_c`` and the roller deflection

``delta_k = X cos theta_k + Y sin theta_k - delta0``

where ``(X, Y)`` is the LP journal's displacement relative to the HP seat at the
bearing (m). The force acts as ``-F`` on the LP rotor and ``+F`` on the HP rotor.

Rollers are padded to a static maximum ``n_max`` and masked, so one compiled
program serves every ``Nb <= n_max`` (studies over Nb compile once). The roller
angles are computed once per member (:func:`roller_geometry`); each evaluation
needs one sin/cos pair of the cage angle (angle addition rotates ``(X, Y)`` into
the cage frame).

Layout: the roller axis is the *leading* axis (``(n_max,)`` for one member, the
layout the sweep integrates and ``vmap``-s over its members, see
:mod:`.._engine.speed_scan`).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from .trig import sincos

__all__ = ["RollerGeometry", "roller_geometry", "hertz_contact", "bearing_force"]

#: Hertz exponent of a line (roller) contact in Eq. (2).
HERTZ_EXPONENT = 10.0 / 9.0


class RollerGeometry(eqx.Module):
    """Roller angles in the cage frame, padded to ``n_max`` (shape ``(n_max, *batch)``).

    ``cos``, ``sin``: of ``2 pi k / Nb`` (-); ``active``: ``k < Nb``.
    """

    cos: jnp.ndarray
    sin: jnp.ndarray
    active: jnp.ndarray


def roller_geometry(Nb, n_max: int) -> RollerGeometry:
    """Cage-frame roller angles ``2 pi k / Nb``, ``k = 0..n_max-1``, masked to ``Nb``.

    ``Nb`` may be traced, a scalar or an array of members (a batch mixing roller
    numbers: the result has shape ``(n_max, *Nb.shape)``); ``n_max`` is a static
    Python int, at least the largest ``Nb`` of the study.
    """
    Nb = jnp.asarray(Nb)
    k = jnp.arange(n_max).reshape((n_max,) + (1,) * Nb.ndim)
    # k times the angular pitch 2 pi / Nb, the pitch behind a barrier: left to itself
    # XLA rewrites ``2 pi k / Nb`` differently for a lone member (Nb a broadcast scalar:
    # k (2 pi (1 / Nb))) than for a batch, an ulp apart at some rollers, and a lone
    # member would then not be integrated as it is in a batch
    angle = k * jax.lax.optimization_barrier(2.0 * jnp.pi / Nb)
    return RollerGeometry(cos=jnp.cos(angle), sin=jnp.sin(angle), active=k < Nb)


def _inverse_ninth_root(x):
    """``x^(-1/9)`` for float64 ``x > 0`` without exp/log (the hot loop's cost).

    Seed from the exponent bits (``bits(x^a) ~ B + a (bits(x) - B)``, B the bits of
    1.0: relative error below 7 % for every positive normal ``x``), then five
    division-free Newton steps ``s <- s (10 - x s^9) / 9``; the worst relative error
    after each step: 2.8e-2, 3.6e-3, 6.4e-5, 2.1e-8, 4.4e-15.
    """
    # the bits of 1.0 and the matching integer type, float64 or (a 32-bit session) float32
    one, itype = (0x3FF0000000000000, jnp.int64) if x.dtype == jnp.float64 else (0x3F800000, jnp.int32)
    bits = jax.lax.bitcast_convert_type(x, itype)
    seed = one - ((bits - one).astype(x.dtype) * (1.0 / 9.0)).astype(itype)
    s = jax.lax.bitcast_convert_type(seed, x.dtype)
    for _ in range(5):
        s2 = s * s
        s4 = s2 * s2
        s = s * (10.0 - x * (s4 * s4 * s)) * (1.0 / 9.0)
    return s


@jax.custom_jvp
def hertz_power(x):
    """``x^(10/9) = x (x (x^(-1/9))^8)`` for ``x > 0`` (about 3x cheaper than ``pow``
    on CPU, to a few ulp); exact derivative ``(10/9) x^(1/9)``."""
    s = _inverse_ninth_root(x)
    s2 = s * s
    s4 = s2 * s2
    return x * (x * (s4 * s4))  # x * x^(1/9): x * x alone would underflow below 1e-162


@hertz_power.defjvp
def _hertz_power_jvp(primals, tangents):
    (x,), (dx,) = primals, tangents
    s = _inverse_ninth_root(x)
    s2 = s * s
    s8 = (s2 * s2) * (s2 * s2)
    root = x * s8  # x^(1/9)
    return x * root, HERTZ_EXPONENT * root * dx


def hertz_contact(delta, active=True) -> tuple[jax.Array, jax.Array]:
    """``delta^(10/9) H(delta)`` (m^(10/9)), safe at ``delta <= 0``, and the contact mask.

    Zero, with zero gradient, where the roller is out of contact or inactive; the
    power is never evaluated at a non-positive base, so neither values nor
    gradients hold NaN. At contact onset the gradient ``(10/9) delta^(1/9)`` tends
    to 0 continuously.
    """
    contact = (delta > 0) & active
    safe = jnp.where(contact, delta, 1.0)
    return jnp.where(contact, hertz_power(safe), 0.0), contact


def bearing_force(X, Y, cage_angle, Kb, delta0, rollers: RollerGeometry) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Bearing restoring force, Eq. (2).

    Parameters
    ----------
    X, Y : float or array of members (m)
        Displacement of the LP journal relative to the HP seat at the bearing,
        ``X = x1 + theta_y (l2 - l5) - x2 - phi_y l4``,
        ``Y = y1 - theta_x (l2 - l5) - y2 + phi_x l4``.
    cage_angle : float (rad)
        Cage angle ``phi_c`` (``omega_c t`` in the paper, carried continuously).
    Kb : float (N/m^(10/9))
        Hertz contact stiffness.
    delta0 : float (m)
        Half the radial clearance.
    rollers : RollerGeometry
        From :func:`roller_geometry`; members that share it (shape ``(n_max,)``)
        broadcast against ``X``.

    Returns
    -------
    Fx, Fy : float (N)
        The force on the HP rotor (the LP rotor receives ``-F``).
    n_contact : float (-)
        Number of rollers with ``delta_k > 0``.
    """
    s, c = sincos(cage_angle)
    u = X * c + Y * s  # (X, Y) in the cage frame
    v = Y * c - X * s
    rc, rs, active = (_lead(a, u) for a in (rollers.cos, rollers.sin, rollers.active))
    p, contact = hertz_contact(u * rc + v * rs - delta0, active)
    # One reduction over the rollers (the leading axis) of both products, stacked on
    # the next axis: XLA:CPU then evaluates the Hertz power once per roller, where two
    # reductions would each recompute it (``benchmarks/experiments/roller_sum.py``).
    # Kb scales each sum after the reduction: ``Kb * sum(...)`` lets XLA fuse the
    # reduction into the multiply's loop, which evaluates it once per *output*
    # element, i.e. every roller's power twice and the cage angle's sine and cosine
    # in every roller's term.
    fu, fv = jnp.sum(jnp.stack([p * rc, p * rs], axis=1), axis=0)
    fu, fv = Kb * fu, Kb * fv
    Fx = fu * c - fv * s
    Fy = fu * s + fv * c
    return Fx, Fy, jnp.sum(contact, axis=0, dtype=Fx.dtype)


def _lead(a, like):
    """``a`` (rollers leading) reshaped to broadcast against members shaped like ``like``."""
    return jnp.reshape(a, jnp.shape(a) + (1,) * (jnp.ndim(like) + 1 - jnp.ndim(a)))
