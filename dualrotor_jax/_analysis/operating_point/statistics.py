"""Window statistics of an operating point's recorded window, as the sweep defines
them (Eq. 3, docs/model.md section 3): RMS amplitudes of both rotors, the dynamic load
and the mean bearing force, over the whole window and over blocks as long as the
sweep's record window (whose scatter shows whether the response is stationary).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["signal_variances", "window_statistics", "block_statistics", "BLOCK_STATISTICS"]

#: The statistics also given per block, in order.
BLOCK_STATISTICS = ("amplitude_lp", "amplitude_hp", "dynamic_load")


def signal_variances(signals: dict) -> dict:
    """Each signal's variance about its mean over the samples (units squared)."""
    return {name: float(np.var(x)) for name, x in signals.items()}


def _rms_amplitudes(var: dict) -> dict:
    """RMS amplitudes (m) of the LP and HP rotors and the dynamic load of Eq. (3)
    (N), from the variances of ``x1, y1, x2, y2, Fx, Fy``."""
    return {
        "amplitude_lp": math.sqrt(var["x1"] + var["y1"]),
        "amplitude_hp": math.sqrt(var["x2"] + var["y2"]),
        "dynamic_load": math.sqrt(var["Fx"] + var["Fy"]),
    }


def window_statistics(variances: dict, Fx: np.ndarray, Fy: np.ndarray, n_contact: np.ndarray) -> dict:
    """The sweep's per-speed outputs over the whole window: :data:`BLOCK_STATISTICS`
    from ``variances``, then the mean bearing force (N) and the mean number of
    stressed rollers (-)."""
    return {
        **_rms_amplitudes(variances),
        "mean_force_x": float(np.mean(Fx)),
        "mean_force_y": float(np.mean(Fy)),
        "stressed_rollers": float(np.mean(n_contact)),
    }


def block_statistics(signals: dict, block_samples: int) -> dict:
    """:data:`BLOCK_STATISTICS` over consecutive blocks of ``block_samples`` samples
    (at least one block; a last partial block is dropped): name -> list over blocks."""
    N = next(iter(signals.values())).size
    blocks = {k: [] for k in BLOCK_STATISTICS}
    for k in range(max(1, N // block_samples)):
        sl = slice(k * block_samples, min((k + 1) * block_samples, N))
        for name, value in _rms_amplitudes(signal_variances({n: x[sl] for n, x in signals.items()})).items():
            blocks[name].append(value)
    return blocks
