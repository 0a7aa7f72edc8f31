"""``thermal_response``: bearing heats and temperatures of a finished sweep, Eqs. (4)-(15).

The thermal model is steady and one-way coupled: it reads the dynamic load ``F_b``
(Eq. 3) and the stressed roller number ``n_b`` that a sweep recorded at each speed and
direction, and never integrates the dynamics again. So a sweep's dataset can be
re-evaluated cheaply for other thermal parameters (``nu``, ``T_inf``, ...), which by
construction leave the jump speeds unchanged (paper Figs. 18-19).

Per point: friction heat (:mod:`.friction`, Eqs. 4-6), the nine resistances
(:mod:`.resistances`, Eqs. 9-15), and the six node temperatures of the network
(:mod:`.network`, Eqs. 7-8).
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import json
import math
from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp
import numpy as np

from .friction import friction_heat
from .network import GS_MAX_ITERATIONS, GS_TOLERANCE, NODES, network_system, solve_network
from .._params.errors import InputError
from .._params.spec import group_meta
from .._params.groups import Params, ThermalParams, resolve_name
from .resistances import ThermalOptions, thermal_resistances
from .._results.cf import DIMENSIONLESS, flag_attrs, parameter_attrs
from .._params.batch import take_members
from .._results.dataset import parameter_record
from .._results.members import INDEX, result_members, with_member_table
from .._engine.cache import package_cache
from .._engine.status import Status, status_table
from .._engine.x64 import float64

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["ThermalFlag", "THERMAL_VARIABLES", "thermal_response", "thermal_dataset", "thermal_flag_table", "check_thermal_method"]


class ThermalFlag(enum.IntFlag):
    """Bits of the ``thermal_flags`` variable: a correlation used outside its validity
    range (ranges on :class:`~dualrotor_jax._thermal.resistances.ThermalOptions`), or a
    Gauss-Seidel solve that did not converge."""

    OK = 0
    #: Roller-inner race contact (9): Pe*_i below the high-Peclet limit, or eps_m > 1.
    CONTACT_INNER = 1
    #: Roller-outer race contact (9): Pe*_o below the high-Peclet limit, or eps_m > 1.
    CONTACT_OUTER = 2
    #: Fand, lubricant-rollers (13): Re outside its range.
    FAND = 4
    #: Gazley, lubricant-inner race (14): Ta outside its range.
    GAZLEY_INNER = 8
    #: Gazley, lubricant-outer race (14): Ta outside its range.
    GAZLEY_OUTER = 16
    #: LP seat to air (15): Re outside its range.
    SEAT_LP = 32
    #: HP seat to air (15): Re outside its range.
    SEAT_HP = 64
    #: Gauss-Seidel reached its iteration cap before the 1e-12 K stopping rule.
    GAUSS_SEIDEL_NOT_CONVERGED = 128


#: ``{name: (units, long_name)}`` of every variable :func:`thermal_response` writes.
THERMAL_VARIABLES: dict[str, tuple[str, str]] = {
    "heat_load": ("W", "load friction heat Q_l (Eq. 5b)"),
    "heat_viscous": ("W", "viscous friction heat Q_v (Eq. 5c)"),
    "heat_total": ("W", "total friction heat Q (Eq. 5a)"),
    "T_r": ("degC", "roller temperature T_r (Eq. 7)"),
    "T_i": ("degC", "inner race temperature T_i (Eq. 7)"),
    "T_o": ("degC", "outer race temperature T_o (Eq. 7)"),
    "T_LP": ("degC", "LP rotor seat temperature T_LP (Eq. 7)"),
    "T_HP": ("degC", "HP rotor seat temperature T_HP (Eq. 7)"),
    "T_L": ("degC", "lubricant temperature T_L (Eq. 7)"),
    "R_ri": ("K/W", "contact resistance rollers-inner race R_ri (Eqs. 9-10)"),
    "R_ro": ("K/W", "contact resistance rollers-outer race R_ro (Eqs. 9-10)"),
    "R_i": ("K/W", "conduction resistance inner race-LP seat R_i (Eq. 11)"),
    "R_o": ("K/W", "conduction resistance outer race-HP seat R_o (Eq. 11)"),
    "R_Lr": ("K/W", "convection resistance lubricant-rollers R_Lr (Eqs. 12-13)"),
    "R_Li": ("K/W", "convection resistance lubricant-inner race R_Li (Eqs. 12, 14)"),
    "R_Lo": ("K/W", "convection resistance lubricant-outer race R_Lo (Eqs. 12, 14)"),
    "R_LP": ("K/W", "convection resistance LP seat-ambient R_LP (Eqs. 12, 15)"),
    "R_HP": ("K/W", "convection resistance HP seat-ambient R_HP (Eqs. 12, 15)"),
    "thermal_flags": (DIMENSIONLESS, "thermal validity bit field (0 = every correlation in range)"),
}

_RESISTANCES = ("R_ri", "R_ro", "R_i", "R_o", "R_Lr", "R_Li", "R_Lo", "R_LP", "R_HP")
_FLAG_OF = {
    "contact_inner": ThermalFlag.CONTACT_INNER,
    "contact_outer": ThermalFlag.CONTACT_OUTER,
    "fand": ThermalFlag.FAND,
    "gazley_inner": ThermalFlag.GAZLEY_INNER,
    "gazley_outer": ThermalFlag.GAZLEY_OUTER,
    "seat_lp": ThermalFlag.SEAT_LP,
    "seat_hp": ThermalFlag.SEAT_HP,
}
#: Solvers of the network's Eq. (8), by the names a user may give.
THERMAL_METHODS = {"direct": "direct", "gauss-seidel": "gauss-seidel", "gauss_seidel": "gauss-seidel"}


def check_thermal_method(method) -> str:
    """The solver's canonical name (``"direct"`` or ``"gauss-seidel"``), or a
    ``ValueError`` naming the value; the one check of this option."""
    if not isinstance(method, str) or method not in THERMAL_METHODS:
        raise InputError(f"thermal_method: {method!r} is not 'direct' or 'gauss-seidel'.")
    return THERMAL_METHODS[method]


def thermal_flag_table(options: ThermalOptions | None = None) -> str:
    """The meaning of each ``thermal_flags`` bit, with the ranges in force.

    >>> thermal_flag_table().split("; ")[2]
    '4: FAND (Fand lubricant-rollers (Eq. 13): Re outside (0.1, 100000))'
    """
    o = ThermalOptions() if options is None else options

    def rng(r):
        return f"[{r[0]:g}, {r[1]:g})"

    text = {
        ThermalFlag.CONTACT_INNER: f"roller-inner race contact (Eq. 9): Pe*_i < {o.contact_pe_min:g} or eps_m > 1",
        ThermalFlag.CONTACT_OUTER: f"roller-outer race contact (Eq. 9): Pe*_o < {o.contact_pe_min:g} or eps_m > 1",
        ThermalFlag.FAND: f"Fand lubricant-rollers (Eq. 13): Re outside ({o.fand_re_range[0]:g}, {o.fand_re_range[1]:g})",
        ThermalFlag.GAZLEY_INNER: f"Gazley lubricant-inner race (Eq. 14): Ta outside {rng(o.gazley_ta_range)}",
        ThermalFlag.GAZLEY_OUTER: f"Gazley lubricant-outer race (Eq. 14): Ta outside {rng(o.gazley_ta_range)}",
        ThermalFlag.SEAT_LP: f"LP seat-air (Eq. 15): Re outside {rng(o.seat_re_range)}",
        ThermalFlag.SEAT_HP: f"HP seat-air (Eq. 15): Re outside {rng(o.seat_re_range)}",
        ThermalFlag.GAUSS_SEIDEL_NOT_CONVERGED: "Gauss-Seidel did not reach its stopping rule within the iteration cap",
    }
    return "; ".join(f"{int(f)}: {f.name} ({text[f]})" for f in ThermalFlag if f.value)


@functools.partial(jax.jit, static_argnames=("method", "tolerance", "max_iterations", "options"))
def _thermal_core(F_b, n_b, omega_1, lam, bearing, thermal, *, method, tolerance, max_iterations, options):
    omega_2 = lam * omega_1
    t = thermal
    heat = friction_heat(F_b, omega_1, omega_2, f_l=t.f_l, f_v=t.f_v, nu=t.nu, D_m=bearing.D_m)
    R, flags = thermal_resistances(F_b, n_b, omega_1, omega_2, bearing, t, options)
    A, B = network_system(R, heat.Q_r, heat.Q_i, heat.Q_o, t.T_inf)
    # Gauss-Seidel starts from ambient: the only temperature known before solving.
    T0 = jnp.broadcast_to(jnp.asarray(t.T_inf)[..., None], B.shape)
    T, converged = solve_network(
        A, B, method=method, tolerance=tolerance, max_iterations=max_iterations, T0=T0
    )
    bits = jnp.zeros(T.shape[:-1], jnp.int32)
    for name, flag in _FLAG_OF.items():
        bits = bits | jnp.where(getattr(flags, name), int(flag), 0)
    bits = bits | jnp.where(converged, 0, int(ThermalFlag.GAUSS_SEIDEL_NOT_CONVERGED))
    shape = T.shape[:-1]
    out = {
        "heat_load": heat.Q_l,
        "heat_viscous": heat.Q_v,
        "heat_total": heat.Q,
        **{node: T[..., k] for k, node in enumerate(NODES)},
        **{name: getattr(R, name) for name in _RESISTANCES},
    }
    out = {k: jnp.broadcast_to(v, shape) for k, v in out.items()}
    return out, bits, converged


#: Points (speed, direction, grid point) per block of the thermal evaluation.
THERMAL_BLOCK = 256


@functools.partial(jax.jit, static_argnames=("method", "tolerance", "max_iterations", "options"))
def _thermal_blocks(inputs, **static):
    """:func:`_thermal_core` over blocks of :data:`THERMAL_BLOCK` points (leaves of
    shape ``(blocks, THERMAL_BLOCK)``), one block after another: every point is
    evaluated by the same code on the same shape whatever the size of its result,
    so its temperatures are bitwise the same in a sweep and in any study (an
    elementwise program over a whole result would put some points in scalar
    remainder loops, which round differently)."""
    return jax.lax.map(lambda block: _thermal_core(*block, **static), inputs)


def _blocked(leaf, shape, size: int) -> np.ndarray:
    """``leaf`` broadcast to ``shape``, flattened, padded (repeating its last point)
    to ``size`` points and split into blocks."""
    flat = np.broadcast_to(np.asarray(leaf), shape).reshape(-1)
    return np.pad(flat, (0, size - flat.size), mode="edge").reshape(-1, THERMAL_BLOCK)


def _resolve_thermal(params: Params, thermal_params, overrides) -> ThermalParams:
    tp = params.thermal if thermal_params is None else thermal_params
    if not isinstance(tp, ThermalParams):
        raise TypeError(f"thermal_params: expected ThermalParams or None, got {type(tp).__name__}.")
    if overrides:
        for key in overrides:
            meta = resolve_name(key)  # ValueError with suggestions for unknown names
            if meta.group != "thermal":
                raise ValueError(
                    f"thermal_response: {key!r} is a {meta.group} parameter; it changes the "
                    "dynamics, so run a new sweep instead (only thermal parameters can be "
                    "overridden here)."
                )
    # Rebuilding Params validates the thermal set against the dataset's bearing
    # (seat diameters against race radii, Eq. 11).
    full = dataclasses.replace(params, thermal=tp)
    return full.replace(**overrides).thermal if overrides else full.thermal


def _along_member(value, like: xr.DataArray, index: xr.DataArray | None = None):
    """A parameter leaf as an array aligned with ``like``: a scalar, a batch along
    ``member`` (``index`` None), or one value per parameter set, each grid point taking
    the set ``index`` (an int DataArray over grid dims of ``like``) names."""
    import xarray as xr

    a = np.asarray(value)
    if a.ndim == 0:
        return a
    if index is not None:
        da = xr.DataArray(a[np.asarray(index.values)], dims=index.dims)
        return da.broadcast_like(like).transpose(*like.dims).values
    if "member" not in like.dims:
        raise ValueError(
            f"thermal parameters batched with shape {a.shape} need a dataset with a "
            "'member' dim; this one has none."
        )
    if a.shape != (like.sizes["member"],):
        raise ValueError(
            f"thermal parameters batched with shape {a.shape} do not match the dataset's "
            f"{like.sizes['member']} members."
        )
    da = xr.DataArray(a, dims=("member",))
    return da.broadcast_like(like).transpose(*like.dims).values


def _check_dataset(ds: xr.Dataset, *, needs_record: bool) -> None:
    import xarray as xr

    if not isinstance(ds, xr.Dataset):
        raise TypeError(f"ds: expected an xarray.Dataset from dualrotor_jax.sweep, got {type(ds).__name__}.")
    missing = [v for v in ("dynamic_load", "stressed_rollers") if v not in ds]
    unrecorded = needs_record and "parameters" not in ds.attrs and INDEX not in ds.variables
    if missing or "speed" not in ds.coords or unrecorded:
        raise ValueError(
            "ds: expected a sweep dataset with variables 'dynamic_load' and "
            "'stressed_rollers', coordinate 'speed'"
            + (" and attrs['parameters'] (or pass params=)" if needs_record else "")
            + (f"; missing {missing}" if missing else "")
            + "."
        )
    if ds["stressed_rollers"].dims != ds["dynamic_load"].dims:
        raise ValueError("ds: 'stressed_rollers' and 'dynamic_load' must share their dims.")


def _record_thermal(out: xr.Dataset, params: Params, tp: ThermalParams, index: xr.DataArray | None) -> xr.Dataset:
    """Record the parameters used (the dynamics' with these thermal ones) in the
    member table, in attrs['parameters'] and, where a thermal value differs between
    the members of a batch, as a member coordinate."""
    import xarray as xr

    by_set = index is not None and index.dims == ("member",)  # a batch sweep's own sets
    for name, meta in group_meta(ThermalParams).items():
        value = np.asarray(getattr(tp, name))
        if by_set and value.ndim:
            value = value[np.asarray(index.values)]
        if (index is None or by_set) and value.ndim > 0 and bool(np.any(value != value.ravel()[0])):
            out.coords[name] = ("member", value)
            out[name].attrs.update(units=meta.unit, long_name=meta.description, source=meta.source)
        elif name in out.coords and out[name].dims == ("member",):
            out = out.drop_vars(name)
    used = dataclasses.replace(params, thermal=tp)
    if index is None:  # one set, or a batch along member
        index = 0 if used.batch_shape == () else xr.DataArray(np.arange(used.batch_shape[0]), dims="member")
    out = with_member_table(out, used, index)
    out.attrs["parameters"] = parameter_record(used)
    out.attrs.update(parameter_attrs(out.attrs["parameters"]))
    return out


def _solver_record(method: str, tolerance: float, max_iterations: int, options: ThermalOptions) -> dict:
    return {
        "thermal_solver": json.dumps(
            {"method": method, "tolerance": float(tolerance), "max_iterations": int(max_iterations)}
            if method == "gauss-seidel"
            else {"method": method}
        ),
        "thermal_options": json.dumps({f.name: _jsonable(getattr(options, f.name)) for f in dataclasses.fields(options)}),
    }


def thermal_dataset(
    ds: xr.Dataset,
    params: Params,
    thermal: ThermalParams,
    *,
    method: str = "direct",
    max_iterations: int = GS_MAX_ITERATIONS,
    tolerance: float = GS_TOLERANCE,
    options: ThermalOptions | None = None,
    index: xr.DataArray | None = None,
    record: bool = True,
) -> xr.Dataset:
    """The thermal evaluation of a sweep's dataset, from parameter objects.

    ``params`` are the parameters the dynamics of ``ds`` were integrated with and
    ``thermal`` the thermal set to evaluate: each one set, or a batch along ``ds``'s
    ``member`` dim, or, with ``index`` (an int DataArray over grid dims of ``ds``),
    a batch of parameter sets of which each grid point takes the one ``index`` names
    (:func:`~dualrotor_jax._results.members.result_members`). Inputs must already be
    validated (:func:`thermal_response` is the checked public form). With ``record``,
    the parameters used are recorded (member table, ``attrs["parameters"]``); without,
    the caller records them. Returns a new dataset.
    """
    options = ThermalOptions() if options is None else options
    like = ds["dynamic_load"]
    if index is not None:  # the grid points' sets may vary along dims the dynamics do not (thermal axes)
        like = like.broadcast_like(index).transpose(*index.dims, ...)
    dims = like.dims
    align = functools.partial(_along_member, like=like, index=index)
    inputs = (
        like.values.astype(np.float64),
        ds["stressed_rollers"].broadcast_like(like).transpose(*dims).values.astype(np.float64),
        ds["speed"].broadcast_like(like).transpose(*dims).values.astype(np.float64),
        align(params.operating.lam),
        jax.tree.map(align, params.bearing),
        jax.tree.map(align, thermal),
    )
    size = -(-like.size // THERMAL_BLOCK) * THERMAL_BLOCK
    blocks = jax.tree.map(lambda x: _blocked(x, like.shape, size), inputs)
    with package_cache():  # compiled through the package's compilation cache (_engine/cache.py)
        out_blocks = _thermal_blocks(
            blocks, method=method, tolerance=float(tolerance), max_iterations=int(max_iterations), options=options,
        )
    values, bits, converged = jax.tree.map(lambda x: np.asarray(x).reshape(-1)[: like.size].reshape(like.shape),
                                           out_blocks)
    out = ds.copy(deep=False)
    out.attrs = dict(ds.attrs)
    for name, value in values.items():
        units, long_name = THERMAL_VARIABLES[name]
        out[name] = (dims, np.asarray(value, dtype=np.float64), {"units": units, "long_name": long_name})
    units, long_name = THERMAL_VARIABLES["thermal_flags"]
    out["thermal_flags"] = (
        dims,
        np.asarray(bits, dtype=np.int32),
        {"units": units, "long_name": long_name,
         **flag_attrs(ThermalFlag, thermal_flag_table(options), "quality_flag")},
    )
    not_converged = np.where(np.asarray(converged), 0, int(Status.THERMAL_NOT_CONVERGED)).astype(np.int32)
    if "status" in ds:
        status = ds["status"].broadcast_like(like).transpose(*dims).values.astype(np.int32) | not_converged
        out["status"] = (dims, status, dict(ds["status"].attrs))
    else:
        out["status"] = (dims, not_converged, {"units": DIMENSIONLESS, "long_name": "status bit field (0 = ok)",
                                               **flag_attrs(Status, status_table(), "status_flag")})
    if record:
        out = _record_thermal(out, params, thermal, index)
    out.attrs.update(_solver_record(method, tolerance, max_iterations, options))
    return out


@float64
def thermal_response(
    ds: xr.Dataset,
    thermal_params: ThermalParams | None = None,
    *,
    params: Params | None = None,
    method: str = "direct",
    max_iterations: int = GS_MAX_ITERATIONS,
    tolerance: float = GS_TOLERANCE,
    options: ThermalOptions | None = None,
    **overrides,
) -> xr.Dataset:
    """Friction heat, thermal resistances and bearing temperatures of a sweep.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep (``dualrotor_jax.sweep(..., thermal=False)``), fresh or loaded from a
        file: ``dynamic_load`` (N) and ``stressed_rollers`` (-) over
        ``(direction, speed)`` or ``(member, direction, speed)`` and coordinate
        ``speed`` = omega_1 (rad/s). Not modified.
    thermal_params : ThermalParams, optional
        Thermal parameters (Eqs. 4-15); default the dataset's own. Leaves may be
        batched along ``member`` (shape ``(n_members,)``).
    params : Params, optional
        The parameters the sweep was integrated with (single, or a batch along
        ``member``); default: the result's own (its member table,
        :func:`~dualrotor_jax._results.members.result_members`), for a sweep or any
        dataset of a study.
    method : {"direct", "gauss-seidel"}
        Solver of Eq. (8): LU (default) or the paper's Gauss-Seidel iteration.
    max_iterations : int
        Gauss-Seidel iteration cap; points that reach it are flagged (bit 128 of
        ``thermal_flags``) and get ``Status.THERMAL_NOT_CONVERGED`` in ``status``.
    tolerance : float (K)
        Gauss-Seidel stopping rule on the largest change of one sweep (paper: 1e-12).
    options : ThermalOptions, optional
        The modelling **[choice]** items of docs/model.md section 6 and the correlations'
        validity ranges (default: docs/model.md's).
    **overrides
        Thermal parameters by name or symbol, with units as strings:
        ``thermal_response(ds, nu="8 cSt", T_inf="30 degC")``.

    Returns
    -------
    xarray.Dataset
        A new dataset: the input's variables plus ``heat_load``, ``heat_viscous``,
        ``heat_total`` (W); ``T_r``, ``T_i``, ``T_o``, ``T_LP``, ``T_HP``, ``T_L``
        (degC); ``R_ri``, ``R_ro``, ``R_i``, ``R_o``, ``R_Lr``, ``R_Li``, ``R_Lo``,
        ``R_LP``, ``R_HP`` (K/W); ``thermal_flags`` (bit field, meanings in its
        ``flag_masks`` / ``flag_meanings`` attrs, CF). ``attrs["parameters"]`` records the thermal
        parameters used; ``attrs["thermal_solver"]`` and ``attrs["thermal_options"]``
        the solver and the modelling choices (JSON).
    """
    _check_dataset(ds, needs_record=params is None)
    method = check_thermal_method(method)
    if not isinstance(max_iterations, (int, np.integer)) or isinstance(max_iterations, bool) or max_iterations < 1:
        raise ValueError(f"max_iterations: expected a positive int, got {max_iterations!r}.")
    if not (isinstance(tolerance, (int, float)) and not isinstance(tolerance, bool) and tolerance > 0):
        raise ValueError(f"tolerance: expected a float > 0 (K), got {tolerance!r}.")
    if options is not None and not isinstance(options, ThermalOptions):
        raise TypeError(f"options: expected ThermalOptions, got {type(options).__name__}.")
    index = None
    if params is None:
        params, index = _members_of(ds, thermal_params)  # a result's own parameter sets
    elif not isinstance(params, Params):
        raise TypeError(f"params: expected Params or None, got {type(params).__name__}.")
    tp = _resolve_thermal(params, thermal_params, overrides)
    return thermal_dataset(
        ds, params, tp, method=method, max_iterations=max_iterations, tolerance=tolerance, options=options,
        index=index,
    )


def _members_of(ds: xr.Dataset, thermal_params) -> tuple[Params, xr.DataArray | None]:
    """The parameter sets of ``ds`` and their index; one set per member (index None:
    along ``member``) where ``thermal_params`` are batched along ``member``."""
    sets, index = result_members(ds)
    batched = isinstance(thermal_params, ThermalParams) and any(np.ndim(x) for x in jax.tree.leaves(thermal_params))
    if not batched:
        return sets, index
    if index.dims != ("member",):
        raise ValueError(
            "thermal parameters batched along 'member' need a batch sweep's dataset (dim 'member'); "
            f"this one's parameter sets are over {list(index.dims) or 'no dims'}."
        )
    return take_members(sets, np.asarray(index.values)), None


def _jsonable(v):
    if isinstance(v, tuple):
        return [_jsonable(x) for x in v]
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return v
