"""Checks and the step schedule of a batch, before anything is compiled.

A batch shares its speed grid; each member steps by its own rule (docs/model.md
section 3), so that its result does not depend on the batch it is in. The schedule is
computed once, in NumPy, from the validated speeds and the members' parameters;
:func:`check_physics` refuses points the model cannot integrate.
"""

from __future__ import annotations

import numpy as np

from .._params.errors import InputError
from .._params.bounds import check_speed_bounds
from .._params.groups import Params
from .._params.limits import MAX_SPEEDS
from .._params.units import ANGULAR_SPEED_HELP, angular_speed
from .._physics.trig import MAX_ARGUMENT
from .config import SweepConfig, member_schedule

__all__ = ["MAX_SPEEDS", "check_speeds", "check_physics", "make_schedule", "take_schedule", "WINDOWS"]




def _speed_array(speeds) -> np.ndarray:
    """``speeds`` as a float64 array (rad/s); strings with units (``"100 Hz"``,
    ``"6000 rpm"``) are read as angular speeds; a boolean is never a speed."""
    if speeds is None or isinstance(speeds, (str, bytes)):
        raise InputError(f"speeds = {speeds!r}: expected a list or array of LP speeds ({ANGULAR_SPEED_HELP}).")
    if isinstance(speeds, (list, tuple)):
        if len(speeds) > MAX_SPEEDS:
            raise InputError(f"speeds: {len(speeds)} speeds, more than the {MAX_SPEEDS} a study may have; split the range.")
        if any(isinstance(v, str) or isinstance(v, (bool, np.bool_)) or v is None for v in speeds):
            return np.asarray([angular_speed(v, name=f"speeds[{i}]") for i, v in enumerate(speeds)], dtype=np.float64)
    a = np.asarray(speeds)
    if a.dtype.kind == "b":
        raise InputError("speeds: an array of booleans is not a list of speeds.")
    if a.dtype.kind not in "fiu":
        raise InputError(f"speeds: expected a 1-D array of LP speeds ({ANGULAR_SPEED_HELP}), got {type(speeds).__name__} of {a.dtype}.")
    return a.astype(np.float64)


def check_speeds(speeds, *, allow_out_of_bounds: bool = False) -> np.ndarray:
    """Validate an LP speed grid (rad/s): 1-D, finite, positive, strictly increasing,
    at most :data:`MAX_SPEEDS` long and, unless ``allow_out_of_bounds``, within the
    physical bounds :data:`~dualrotor_jax._params.bounds.SPEED_BOUND`. Numbers are
    rad/s; strings carry their unit."""
    a = _speed_array(speeds)
    if a.ndim != 1 or a.size == 0:
        raise InputError(f"speeds: expected a non-empty 1-D array of LP speeds (rad/s), got shape {a.shape}.")
    if a.size > MAX_SPEEDS:
        raise InputError(f"speeds: {a.size} speeds, more than the {MAX_SPEEDS} a study may have; split the range.")
    if not np.all(np.isfinite(a)):
        raise InputError(f"speeds: every LP speed must be finite (rad/s); got {float(a[~np.isfinite(a)][0])}.")
    if np.any(a <= 0):
        raise InputError(f"speeds: LP speeds must be > 0 rad/s; got {float(a[a <= 0][0]):g}.")
    if np.any(np.diff(a) <= 0):
        i = int(np.argmax(np.diff(a) <= 0))
        raise InputError(
            f"speeds: must be strictly increasing (the run-up order); speeds[{i}] = "
            f"{float(a[i]):.15g} is followed by {float(a[i + 1]):.15g}."
        )
    if not allow_out_of_bounds:
        check_speed_bounds(a)
    return a


def check_physics(batch: Params) -> None:
    """Refuse parameter points the model cannot integrate, before compiling."""
    Kb = np.asarray(batch.bearing.Kb)
    g = np.asarray(batch.rotor.g)
    bad = (Kb == 0) & (g > 0)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(
            f"member {i}: Kb = 0 with gravity on (g = {g[i]} m/s^2): the HP rotor, held "
            "by k3 at one point, has no tilt stiffness without the bearing and so no "
            "equilibrium under gravity. Set g = 0 for the linear (decoupled) check."
        )


def make_schedule(batch: Params, speeds: np.ndarray, config: SweepConfig) -> dict:
    """The per-speed windows and steps of every member of ``batch``, each by its own
    step rule (:func:`~dualrotor_jax._engine.config.member_schedule`): ``speeds``
    (rad/s) over speeds, ``n_settle``, ``dt_settle`` (s), ``n_record``, ``dt_record``
    (s) of shape ``(speeds, members)``. Windows beyond the phase range, then windows of
    too many steps, are refused first."""
    record_s = config.record_revolutions * 2 * np.pi / np.asarray(speeds)
    _check_phase_range(batch, speeds, config.settle_time, 0.5 * record_s)
    n_settle, dt_settle, n_record, dt_record = member_schedule(
        config, speeds, batch.operating.lam, batch.bearing.Nb, batch.bearing.r_i, batch.bearing.r_o
    )
    return {
        "speeds": speeds,
        "n_settle": n_settle,
        "dt_settle": dt_settle,
        "n_record": n_record,
        "dt_record": dt_record,
    }


#: The per-member entries of a schedule (arrays ``(speeds, members)``).
WINDOWS = ("n_settle", "dt_settle", "n_record", "dt_record")


def take_schedule(schedule: dict, members, size: int | None = None) -> dict:
    """The schedule of the ``members`` (indices) of a batch, padded to ``size`` members
    by repeating the last one's windows (as :func:`~dualrotor_jax._params.batch.pad_batch`
    pads the parameters)."""
    idx = list(members)
    idx += idx[-1:] * ((len(idx) if size is None else size) - len(idx))
    return {"speeds": schedule["speeds"], **{k: np.asarray(schedule[k])[:, idx] for k in WINDOWS}}


def _check_phase_range(batch: Params, speeds, settle_s, half_record_s) -> None:
    """The phases within a window reach ``2 pi + omega T``; refuse a schedule beyond
    the range where :func:`~dualrotor_jax._physics.trig.sincos` is accurate."""
    lam = np.abs(np.atleast_1d(batch.operating.lam))
    fastest = np.asarray(speeds) * max(1.0, float(lam.max()))  # |omega_c| lies between omega1 and omega2
    reach = float(np.max(2 * np.pi + fastest * np.maximum(settle_s, half_record_s)))
    if reach > MAX_ARGUMENT:
        raise InputError(
            f"windows too long for the speeds: phases reach {reach:.3g} rad within one window, "
            f"beyond {MAX_ARGUMENT:.3g} rad where the phase sine/cosine stays accurate; "
            "shorten settle_time or record_revolutions."
        )
