"""Thermal resistances of the bearing's heat network, Eqs. (9)-(15) (K/W).

Nine resistances join the six nodes of Eq. (7):

- ``R_ri``, ``R_ro``: contact conduction roller-inner race and roller-outer race,
  Eqs. (9)-(10): a moving rectangular heat source (Hertz line contact) at high
  Peclet number, ``n_b`` stressed rollers in parallel;
- ``R_i``, ``R_o``: conduction race to rotor seat through a hollow cylinder, Eq. (11);
- ``R_Lr``: lubricant-rollers convection, Fand's cylinder-in-crossflow correlation (13);
- ``R_Li``, ``R_Lo``: lubricant-races convection, Gazley's rotating-annulus
  correlation (14);
- ``R_LP``, ``R_HP``: rotor seats to ambient air, Eq. (15);

each convection resistance through Eq. (12), ``R = L / (A k Nu)``.

Every **[choice]** of docs/model.md section 6 is a field of :class:`ThermalOptions` with
docs/model.md's default. Every correlation reports, per point, whether it was used outside
its validity range (:class:`ValidityFlags`); the ranges, and where each comes from,
are documented on :class:`ThermalOptions`. Inputs are SI; the paper's mm-based Hertz
formula is converted here. Pure :mod:`jax.numpy`, broadcasting over any batch shape.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax.numpy as jnp

__all__ = [
    "ThermalOptions",
    "ThermalResistances",
    "ValidityFlags",
    "lubricant_relative_speed",
    "hertz_half_width",
    "contact_resistance_one",
    "contact_resistances",
    "race_seat_resistances",
    "convection_resistance",
    "oil_prandtl",
    "fand_nusselt",
    "gazley_nusselt",
    "seat_nusselt",
    "thermal_resistances",
]

#: Hertz half-width constant of a steel-steel line contact (paper, after Harris):
#: ``b = 3.35e-3 sqrt(F_n / (a_r sum_rho))`` mm with ``F_n`` in N. ``a_r sum_rho`` is
#: dimensionless, so in metres the constant is 3.35e-6 m N^(-1/2).
_HERTZ_B_M = 3.35e-3 * 1e-3

#: Breakpoints of the piecewise correlations (the published values).
GAZLEY_TA_LAMINAR = 41.0
GAZLEY_TA_TURBULENT = 100.0
SEAT_RE_1 = 7300.0
SEAT_RE_2 = 9600.0


class ThermalOptions(eqx.Module):
    """Modelling choices of Eqs. (9)-(15) and the correlations' validity ranges.

    Defaults are docs/model.md's **[choice]** items. All fields are static Python values.

    Attributes
    ----------
    fand_pr_exponent : float (-)
        Exponent of Pr in Fand's correlation (13). **[choice]** 0.3, Fand's original;
        the paper prints Pr (exponent 1).
    gazley_length_factor : float (-)
        Characteristic length of Gazley's correlation (14) in units of the race gap
        ``delta_io = r_o - r_i``. **[choice]** 2 (the hydraulic diameter of the
        annulus, which makes the laminar ``Nu = 2`` pure conduction across the gap).
    seat_reynolds_factor : float (-)
        Eq. (15) uses ``Re = factor |omega| d^2 / nu_air``. **[choice]** 1/2, i.e. the
        seat's surface speed ``|omega| d / 2`` times the diameter ``d`` over
        ``nu_air``.
    contact_pe_min : float (-)
        Lower end of the validity of the contact resistance (9): ``R = 1.13 / (k
        sqrt(A Pe*))`` is the high-Peclet-number asymptote of the moving heat source
        (paper ref. 31). Flagged where ``Pe* < contact_pe_min`` or where the contact
        is not a slender rectangle (``eps_m = b / (a_r/2) > 1``). **[choice]** 10,
        the conventional lower bound of the high-Peclet regime (the paper states no
        bound).
    fand_re_range : (float, float) (-)
        Fand (13) is flagged outside ``lo < Re < hi``. Default ``(0.1, 1e5)``: the
        range of Fand's experiments as the paper states it (section 3.3(2a)).
    gazley_ta_range : (float, float) (-)
        Gazley (14) is flagged outside ``lo <= Ta < hi``. Default ``(0, inf)``: the
        paper prints branches covering every Ta >= 0 and no upper limit, and its
        source (Gazley 1958, via the paper's ref. 21) is not available to this
        project; give a finite ``hi`` to flag extrapolation.
    seat_re_range : (float, float) (-)
        Eq. (15) is flagged outside ``lo <= Re < hi``. Default ``(0, inf)``: the
        paper prints branches covering every Re >= 0 and no upper limit (source: its
        ref. 34, not available to this project); give a finite ``hi`` to flag
        extrapolation (at the defaults the seats run at Re ~ 1e5-1e6, far above the
        last breakpoint 9600).
    """

    fand_pr_exponent: float = eqx.field(default=0.3, static=True)
    gazley_length_factor: float = eqx.field(default=2.0, static=True)
    seat_reynolds_factor: float = eqx.field(default=0.5, static=True)
    contact_pe_min: float = eqx.field(default=10.0, static=True)
    fand_re_range: tuple = eqx.field(default=(0.1, 1e5), static=True)
    gazley_ta_range: tuple = eqx.field(default=(0.0, math.inf), static=True)
    seat_re_range: tuple = eqx.field(default=(0.0, math.inf), static=True)

    def __check_init__(self):
        for name in ("fand_re_range", "gazley_ta_range", "seat_re_range"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"ThermalOptions.{name} = {(lo, hi)}: need lo < hi.")
        if not self.gazley_length_factor > 0 or not self.seat_reynolds_factor > 0:
            raise ValueError("ThermalOptions: length and Reynolds factors must be > 0.")


class ThermalResistances(eqx.Module):
    """The nine resistances of Eq. (7) (K/W); see the module docstring."""

    R_ri: jnp.ndarray
    R_ro: jnp.ndarray
    R_i: jnp.ndarray
    R_o: jnp.ndarray
    R_Lr: jnp.ndarray
    R_Li: jnp.ndarray
    R_Lo: jnp.ndarray
    R_LP: jnp.ndarray
    R_HP: jnp.ndarray


class ValidityFlags(eqx.Module):
    """Per point, True where a correlation was used outside its validity range
    (ranges on :class:`ThermalOptions`)."""

    contact_inner: jnp.ndarray
    contact_outer: jnp.ndarray
    fand: jnp.ndarray
    gazley_inner: jnp.ndarray
    gazley_outer: jnp.ndarray
    seat_lp: jnp.ndarray
    seat_hp: jnp.ndarray


def lubricant_relative_speed(omega_1, omega_2, r_i, r_o):
    """Surface speed of races and rollers relative to the lubricant (m/s).

    **[choice]** (docs/model.md section 6): the lubricant moves with the cage, ``omega_c =
    (omega_1 r_i + omega_2 r_o) / (r_i + r_o)``, so the inner race slides past it at
    ``|omega_1 - omega_c| r_i = |omega_2 - omega_1| r_i r_o / (r_i + r_o)``; the outer
    race and, under pure rolling, the roller surfaces move at the same speed.

    Hand value (defaults, 675 rad/s, lam = 1.2): 135 * 0.0565 * 0.0685 / 0.125 =
    4.1799 m/s.

    >>> round(float(lubricant_relative_speed(675.0, 810.0, 0.0565, 0.0685)), 4)
    4.1799
    """
    return jnp.abs(omega_2 - omega_1) * r_i * r_o / (r_i + r_o)


def hertz_half_width(F_n, a_r, curvature_sum):
    """Half-width ``b`` of a steel-steel Hertz line contact (m), Eq. (9) text.

    ``b = 3.35e-3 sqrt(F_n / (a_r sum_rho))`` mm (F_n in N, a_r in mm, sum_rho in
    1/mm); ``a_r sum_rho`` is dimensionless, so SI inputs (N, m, 1/m) give ``b`` in m
    with the constant 3.35e-6.

    Parameters
    ----------
    F_n : float (N)
        Normal load of one roller.
    a_r : float (m)
        Roller length.
    curvature_sum : float (1/m)
        ``2/d_r + 1/r_i`` (inner) or ``2/d_r - 1/r_o`` (outer).

    Hand value: F_n = 50 N, a_r = 14 mm, sum_rho_i = 2/12 + 1/56.5 = 0.184366 1/mm:
    b = 3.35e-3 sqrt(50 / 2.581121) mm = 0.0147444 mm.

    >>> round(float(hertz_half_width(50.0, 0.014, 2 / 0.012 + 1 / 0.0565)) * 1e6, 4)
    14.7444
    """
    return _HERTZ_B_M * jnp.sqrt(F_n / (a_r * curvature_sum))


def contact_resistance_one(F_n, surface_speed, a_r, curvature_sum, k_steel, alpha_steel):
    """Contact resistance of one roller on one race, Eq. (9) (K/W).

    ``A = 2 a_r b`` (rectangle), aspect ratio ``eps_m = b / (a_r/2)``, characteristic
    length ``sqrt(A)`` (paper Table 4), ``Pe* = sqrt(eps_m) V sqrt(A) / alpha`` and
    ``R_one = 1.13 / (k sqrt(A Pe*))``.

    Parameters
    ----------
    F_n : float (N)
        Normal load of the roller.
    surface_speed : float (m/s)
        ``|omega_1| r_i`` (inner race) or ``|omega_2| r_o`` (outer race).
    a_r : float (m)
        Roller length.
    curvature_sum : float (1/m)
        See :func:`hertz_half_width`.
    k_steel : float (W/(m K))
    alpha_steel : float (m^2/s)

    Returns
    -------
    (R_one (K/W), Pe_star (-), eps_m (-))

    Hand value (defaults, inner race, F_n = 50 N, 675 rad/s): b = 14.7444 um,
    A = 4.12842e-7 m^2, eps_m = 2.10634e-3, V = 38.1375 m/s, Pe* = 94.506,
    R_one = 1.13 / (42.6 sqrt(3.90162e-5)) = 4.2467 K/W.

    >>> R, pe, eps = contact_resistance_one(
    ...     50.0, 675.0 * 0.0565, 0.014, 2 / 0.012 + 1 / 0.0565, 42.6, 1.19e-5)
    >>> round(float(R), 4), round(float(pe), 3)
    (4.2467, 94.506)
    """
    b = hertz_half_width(F_n, a_r, curvature_sum)
    A = 2.0 * a_r * b
    eps_m = b / (0.5 * a_r)
    pe_star = jnp.sqrt(eps_m) * surface_speed * jnp.sqrt(A) / alpha_steel
    R_one = 1.13 / (k_steel * jnp.sqrt(A * pe_star))
    return R_one, pe_star, eps_m


def contact_resistances(
    F_b, n_b, omega_1, omega_2, *, r_i, r_o, d_r, a_r, k_steel, alpha_steel, Fn_min, pe_min=10.0
):
    """Roller-race contact resistances ``R_ri``, ``R_ro`` (K/W), Eqs. (9)-(10).

    **[choice]** (docs/model.md section 6): the per-roller load is ``F_n = F_b / n_b``
    with ``n_b`` floored at 1, and ``F_n`` floored at ``Fn_min`` (keeps the
    resistance finite at zero dynamic load); ``n_b`` rollers conduct in parallel,
    ``R = R_one / n_b``.

    Parameters
    ----------
    F_b : float (N)
        Dynamic load (Eq. 3).
    n_b : float (-)
        Stressed roller number (time mean, may be fractional).
    omega_1, omega_2 : float (rad/s)
        LP (inner race) and HP (outer race) speeds.
    r_i, r_o, d_r, a_r : float (m)
        Race radii, roller diameter and length.
    k_steel : float (W/(m K)); alpha_steel : float (m^2/s)
    Fn_min : float (N)
    pe_min : float (-)
        Validity limit, see :class:`ThermalOptions`.

    Returns
    -------
    (R_ri, R_ro, flag_inner, flag_outer)
    """
    n_eff = jnp.maximum(n_b, 1.0)
    F_n = jnp.maximum(F_b / n_eff, Fn_min)
    R_one_i, pe_i, eps_i = contact_resistance_one(
        F_n, jnp.abs(omega_1) * r_i, a_r, 2.0 / d_r + 1.0 / r_i, k_steel, alpha_steel
    )
    R_one_o, pe_o, eps_o = contact_resistance_one(
        F_n, jnp.abs(omega_2) * r_o, a_r, 2.0 / d_r - 1.0 / r_o, k_steel, alpha_steel
    )
    flag_i = (pe_i < pe_min) | (eps_i > 1.0)
    flag_o = (pe_o < pe_min) | (eps_o > 1.0)
    return R_one_i / n_eff, R_one_o / n_eff, flag_i, flag_o


def race_seat_resistances(*, r_i, r_o, d_L, d_H, k_steel, B):
    """Conduction race to rotor seat through hollow cylinders, Eq. (11) (K/W).

    ``R_i = ln(2 r_i / d_L) / (2 pi k B)``, ``R_o = ln(d_H / (2 r_o)) / (2 pi k B)``.
    Exact for radial conduction; no validity range.

    Hand values (defaults): ln(0.113/0.08) / (2 pi 42.6 0.024) = 0.053762 K/W and
    ln(0.18/0.137) / 6.423929 = 0.042494 K/W.

    >>> R_i, R_o = race_seat_resistances(
    ...     r_i=0.0565, r_o=0.0685, d_L=0.08, d_H=0.18, k_steel=42.6, B=0.024)
    >>> round(float(R_i), 6), round(float(R_o), 6)
    (0.053762, 0.042494)
    """
    denom = 2.0 * jnp.pi * k_steel * B
    return jnp.log(2.0 * r_i / d_L) / denom, jnp.log(d_H / (2.0 * r_o)) / denom


def convection_resistance(Nu, L, A, k):
    """Convection resistance ``R = L / (A k Nu)``, Eq. (12) (K/W).

    ``Nu`` (-), characteristic length ``L`` (m), wetted area ``A`` (m^2), fluid
    conductivity ``k`` (W/(m K)).

    >>> round(float(convection_resistance(2.0, 0.024, 8.5e-3, 0.13)), 4)
    10.8597
    """
    return L / (A * k * Nu)


def oil_prandtl(nu, rho, cp, k):
    """Prandtl number of the oil, ``Pr = nu rho c_p / k`` (-).

    Hand value (defaults): 5e-6 * 870 * 1900 / 0.13 = 63.5769.

    >>> round(float(oil_prandtl(5e-6, 870.0, 1900.0, 0.13)), 4)
    63.5769
    """
    return nu * rho * cp / k


def fand_nusselt(Re, Pr, *, pr_exponent=0.3, re_range=(0.1, 1e5)):
    """Fand's cylinder-in-crossflow correlation, Eq. (13).

    ``Nu = (0.35 + 0.34 Re^0.5 + 0.15 Re^0.58) Pr^pr_exponent``; **[choice]**
    ``pr_exponent = 0.3`` (Fand's original; the paper prints Pr). Valid for
    ``0.1 < Re < 1e5`` (paper section 3.3(2a), after Fand 1965).

    Returns ``(Nu, out_of_range)``. Hand value: Re = 1e4, Pr = 1:
    0.35 + 0.34 * 100 + 0.15 * 1e4^0.58 = 34.35 + 0.15 * 208.9296 = 65.6894.

    >>> Nu, bad = fand_nusselt(1e4, 1.0)
    >>> round(float(Nu), 4), bool(bad)
    (65.6894, False)
    """
    Re = jnp.asarray(Re)
    Re_pos = jnp.maximum(Re, 0.0)
    Nu = (0.35 + 0.34 * Re_pos**0.5 + 0.15 * Re_pos**0.58) * Pr**pr_exponent
    lo, hi = re_range
    return Nu, ~((Re > lo) & (Re < hi))


def gazley_nusselt(Ta, Pr, *, ta_range=(0.0, math.inf)):
    """Gazley's correlation for the annulus between rotating cylinders, Eq. (14).

    ``Nu = 2`` (Ta < 41), ``0.167 Ta^0.69 Pr^0.4`` (41 <= Ta < 100),
    ``0.401 Ta^0.5 Pr^0.4`` (Ta >= 100), with ``Ta = Re sqrt(delta_io / r)``.
    The laminar branch lacks the Pr factor, so at Ta = 41 the correlation jumps from
    2 to ``2.1654 Pr^0.4`` (8.3 % at Pr = 1); at Ta = 100 the two turbulent
    branches meet to 0.09 % (4.0061 vs 4.01, times Pr^0.4).

    Returns ``(Nu, out_of_range)`` (range on :class:`ThermalOptions`). Hand value:
    Ta = 400, Pr = 1: 0.401 * 20 = 8.02.

    >>> Nu, bad = gazley_nusselt(400.0, 1.0)
    >>> round(float(Nu), 6), bool(bad)
    (8.02, False)
    """
    Ta = jnp.asarray(Ta)
    Ta_pos = jnp.maximum(Ta, 0.0)
    pr = Pr**0.4
    Nu = jnp.where(
        Ta < GAZLEY_TA_LAMINAR,
        2.0,
        jnp.where(Ta < GAZLEY_TA_TURBULENT, 0.167 * Ta_pos**0.69 * pr, 0.401 * Ta_pos**0.5 * pr),
    )
    lo, hi = ta_range
    return Nu, ~((Ta >= lo) & (Ta < hi))


def seat_nusselt(Re, *, re_range=(0.0, math.inf)):
    """Rotating rotor seat to ambient air, Eq. (15).

    ``Nu = 0.00308 Re + 4.432`` (Re < 7300), ``Re^0.37`` (7300 <= Re < 9600),
    ``30.5 Re^-0.0042`` (Re >= 9600). The published coefficients jump by 0.13 % at
    Re = 7300 (26.916 vs 26.881) and by 1.3 % at Re = 9600 (29.75 vs 29.35).

    Returns ``(Nu, out_of_range)`` (range on :class:`ThermalOptions`). Hand value:
    Re = 1e5: 30.5 * 1e5^-0.0042 = 30.5 * 0.952796 = 29.0603.

    >>> Nu, bad = seat_nusselt(1e5)
    >>> round(float(Nu), 4), bool(bad)
    (29.0603, False)
    """
    Re = jnp.asarray(Re)
    Re_pos = jnp.maximum(Re, 1e-300)
    Nu = jnp.where(
        Re < SEAT_RE_1,
        0.00308 * Re_pos + 4.432,
        jnp.where(Re < SEAT_RE_2, Re_pos**0.37, 30.5 * Re_pos**-0.0042),
    )
    lo, hi = re_range
    return Nu, ~((Re >= lo) & (Re < hi))


def thermal_resistances(
    F_b, n_b, omega_1, omega_2, bearing, thermal, options: ThermalOptions | None = None, *, V_rel=None
) -> tuple[ThermalResistances, ValidityFlags]:
    """All nine resistances of Eq. (7), Eqs. (9)-(15), and their validity flags.

    Parameters
    ----------
    F_b : float (N)
        Dynamic load (Eq. 3).
    n_b : float (-)
        Stressed roller number.
    omega_1, omega_2 : float (rad/s)
        LP and HP speeds.
    bearing : BearingParams (or any object with ``Nb``, ``r_i``, ``r_o``, ``B``,
        ``d_r``, ``a_r``, SI)
    thermal : ThermalParams (or any object with its fields, SI)
    options : ThermalOptions, optional
        The modelling choices and validity ranges (default: docs/model.md's).
    V_rel : float (m/s), optional
        Surface speed relative to the lubricant; default
        :func:`lubricant_relative_speed` (a **[choice]**).

    Every array broadcasts against every other (any batch shape).

    Returns
    -------
    (ThermalResistances, ValidityFlags)
    """
    o = ThermalOptions() if options is None else options
    b, t = bearing, thermal
    if V_rel is None:
        V_rel = lubricant_relative_speed(omega_1, omega_2, b.r_i, b.r_o)

    R_ri, R_ro, flag_ci, flag_co = contact_resistances(
        F_b, n_b, omega_1, omega_2,
        r_i=b.r_i, r_o=b.r_o, d_r=b.d_r, a_r=b.a_r,
        k_steel=t.k_steel, alpha_steel=t.alpha_steel, Fn_min=t.Fn_min, pe_min=o.contact_pe_min,
    )
    R_i, R_o = race_seat_resistances(r_i=b.r_i, r_o=b.r_o, d_L=t.d_L, d_H=t.d_H, k_steel=t.k_steel, B=b.B)

    Pr = oil_prandtl(t.nu, t.rho_oil, t.cp_oil, t.k_oil)
    # Lubricant-rollers (13): all Nb rollers are wetted, stressed or not.
    Re_r = V_rel * b.d_r / t.nu
    Nu_r, flag_f = fand_nusselt(Re_r, Pr, pr_exponent=o.fand_pr_exponent, re_range=o.fand_re_range)
    R_Lr = convection_resistance(Nu_r, b.d_r, b.Nb * jnp.pi * b.d_r * b.a_r, t.k_oil)

    # Lubricant-races (14).
    gap = b.r_o - b.r_i
    Re_g = V_rel * gap / t.nu
    L_g = o.gazley_length_factor * gap
    Nu_i, flag_gi = gazley_nusselt(Re_g * jnp.sqrt(gap / b.r_i), Pr, ta_range=o.gazley_ta_range)
    Nu_o, flag_go = gazley_nusselt(Re_g * jnp.sqrt(gap / b.r_o), Pr, ta_range=o.gazley_ta_range)
    R_Li = convection_resistance(Nu_i, L_g, 2.0 * jnp.pi * b.r_i * b.B, t.k_oil)
    R_Lo = convection_resistance(Nu_o, L_g, 2.0 * jnp.pi * b.r_o * b.B, t.k_oil)

    # Seats to ambient air (15): the LP seat turns with omega_1, the HP with omega_2.
    Re_lp = o.seat_reynolds_factor * jnp.abs(omega_1) * t.d_L**2 / t.nu_air
    Re_hp = o.seat_reynolds_factor * jnp.abs(omega_2) * t.d_H**2 / t.nu_air
    Nu_lp, flag_lp = seat_nusselt(Re_lp, re_range=o.seat_re_range)
    Nu_hp, flag_hp = seat_nusselt(Re_hp, re_range=o.seat_re_range)
    R_LP = convection_resistance(Nu_lp, t.d_L, jnp.pi * t.d_L * t.L_LP, t.k_air)
    R_HP = convection_resistance(Nu_hp, t.d_H, jnp.pi * t.d_H * t.L_HP, t.k_air)

    R = ThermalResistances(
        R_ri=R_ri, R_ro=R_ro, R_i=R_i, R_o=R_o, R_Lr=R_Lr, R_Li=R_Li, R_Lo=R_Lo, R_LP=R_LP, R_HP=R_HP
    )
    flags = ValidityFlags(
        contact_inner=flag_ci, contact_outer=flag_co, fand=flag_f,
        gazley_inner=flag_gi, gazley_outer=flag_go, seat_lp=flag_lp, seat_hp=flag_hp,
    )
    return R, flags
