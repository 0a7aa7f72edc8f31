"""Parameter groups of the dual-rotor model, as the physics groups them.

``RotorParams`` (Eq. 1), ``BearingParams`` (Eq. 2 and Table 1), ``OperatingParams``
(speed ratio and unbalances, section 4.1) and ``ThermalParams`` (Eqs. 4-15) are
immutable :class:`equinox.Module` pytrees; :class:`Params` holds one of each.
Defaults come from the package's ``parameters.json``; the rotor values of Eq. (1) are
**calibrated** (the paper prints them only in its unavailable references) and are
labelled so wherever they appear.

Use :func:`default_params` to get the default set with overrides by field name or by
the paper's symbol (``lam``/``lambda``, ``delta0``/``delta_0``, ``Kb``/``K_b``, ...);
string values carry units (``"3 um"``, ``"5 cSt"``, ``"30 degC"``).
"""

from __future__ import annotations

import dataclasses
import difflib
from typing import TYPE_CHECKING, Any

import equinox as eqx
import jax
import numpy as np

from .bounds import check_bounds
from .display import format_parameter_frame, group_text, parameter_frame
from .errors import InputError
from .spec import (
    ParamMeta,
    check_group,
    document_group,
    group_meta,
    param_field,
)
from .units import to_unit


if TYPE_CHECKING:
    import pandas

__all__ = [
    "RotorParams",
    "BearingParams",
    "OperatingParams",
    "ThermalParams",
    "Params",
    "default_params",
    "resolve_name",
    "parameter_table",
    "parameter_metadata",
    "format_parameter_table",
    "overrides_of",
]


class RotorParams(eqx.Module):
    m1: Any = param_field("rotor", "m1", "positive")
    m2: Any = param_field("rotor", "m2", "positive")
    Jd1: Any = param_field("rotor", "Jd1", "positive")
    Jp1: Any = param_field("rotor", "Jp1", "positive")
    Jd2: Any = param_field("rotor", "Jd2", "positive")
    Jp2: Any = param_field("rotor", "Jp2", "positive")
    k1: Any = param_field("rotor", "k1", "positive")
    k2: Any = param_field("rotor", "k2", "positive")
    k3: Any = param_field("rotor", "k3", "positive")
    c1: Any = param_field("rotor", "c1", "positive")
    c2: Any = param_field("rotor", "c2", "positive")
    c3: Any = param_field("rotor", "c3", "positive")
    l1: Any = param_field("rotor", "l1", "positive")
    l2: Any = param_field("rotor", "l2", "positive")
    l3: Any = param_field("rotor", "l3", "positive")
    l4: Any = param_field("rotor", "l4", "positive")
    l5: Any = param_field("rotor", "l5", "finite")
    g: Any = param_field("rotor", "g", "nonnegative")

    def __check_init__(self):
        check_group(self)


class BearingParams(eqx.Module):
    Kb: Any = param_field("bearing", "Kb", "nonnegative")
    Nb: Any = param_field("bearing", "Nb", "count>=3", count=True)
    delta0: Any = param_field("bearing", "delta0", "nonnegative")
    d: Any = param_field("bearing", "d", "positive")
    r_i: Any = param_field("bearing", "r_i", "positive")
    r_o: Any = param_field("bearing", "r_o", "positive")
    D_m: Any = param_field("bearing", "D_m", "positive")
    D: Any = param_field("bearing", "D", "positive")
    B: Any = param_field("bearing", "B", "positive")
    d_r: Any = param_field("bearing", "d_r", "positive")
    a_r: Any = param_field("bearing", "a_r", "positive")

    def __check_init__(self):
        check_group(self)
        if _concrete(self.r_i, self.r_o) and np.any(
            np.asarray(self.r_o) <= np.asarray(self.r_i)
        ):
            raise InputError(
                f"BearingParams: outer race radius r_o = {self.r_o} m must exceed the "
                f"inner race radius r_i = {self.r_i} m."
            )


class OperatingParams(eqx.Module):
    lam: Any = param_field("operating", "lam", "finite")
    e1: Any = param_field("operating", "e1", "nonnegative")
    e2: Any = param_field("operating", "e2", "nonnegative")
    allow_any_lam: bool = eqx.field(default=False, static=True)

    def __check_init__(self):
        check_group(self)
        if (
            not self.allow_any_lam
            and _concrete(self.lam)
            and np.any(np.abs(np.asarray(self.lam)) <= 1)
        ):
            raise InputError(
                f"OperatingParams.lam (speed ratio omega2/omega1) = {self.lam}: must "
                "satisfy |lam| > 1 (lam > 1 co-rotating, lam < -1 counter-rotating, "
                "the paper's scope); pass allow_any_lam=True to go outside it."
            )


