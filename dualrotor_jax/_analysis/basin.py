"""Basin stability: which branch a start state reaches, and how often.

A state integrated at a fixed speed through a sweep's settle and record windows ends
on one of the responses the run-up / run-down sweep finds at that speed. Each sample
is classified by its record-window statistics (``dynamic_load``, ``amplitude_lp``,
``amplitude_hp``) against the two sweep branches at the same speed:

- where the two branches differ (the relative distance between them, below, exceeds
  ``rtol``) the speed is *bistable*: a sample within ``rtol`` of a branch, and
  nearer to it than to the other, is ``"upper"`` (the branch with the larger dynamic
  load) or ``"lower"``;
- where they agree the speed has one branch: a sample within ``rtol`` of it is
  ``"single"``;
- any other sample, and any that failed (``status != 0``), is ``"neither"``.

The default tolerance, 0.4, admits the scatter of one record window on a rattling
lower branch (its dynamic load and amplitudes vary by up to ~30 % between windows
from different starts) and stays below the distance between the branches of the
defaults' two loops (~0.8).

The relative distance of statistics ``x`` from a branch ``r`` is
``max_j |x_j - r_j| / max(|up_j|, |down_j|)`` over the three statistics ``j``
(normalised by the larger of the two branches, so that both branches are measured on
one scale). The probability of each outcome is the fraction of samples taking it,
with its 95 % Wilson interval (:func:`~dualrotor_jax._analysis.ensemble.wilson_interval`).
"""

from __future__ import annotations

import numpy as np

from .ensemble import wilson_interval

__all__ = ["OUTCOMES", "FEATURES", "MATCH_RTOL", "classify_samples", "outcome_probabilities"]

#: The outcomes a sample is classified onto, in the order of their codes 0..3.
OUTCOMES = ("upper", "lower", "single", "neither")
#: Record-window statistics compared with the sweep's branches.
FEATURES = ("dynamic_load", "amplitude_lp", "amplitude_hp")
#: Default tolerance of a match: relative distance from a branch (see above).
MATCH_RTOL = 0.4


def _distance(x: np.ndarray, r: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Relative distance ``max_j |x_j - r_j| / scale_j``; features on the last axis."""
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.abs(x - r) / scale
    return np.where(np.isnan(d), np.inf, d).max(axis=-1)


def classify_samples(samples: np.ndarray, up: np.ndarray, down: np.ndarray, *, status=None,
                     rtol: float = MATCH_RTOL) -> tuple[np.ndarray, np.ndarray]:
    """``(outcome, bistable)``: each sample's outcome code (index into
    :data:`OUTCOMES`) and, per point, whether its two branches differ.

    ``samples``: statistics ``(..., sample, features)``; ``up``, ``down``: the two
    sweep branches' statistics ``(..., features)``; ``status``: ``(..., sample)``,
    nonzero for a failed sample. ``rtol``: the match tolerance (> 0, < 1).
    """
    samples, up, down = (np.asarray(a, np.float64) for a in (samples, up, down))
    scale = np.maximum(np.abs(up), np.abs(down))
    scale = np.where(scale > 0, scale, np.finfo(float).tiny)
    bistable = _distance(up, down, scale) > rtol
    upper_is_up = up[..., 0] >= down[..., 0]
    hi = np.where(upper_is_up[..., None], up, down)[..., None, :]
    lo = np.where(upper_is_up[..., None], down, up)[..., None, :]
    d_hi, d_lo = _distance(samples, hi, scale[..., None, :]), _distance(samples, lo, scale[..., None, :])
    two = bistable[..., None]
    outcome = np.full(samples.shape[:-1], OUTCOMES.index("neither"), np.int8)
    outcome[two & (d_hi <= rtol) & (d_hi <= d_lo)] = OUTCOMES.index("upper")
    outcome[two & (d_lo <= rtol) & (d_lo < d_hi)] = OUTCOMES.index("lower")
    outcome[~two & (np.minimum(d_hi, d_lo) <= rtol)] = OUTCOMES.index("single")
    if status is not None:
        outcome[np.asarray(status) != 0] = OUTCOMES.index("neither")
    return outcome, bistable


def outcome_probabilities(outcome: np.ndarray, axis: int = -1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(probability, lo, hi)`` of each outcome over ``axis`` (the samples): the
    fraction of samples taking it and its 95 % Wilson interval, the outcomes on a new
    last axis (:data:`OUTCOMES`)."""
    outcome = np.moveaxis(np.asarray(outcome), axis, -1)
    n = outcome.shape[-1]
    counts = np.stack([(outcome == k).sum(axis=-1) for k in range(len(OUTCOMES))], axis=-1)
    lo, hi = wilson_interval(counts, np.full(counts.shape, n))
    return counts / n, lo, hi
