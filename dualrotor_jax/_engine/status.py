"""Per-member, per-speed status codes: a bit field (0 = ok).

A failed member's later speeds carry its bits too (the continuation passes a broken
state on), while every other member is unaffected.
"""

from __future__ import annotations

import enum

__all__ = ["Status", "status_table"]


class Status(enum.IntFlag):
    """Bits of the ``status`` variable of a sweep."""

    OK = 0
    #: The gravity equilibrium the run-up starts from was not found (e.g. Kb = 0 with
    #: gravity on: the HP rotor has no tilt stiffness).
    NO_EQUILIBRIUM = 1
    #: The state became NaN or infinite.
    NONFINITE = 2
    #: A rotor amplitude exceeded ``SweepConfig.amplitude_bound``.
    AMPLITUDE_BOUND = 4
    #: diffrax reported a failed solve.
    SOLVER_FAILED = 8
    #: The thermal network's iterative solve did not converge.
    THERMAL_NOT_CONVERGED = 16


def status_table() -> str:
    """``'1: NO_EQUILIBRIUM, 2: NONFINITE, ...'``: the code table stored in results."""
    return ", ".join(f"{int(s)}: {s.name}" for s in Status if s.value)