class ThermalParams(eqx.Module):
    f_l: Any = param_field("thermal", "f_l", "positive")
    f_v: Any = param_field("thermal", "f_v", "positive")
    nu: Any = param_field("thermal", "nu", "positive")
    T_inf: Any = param_field("thermal", "T_inf", "finite")
    rho_oil: Any = param_field("thermal", "rho_oil", "positive")
    cp_oil: Any = param_field("thermal", "cp_oil", "positive")
    k_oil: Any = param_field("thermal", "k_oil", "positive")
    k_steel: Any = param_field("thermal", "k_steel", "positive")
    alpha_steel: Any = param_field("thermal", "alpha_steel", "positive")
    k_air: Any = param_field("thermal", "k_air", "positive")
    nu_air: Any = param_field("thermal", "nu_air", "positive")
    Pr_air: Any = param_field("thermal", "Pr_air", "positive")
    d_L: Any = param_field("thermal", "d_L", "positive")
    d_H: Any = param_field("thermal", "d_H", "positive")
    L_LP: Any = param_field("thermal", "L_LP", "positive")
    L_HP: Any = param_field("thermal", "L_HP", "positive")
    Fn_min: Any = param_field("thermal", "Fn_min", "positive")

    def __check_init__(self):
        check_group(self)
        if _concrete(self.T_inf) and np.any(np.asarray(self.T_inf) <= -273.15):
            raise InputError(
                f"ThermalParams.T_inf (ambient temperature) = {self.T_inf} degC: must "
                "be above absolute zero (-273.15 degC)."
            )


document_group(
    RotorParams,
    "Rotor masses, inertias, supports and lengths of Eq. (1) (SI units).\n\n"
    "All values except g are **calibrated**: the paper gives them only in its "
    "references 26-27, which are unavailable (docs/model.md section 7).",
)
document_group(
    BearingParams,
    "The inter-shaft roller bearing (NU1020, paper Table 1): Hertz stiffness, roller "
    "number, clearance (Eq. 2) and geometry (Eqs. 4, 9-14).",
)
document_group(
    OperatingParams,
    "Operating point: speed ratio lam = omega2/omega1 and unbalances (section 4.1).\n\n"
    "``allow_any_lam`` (static, default False) admits |lam| <= 1, outside the "
    "paper's scope.",
)
document_group(
    ThermalParams,
    "Friction (Palmgren, Eqs. 4-5), lubricant, steel, air and seat geometry of the "
    "thermal network (Eqs. 7-15). ``nu`` is in m^2/s inside (5 cSt = 5e-6 m^2/s); "
    "pass strings such as ``'5 cSt'`` at the boundary. ``T_inf`` is in degC.",
)


_GROUPS = {
    "rotor": RotorParams,
    "bearing": BearingParams,
    "operating": OperatingParams,
    "thermal": ThermalParams,
}
for _cls in _GROUPS.values():  # values with units, not the shapes of arrays
    _cls.__repr__ = group_text


def _concrete(*xs) -> bool:
    return all(not isinstance(x, jax.core.Tracer) for x in xs)


