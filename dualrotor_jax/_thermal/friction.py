"""Friction heat of the inter-shaft bearing: Palmgren's torques, Eqs. (4)-(6).

The paper writes Palmgren's formulas in mixed units: torques in N mm, the pitch
diameter ``D_m`` in mm, the viscosity ``nu`` in cSt (mm^2/s) and the speed difference
``Delta n`` in rpm. This module is the one place where those units are converted:
every function takes SI inputs (N, m, m^2/s, rad/s) and returns SI outputs (torques in
N m, heats in W).

Both races turn (inner with the LP rotor at ``omega_1``, outer with the HP rotor at
``omega_2 = lam * omega_1``), so friction works at the speed *difference*
``|omega_2 - omega_1|`` (Eq. 5). The functions are pure :mod:`jax.numpy` and
broadcast over any batch shape.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

__all__ = [
    "VISCOUS_BREAKPOINT",
    "FrictionHeat",
    "speed_difference_rpm",
    "load_friction_torque",
    "viscous_friction_torque",
    "heat_split",
    "friction_heat",
]

#: ``nu * Delta n`` (cSt rpm) at which Eq. (4c) switches branch. The two branches
#: differ there by ``(160 - 2000**(2/3)) / 160 = 0.787 %``: Palmgren's constant 160
#: rounds ``2000**(2/3) = 158.74``.
VISCOUS_BREAKPOINT = 2000.0

_RAD_S_TO_RPM = 60.0 / (2.0 * jnp.pi)
_M2_S_TO_CST = 1e6
_M_TO_MM = 1e3
_NMM_TO_NM = 1e-3


def speed_difference_rpm(omega_1, omega_2):
    """``Delta n = 60/(2 pi) |omega_2 - omega_1|`` (rpm), the speed of the outer race
    relative to the inner one, as used in Eq. (4c).

    >>> round(float(speed_difference_rpm(675.0, 810.0)), 5)
    1289.15504
    """
    return _RAD_S_TO_RPM * jnp.abs(omega_2 - omega_1)


def load_friction_torque(F_b, f_l, D_m):
    """Load friction torque ``M_l = f_l F_b D_m``, Eq. (4b), in N m.

    Parameters
    ----------
    F_b : float (N)
        Dynamic load of the bearing (Eq. 3).
    f_l : float (-)
        Palmgren load coefficient.
    D_m : float (m)
        Pitch diameter.

    The paper's form gives N mm with ``D_m`` in mm; with ``D_m`` in m the same
    product is the torque in N m. Hand value: 0.0003 * 500 N * 0.125 m = 0.01875 N m.

    >>> round(float(load_friction_torque(500.0, 3e-4, 0.125)), 8)
    0.01875
    """
    return f_l * F_b * D_m


def viscous_friction_torque(nu, delta_n, f_v, D_m):
    """Viscous friction torque ``M_v``, Eq. (4c), in N m.

    ``M_v = 1e-7 f_v (nu Delta n)^(2/3) D_m^3`` (N mm) where ``nu Delta n >= 2000``
    and ``160e-7 f_v D_m^3`` (N mm) below, with ``nu`` in cSt, ``Delta n`` in rpm
    and ``D_m`` in mm; converted here from SI inputs.

    Parameters
    ----------
    nu : float (m^2/s)
        Lubricant kinematic viscosity.
    delta_n : float (rpm)
        Speed difference of the races, :func:`speed_difference_rpm`.
    f_v : float (-)
        Palmgren viscosity coefficient (paper Table 3).
    D_m : float (m)
        Pitch diameter.

    Hand values (f_v = 2, D_m = 125 mm, so 1e-7 f_v D_m^3 = 0.390625 N mm):
    5 cSt at 1289.1551 rpm gives nu Delta n = 6445.7755 and
    M_v = 0.390625 * 6445.7755^(2/3) N mm = 135.2935 N mm; 1 cSt at 1000 rpm is
    below the breakpoint: M_v = 160 * 0.390625 N mm = 62.5 N mm.

    >>> round(float(viscous_friction_torque(5e-6, 1289.1551, 2.0, 0.125)), 7)
    0.1352935
    >>> round(float(viscous_friction_torque(1e-6, 1000.0, 2.0, 0.125)), 7)
    0.0625
    """
    nu_dn = nu * _M2_S_TO_CST * delta_n
    coefficient = 1e-7 * f_v * (D_m * _M_TO_MM) ** 3
    # The 2/3 power is only evaluated on the branch that uses it (keeps gradients
    # finite at nu * Delta n = 0).
    safe = jnp.where(nu_dn >= VISCOUS_BREAKPOINT, nu_dn, VISCOUS_BREAKPOINT)
    torque_nmm = jnp.where(
        nu_dn >= VISCOUS_BREAKPOINT, coefficient * safe ** (2.0 / 3.0), 160.0 * coefficient
    )
    return torque_nmm * _NMM_TO_NM


def heat_split(Q):
    """Distribution of the friction heat, Eq. (6): ``(Q_r, Q_i, Q_o) = (0.5, 0.25,
    0.25) Q`` to the rollers, inner race and outer race (W)."""
    return 0.5 * Q, 0.25 * Q, 0.25 * Q


class FrictionHeat(eqx.Module):
    """Friction torques and heats of Eqs. (4)-(6), SI.

    Attributes
    ----------
    M_l, M_v : (N m)
        Load and viscous friction torques (4b), (4c).
    Q_l, Q_v, Q : (W)
        Load heat, viscous heat and total heat (5).
    Q_r, Q_i, Q_o : (W)
        Heat delivered to rollers, inner race and outer race (6).
    """

    M_l: jnp.ndarray
    M_v: jnp.ndarray
    Q_l: jnp.ndarray
    Q_v: jnp.ndarray
    Q: jnp.ndarray
    Q_r: jnp.ndarray
    Q_i: jnp.ndarray
    Q_o: jnp.ndarray


def friction_heat(F_b, omega_1, omega_2, *, f_l, f_v, nu, D_m) -> FrictionHeat:
    """Friction torques and heats of the bearing, Eqs. (4)-(6).

    Parameters
    ----------
    F_b : float (N)
        Dynamic load (Eq. 3).
    omega_1, omega_2 : float (rad/s)
        LP and HP rotor speeds.
    f_l, f_v : float (-)
        Palmgren coefficients.
    nu : float (m^2/s)
        Lubricant kinematic viscosity.
    D_m : float (m)
        Pitch diameter.

    ``Q_x = 1e-3 |omega_2 - omega_1| M_x`` with ``M_x`` in N mm (5) is
    ``|omega_2 - omega_1| M_x`` with ``M_x`` in N m. Hand values at 675 rad/s,
    lam = 1.2 (Delta omega = 135 rad/s), F_b = 500 N and the defaults:
    Q_l = 135 * 0.01875 = 2.53125 W, Q_v = 135 * 0.1352935 = 18.2646 W.

    >>> h = friction_heat(500.0, 675.0, 810.0, f_l=3e-4, f_v=2.0, nu=5e-6, D_m=0.125)
    >>> round(float(h.Q_l), 5), round(float(h.Q_v), 4), round(float(h.Q_r / h.Q), 3)
    (2.53125, 18.2646, 0.5)
    """
    delta_omega = jnp.abs(omega_2 - omega_1)
    M_l = load_friction_torque(F_b, f_l, D_m)
    M_v = viscous_friction_torque(nu, _RAD_S_TO_RPM * delta_omega, f_v, D_m)
    Q_l = delta_omega * M_l
    Q_v = delta_omega * M_v
    Q = Q_l + Q_v
    Q_r, Q_i, Q_o = heat_split(Q)
    return FrictionHeat(M_l=M_l, M_v=M_v, Q_l=Q_l, Q_v=Q_v, Q=Q, Q_r=Q_r, Q_i=Q_i, Q_o=Q_o)
