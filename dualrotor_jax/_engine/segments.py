"""The speed scan in segments: one compiled ``lax.scan`` over a block of speeds, run
block after block with the state carried from one to the next.

A scan over ``total`` speed steps is cut into blocks of :func:`segment_length` steps
(a fixed length per run; the last block padded with copies of the last speed's
schedule that take no RK4 step, whose outputs are dropped: the carry after the last
block is not used).
Each block runs through the same compiled program, so a run compiles one segment
program whatever its number of speeds, and between blocks the host can report
progress with no callback inside the program. A segment computes exactly what the
same steps compute inside one scan: the results are bitwise those of a single
scan over every speed (``tests/test_progress.py``).
"""

from __future__ import annotations

from collections.abc import Callable

import jax
import numpy as np

__all__ = ["segment_length", "blocks", "run_segments", "SEGMENTS", "MIN_SEGMENT", "STEP_COUNTS"]

#: Segments a scan is cut into, about (fewer where that would make them shorter
#: than :data:`MIN_SEGMENT` steps).
SEGMENTS = 16

#: Fewest speed steps per segment: a ``lax.scan`` of one step is compiled as a
#: straight-line program, which XLA may fuse differently from a loop body.
MIN_SEGMENT = 2

#: Positions of the step counts ``n_settle`` and ``n_record`` in a schedule
#: ``(omega1, n_settle, dt_settle, n_record, dt_record)``: a padded step has none, so
#: padding costs no integration.
STEP_COUNTS = (1, 3)


def segment_length(total: int) -> int:
    """Speed steps per segment for a scan of ``total`` steps."""
    return max(MIN_SEGMENT, -(-int(total) // SEGMENTS))


def blocks(schedule: tuple, length: int, axis: int = 0) -> list[tuple]:
    """``schedule`` (``(omega1, n_settle, dt_settle, n_record, dt_record)``, arrays with
    the speed steps along ``axis``) cut into blocks of ``length`` steps; the last block
    padded with copies of the last step with zero step counts (:data:`STEP_COUNTS`)."""
    total = np.shape(schedule[0])[axis]
    n = max(1, -(-total // length))
    padded = []
    for k, a in enumerate(schedule):
        a = np.asarray(a)
        ax = axis if a.ndim > axis else 0
        pad = [(0, 0)] * a.ndim
        pad[ax] = (0, n * length - a.shape[ax])
        padded.append((np.pad(a, pad, mode="constant") if k in STEP_COUNTS else np.pad(a, pad, mode="edge"), ax))
    return [tuple(np.ascontiguousarray(np.take(a, np.arange(i * length, (i + 1) * length), axis=ax))
                  for a, ax in padded) for i in range(n)]


def run_segments(segment: Callable, carry, schedule_blocks: list, *, axis: int = 0, total: int,
                 on_segment: Callable[[int], None] | None = None):
    """``segment(block, carry) -> (carry, outputs)`` over every block in turn; the
    outputs concatenated along ``axis`` (their speed-step axis) and cut to ``total``
    steps, as NumPy arrays. ``on_segment(steps)`` after each block, with the real
    (not padded) steps it held."""
    outs, done = [], 0
    for block in schedule_blocks:
        carry, out = segment(block, carry)
        out = jax.block_until_ready(out)
        length = np.shape(jax.tree.leaves(out)[0])[axis]
        steps = min(length, total - done)
        done += steps
        outs.append(out)
        if on_segment is not None:
            on_segment(steps)
    cut = [slice(None)] * axis + [slice(0, total)]
    return jax.tree.map(lambda *xs: np.concatenate([np.asarray(x) for x in xs], axis=axis)[tuple(cut)], *outs)