class Params(eqx.Module):
    """The complete parameter set: rotor, bearing, operating point and thermal.

    Leaves are float64 arrays (``Nb``: int64). A single set has scalar leaves; a
    *batch* (see :func:`stack_params`) has leaves of shape ``(n_members,)``.
    Build one with :func:`default_params`; derive variants with :meth:`replace`.

    Every value must lie within its physical bounds (:mod:`~dualrotor_jax._params.bounds`)
    unless ``allow_out_of_bounds`` (static, default False) opts out, which the
    parameter record carries into every result.
    """

    rotor: RotorParams = eqx.field(default_factory=RotorParams)
    bearing: BearingParams = eqx.field(default_factory=BearingParams)
    operating: OperatingParams = eqx.field(default_factory=OperatingParams)
    thermal: ThermalParams = eqx.field(default_factory=ThermalParams)
    allow_out_of_bounds: bool = eqx.field(default=False, static=True)

    def __check_init__(self):
        if not isinstance(self.allow_out_of_bounds, (bool, np.bool_)):
            raise InputError(f"allow_out_of_bounds = {self.allow_out_of_bounds!r}: expected true or false (a boolean).")
        if not self.allow_out_of_bounds:
            for gname, group in ((g, getattr(self, g)) for g in _GROUPS):
                for name, meta in group_meta(type(group)).items():
                    value = getattr(group, name)
                    if _concrete(value):
                        check_bounds(type(group).__name__, name, value, meta.unit, meta.description)
        t, b = self.thermal, self.bearing
        if _concrete(t.d_L, t.d_H, b.r_i, b.r_o):
            if np.any(np.asarray(t.d_L) >= 2 * np.asarray(b.r_i)):
                raise InputError(
                    f"ThermalParams.d_L (LP seat bore) = {t.d_L} m must be smaller than "
                    f"the inner race diameter 2 r_i = {2 * b.r_i} m (Eq. 11)."
                )
            if np.any(np.asarray(t.d_H) <= 2 * np.asarray(b.r_o)):
                raise InputError(
                    f"ThermalParams.d_H (HP seat diameter) = {t.d_H} m must exceed the "
                    f"outer race diameter 2 r_o = {2 * b.r_o} m (Eq. 11)."
                )

    def __repr__(self) -> str:
        groups = ",\n".join(f"  {g}={group_text(getattr(self, g), '  ')}" for g in _GROUPS)
        return f"Params(\n{groups},\n  allow_out_of_bounds={self.allow_out_of_bounds}\n)"

    # -- derived ------------------------------------------------------------------
    @property
    def batch_shape(self) -> tuple[int, ...]:
        """``()`` for one parameter set, ``(n,)`` for a batch of ``n`` members."""
        return np.shape(self.rotor.m1)

    # -- variants -----------------------------------------------------------------
    def replace(self, **overrides) -> Params:
        """A copy with parameters replaced, by field name or paper symbol.

        ``params.replace(lam=1.1, delta0="5 um", Nb=16)``. Strings carry units; a
        boolean is never a number. The options (booleans only) ``allow_any_lam=True``
        admits |lam| <= 1 and ``allow_out_of_bounds=True`` values outside the
        physical bounds.
        """
        per_group: dict[str, dict[str, Any]] = {g: {} for g in _GROUPS}
        allow_out = self.allow_out_of_bounds
        given: dict[str, str] = {}
        for key, value in overrides.items():
            if key in OPTIONS:
                if not isinstance(value, (bool, np.bool_)):  # "false" is a string, not False
                    raise InputError(f"{key} = {value!r}: expected true or false (a boolean).")
                if key == "allow_any_lam":
                    per_group["operating"]["allow_any_lam"] = bool(value)
                else:
                    allow_out = bool(value)
                continue
            meta = resolve_name(key)
            if meta.name in given:  # delta0 and delta_0 (or δ0): which one would be meant?
                raise InputError(f"{given[meta.name]!r} and {key!r} both name the parameter {meta.name!r}; give it once.")
            given[meta.name] = key
            per_group[meta.group][meta.name] = _coerce(value, meta)
        new = {}
        for gname, changes in per_group.items():
            group = getattr(self, gname)
            new[gname] = dataclasses.replace(group, **changes) if changes else group
        return Params(**new, allow_out_of_bounds=allow_out)

    def get(self, name: str):
        """The value of a parameter given by field name or paper symbol."""
        meta = resolve_name(name)
        return getattr(getattr(self, meta.group), meta.name)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """``{name: {value, unit, symbol, source, description, group}}`` with plain
        Python values (lists for a batch): the provenance recorded in results."""
        out = {}
        for gname in _GROUPS:
            group = getattr(self, gname)
            for name, meta in group_meta(type(group)).items():
                value = np.asarray(getattr(group, name))
                out[name] = {
                    "value": value.tolist(),
                    "unit": meta.unit,
                    "symbol": meta.symbol,
                    "source": meta.source,
                    "description": meta.description,
                    "group": gname,
                }
        out["allow_any_lam"] = {
            "value": self.operating.allow_any_lam,
            "unit": "1",
            "symbol": "-",
            "source": "option",
            "description": "admit |lam| <= 1",
            "group": "operating",
        }
        out["allow_out_of_bounds"] = {
            "value": self.allow_out_of_bounds,
            "unit": "-",
            "symbol": "-",
            "source": "option",
            "description": "admit values outside the physical bounds",
            "group": "options",
        }
        return out


#: The boolean options a parameter set carries beside its values.
OPTIONS = ("allow_any_lam", "allow_out_of_bounds")


def _coerce(value, meta: ParamMeta):
    """A number or a string with a unit, in SI; a list of them (a batch's values)."""
    if isinstance(value, (list, tuple)):
        return [to_unit(v, meta.unit, name=f"{meta.name}[{i}]") for i, v in enumerate(value)]
    return to_unit(value, meta.unit, name=meta.name)


