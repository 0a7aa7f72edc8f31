"""Eq. (1) linearised about the gravity equilibrium: the state matrix of the
Campbell diagram.

``dy/dt = A(omega1) y`` for small motions ``y`` about a static state, with ``A`` the
Jacobian (``jax.jacfwd``) of the package's own vector field
(:func:`~dualrotor_jax._physics.rotor.rotor_rhs`, Eqs. 1a-1h with the bearing of
Eq. 2) with respect to the 16-state. The unbalance forcing does not depend on the
state and gravity is constant, so neither enters ``A``; the gyroscopic terms
``+-omega Jp dtheta/dt`` do, and make ``A`` depend on the speed.

The bearing, three ways (``bearing=``):

``"open"``
    No contact (``Kb = 0``): the rotors decouple. Eq. (1) is then linear, so its
    Jacobian is the same about every state, equilibrium or not (with gravity on, the
    HP rotor, held by k3 at one point, has none: its pivot about support 3 is a
    zero-frequency mode of the diagram).
``"static"``
    The Hertz contact linearised at the gravity-loaded static contact state
    (:func:`~dualrotor_jax._physics.rotor.gravity_equilibrium`, cage angle 0: a
    roller at the bottom). ``delta^(10/9)`` has the tangent stiffness
    ``(10/9) Kb delta^(1/9)`` per loaded roller along its own direction, and none
    out of contact, so the linearised bearing is anisotropic: stiff along the
    loaded rollers (vertical), nearly free across them. The cage angle is frozen:
    the contact stiffness varies at the roller-passing frequency ``Nb omega_c`` in
    motion, which a time-invariant linearisation cannot hold. Where no roller is
    loaded at rest (``g = 0``), the Hertz contact has no stiffness there and the
    linearisation is exactly the open bearing's; :func:`linearise` says so in its
    ``info`` (and :func:`~dualrotor_jax._analysis.campbell.campbell` warns).
a stiffness ``k`` (N/m)
    An isotropic linear spring between the LP journal and the HP seat: the open
    Jacobian plus ``-M^-1 k (g_x g_x^T + g_y g_y^T)``, with ``g_x``, ``g_y`` the
    Jacobians of the bearing's relative displacement (Eq. 2's brackets, from
    :func:`~dualrotor_jax._physics.rotor.bearing_displacement`) and the generalised
    force ``-(F_x g_x + F_y g_y)`` of the bearing force by virtual work (the
    ``-F`` on the LP and ``+F`` on the HP of Eqs. 1a-1h).
"""

from __future__ import annotations

import functools
import math
import numbers

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._engine.x64 import float64
from .._params.groups import Params
from .._physics.rotor import (
    N_DOF,
    _generalised_inertia,
    bearing_displacement,
    gravity_equilibrium,
    rotor_rhs,
    speed_case,
)

__all__ = ["bearing_geometry", "check_bearing", "check_campbell_speeds", "linearise", "mass_matrix"]

BEARINGS = ("open", "static")


def check_bearing(bearing):
    """Validate ``bearing``: ``"open"``, ``"static"`` or a finite stiffness >= 0 (N/m);
    returns it (a stiffness as a float)."""
    if isinstance(bearing, str):
        if bearing not in BEARINGS:
            raise ValueError(f"bearing: expected 'open', 'static' or a stiffness in N/m, got {bearing!r}.")
        return bearing
    if isinstance(bearing, bool) or not isinstance(bearing, numbers.Real):
        raise TypeError(f"bearing: expected 'open', 'static' or a stiffness in N/m, got {type(bearing).__name__}.")
    k = float(bearing)
    if not math.isfinite(k) or k < 0:
        raise ValueError(f"bearing: a stiffness must be a finite number >= 0 (N/m), got {bearing!r}.")
    return k


def check_campbell_speeds(speeds) -> np.ndarray:
    """Validate LP speeds for a Campbell diagram (rad/s): 1-D, finite, >= 0, strictly
    increasing (modes are followed from one speed to the next)."""
    a = np.asarray(speeds, dtype=np.float64)
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"speeds: expected a non-empty 1-D array of LP speeds (rad/s), got shape {a.shape}.")
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        bad = a[~np.isfinite(a) | (a < 0)][0]
        raise ValueError(f"speeds: every LP speed must be finite and >= 0 rad/s; got {bad!r}.")
    if np.any(np.diff(a) <= 0):
        i = int(np.argmax(np.diff(a) <= 0))
        raise ValueError(f"speeds: must be strictly increasing; speeds[{i}] = {a[i]!r} is followed by {a[i + 1]!r}.")
    return a


def mass_matrix(params: Params) -> np.ndarray:
    """Diagonal generalised inertia of Eq. (1) (kg, kg, kg m^2, ... ; shape ``(8,)``)."""
    return np.asarray(_generalised_inertia(params.rotor), dtype=np.float64)


def _without(params: Params, **zeros) -> Params:
    """``params`` with fields set to 0 (tree_at: no re-validation, so a set built
    with e.g. ``Jp = 0`` for a check stays usable)."""
    groups = {"Kb": "bearing", "e1": "operating", "e2": "operating"}
    z = jnp.zeros((), dtype=jnp.float64)
    for name in zeros:
        params = eqx.tree_at(lambda p, n=name: getattr(getattr(p, groups[n]), n), params, z)
    return params


