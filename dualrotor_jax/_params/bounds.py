"""Physical bounds of every parameter: the values a real dual-rotor bearing can have.

The rules of :mod:`~dualrotor_jax._params.spec` say what the equations accept
(a mass > 0, a roller count >= 3); these bounds say what is physically plausible,
so that a unit slip (a clearance of 1 m instead of 1 um, a mass in grams) is refused
before it runs with ``status`` ok. Each bound is inclusive, in the parameter's SI
unit, and generous: about two orders of magnitude around the paper's NU1020 bearing
and its test rig, so that every study of the paper and any engine-sized rotor passes.

A value outside its bounds is refused with the bound named, unless the parameter set
opts out explicitly (``default_params(..., allow_out_of_bounds=True)``, a study's
``[study] allow_out_of_bounds = true``); the opt-out is recorded with the parameters
(``attrs["parameters"]``) and in the study record.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError

__all__ = ["Bound", "BOUNDS", "SPEED_BOUND", "OutOfBoundsError", "check_bounds", "check_speed_bounds", "bound_text"]


@dataclass(frozen=True)
class Bound:
    """Inclusive physical bounds ``low <= value <= high`` (SI) and why."""

    low: float
    high: float
    why: str


_MASS = Bound(0.1, 1e4, "rotors of 100 g to 10 t")
_INERTIA = Bound(1e-5, 1e4, "moments of inertia of such rotors")
_SUPPORT_K = Bound(1e3, 1e11, "bearing supports")
_SUPPORT_C = Bound(0.1, 1e6, "support damping")
_LENGTH = Bound(1e-3, 10.0, "rotor lengths")
_GEOMETRY = Bound(1e-4, 2.0, "bearing dimensions; NU1020: 12-150 mm")
_UNBALANCE = Bound(0.0, 1e-3, "unbalance eccentricities; the paper: 2-5 um")
_CONDUCTIVITY_AIR = Bound(1e-3, 1.0, "gas thermal conductivity")
_VISCOSITY_GAS = Bound(1e-7, 1e-3, "gas kinematic viscosity")
_SEAT = Bound(1e-3, 10.0, "seat and shaft dimensions")

#: ``{parameter: Bound}`` for every parameter of the model (SI units).
BOUNDS: dict[str, Bound] = {
    "m1": _MASS, "m2": _MASS,
    "Jd1": _INERTIA, "Jp1": _INERTIA, "Jd2": _INERTIA, "Jp2": _INERTIA,
    "k1": _SUPPORT_K, "k2": _SUPPORT_K, "k3": _SUPPORT_K,
    "c1": _SUPPORT_C, "c2": _SUPPORT_C, "c3": _SUPPORT_C,
    "l1": _LENGTH, "l2": _LENGTH, "l3": _LENGTH, "l4": _LENGTH,
    "l5": Bound(-10.0, 10.0, "a signed offset along the shaft"),
    "g": Bound(0.0, 100.0, "0 (no gravity) to about 10 g"),
    "Kb": Bound(0.0, 1e11, "0 is the linear check without contact; Table 1: 1e8"),
    "Nb": Bound(3, 100, "rollers a bearing can hold; Table 1: 24"),
    "delta0": Bound(0.0, 1e-3, "a clearance is micrometres, not metres; Table 1: 10 um"),
    "d": _GEOMETRY, "r_i": _GEOMETRY, "r_o": _GEOMETRY, "D_m": _GEOMETRY, "D": _GEOMETRY,
    "B": _GEOMETRY, "d_r": _GEOMETRY, "a_r": _GEOMETRY,
    "lam": Bound(-10.0, 10.0, "speed ratios of dual-rotor engines; the paper: 1.1-1.25"),
    "e1": _UNBALANCE, "e2": _UNBALANCE,
    "f_l": Bound(1e-5, 1e-2, "Palmgren load coefficients; cylindrical rollers: 2e-4 to 4e-4"),
    "f_v": Bound(0.1, 50.0, "Palmgren viscosity coefficients; Table 3: 1.5-12"),
    "nu": Bound(1e-7, 1e-2, "0.1 to 10000 cSt"),
    "T_inf": Bound(-100.0, 300.0, "ambient temperatures"),
    "rho_oil": Bound(500.0, 2000.0, "lubricant density"),
    "cp_oil": Bound(500.0, 5000.0, "lubricant specific heat"),
    "k_oil": Bound(0.01, 1.0, "lubricant thermal conductivity"),
    "k_steel": Bound(1.0, 500.0, "metal thermal conductivity"),
    "alpha_steel": Bound(1e-7, 1e-3, "metal thermal diffusivity"),
    "k_air": _CONDUCTIVITY_AIR,
    "nu_air": _VISCOSITY_GAS,
    "Pr_air": Bound(0.1, 10.0, "gas Prandtl number"),
    "d_L": _SEAT, "d_H": _SEAT, "L_LP": _SEAT, "L_HP": _SEAT,
    "Fn_min": Bound(1e-6, 1e3, "a floor of the roller load"),
}


#: Bounds of an LP shaft speed omega_1 (rad/s), as of every parameter: the speeds of a
#: sweep, a study, an operating point and a refinement.
SPEED_BOUND = Bound(1.0, 1e4, "LP shaft speeds of about 10 rpm to 95 000 rpm; the paper: 400-1400 rad/s")

_OPT_OUT = ("allow_out_of_bounds=True (in a study file [study] allow_out_of_bounds = true) admits it "
            "and is recorded with the result.")


class OutOfBoundsError(InputError):
    """A parameter outside its physical bounds (without the opt-out)."""


def _suffix(unit: str) -> str:
    return "" if unit in ("-", "", "1") else f" {unit}"


def bound_text(name: str, unit: str) -> str:
    """``"0 to 0.001 m (a clearance is micrometres, ...)"``: a bound for messages and docs."""
    b = BOUNDS[name]
    return f"{b.low:g} to {b.high:g}{_suffix(unit)} ({b.why})"


def check_bounds(group_name: str, name: str, value, unit: str, description: str) -> None:
    """Refuse ``value`` (a number or a batch's array) outside the bounds of ``name``,
    naming the parameter, the value, the bound and the opt-out."""
    b = BOUNDS[name]
    a = np.asarray(value, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        bad = ~((a >= b.low) & (a <= b.high))
    if np.any(bad):
        shown = float(a[bad].ravel()[0] if a.ndim else a)
        raise OutOfBoundsError(
            f"{group_name}.{name} ({description}) = {shown:.15g}{_suffix(unit)}: outside the physical "
            f"bounds {bound_text(name, unit)}; {_OPT_OUT}"
        )


def check_speed_bounds(speeds, what: str = "speeds") -> None:
    """Refuse LP speeds (rad/s) outside :data:`SPEED_BOUND`, naming the first one,
    the bound and the opt-out."""
    b = SPEED_BOUND
    a = np.asarray(speeds, dtype=np.float64)
    bad = ~((a >= b.low) & (a <= b.high))
    if np.any(bad):
        raise OutOfBoundsError(
            f"{what}: LP speed {float(a[bad].ravel()[0]):.15g} rad/s is outside the physical bounds "
            f"{b.low:g} to {b.high:g} rad/s ({b.why}); {_OPT_OUT}"
        )
