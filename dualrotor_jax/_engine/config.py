"""Solver configuration of a sweep: step-size rule and window lengths (docs/model.md 3).

The defaults are the cheapest setting that passed the convergence rule of the
project (``benchmarks/convergence.py``; numbers in ``docs/convergence.md``):
dynamic load and amplitudes within 0.5 % of a run with twice the steps and twice
the windows, and jump speeds moved by at most one speed step.
"""

from __future__ import annotations

import math

import equinox as eqx
import numpy as np

from .._params.errors import InputError
from .orders import DEFAULT_ORDERS, check_user_orders, order_label, tracked_orders

__all__ = ["SweepConfig"]


class SweepConfig(eqx.Module):
    """How each speed of a sweep is integrated.

    Attributes
    ----------
    steps_per_period : int
        Fixed RK4 steps per period of the fastest excitation, the roller-passing
        frequency ``Nb |omega_c|`` (or ``|omega_1|``, ``|omega_2|`` if faster), of
        each member on its own: its steps never depend on the batch it is in (-).
    max_dt : float
        Upper bound of the step (s), so that the bearing's contact modes stay
        resolved at low speed.
    settle_time : float
        Settle window per speed (s): decay of the transient after the speed step.
        Seconds, not revolutions, are what damping needs (time constants 2m/c).
    record_revolutions : int
        Record window per speed in LP revolutions (-). A whole number of common
        periods where lambda is rational: 20 LP revolutions hold 4 common periods
        at lambda = 6/5, 2 at 11/10, 1 at 23/20, 5 at 5/4.
    amplitude_bound : float
        A rotor RMS amplitude above this (m) marks the member as failed
        (``Status.AMPLITUDE_BOUND``); 100 times the default clearance.
    orders : tuple of (p, q)
        Orders ``p omega1 + q omega2`` tracked in the record window besides 1xLP
        ``(1, 0)`` and 1xHP ``(0, 1)``, which every sweep tracks: e.g. ``((-1, 2),)``
        for ``2 omega2 - omega1`` ("2xHP-1xLP"). Integers, ``|p|, |q| <= 20``
        (``dualrotor_jax._engine.orders``; docs/model.md section 3).
    """

    steps_per_period: int = eqx.field(default=16, static=True)
    max_dt: float = eqx.field(default=5e-5, static=True)
    settle_time: float = eqx.field(default=0.35, static=True)
    record_revolutions: int = eqx.field(default=20, static=True)
    amplitude_bound: float = eqx.field(default=1e-3, static=True)
    orders: tuple = eqx.field(default=(), static=True)

    def __post_init__(self):
        self.orders = check_user_orders(self.orders)

    def __check_init__(self):
        checks = [
            ("steps_per_period", self.steps_per_period, _integer(self.steps_per_period) and self.steps_per_period >= 4, "an integer >= 4"),
            ("max_dt", self.max_dt, _finite(self.max_dt) and self.max_dt > 0, "a finite number > 0 (s)"),
            ("settle_time", self.settle_time, _finite(self.settle_time) and self.settle_time >= 0, "a finite number >= 0 (s)"),
            ("record_revolutions", self.record_revolutions, _integer(self.record_revolutions) and self.record_revolutions >= 1, "an integer >= 1"),
            ("amplitude_bound", self.amplitude_bound, _finite(self.amplitude_bound) and self.amplitude_bound > 0, "a finite number > 0 (m)"),
        ]
        for name, value, ok, text in checks:
            if not ok:
                raise InputError(f"SweepConfig.{name} = {value!r}: must be {text}.")

    def to_dict(self) -> dict:
        return {
            "solver": "RK4 (classical, fixed step, diffrax)",
            "step_rule": (
                "per member: dt = min(max_dt, 2 pi / (steps_per_period * "
                "max(Nb |omega_c|, |omega_1|, |omega_2|))), then shortened so that each "
                "window holds a whole number of steps"
            ),
            "steps_per_period": self.steps_per_period,
            "max_dt_s": self.max_dt,
            "settle_time_s": self.settle_time,
            "record_revolutions": self.record_revolutions,
            "amplitude_bound_m": self.amplitude_bound,
            "orders": [list(o) for o in tracked_orders(self.orders)],
            "order_labels": [order_label(o) for o in tracked_orders(self.orders)],
        }

    @classmethod
    def from_dict(cls, record: dict) -> SweepConfig:
        """The configuration a :meth:`to_dict` record describes (a result's
        ``attrs["solver"]`` or a study record's ``"solver"``)."""
        fields = {name: record[key] for name, key in _RECORD_KEYS.items() if key in record}
        if "orders" in record:  # the record lists every tracked order, the defaults first
            fields["orders"] = tuple(tuple(o) for o in record["orders"] if tuple(o) not in DEFAULT_ORDERS)
        return cls(**fields)