@functools.partial(jax.jit, static_argnums=3)
def _jacobians(params: Params, y0, speeds, n_max: int):
    """``A(omega1)`` at every speed (shape ``(n, 16, 16)``): ``jax.jacfwd`` of Eq. (1)
    about ``y0``, cage angle and unbalance phases 0 (``A`` depends on neither)."""

    def one(w):
        case = speed_case(params, w, jnp.zeros(3, dtype=y0.dtype), n_max)
        return jax.jacfwd(lambda y: rotor_rhs(jnp.zeros((), y0.dtype), y, case)[0])(y0)

    return jax.vmap(one)(speeds)


def bearing_geometry(params: Params) -> np.ndarray:
    """``G`` (shape ``(2, 8)``): the bearing's relative displacement ``(X, Y) = G q``
    (Eq. 2's brackets, :func:`~dualrotor_jax._physics.rotor.bearing_displacement`,
    which is linear in ``q``: evaluated on the unit vectors)."""
    X, Y = bearing_displacement(np.eye(N_DOF), params.rotor)
    return np.stack([np.asarray(X, dtype=np.float64), np.asarray(Y, dtype=np.float64)])


def _spring_block(params: Params, k: float) -> np.ndarray:
    """``-M^-1 k (g_x g_x^T + g_y g_y^T)``: the isotropic spring's acceleration per
    displacement (shape ``(8, 8)``)."""
    G = bearing_geometry(params)
    return -(k * (G.T @ G)) / mass_matrix(params)[:, None]


#: The gravity equilibrium, compiled once per roller padding (eager it retraces its
#: Newton loop: 20 s against 5 s).
_equilibrium = jax.jit(gravity_equilibrium, static_argnums=1)


def _static_state(params: Params, n_max: int):
    y0, converged = _equilibrium(params, n_max)
    if not bool(converged):
        raise ValueError(
            f"bearing='static': no static equilibrium under gravity (g = {float(params.rotor.g)} m/s^2, "
            f"Kb = {float(params.bearing.Kb)} N/m^(10/9)); with Kb = 0 the HP rotor has no tilt "
            "stiffness. Use bearing='open' or a stiffness."
        )
    y0 = np.asarray(y0, dtype=np.float64)
    X, Y = bearing_displacement(y0[:N_DOF], params.rotor)
    nb = int(params.bearing.Nb)
    theta = 2 * np.pi * np.arange(nb) / nb
    delta = float(X) * np.cos(theta) + float(Y) * np.sin(theta) - float(params.bearing.delta0)
    loaded = delta > 0
    info = {
        "static_state": y0[:N_DOF],
        "static_loaded_rollers": int(np.sum(loaded)),
        "static_max_penetration": float(max(delta.max(), 0.0)),
    }
    return y0, info


@float64
def linearise(params: Params, speeds, bearing) -> tuple[np.ndarray, dict]:
    """State matrices ``A`` of Eq. (1) linearised about the gravity equilibrium.

    Parameters
    ----------
    params : Params
        One parameter set (not a batch); already validated.
    speeds : array (rad/s)
        LP speeds omega1 (the HP runs at ``lam omega1``); already validated.
    bearing : "open", "static" or float (N/m)
        See the module docstring.

    Returns
    -------
    A : ndarray, shape ``(n_speeds, 16, 16)`` (1/s, 1/s^2)
        ``d(dy/dt)/dy`` with ``y = (q, dq/dt)``.
    info : dict
        ``bearing_stiffness`` (shape ``(8, 8)``, N/m, N, N m: the bearing's part of
        the stiffness matrix, ``-M (A - A_open)`` in its displacement block; zeros
        for "open"), ``static_state`` (q of the static state, shape ``(8,)``; zeros
        for "open" and a stiffness), ``static_loaded_rollers`` and
        ``static_max_penetration`` (m) for "static", and ``bearing_note``: what was
        linearised, in words.
    """
    n_max = int(np.max(np.asarray(params.bearing.Nb)))
    w = jnp.asarray(speeds, dtype=jnp.float64)
    zeros = jnp.zeros(2 * N_DOF, dtype=jnp.float64)
    A_open = np.array(_jacobians(_without(params, Kb=0, e1=0, e2=0), zeros, w, n_max))
    info: dict = {"static_state": np.zeros(N_DOF), "bearing_stiffness": np.zeros((N_DOF, N_DOF))}
    if bearing == "open":
        info["bearing_note"] = "bearing open (no contact): rotors decoupled"
        return A_open, info
    if bearing == "static":
        y0, extra = _static_state(params, n_max)
        info.update(extra)
        A = np.array(_jacobians(_without(params, e1=0, e2=0), jnp.asarray(y0), w, n_max))
        if extra["static_loaded_rollers"] == 0:
            info["bearing_note"] = ("static contact state has no loaded roller (the Hertz contact has no "
                                    "stiffness at zero penetration): linearised as the open bearing")
        else:
            info["bearing_note"] = (
                f"Hertz contact linearised at the gravity-loaded static state, cage angle 0: "
                f"{extra['static_loaded_rollers']} loaded roller(s), largest penetration "
                f"{extra['static_max_penetration']:.3g} m")
    else:
        A = A_open.copy()
        A[:, N_DOF:, :N_DOF] += _spring_block(params, bearing)[None]
        info["bearing_note"] = f"isotropic linear bearing spring k = {bearing:g} N/m"
    info["bearing_stiffness"] = -mass_matrix(params)[:, None] * (A - A_open)[0, N_DOF:, :N_DOF]
    return A, info
