"""Campbell diagram and critical speeds of Eq. (1) linearised about the gravity
equilibrium (:mod:`.linearise`).

At each LP speed the eigenvalues ``s`` of the state matrix ``A(omega1)`` (16 states)
come in conjugate pairs, one per mode (8 modes); a mode's *natural frequency* is
``|s|`` (rad/s, the undamped natural frequency of a lightly damped mode), its damped
natural frequency ``Im s`` and its damping ratio ``-Re s / |s|``. A non-oscillating
pair (two real eigenvalues ``s1, s2``: overdamped, or a rigid-body mode such as the
HP rotor's pivot about support 3 with the bearing open) has natural frequency
``sqrt(s1 s2)`` and damped frequency 0.

**Whirl.** From a mode shape ``q`` (complex, motion ``Re(q exp(i Im(s) t))``), each of
the four orbits (LP disk centre ``(x1, y1)``, LP disk normal ``(theta_y, -theta_x)``,
HP likewise) turns in the sense of ``Im(X conj(Y))``; weighted by mass and diametral
inertia, ``whirl_ratio = sum w Im(2 X conj Y) / sum w (|X|^2 + |Y|^2)`` is +1 for a
circular forward whirl (in the LP rotor's sense of rotation, ``x`` towards ``y``), -1
for a circular backward whirl, 0 for a straight line. ``whirl`` is "forward" (> 0),
"backward" (< 0) or "-" (a non-oscillating mode, or no whirl at all).

**Mode tracking.** Modes are numbered by natural frequency at the first speed and then
followed from speed to speed by eigenvector continuity: the assignment that maximises
the summed modal assurance criterion ``MAC = |u_a^H u_b|^2 / (|u_a|^2 |u_b|^2)`` of
the mass-weighted shapes ``u = M^(1/2) q`` (exhaustive over the 8! assignments), not by
sorting frequencies, so that modes that cross keep their identity.
"""

from __future__ import annotations

import itertools
import json
import warnings

import numpy as np
import xarray as xr

from .._engine.x64 import float64
from .._params.groups import Params
from .._physics.rotor import N_DOF, cage_speed
from .._version import __version__
from .linearise import check_bearing, check_campbell_speeds, linearise, mass_matrix

__all__ = ["campbell", "critical_speeds"]

N_MODES = N_DOF
#: Eigenvalues smaller than this fraction of the largest are zero to rounding (a
#: rigid-body mode's eigenvalue 0 is defective, and rounding splits it by about
#: sqrt(eps) times the largest: up to a few 1e-6 relative with the bearing open).
_ZERO = 1e-5
#: Frequency scale (rad/s) of the displacement part of the state vectors compared by
#: MAC: far below every natural frequency, it only separates a non-oscillating mode
#: (velocity part zero) from an oscillating one of the same shape.
_OMEGA_REF = 1.0
_PERMUTATIONS: np.ndarray | None = None


def _permutations() -> np.ndarray:
    global _PERMUTATIONS
    if _PERMUTATIONS is None:
        _PERMUTATIONS = np.array(list(itertools.permutations(range(N_MODES))), dtype=np.int8)
    return _PERMUTATIONS


def _modes(A: np.ndarray, zero: float):
    """The 8 modes of one state matrix: ``(s, omega_n, zeta, shapes)`` with ``s`` the
    representative eigenvalue (Im >= 0), natural frequency, damping ratio (NaN for a
    rigid-body mode) and displacement shapes (8 x 8, one column per mode)."""
    w, V = np.linalg.eig(A)
    osc = (w.imag > zero) & (np.abs(w) > zero)
    pairs = (w.imag >= -zero) & ~osc
    s_osc, V_osc = w[osc], V[:N_DOF, osc]
    real_idx = np.flatnonzero(pairs & (np.abs(w.imag) <= zero))
    real_idx = real_idx[np.argsort(w.real[real_idx])[::-1]]
    s_list, wn, zeta, shapes = list(s_osc), list(np.abs(s_osc)), list(-s_osc.real / np.abs(s_osc)), list(V_osc.T)
    for a, b in zip(real_idx[::2], real_idx[1::2]):
        s1, s2 = w[a].real, w[b].real
        prod = s1 * s2
        omega = np.sqrt(prod) if prod > zero**2 else 0.0
        s_list.append(complex(max(s1, s2), 0.0))
        wn.append(omega)
        zeta.append(-(s1 + s2) / (2 * omega) if omega > 0 else np.nan)
        shapes.append(V[:N_DOF, a])
    if len(s_list) != N_MODES:
        raise RuntimeError(f"internal: {len(s_list)} modes from the eigenvalues, expected {N_MODES}")
    return np.array(s_list), np.array(wn), np.array(zeta), np.array(shapes).T