#: Field of :class:`SweepConfig` -> key of its :meth:`~SweepConfig.to_dict` record.
_RECORD_KEYS = {
    "steps_per_period": "steps_per_period",
    "max_dt": "max_dt_s",
    "settle_time": "settle_time_s",
    "record_revolutions": "record_revolutions",
    "amplitude_bound": "amplitude_bound_m",
}


def _finite(x) -> bool:
    if isinstance(x, (bool, np.bool_)):  # a boolean is never a number
        return False
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def _integer(x) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


#: Most fixed steps one window (settle or record) may take: 10^4 times the defaults'
#: ~10^4. Beyond it a run takes days, or the step counts overflow.
MAX_STEPS_PER_WINDOW = 10**8


def _fastest_frequency(speeds, lam, Nb, r_i, r_o):
    """The fastest of the LP, HP and roller-passing frequencies (rad/s), broadcast."""
    w2 = lam * speeds
    wc = (speeds * r_i + w2 * r_o) / (r_i + r_o)
    return np.maximum(np.maximum(Nb * np.abs(wc), np.abs(speeds)), np.abs(w2))


def _windows(config: SweepConfig, speeds, dt):
    """Step counts and steps of the settle and record windows for steps of at most
    ``dt`` (s), broadcast over ``speeds`` (rad/s, the last axis or one per row)."""
    settle = config.settle_time
    record = config.record_revolutions * 2 * np.pi / speeds
    most = max(float(np.max(settle / dt)), float(np.max(record / dt)))
    if not most <= MAX_STEPS_PER_WINDOW:
        raise InputError(
            f"solver settings give {most:.3g} steps in one window (settle_time or record_revolutions "
            f"over a step of {float(np.min(dt)):.3g} s), more than {MAX_STEPS_PER_WINDOW:.0e}; "
            "raise max_dt, lower steps_per_period or shorten the windows."
        )
    n_settle = np.ceil(settle / dt - 1e-9).astype(np.int64)
    dt_settle = np.where(n_settle > 0, settle / np.maximum(n_settle, 1), 0.0)
    # even, so that the record window splits into two equal halves
    n_record = (2 * np.ceil(record / (2 * dt) - 1e-9)).astype(np.int64)
    dt_record = record / n_record
    return n_settle, dt_settle, n_record, dt_record


def member_schedule(config: SweepConfig, speeds: np.ndarray, lam, Nb, r_i, r_o):
    """Per-speed windows and steps of each member, by its own step rule (NumPy,
    before compiling): a member's steps depend on its own ``lam``, ``Nb``, ``r_i``,
    ``r_o`` and on nothing else in its batch.

    ``speeds`` (rad/s) of shape ``(speeds,)``; the parameters scalars or arrays over
    members. Returns ``(n_settle, dt_settle, n_record, dt_record)`` of shape
    ``(speeds, members)``: step counts (int) and step sizes (s).
    """
    speeds = np.asarray(speeds, dtype=np.float64)[:, None]
    lam, Nb = np.atleast_1d(lam)[None, :], np.atleast_1d(Nb)[None, :]
    r_i, r_o = np.atleast_1d(r_i)[None, :], np.atleast_1d(r_o)[None, :]
    fastest = _fastest_frequency(speeds, lam, Nb, r_i, r_o)
    dt = np.minimum(config.max_dt, 2 * np.pi / (config.steps_per_period * fastest))
    return _windows(config, np.broadcast_to(speeds, dt.shape), dt)
