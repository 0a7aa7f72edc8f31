"""Labelled results: the xarray dataset of a sweep and its provenance.

Dims and coordinates are what the package understands; ``units`` and
``long_name`` attrs are for people (plots label themselves from them).
"""

from __future__ import annotations

import datetime
import json
from typing import TYPE_CHECKING, Any

import numpy as np

from .._engine.config import SweepConfig
from .._engine.orders import order_label, tracked_orders
from .._params.spec import group_meta
from .._params.batch import take_members
from .._params.groups import Params
from .._engine.status import Status, status_table
from .._version import __version__
from .cf import CONVENTIONS, DIMENSIONLESS, flag_attrs, parameter_attrs
from .members import result_members, with_member_table

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["VARIABLES", "ORDER_VARIABLES", "sweep_dataset", "params_from_dataset", "provenance_attrs"]

#: ``{name: (units, long_name)}`` of every result variable the package writes.
VARIABLES: dict[str, tuple[str, str]] = {
    "amplitude_lp": ("m", "LP rotor RMS amplitude"),
    "amplitude_hp": ("m", "HP rotor RMS amplitude"),
    "dynamic_load": ("N", "bearing dynamic load F_b (Eq. 3)"),
    "mean_force_x": ("N", "mean bearing force on the HP rotor, x (vertical)"),
    "mean_force_y": ("N", "mean bearing force on the HP rotor, y"),
    "stressed_rollers": (DIMENSIONLESS, "stressed roller number n_b (time mean)"),
    "window_variation": (DIMENSIONLESS, "relative change of F_b between the record window's halves (0: periodic)"),
    "status": (DIMENSIONLESS, "status bit field (0 = ok)"),
    "steps_per_speed": (DIMENSIONLESS, "fixed RK4 steps integrated at each speed"),
    "dt_settle": ("s", "step in the settle window"),
    "dt_record": ("s", "step in the record window"),
}

#: attrs of ``end_state``: its components have units of their own (coordinate ``state_units``).
_END_STATE_ATTRS = {
    "long_name": "state at the end of the speed's record window: Eq. (1) state and the continuous "
                 "phases, from which the branch continues (dualrotor_jax.refine_jumps)",
    "comment": "one unit per component: see the coordinate state_units",
}

#: ``{name: (units, long_name)}`` of the order-tracking variables (dims ``order``,
#: ``direction``, ``speed``; docs/model.md section 3): amplitude = RMS of the order's
#: part of the orbit, phase = lag of x (or Fx) behind the order angle p phi1 + q phi2.
ORDER_VARIABLES: dict[str, tuple[str, str]] = {
    "order_amplitude_lp": ("m", "LP rotor order amplitude (RMS of the order's part of the orbit)"),
    "order_phase_lp": ("degree", "LP rotor order phase (lag of x1 behind the order angle)"),
    "order_amplitude_hp": ("m", "HP rotor order amplitude (RMS of the order's part of the orbit)"),
    "order_phase_hp": ("degree", "HP rotor order phase (lag of x2 behind the order angle)"),
    "order_amplitude_force": ("N", "bearing force order amplitude (RMS of the order's part of the force)"),
    "order_phase_force": ("degree", "bearing force order phase (lag of Fx behind the order angle)"),
}

_COORDS = {
    "speed": ("rad/s", "LP rotor speed omega_1"),
    "direction": (None, "sweep direction"),  # a string coordinate: no units (CF)
    "order": (None, "tracked order p omega_1 + q omega_2"),
    "order_p": (DIMENSIONLESS, "order multiple p of the LP speed omega_1"),
    "order_q": (DIMENSIONLESS, "order multiple q of the HP speed omega_2"),
}


def parameter_record(params: Params) -> str:
    """The ``parameters`` attr of a result: every parameter with its value, unit,
    symbol, source and description (JSON); a batch's value is a list over members,
    or one value where all members agree."""
    pdict = params.to_dict()
    for entry in pdict.values():
        v = entry["value"]
        if isinstance(v, list) and v and all(x == v[0] for x in v):
            entry["value"] = v[0]
    return json.dumps(pdict)


