"""How big a study is, known before anything is allocated or compiled.

The members follow from the axis lengths (product, zip or one-at-a-time), the speeds
from their count, the steps from the step schedule of a few extreme members: so a
study too large for memory is refused in milliseconds, whatever its grid, and one
that would take hours says so (:func:`runtime_estimate`) before it starts.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._engine.rates import member_step_rate
from .._engine.schedule import make_schedule
from .._params.batch import stack_params
from .._params.errors import InputError
from .._params.groups import Params
from .axes import StudyAxis
from .plan import plan_study

__all__ = ["member_counts", "check_size", "estimate_memory", "RuntimeEstimate", "runtime_estimate"]

#: Bytes of results per (member, thermal combination, speed, direction): about 40
#: float64 variables, 12 more of order tracking (6 per order, 1xLP and 1xHP) and the
#: 19 numbers of the stored end state (``end_state``).
_BYTES_PER_POINT = 71 * 8
#: Bytes the plan holds per dynamic member before it runs (its parameter set and
#: its grid point: about 50 small arrays).
_BYTES_PER_MEMBER = 16_000


def member_counts(mode: str, axes: Sequence[StudyAxis]) -> tuple[int, int]:
    """``(members, thermal)``: at most how many dynamic members the study integrates
    (points equal to the base are shared, so a one-at-a-time study may need fewer)
    and the most thermal combinations one of its views evaluates on them."""
    dynamic = [len(a.values) for a in axes if not a.thermal_only]
    thermal = [len(a.values) for a in axes if a.thermal_only]
    if mode == "product":
        return math.prod(dynamic), math.prod(thermal)
    if mode == "zip":
        return (len(axes[0].values) if axes else 1), 1
    return max(sum(dynamic), 1), max(thermal, default=1)  # one-at-a-time


def estimate_memory(n_members: int, n_thermal: int, n_speeds: int, *, limit: float | None = None) -> int:
    """Refuse a study whose plan and results would not fit in memory (before running)."""
    need = n_members * n_thermal * n_speeds * 2 * _BYTES_PER_POINT + n_members * _BYTES_PER_MEMBER
    if limit is None:
        try:
            limit = 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError, AttributeError):  # pragma: no cover
            limit = 8e9
    if need > limit:
        raise InputError(
            f"the study would take about {need / 1e9:.1f} GB of memory for its members and results "
            f"({n_members} dynamic members x {n_thermal} thermal combinations x {n_speeds} speeds x 2 directions), "
            f"more than the {limit / 1e9:.1f} GB allowed (half this machine's memory); split the grid."
        )
    return need


def check_size(mode: str, axes: Sequence[StudyAxis], n_speeds: int) -> tuple[int, int]:
    """The member counts of :func:`member_counts`, refused if they cannot fit."""
    members, thermal = member_counts(mode, axes)
    estimate_memory(members, thermal, n_speeds)
    return members, thermal


#: Seconds allowed for compiling the engine, once per process and cold (a shape
#: compiled before loads from the compilation cache much faster).
_COMPILE_S = 20.0


def _seconds(n_chunks: int, size: int, threads: int, member_steps_per_member: float) -> float:
    """Integration time of ``n_chunks`` chunks of ``size`` members on ``threads`` threads,
    as :class:`~dualrotor_jax._study.executor.LocalExecutor` runs them: rounds of
    ``threads`` chunks, one per thread, and a last round of fewer chunks split over
    all threads."""
    full, rest = divmod(n_chunks, threads)
    seconds = full * size * member_steps_per_member / member_step_rate(size)
    if rest:
        per_thread = -(-rest * size // min(threads, rest * size))
        seconds += per_thread * member_steps_per_member / member_step_rate(per_thread)
    return seconds


@dataclass(frozen=True)
class RuntimeEstimate:
    """A rough, deliberately long, estimate of a study's integration time."""

    members: int
    padded_members: int
    n_speeds: int
    steps_per_speed: int  # the most of any speed (settle + record)
    member_steps: float
    rate: float  # member-steps/s assumed, all threads together
    seconds: float
    threads: int = 1

    def text(self) -> str:
        s = self.seconds
        when = f"{s:.0f} s" if s < 120 else f"{s / 60:.0f} min" if s < 7200 else f"{s / 3600:.1f} h"
        return (
            f"{self.members} dynamic member(s) x {self.n_speeds} speeds x 2 directions, up to "
            f"{self.steps_per_speed} steps per speed: {self.member_steps:.2g} member-steps, estimated "
            f"{when} (an estimate on the slow side: {self.rate:.2g} member-steps/s on "
            f"{self.threads} thread(s), and up to {_COMPILE_S:.0f} s to compile)"
        )


def _envelope(base: Params, axes: Sequence[StudyAxis]) -> Params:
    """The base, each dynamic axis at its extremes, and all axes at their largest
    magnitude at once: the members with the finest steps (each member steps by its
    own rule; a chunk runs to its members' largest step count)."""
    dynamic = [a for a in axes if not a.thermal_only]
    points = [{}] + [{a.name: v} for a in dynamic for v in (min(a.values), max(a.values))]
    points.append({a.name: max(a.values, key=abs) for a in dynamic})
    members = []
    for p in points:
        try:
            members.append(base.replace(**p))
        except InputError:  # a corner that is no member of a zip or one-at-a-time study
            continue
    return stack_params(members)


def runtime_estimate(study, threads: int = 1) -> RuntimeEstimate:
    """The integration time of a :class:`~dualrotor_jax.StudyDefinition` on ``threads``
    threads (or Dask workers) from its distinct members (its plan) and the step schedule
    of its extreme members (which also checks the steps per window and the phase
    range), before it runs."""
    members = plan_study(study).n_members
    speeds, chunk_size = study.speeds, study.chunk_size
    schedule = make_schedule(_envelope(study.base, study.axes), speeds, study.config)
    # a chunk's window runs to its members' largest step count: the envelope's, per speed
    steps = np.max((schedule["n_settle"] + schedule["n_record"]).astype(np.float64), axis=1)
    size = min(chunk_size, members)
    padded = -(-members // size) * size
    per_member = 2 * float(np.sum(steps))
    member_steps = padded * per_member
    threads = max(1, int(threads))
    integration = _seconds(padded // size, size, threads, per_member)
    return RuntimeEstimate(
        members=members, padded_members=padded, n_speeds=int(speeds.size), steps_per_speed=int(np.max(steps)),
        member_steps=member_steps, rate=member_steps / integration, seconds=integration + _COMPILE_S,
        threads=threads,
    )
