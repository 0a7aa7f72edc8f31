"""Sizes a user can set, checked against memory and against the speed grid before anything runs.

Every count or resolution that decides how much is allocated (a study's members and
speeds, a refinement's fine speeds, an operating point's recorded window, the samples
and replicas of an ensemble) is checked here, in milliseconds, so that a typo
(``1e-9`` for ``1``, ``100000000`` revolutions) is one clear refusal instead of a
``MemoryError`` or a kill for memory after minutes of work. The memory allowed is
half this machine's physical memory (:func:`memory_limit`).
"""

from __future__ import annotations

import math
import os

import numpy as np

from .errors import InputError

__all__ = ["memory_limit", "check_memory", "check_count", "check_refinement", "speed_range", "MAX_REFINE_SPEEDS",
           "MAX_SPEEDS"]

#: Start states per speed and grid point of a basin-stability estimate, by default.
DEFAULT_SAMPLES = 64

#: Most LP speeds one sweep or study may have (a sanity bound: each speed is a settle
#: and a record window, about 2 x 10^4 steps at the defaults).
MAX_SPEEDS = 100_000

#: Most fine speeds a refinement integrates per jump (twice the bracket, the step of
#: the grid, over the resolution: a 10 rad/s grid refines down to 0.002 rad/s).
MAX_REFINE_SPEEDS = 10_000


def memory_limit() -> float:
    """Bytes a run may take: half this machine's physical memory."""
    try:
        return 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - exotic platforms
        return 8e9


def check_memory(nbytes: float, what: str, fix: str, *, limit: float | None = None) -> float:
    """Refuse ``what`` if it needs more than ``limit`` bytes (default
    :func:`memory_limit`), saying how much and ``fix`` (what to change)."""
    limit = memory_limit() if limit is None else limit
    if not nbytes <= limit:
        raise InputError(
            f"{what} would take about {nbytes / 1e9:.3g} GB of memory, more than the {limit / 1e9:.3g} GB "
            f"allowed (half this machine's memory); {fix}."
        )
    return float(nbytes)


def check_count(name: str, value, minimum: int = 1, *, bytes_each: float = 0.0, fix: str = "") -> int:
    """A count a user sets (``--revolutions``, samples, replicas): an int (never a
    bool or a float) ``>= minimum`` whose ``value * bytes_each`` fits in memory."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} = {value!r}: expected a whole number >= {minimum}.")
    if value < minimum:
        raise InputError(f"{name} = {int(value)}: expected a whole number >= {minimum}.")
    if bytes_each:
        check_memory(float(value) * bytes_each, f"{name} = {int(value)}", fix or f"choose a smaller {name}")
    return int(value)


def check_refinement(resolution: float, speeds, what: str = "--refine-jumps") -> float:
    """Refuse a jump-refinement resolution (rad/s) that is not finer than the grid's
    largest step ``speeds`` (nothing to refine) or so fine that a jump would take more
    than :data:`MAX_REFINE_SPEEDS` fine speeds."""
    speeds = np.asarray(speeds, dtype=np.float64).ravel()
    if not (isinstance(resolution, (int, float, np.floating, np.integer)) and math.isfinite(resolution) and resolution > 0):
        raise InputError(f"{what} {resolution!r}: must be a finite speed > 0 (rad/s).")
    if speeds.size < 2:
        raise InputError(f"{what} {resolution:g} rad/s: the grid has one speed, so there is no jump to refine.")
    step = float(np.max(np.diff(speeds)))
    if resolution >= step:
        raise InputError(
            f"{what} {resolution:g} rad/s is not finer than the grid's step ({step:g} rad/s): nothing to refine; "
            f"choose a resolution below {step:g} rad/s (e.g. {step / 10:g})."
        )
    fine = 2 * math.ceil(step / resolution - 1e-9)
    if fine > MAX_REFINE_SPEEDS:
        finest = 2 * step / MAX_REFINE_SPEEDS
        raise InputError(
            f"{what} {resolution:g} rad/s: a jump would take {fine:.3g} fine speeds (twice the grid's step "
            f"{step:g} rad/s over the resolution), more than the {MAX_REFINE_SPEEDS} allowed; choose a resolution "
            f"of at least {finest:.3g} rad/s."
        )
    return float(resolution)


def speed_range(start: float, stop: float, step: float, what: str = "speeds") -> np.ndarray:
    """The speeds ``start, start + step, ...`` up to ``stop`` included (rad/s), counted
    before anything is allocated: finite, ``step > 0``, ``stop >= start``, a step no
    larger than the range (unless ``start == stop``, one speed), at most
    :data:`MAX_SPEEDS` speeds."""
    for label, v in (("START", start), ("STOP", stop), ("STEP", step)):
        if not math.isfinite(v):
            raise InputError(f"{what}: {label} = {v}: expected a finite speed (rad/s).")
    if step <= 0:
        raise InputError(f"{what}: STEP = {step:g} rad/s: must be > 0.")
    if stop < start:
        raise InputError(f"{what}: STOP ({stop:g} rad/s) is below START ({start:g} rad/s); the run-up goes up: "
                         "give the lower speed first.")
    if stop > start and step > stop - start:
        raise InputError(f"{what}: STEP ({step:g} rad/s) is larger than the range {start:g} to {stop:g} rad/s, which "
                         "would give one speed; choose a smaller step (or START = STOP for one speed).")
    count = math.floor((stop - start) / step + 1e-9) + 1
    if not count <= MAX_SPEEDS:
        raise InputError(f"{what}: {start:g} to {stop:g} by {step:g} rad/s gives {count:.3g} speeds, more than the "
                         f"{MAX_SPEEDS} a study may have; choose a larger step or a smaller range.")
    return start + step * np.arange(int(count))
