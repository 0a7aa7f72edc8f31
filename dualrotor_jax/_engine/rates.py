"""The engine's integration rates, as the run-time estimates assume them.

A rate is in member-steps per second per thread (one RK4 step of one member), with
every thread busy; a larger batch per thread integrates faster per member.
``benchmarks/ci.py`` measures the engine's actual rates.
"""

from __future__ import annotations

import numpy as np

__all__ = ["RATES", "member_step_rate"]

#: ``((members per thread, member-steps/s), ...)``, interpolated log-log between the
#: entries. They are set on the slow side, so that an estimate errs long.
RATES = ((1, 3.8e5), (10, 7.5e5), (64, 9.5e5), (512, 1.05e6))


def member_step_rate(members_per_thread: float) -> float:
    """The assumed rate (member-steps/s per thread) of a batch of ``members_per_thread``
    members on each thread (:data:`RATES`, log-log interpolation, held at the ends)."""
    sizes, rates = zip(*RATES)
    return float(np.exp(np.interp(np.log(max(1.0, members_per_thread)), np.log(sizes), np.log(rates))))
