"""Physical names of the resonance regions: A, the loop the HP unbalance drives
through the contact mode, and B, the loop the LP unbalance drives (the paper's
Figs. 4, 9; docs/model.md section 8).

Both loops are resonances of one mode, the *contact mode* (at the defaults the HP
rotor pivoting about its support k3 against the bearing, forward whirl), reached by
two excitation lines of the Campbell diagram: ``omega2 = lam omega1`` (HP unbalance
e2) meets it at the critical speed ``omega_A*``, ``omega1`` (LP unbalance e1) at
``omega_B* > omega_A*`` (``|lam| > 1``). Of the modes each line meets, whirling in
the excitation's sense, the contact mode is the one whose resonance drives the
bearing hardest: the largest relative displacement at the bearing in the linearised
unbalance response (:func:`bearing_response`). A loop is named after the critical
speed it lies nearer to, in ratio: "A" where its centre ``sqrt(differ_lo
differ_hi)`` lies below the boundary ``sqrt(omega_A* omega_B*)``, else "B". A grid
point with one loop names that loop so; the other region is NaN there, never filled
by relabelling.

The contact in motion has no stiffness at the static state (Hertz 10/9 with
clearance), so the critical speeds are those of :func:`.campbell.campbell` with the
bearing as the isotropic spring that Eq. (2), averaged over the cage angle, presents
to a circular whirl of radius ``1.5 delta0`` (a penetration of half the clearance
``delta0``): its secant stiffness (:func:`whirl_contact_stiffness`; 3.29e7 N/m at the
defaults, for a whirl carrying about 500 N, the loops' dynamic load). With it the
contact mode's critical speeds fall on the reference run's loops (685 and 876 rad/s
against loops at 670-690 and 840-890 rad/s; lam = 1.1: 748 / 851 against about 750 /
830-910; lam = 1.25: 658 / 888 against 640-660 / 830-910; docs/model.md section 9). The
names depend on the stiffness only through the boundary: 775 rad/s at the defaults,
between the highest A loop (about 715 rad/s, delta0 = 5 um) and the lowest B loop
(about 830 rad/s) of the reference variants; it moves from 709 to 823 rad/s for
penetrations from delta0/5 to 2 delta0 (1.1e7 to 1.0e8 N/m).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import xarray as xr

from .._params.batch import take_members
from .._params.groups import BearingParams, OperatingParams, Params, RotorParams
from .._params.spec import group_meta
from .._physics.rotor import N_DOF
from .._results.members import grid_params
from .campbell import campbell, critical_speeds
from .linearise import bearing_geometry, linearise, mass_matrix

__all__ = ["whirl_contact_stiffness", "bearing_response", "contact_critical_speeds", "region_boundaries", "assign_regions", "name_regions", "REGION_VARIABLES"]

REGIONS = ("A", "B")
#: Penetration of the reference whirl, as a fraction of delta0 (see the module docstring).
PENETRATION = 0.5
_DYNAMIC_NAMES = tuple(n for cls in (RotorParams, BearingParams, OperatingParams) for n in group_meta(cls))
_GAUSS = np.polynomial.legendre.leggauss(64)


def whirl_contact_stiffness(Kb: float, Nb: float, delta0: float, penetration: float) -> float:
    """Secant stiffness ``F(R) / R`` (N/m) of the bearing of Eq. (2), averaged over the
    cage angle, for a circular whirl of radius ``R = delta0 + penetration`` (m):
    ``F(R) = Kb Nb / (2 pi) int_{|a| < a0} (R cos a - delta0)^(10/9) cos a da``, with
    ``cos a0 = delta0 / R`` (the loaded arc). 0 where ``R = 0``."""
    R = delta0 + penetration
    if R <= 0 or penetration <= 0:
        return 0.0
    a0 = math.acos(delta0 / R)
    x, w = _GAUSS
    a = a0 * x
    d = np.maximum(R * np.cos(a) - delta0, 0.0)
    F = Kb * Nb / (2 * np.pi) * a0 * np.sum(w * d ** (10.0 / 9.0) * np.cos(a))
    return float(F / R)


@dataclass(frozen=True)
class _Dynamics:
    """A parameter set, compared and hashed by what the critical speeds depend on:
    the dynamic parameters but the unbalances (which scale the forcing, not the
    modes)."""

    key: tuple
    params: Params = field(compare=False, hash=False)

    @classmethod
    def of(cls, params: Params) -> _Dynamics:
        key = tuple((n, float(params.get(n))) for n in _DYNAMIC_NAMES if n not in ("e1", "e2"))
        return cls(key, params)


@lru_cache(maxsize=256)
def _critical_pair(dynamics: _Dynamics, top_speed: float) -> tuple[float, float, float]:
    params = dynamics.params
    b = params.bearing
    k = whirl_contact_stiffness(float(b.Kb), float(b.Nb), float(b.delta0), PENETRATION * float(b.delta0))
    if k <= 0:
        return math.nan, math.nan, k
    return (*contact_critical_speeds(params, np.linspace(0.0, top_speed, 97), k), k)


#: Candidate crossings evaluated per call (padded: one compiled shape).
_SLOTS = 16


def bearing_response(params, speeds, stiffness: float, line: str) -> np.ndarray:
    """Relative displacement amplitude at the bearing per metre of eccentricity (m/m),
    ``sqrt(|X|^2 + |Y|^2)``, of the linearised steady unbalance response
    (:func:`.linearise.linearise`, the bearing an isotropic spring of ``stiffness``
    N/m) to the HP unbalance (``line="1xHP"``: ``m2 omega2^2`` on the HP disk at
    ``omega2 = lam omega1``) or the LP unbalance (``"1xLP"``: ``m1 omega1^2`` at
    ``omega1``), at each LP speed of ``speeds``."""
    w = np.asarray(speeds, dtype=np.float64)
    pad = np.concatenate([w, np.full((-w.size) % _SLOTS, w[-1] if w.size else 1.0)])
    A, _ = linearise(params, pad, stiffness)
    r = params.rotor
    ratio, mass, dof = (float(params.operating.lam), float(r.m2), 4) if line == "1xHP" else (1.0, float(r.m1), 0)
    inertia = mass_matrix(params)
    G = bearing_geometry(params)
    out = []
    for a, omega in zip(A, pad * ratio):
        f = np.zeros(2 * N_DOF, dtype=complex)
        f[N_DOF + dof : N_DOF + dof + 2] = mass * omega**2 * np.array([1.0, -1.0j]) / inertia[dof]
        y = np.linalg.solve(1j * omega * np.eye(2 * N_DOF) - a, f)
        out.append(np.linalg.norm(G @ y[:N_DOF]))
    return np.asarray(out[: w.size])


def contact_critical_speeds(params, speeds, stiffness: float) -> tuple[float, float]:
    """``(omega_A*, omega_B*)`` (rad/s): the critical speeds of the contact mode on the
    1xHP and the 1xLP lines. Of the crossings of a line (:func:`.campbell.critical_speeds`
    of the diagram over ``speeds`` with the bearing a spring of ``stiffness``) by a mode
    that whirls in the excitation's sense (forward for the LP unbalance; for the HP
    unbalance forward where ``lam > 0``, backward where ``lam < -1``), the one at which
    that unbalance drives the bearing hardest (:func:`bearing_response`). NaN where no
    such crossing lies in the speed range."""
    crit = critical_speeds(campbell(params, speeds, bearing=stiffness))
    lam = float(params.operating.lam)
    out = []
    for line, sense in (("1xHP", "forward" if lam > 0 else "backward"), ("1xLP", "forward")):
        pick = (crit["excitation"].values == line) & (crit["whirl"].values == sense)
        candidates = crit["speed"].values[pick]
        if candidates.size == 0:
            out.append(math.nan)
            continue
        response = np.concatenate([bearing_response(params, candidates[i : i + _SLOTS], stiffness, line)
                                   for i in range(0, candidates.size, _SLOTS)])
        out.append(float(candidates[int(np.argmax(response))]))
    return out[0], out[1]


def region_boundaries(ds: xr.Dataset, grid_dims: tuple, grid_shape: tuple, speeds: np.ndarray) -> dict:
    """Per grid point, from the parameter sets of the result
    (:func:`~dualrotor_jax._results.members.grid_params`): ``critical_speed`` (shape
    ``grid + (2,)``: omega_A*, omega_B*, rad/s), ``region_boundary`` (rad/s) and
    ``contact_stiffness`` (N/m). Each distinct dynamic parameter set is analysed once."""
    points = grid_params(ds, grid_dims)
    top = 2.0 * float(np.max(speeds))
    crit = np.full(grid_shape + (2,), np.nan)
    stiffness = np.full(grid_shape, np.nan)
    for i, idx in enumerate(np.ndindex(*grid_shape)):
        a, b, k = _critical_pair(_Dynamics.of(take_members(points, i)), top)
        crit[idx] = (a, b)
        stiffness[idx] = k
    boundary = np.sqrt(crit[..., 0] * crit[..., 1])
    return {"critical_speed": crit, "region_boundary": boundary, "contact_stiffness": stiffness}


def _total_jump(row: dict) -> float:
    return sum(0.0 if math.isnan(row[k]) else row[k] for k in ("jump_up", "jump_down"))


def assign_regions(rows: list[dict], boundary: float) -> tuple[list[dict | None], int]:
    """``([row of A or None, row of B or None], dropped)``: each loop named after the
    side of ``boundary`` (rad/s) its centre ``sqrt(differ_lo differ_hi)`` lies on;
    where two loops share a side, the one with the larger total jump is kept and the
    other counted in ``dropped``. No loop is named where the boundary is NaN."""
    named: list[dict | None] = [None, None]
    if math.isnan(boundary):
        return named, len(rows)
    dropped = 0
    for row in rows:
        side = 0 if math.sqrt(row["differ_lo"] * row["differ_hi"]) < boundary else 1
        if named[side] is not None:
            dropped += 1
            if _total_jump(row) <= _total_jump(named[side]):
                continue
        named[side] = row
    return named, dropped


#: The variables :func:`name_regions` adds to a jumps result: ``{name: (units, long_name)}``.
REGION_VARIABLES = {
    "critical_speed": ("rad/s", "critical speed of the contact mode: 1xHP line (A), 1xLP line (B)"),
    "region_boundary": ("rad/s", "A/B boundary sqrt(omega_A* omega_B*) of the critical speeds"),
    "contact_stiffness": ("N/m", "isotropic bearing stiffness of the critical speeds (whirl secant, Eq. 2)"),
}


def name_regions(found: dict, keys: list[str], ds: xr.Dataset, grid_dims: tuple, grid_shape: tuple,
                 speeds: np.ndarray, name: str):
    """``find_jumps``'s step 7 with physical names: ``found`` maps each grid index to
    its loops (dicts of ``keys``); returns ``(out, extra)``, the arrays of ``keys``
    with a region axis (A, B) and the :data:`REGION_VARIABLES`."""
    extra = region_boundaries(ds, grid_dims, grid_shape, speeds)
    out = {k: np.full(grid_shape + (2,), np.nan) for k in keys}
    dropped = unbounded = 0
    for idx, rows in found.items():
        named, n_dropped = assign_regions(rows, float(extra["region_boundary"][idx]))
        if rows and math.isnan(extra["region_boundary"][idx]):
            unbounded += 1
        else:
            dropped += n_dropped
        for j, row in enumerate(named):
            for k, v in (row or {}).items():
                out[k][idx + (j,)] = v
    _warn_unnamed(name, dropped, unbounded)
    return out, extra


def _warn_unnamed(name: str, n_dropped: int, n_unbounded: int) -> None:
    """The ``UserWarning`` of loops :func:`assign_regions` could not name."""
    if n_dropped:
        warnings.warn(
            f"find_jumps: {n_dropped} loop(s) of {name!r} shared a side of the A/B boundary with a "
            "larger loop and were dropped (n_regions still counts them).",
            UserWarning,
            stacklevel=4,
        )
    if n_unbounded:
        warnings.warn(
            f"find_jumps: at {n_unbounded} grid point(s) the contact mode's critical speeds lie outside "
            "the diagram (or the clearance is zero): their loops are not named.",
            UserWarning,
            stacklevel=4,
        )