# -- names ----------------------------------------------------------------------
def _build_aliases() -> dict[str, ParamMeta]:
    table: dict[str, ParamMeta] = {}
    for gname, cls in _GROUPS.items():
        for name, meta in group_meta(cls).items():
            table[name] = meta
    for gname, cls in _GROUPS.items():
        for name, meta in group_meta(cls).items():
            sym = meta.symbol
            if sym not in ("-", "") and sym not in table and sym != "k":
                table[sym] = meta
    extra = {
        "lambda": "lam",
        "λ": "lam",
        "δ0": "delta0",
        "ν": "nu",
        "T∞": "T_inf",
        "Tinf": "T_inf",
        "f_1": "f_l",
        "fl": "f_l",
        "fv": "f_v",
        "Dm": "D_m",
        "ri": "r_i",
        "ro": "r_o",
        "dr": "d_r",
        "ar": "a_r",
    }
    for alias, name in extra.items():
        table.setdefault(alias, table[name])
    return table


_ALIASES = _build_aliases()


def resolve_name(name: str) -> ParamMeta:
    """The :class:`ParamMeta` of a parameter given by field name or paper symbol.

    Raises ``ValueError`` with the nearest valid names for an unknown name.
    """
    try:
        return _ALIASES[name]
    except KeyError:
        close = difflib.get_close_matches(name, list(_ALIASES), n=3, cutoff=0.5)
        hint = f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        raise InputError(f"unknown parameter {name!r}.{hint}") from None


def parameter_metadata() -> list[ParamMeta]:
    """Metadata of every parameter (:class:`ParamMeta`), in group order."""
    return [m for cls in _GROUPS.values() for m in group_meta(cls).values()]


def parameter_table(params: Params | None = None) -> pandas.DataFrame:
    """Every parameter of ``params`` (default: :func:`default_params`) as a
    :class:`pandas.DataFrame`, one row per parameter (index: its name), in group
    order: ``group``, ``symbol`` (the paper's), ``value`` and ``unit`` (µm for the
    clearance and unbalances, mm²/s for the oil's viscosity, SI otherwise), the
    physical bounds ``low`` and ``high`` in the same unit, ``source`` and
    ``description``. :func:`format_parameter_table` gives it as text."""
    return parameter_frame(Params() if params is None else params, _GROUPS, Params())


def format_parameter_table(params: Params | None = None) -> str:
    """:func:`parameter_table` as text: name, group, symbol, value, unit, bounds and
    source, one parameter a line (``dualrotor params`` prints it)."""
    return format_parameter_frame(parameter_table(params))


def default_params(**overrides) -> Params:
    """The default parameter set (``parameters.json``), with ``overrides`` applied.

    Names are field names or the paper's symbols: ``lam``/``lambda``, ``e1``,
    ``e2``, ``delta0``, ``Kb``, ``Nb``, ``m1``, ``k3``, ``c2``, ``l4``, ``g``,
    ``nu``, ``T_inf``, ... Values are SI numbers or strings with units
    (``default_params(delta0="5 um", nu="8 cSt")``).

    >>> p = default_params(lam=1.1, delta0="5 um")
    >>> float(p.operating.lam), float(p.bearing.delta0)
    (1.1, 5e-06)
    """
    return Params().replace(**overrides) if overrides else Params()


def overrides_of(params: Params, names=None) -> dict:
    """The overrides, in SI units, that rebuild ``params`` from the defaults:
    ``default_params(**overrides_of(p)) == p`` for a single set ``p``.

    ``names`` (field names or paper symbols) records exactly those parameters, in that
    order, under their field names; by default every parameter whose value differs
    from its default, in group order. ``allow_any_lam`` is recorded when it is on or
    named, and so is ``allow_out_of_bounds``. Counts (``Nb``) are ints, everything
    else floats.
    """
    if params.batch_shape != ():
        raise InputError("overrides_of: expected one parameter set, not a batch.")
    defaults = Params()
    options = {"allow_any_lam": params.operating.allow_any_lam, "allow_out_of_bounds": params.allow_out_of_bounds}
    if names is None:
        chosen = [m.name for m in parameter_metadata() if np.any(np.asarray(params.get(m.name)) != np.asarray(defaults.get(m.name)))]
        recorded = [k for k, on in options.items() if on]
    else:
        names = list(names)
        chosen = [resolve_name(n).name for n in names if n not in OPTIONS]
        recorded = [k for k, on in options.items() if on or k in names]
    out: dict = {}
    for name in chosen:
        value = np.asarray(params.get(name))
        out[name] = int(value) if value.dtype.kind in "iu" else float(value)
    for key in recorded:
        out[key] = bool(options[key])
    return out
