"""The response type of an operating point: periodic, quasi-periodic or other, from
its Poincare section once per LP revolution and its combination lines.

*periodic* if the state sampled once per LP revolution (displacements and
velocities / omega_1 of both rotors) repeats after ``m <= 24`` revolutions to within
``period_tol`` (default 2 % of the RMS displacement: the roller passing leaves a
ripple of ~0.5 % on a periodic response); the period ``m`` is recorded: at
lambda = 6/5 a response holding both f_L and f_H repeats after the common period,
m = 5, and is periodic in this strict sense. Else *quasi-periodic* if the identified
combination lines carry at least ``quasi_fraction`` (default 99 %) of the
displacement variance (a two-frequency torus); else *other* (chaotic or rattling,
broadband, a third frequency, or not settled).
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import xarray as xr

from .signals import DISPLACEMENTS, section_coordinates

__all__ = [
    "RESPONSE_TYPES",
    "ClassifierOptions",
    "Response",
    "classify_recording",
    "classify_response",
]

#: Values of ``response_type``.
RESPONSE_TYPES = ("periodic", "quasi-periodic", "other")

_MAX_PERIOD = 24


@dataclasses.dataclass(frozen=True)
class ClassifierOptions:
    """Thresholds of the classifier: ``period_tol`` (-, of the RMS displacement) and
    ``quasi_fraction`` (-, of the displacement variance)."""

    period_tol: float = 0.02
    quasi_fraction: float = 0.99

    def record(self) -> str:
        """The thresholds and the longest period tried, as JSON (the dataset's attrs)."""
        return json.dumps({
            "period_tol": self.period_tol, "quasi_fraction": self.quasi_fraction,
            "max_period_revolutions": _MAX_PERIOD,
        })


@dataclasses.dataclass(frozen=True, eq=False)
class Response:
    """The classified response of a recorded window.

    ``response_type`` (one of :data:`RESPONSE_TYPES`); ``period_revolutions`` (LP
    revolutions, 0: not periodic); ``return_errors`` over lags 1, 2, ... (-, of the
    RMS displacement); ``line_power_fraction`` (-): the displacement variance's share
    in the identified lines; ``section_points_lp`` / ``section_points_hp``: visibly
    distinct Poincare points once per LP / HP revolution.
    """

    response_type: str
    period_revolutions: int
    return_errors: np.ndarray
    line_power_fraction: float
    section_points_lp: int
    section_points_hp: int


def _section_state(positions: np.ndarray, velocities: np.ndarray, omega1: float) -> np.ndarray:
    """The section's coordinates: displacements (m) and velocities / omega_1 (m)."""
    return np.concatenate([positions, velocities / omega1], axis=1)


def _distinct_section_points(points: np.ndarray, tol: float) -> int:
    """Number of visibly distinct points of a section (greedy clustering at ``tol``)."""
    centres = points[:0]
    for pt in points:
        if centres.shape[0] == 0 or np.min(np.linalg.norm(centres - pt, axis=1)) > tol:
            centres = np.concatenate([centres, pt[None]])
    return int(centres.shape[0])


def _return_errors(section: np.ndarray, scale: float, max_period: int) -> np.ndarray:
    """``e[m-1] = max_k |P(k+m) - P(k)| / scale`` for ``m = 1..max_period``."""
    K = section.shape[0]
    out = []
    for m in range(1, max_period + 1):
        if K - m < 3:
            break
        out.append(np.max(np.linalg.norm(section[m:] - section[:-m], axis=1)) / scale)
    return np.array(out)


def _classify_section(section, scale, line_fraction, options: ClassifierOptions):
    """``(response_type, period_revolutions, return_errors)``; the errors are over the
    lags ``m = 1..min(24, K // 3)`` of a section of ``K`` revolutions."""
    lags = min(_MAX_PERIOD, section.shape[0] // 3)
    if not np.isfinite(scale) or not np.all(np.isfinite(section)):
        return "other", 0, np.full(lags, np.nan)
    if scale == 0:
        return "periodic", 1, np.zeros(lags)
    errors = _return_errors(section, scale, lags)
    hits = np.nonzero(errors <= options.period_tol)[0]
    if hits.size:
        return "periodic", int(hits[0]) + 1, errors
    if line_fraction >= options.quasi_fraction:
        return "quasi-periodic", 0, errors
    return "other", 0, errors


def classify_recording(lp_states: np.ndarray, hp_states: np.ndarray, omega1: float, variances: dict,
                       line_power: dict, options: ClassifierOptions) -> Response:
    """Classify a recorded window from its states once per LP and once per HP
    revolution (``(revolutions, 16)``), the LP speed ``omega1`` (rad/s), each
    displacement's variance over the window (m^2) and the variance in its identified
    lines (m^2)."""
    disp_var = sum(variances[n] for n in DISPLACEMENTS)
    line_fraction = sum(line_power[n] for n in DISPLACEMENTS) / disp_var if disp_var > 0 else 1.0
    scale = math.sqrt(disp_var)
    lp_positions, lp_velocities = section_coordinates(lp_states)
    section = _section_state(lp_positions, lp_velocities, omega1)
    kind, period, errors = _classify_section(section, scale, line_fraction, options)
    visible = 0.01 * scale if scale > 0 else 0.0
    hp_positions, _ = section_coordinates(hp_states)
    return Response(kind, period, errors, line_fraction,
                    _distinct_section_points(lp_positions, visible), _distinct_section_points(hp_positions, visible))


def classify_response(ds: xr.Dataset, *, period_tol: float | None = None,
                      quasi_fraction: float | None = None) -> str:
    """Periodic / quasi-periodic / other, from an operating point's dataset
    (:func:`~dualrotor_jax.analyze_point`): its Poincare section once per LP
    revolution and its identified spectral lines.

    *periodic*: the section (displacements and velocities/omega_1 of both rotors)
    repeats after ``m <= 24`` LP revolutions within ``period_tol`` of the RMS
    displacement; *quasi-periodic*: it does not, but the combination lines
    ``p f_L + q f_H`` carry at least ``quasi_fraction`` of the displacement variance;
    *other*: neither. Defaults: the thresholds the dataset was made with.
    """
    if "branch" in ds.dims:
        raise ValueError("classify_response: select one branch first (ds.sel(branch=...)).")
    cfg = json.loads(ds.attrs["classifier"])
    options = ClassifierOptions(
        period_tol=cfg["period_tol"] if period_tol is None else period_tol,
        quasi_fraction=cfg["quasi_fraction"] if quasi_fraction is None else quasi_fraction,
    )
    section = _section_state(ds["poincare_lp_position"].values, ds["poincare_lp_velocity"].values,
                             float(ds["speed"]))
    scale = math.sqrt(sum(float(ds[n].var()) for n in DISPLACEMENTS))
    kind, _, _ = _classify_section(section, scale, float(ds["line_power_fraction"]), options)
    return kind