def provenance_attrs(params: Params, config: SweepConfig, record: str | None = None) -> dict[str, Any]:
    """attrs recording every parameter with its source (``record``, the JSON of
    :func:`parameter_record`, computed from ``params`` where not given), the solver
    settings and the versions of the package and of JAX/diffrax."""
    import diffrax
    import jax

    record = parameter_record(params) if record is None else record
    calibrated = sorted(k for k, e in json.loads(record).items() if str(e["source"]).startswith("calibrated"))
    return {
        "Conventions": CONVENTIONS,
        "title": "dualrotor-jax run-up / run-down sweep",
        "parameters": record,
        **parameter_attrs(record),
        "calibrated_parameters": ", ".join(calibrated),
        "calibration_note": (
            "The rotor parameters of Eq. (1) are calibrated so that the model shows the "
            "paper's phenomena; they are not the paper's values (its refs. 26-27)."
        ),
        "solver": json.dumps(config.to_dict()),
        "status_codes": status_table(),
        "dualrotor_jax_version": __version__,
        "jax_version": jax.__version__,
        "diffrax_version": diffrax.__version__,
        "model": (
            "Gao, Hou, Chen et al., Nonlinear Dynamics: Eqs. (1)-(15) as specified in the project's "
            "docs/model.md"
        ),
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def sweep_dataset(out: dict, sched: dict, batch: Params, config: SweepConfig, *, batched: bool,
                  record: str | None = None) -> xr.Dataset:
    """Assemble the dataset of a sweep from the compiled program's outputs: the
    variables, their labels, the member table of ``batch``
    (:mod:`~dualrotor_jax._results.members`) and the provenance (``record``: the
    ``parameters`` attr, by default :func:`parameter_record` of ``batch``)."""
    import xarray as xr

    from .._engine.speed_scan import END_STATE

    dims = ("member", "direction", "speed")
    data_vars = {}
    failed = np.asarray(out["status"]) != 0  # no number of a failed point is a response: NaN, not 0 N
    for name in ("amplitude_lp", "amplitude_hp", "dynamic_load", "mean_force_x", "mean_force_y", "stressed_rollers", "window_variation"):
        data_vars[name] = (dims, np.where(failed, np.nan, out[name].astype(np.float64)))
    data_vars["status"] = (dims, out["status"].astype(np.int32))
    orders = tracked_orders(config.orders)
    for name in ORDER_VARIABLES:
        if name in out:  # (member, direction, speed, order) -> order before direction
            values = np.moveaxis(out[name], -1, 1).astype(np.float64)
            data_vars[name] = (("member", "order", "direction", "speed"), np.where(failed[:, None], np.nan, values))
    steps = out["num_steps"].astype(np.int64)
    n = batch.batch_shape[0]
    # each member's own windows, (speeds, members) -> (members, speeds)
    expected = (sched["n_settle"] + sched["n_record"]).astype(np.int64).T
    dt_settle, dt_record = np.asarray(sched["dt_settle"]).T, np.asarray(sched["dt_record"]).T
    ok = out["status"] == 0
    if np.any(steps[ok] != np.broadcast_to(expected[:, None, :], steps.shape)[ok]):
        raise RuntimeError("internal: diffrax took a different number of steps than scheduled")
    if "end_state" in out:
        data_vars["end_state"] = (dims + ("state",), out["end_state"].astype(np.float64))
    # per member (its own step rule); a single sweep drops the member dim below
    data_vars["steps_per_speed"] = (("member", "speed"), np.ascontiguousarray(expected))
    data_vars["dt_settle"] = (("member", "speed"), np.ascontiguousarray(dt_settle, np.float64))
    data_vars["dt_record"] = (("member", "speed"), np.ascontiguousarray(dt_record, np.float64))
    coords = {
        "speed": ("speed", np.asarray(sched["speeds"], dtype=np.float64)),
        "direction": ("direction", np.array(["up", "down"])),
    }
    if any(name in out for name in ORDER_VARIABLES):
        coords["order"] = ("order", np.array([order_label(o) for o in orders]))
        coords["order_p"] = ("order", np.array([o[0] for o in orders], dtype=np.int64))
        coords["order_q"] = ("order", np.array([o[1] for o in orders], dtype=np.int64))
    coords["member"] = ("member", np.arange(n))
    for gname in ("rotor", "bearing", "operating", "thermal"):
        group = getattr(batch, gname)
        for fname, meta in group_meta(type(group)).items():
            values = np.asarray(getattr(group, fname))
            if values.ndim and np.any(values != values[0]):
                coords[fname] = ("member", values)
    if "end_state" in out:
        coords["state"] = ("state", np.array([c for c, _ in END_STATE]))
        coords["state_units"] = ("state", np.array([u for _, u in END_STATE]))
    ds = xr.Dataset(data_vars, coords=coords)
    for name in ds.data_vars:
        if name == "end_state":
            ds[name].attrs.update(_END_STATE_ATTRS)
            continue
        units, long_name = {**VARIABLES, **ORDER_VARIABLES}[name]
        ds[name].attrs.update(units=units, long_name=long_name)
    for name, (units, long_name) in _COORDS.items():
        if name in ds.coords:
            ds[name].attrs.update(long_name=long_name, **({"units": units} if units else {}))
    ds["member"].attrs.update(long_name="batch member")
    if "state" in ds.coords:
        ds["state"].attrs.update(long_name="component of the state (Eq. 1) and phases")
        ds["state_units"].attrs.update(long_name="units of each state component")
    for gname in ("rotor", "bearing", "operating", "thermal"):
        for fname, meta in group_meta(type(getattr(batch, gname))).items():
            if fname in ds.coords:
                ds[fname].attrs.update(units=meta.unit, long_name=meta.description, source=meta.source)
    ds.attrs.update(provenance_attrs(batch, config, record))
    ds["status"].attrs.update(flag_attrs(Status, ds.attrs["status_codes"], "status_flag"))
    if not batched:
        ds = ds.isel(member=0, drop=True)
        ds = ds.drop_vars([c for c in ds.coords if c not in ("speed", "direction", "state", "state_units", "order", "order_p", "order_q")], errors="ignore")
        return with_member_table(ds, batch, 0)
    return with_member_table(ds, batch, xr.DataArray(np.arange(n), dims="member"))


def params_from_dataset(ds: xr.Dataset) -> Params:
    """The parameters a result was computed with (its member table,
    :func:`~dualrotor_jax._results.members.result_members`): one set for a result
    without grid dims (a single sweep), else a batch with one member per grid point,
    in the order of ``ds["parameter_set_index"].values.ravel()`` (a batch sweep: along
    ``member``)."""
    sets, index = result_members(ds)
    if index.ndim == 0:
        return take_members(sets, int(index))
    return take_members(sets, np.asarray(index.values).reshape(-1))