def _whirl_ratio(shapes: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """Mass-weighted orbit sense of each mode (+1 forward circular, -1 backward)."""
    q = shapes
    orbits = [  # (X, Y, weight): LP centre, LP disk normal, HP centre, HP disk normal
        (q[0], q[1], inertia[0]),
        (q[3], -q[2], inertia[2]),
        (q[4], q[5], inertia[4]),
        (q[7], -q[6], inertia[6]),
    ]
    num = sum(w * 2 * np.imag(X * np.conj(Y)) for X, Y, w in orbits)
    den = sum(w * (np.abs(X) ** 2 + np.abs(Y) ** 2) for X, Y, w in orbits)
    return num / np.where(den > 0, den, 1.0)


def _track(states: list[np.ndarray]) -> list[np.ndarray]:
    """Permutation of each speed's modes that follows the previous speed's: the
    assignment of largest summed MAC between mass-weighted state vectors (each mode's
    best match where those are distinct, which is then that assignment)."""
    perms = _permutations()
    rows = np.arange(N_MODES)
    order = [np.arange(N_MODES)]
    prev = states[0]
    for cur in states[1:]:
        inner = np.abs(prev.conj().T @ cur) ** 2
        norms = np.outer(np.sum(np.abs(prev) ** 2, 0), np.sum(np.abs(cur) ** 2, 0))
        mac = inner / np.where(norms > 0, norms, 1.0)
        best = np.argmax(mac, axis=1)
        if np.unique(best).size < N_MODES:  # row maxima clash: search every assignment
            best = perms[np.argmax(mac[rows, perms].sum(axis=1))].astype(int)
        order.append(best)
        prev = cur[:, best]
    return order


def _tracked_modes(A: np.ndarray, inertia: np.ndarray):
    """``(s, omega_n, zeta, shapes)`` of every speed (shapes ``(speed, dof, mode)``),
    numbered by natural frequency at the first speed and tracked by MAC."""
    zero = _ZERO * max(float(np.max(np.abs(np.linalg.eigvals(A[-1])))), 1.0)
    modes = [_modes(a, zero) for a in A]
    first = np.argsort(modes[0][1], kind="stable")
    modes[0] = tuple(m[..., first] for m in modes[0])
    root = np.sqrt(inertia)[:, None]
    states = [np.concatenate([_OMEGA_REF * root * sh, root * sh * s[None, :]]) for s, _, _, sh in modes]
    order = _track(states)
    return tuple(np.array([m[i][..., o] for m, o in zip(modes, order)]) for i in range(4))


def _check_params(params) -> Params:
    if not isinstance(params, Params):
        raise TypeError(f"params: expected Params (dualrotor_jax.default_params()), got {type(params).__name__}.")
    if params.batch_shape != ():
        raise ValueError(f"params: campbell takes one parameter set, not a batch (leaf shape {params.batch_shape}).")
    return params


@float64
def campbell(params: Params, speeds, *, bearing="static") -> xr.Dataset:
    """Campbell diagram of Eq. (1) linearised about the gravity equilibrium.

    Parameters
    ----------
    params : Params
        One parameter set. The HP rotor runs at ``lam omega1``.
    speeds : array-like (rad/s)
        LP speeds omega1: 1-D, finite, >= 0, strictly increasing.
    bearing : "open", "static" (default) or float (N/m)
        ``"open"``: no contact, the rotors decoupled; ``"static"``: the Hertz contact
        of Eq. (2) linearised at the gravity-loaded static contact state (cage angle 0;
        with no roller loaded there, as with ``g = 0``, this is the open bearing, with a
        ``UserWarning``); a number: an isotropic linear spring of that stiffness
        between the LP journal and the HP seat. See :mod:`.linearise`.

    Returns
    -------
    xarray.Dataset
        Dims ``speed`` (rad/s) and ``mode`` (0-7, numbered by natural frequency at the
        first speed and tracked by eigenvector continuity). Variables
        ``natural_frequency`` (rad/s, ``|s|``), ``damped_natural_frequency`` (rad/s,
        ``Im s``), ``damping_ratio`` (1; NaN for a rigid-body mode), ``whirl``
        ("forward" / "backward" in the LP's sense of rotation, "-" none),
        ``whirl_ratio`` (1), ``lp_fraction`` (1, the LP rotor's share of the modal
        kinetic energy) and ``bearing_energy_fraction`` (1, the bearing's share of the
        modal strain energy; 0 with the bearing open). attrs: the parameters with
        their sources, the bearing and what was linearised, ``lam`` and the
        roller-passing ratio ``Nb omega_c / omega1`` (read by :func:`critical_speeds`),
        the package version.
    """
    params = _check_params(params)
    speeds = check_campbell_speeds(speeds)
    bearing = check_bearing(bearing)
    A, info = linearise(params, speeds, bearing)
    if bearing == "static" and info["static_loaded_rollers"] == 0:
        warnings.warn(f"campbell: bearing='static': {info['bearing_note']}.", UserWarning, stacklevel=2)
    inertia = mass_matrix(params)
    s, wn, zeta, shapes = _tracked_modes(A, inertia)
    ratio = np.array([_whirl_ratio(sh, inertia) for sh in shapes])
    kinetic = inertia[None, :, None] * np.abs(shapes) ** 2
    K = -inertia[:, None] * A[0, N_DOF:, :N_DOF]  # the stiffness does not depend on speed
    strain = np.einsum("wim,ij,wjm->wm", shapes.conj(), K, shapes).real
    in_bearing = np.einsum("wim,ij,wjm->wm", shapes.conj(), info["bearing_stiffness"], shapes).real
    rigid = wn == 0
    whirl = np.where(rigid | (s.imag <= 0) | (np.abs(ratio) < 1e-9), "-", np.where(ratio > 0, "forward", "backward"))
    data = dict(
        natural_frequency=wn,
        damped_natural_frequency=s.imag,
        damping_ratio=zeta,
        whirl=whirl,
        whirl_ratio=ratio,
        lp_fraction=kinetic[:, :4].sum(1) / kinetic.sum(1),
        bearing_energy_fraction=np.where(strain > 0, in_bearing / np.where(strain > 0, strain, 1.0), 0.0),
    )
    return _dataset(params, speeds, bearing, info, data)


_VARIABLES = {
    "natural_frequency": ("rad/s", "natural frequency |s|"),
    "damped_natural_frequency": ("rad/s", "damped natural frequency Im s"),
    "damping_ratio": ("1", "damping ratio -Re s / |s|"),
    "whirl": ("-", "whirl direction (in the LP rotor's sense of rotation)"),
    "whirl_ratio": ("1", "mass-weighted whirl ratio (+1 forward circular, -1 backward circular, 0 planar)"),
    "lp_fraction": ("1", "LP rotor's share of the modal kinetic energy"),
    "bearing_energy_fraction": ("1", "bearing's share of the modal strain energy"),
}


def _dataset(params, speeds, bearing, info, data) -> xr.Dataset:
    ds = xr.Dataset(
        {k: (("speed", "mode"), v) for k, v in data.items()},
        coords={"speed": ("speed", speeds), "mode": ("mode", np.arange(N_MODES))},
    )
    for k, (units, long_name) in _VARIABLES.items():
        ds[k].attrs.update(units=units, long_name=long_name)
    ds["speed"].attrs.update(units="rad/s", long_name="LP rotor speed omega_1")
    ds["mode"].attrs.update(units="1", long_name="mode (numbered at the first speed, tracked by MAC)")
    b, o = params.bearing, params.operating
    omega_c = float(cage_speed(1.0, float(o.lam), float(b.r_i), float(b.r_o)))
    pdict = params.to_dict()
    ds.attrs.update(
        title="dualrotor-jax Campbell diagram (Eq. 1 linearised about the gravity equilibrium)",
        bearing=str(bearing),
        bearing_note=info["bearing_note"],
        static_state=json.dumps([float(v) for v in info["static_state"]]),
        lam=float(o.lam),
        roller_passing_ratio=abs(float(b.Nb) * omega_c),
        parameters=json.dumps(pdict),
        calibrated_parameters=", ".join(sorted(k for k, e in pdict.items() if str(e["source"]).startswith("calibrated"))),
        dualrotor_jax_version=__version__,
        model="Gao, Hou, Chen et al., Nonlinear Dynamics: Eqs. (1)-(2) as in docs/model.md, linearised",
    )
    for key in ("static_loaded_rollers", "static_max_penetration"):
        if key in info:
            ds.attrs[key] = info[key]
    return ds


def excitation_ratios(campbell_ds: xr.Dataset, *, roller_passing: bool = False) -> dict[str, float]:
    """``{excitation: r}``: the lines ``r omega1`` (rad/s) of the LP unbalance (1),
    the HP unbalance (``|lam|``) and, optionally, the roller passing (``Nb |omega_c|
    / omega1``) of a :func:`campbell` result."""
    out = {"1xLP": 1.0, "1xHP": abs(float(campbell_ds.attrs["lam"]))}
    if roller_passing:
        out["roller passing"] = float(campbell_ds.attrs["roller_passing_ratio"])
    return out


def critical_speeds(campbell_ds: xr.Dataset, *, roller_passing: bool = False) -> xr.Dataset:
    """Critical speeds: where a mode's natural frequency meets an excitation line.

    The lines are 1xLP (``omega1``, the LP unbalance), 1xHP (``omega2 = lam omega1``,
    the HP unbalance; ``|lam| omega1``) and, with ``roller_passing``, the roller
    passing frequency ``Nb |omega_c|``. A crossing is a sign change of
    ``natural_frequency - r omega1`` between neighbouring speeds of the diagram,
    located by linear interpolation (good to the diagram's speed step squared times
    the curvature; refine the speed grid near a crossing for more). A rigid-body mode
    (natural frequency 0) has none, nor an interval where a mode is rigid at either
    end (the trivial meeting at rest, 0 = r 0).

    Returns
    -------
    xarray.Dataset
        Dim ``critical``, one entry per crossing in order of speed: ``speed`` (rad/s,
        the LP speed omega1 at the crossing), ``frequency`` (rad/s), ``mode``,
        ``excitation`` ("1xLP", "1xHP", "roller passing"), ``whirl`` and
        ``damping_ratio`` (of the mode at the nearer diagram speed).
    """
    if not isinstance(campbell_ds, xr.Dataset) or "natural_frequency" not in campbell_ds:
        raise TypeError("critical_speeds: expected the Dataset of dualrotor_jax.campbell().")
    w = np.asarray(campbell_ds["speed"], dtype=np.float64)
    rows = []
    for name, r in excitation_ratios(campbell_ds, roller_passing=roller_passing).items():
        for m in campbell_ds["mode"].values:
            f = np.asarray(campbell_ds["natural_frequency"].sel(mode=m), dtype=np.float64)
            d = f - r * w
            for k in np.flatnonzero((d[:-1] * d[1:] <= 0) & (f[:-1] > 0) & (f[1:] > 0)):
                if d[k] == 0 and k > 0 and d[k - 1] * d[k] <= 0:
                    continue  # already found at the interval ending here
                t = d[k] / (d[k] - d[k + 1]) if d[k] != d[k + 1] else 0.0
                near = k if t <= 0.5 else k + 1
                point = campbell_ds.isel(speed=near).sel(mode=m)
                rows.append((w[k] + t * (w[k + 1] - w[k]), f[k] + t * (f[k + 1] - f[k]), int(m), name,
                             str(point["whirl"].values), float(point["damping_ratio"])))
    rows.sort(key=lambda row: row[0])
    cols = list(zip(*rows)) if rows else [[]] * 6
    out = xr.Dataset(
        {
            "speed": ("critical", np.asarray(cols[0], dtype=np.float64)),
            "frequency": ("critical", np.asarray(cols[1], dtype=np.float64)),
            "mode": ("critical", np.asarray(cols[2], dtype=np.int64)),
            "excitation": ("critical", np.asarray(cols[3], dtype=str)),
            "whirl": ("critical", np.asarray(cols[4], dtype=str)),
            "damping_ratio": ("critical", np.asarray(cols[5], dtype=np.float64)),
        }
    )
    out["speed"].attrs.update(units="rad/s", long_name="critical speed (LP speed omega_1)")
    out["frequency"].attrs.update(units="rad/s", long_name="natural frequency at the critical speed")
    out["damping_ratio"].attrs.update(units="1", long_name="damping ratio of the mode")
    out.attrs.update({k: v for k, v in campbell_ds.attrs.items()})
    out.attrs["title"] = "dualrotor-jax critical speeds"
    return out
