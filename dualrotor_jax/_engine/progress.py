"""The engine's side of progress reporting: what a driver tells a progress display.

The drivers run the speed scan as a sequence of compiled segments (each a
``lax.scan`` over a block of speeds, :mod:`.segments`) and tell a :class:`Reporter`,
between segments, how many speed steps are done: no host callback inside a
compiled program, so every program can be cached. A compile is reported as its own
phase (:func:`compiling`), so that an ETA can be taken from integration alone.

The reporter is passed explicitly (``progress=`` of the drivers); None reports to
nobody. Reports may arrive from several threads (shards integrated concurrently):
a reporter must be thread-safe.
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Iterator

__all__ = ["Reporter", "compiling"]

LOG = logging.getLogger(__name__)


class Reporter:
    """What the engine tells a progress display; every method may be a no-op.

    ``speeds_done(count)``: ``count`` speed steps (one speed in one direction, of
    one chunk) finished; fractions where a step is shared by shards."""

    def compile_started(self) -> None: ...

    def compile_finished(self, seconds: float) -> None: ...

    def speeds_done(self, count: float) -> None: ...


@contextlib.contextmanager
def compiling(reporter: Reporter | None, what: str = "the sweep program") -> Iterator[None]:
    """Mark a compilation: ``reporter`` hears when it starts and how long it took,
    and the log (INFO) too."""
    if reporter is not None:
        reporter.compile_started()
    start = time.perf_counter()
    try:
        yield
    finally:
        seconds = time.perf_counter() - start
        LOG.info("compiled %s in %.1f s", what, seconds)
        if reporter is not None:
            reporter.compile_finished(seconds)
