"""Progress of sweeps, studies, refinements, basin-stability runs and operating points,
and their log lines.

A run shows two phases: the compile of its programs (once per shape; a shape
compiled before loads from the cache in about a second), then the integration, one
step per speed and direction of every chunk, reported by the engine after each
segment of the speed scan (:mod:`._engine.segments`). The integration's rate and
ETA are those of the integration alone. Chunks run on Dask workers advance by whole
chunks.

Off unless asked (``progress=True``); the command line asks when stderr is a terminal.
Output goes to ``sys.stderr`` as it is when the run starts (a notebook's stream, a
terminal, a captured stream):

- on a terminal, and in Jupyter, a bar with an ETA (``tqdm``; in Jupyter with
  ``ipywidgets`` a widget, ``tqdm.notebook``, otherwise a text bar, never tqdm's
  ``IProgress not found`` warning);
- elsewhere (a log file, a batch job), lines: one at the start with the run-time
  estimate, then one at least every :data:`LINE_INTERVAL_S` seconds with the speed
  steps done and the ETA, and one at the end.

What ran and how long it took also goes to the ``dualrotor_jax`` logger (INFO).
:class:`StudyProgress` is the :class:`~dualrotor_jax._engine.progress.Reporter` the
drivers take (``progress=``).
"""

from __future__ import annotations

import logging
import sys
import threading
import time

import numpy as np

from ._engine.progress import Reporter
from ._engine.rates import member_step_rate

__all__ = ["StudyProgress", "bar_class", "in_notebook", "integration_estimate", "integration_seconds",
           "LINE_INTERVAL_S"]

#: tqdm's default bar with whole speed counts (reports of shards are fractions).
_BAR = "{l_bar}{bar}| {n:.0f}/{total_fmt} [{elapsed}<{remaining}, {rate_fmt}{postfix}]"

#: Off a terminal, the most seconds between two progress lines.
LINE_INTERVAL_S = 30.0

#: The fewest seconds between two redraws of a bar.
BAR_INTERVAL_S = 0.5

LOG = logging.getLogger(__name__)


def in_notebook() -> bool:
    """Whether this runs inside a Jupyter kernel."""
    try:
        from IPython import get_ipython

        shell = get_ipython()
        return shell is not None and "IPKernelApp" in shell.config
    except Exception:  # not in IPython
        return False


def bar_class():
    """``tqdm.notebook.tqdm`` inside a Jupyter kernel that has ipywidgets, else the
    plain text ``tqdm``."""
    if in_notebook():
        try:
            import ipywidgets  # noqa: F401  (the widget bar needs it)
            from tqdm.notebook import tqdm

            return tqdm
        except Exception:  # no widgets: text bars
            pass
    from tqdm.std import tqdm

    return tqdm


def integration_seconds(member_steps: float, members: int, threads: int) -> float:
    """A rough, deliberately long, estimate of the time (s) ``member_steps`` RK4 steps
    of ``members`` members take on ``threads`` threads, at the engine rates of
    :data:`~dualrotor_jax._engine.rates.RATES`."""
    threads = max(1, min(int(threads), int(members)))
    return float(member_steps / (threads * member_step_rate(members / threads)))


def integration_estimate(schedule: dict, threads: int) -> float:
    """:func:`integration_seconds` of a run-up and run-down of the members of
    ``schedule`` (:func:`~dualrotor_jax._engine.schedule.make_schedule`)."""
    steps = 2 * (np.asarray(schedule["n_settle"]) + np.asarray(schedule["n_record"])).sum(axis=0)
    return integration_seconds(steps.sum(), steps.size, threads)


def _duration(seconds: float | None) -> str:
    if seconds is None or not np.isfinite(seconds):
        return "?"
    s = int(round(seconds))
    return f"{s} s" if s < 120 else f"{s // 60} min {s % 60:02d} s" if s < 7200 else f"{s / 3600:.1f} h"


class StudyProgress(Reporter):
    """Progress and log lines of one run: ``n_chunks`` chunks of ``speed_steps``
    speed steps each (speeds x 2 directions). Use as a context manager around the
    integration; :meth:`update` counts finished chunks. ``estimate_s``: the
    run-time estimate the start line states (off a terminal)."""

    def __init__(self, n_chunks: int, speed_steps: int, *, enabled: bool, desc: str = "dynamics",
                 members: int | None = None, estimate_s: float | None = None):
        self.n_chunks, self.speed_steps, self.enabled, self.desc = int(n_chunks), int(speed_steps), bool(enabled), desc
        self.members, self.estimate_s = members, estimate_s
        self.total = self.n_chunks * self.speed_steps
        self.chunks_done = 0
        self.done = 0.0  # speed steps shown
        self._reported = 0.0  # speed steps reported by the chunks now running
        self._lock = threading.RLock()
        self._bar = self._compile_bar = None
        self._compile_s, self._compiling = 0.0, False
        self._file = sys.stderr
        self._lines = False
        self._start = self._integration_start = time.perf_counter()
        self._stop = threading.Event()
        self._ticker = None
        self._last_line = time.perf_counter()

    # -- the run ------------------------------------------------------------------------
    def __enter__(self):
        self._file = sys.stderr
        self._start = self._integration_start = self._last_line = time.perf_counter()
        if self.enabled:
            tty = getattr(self._file, "isatty", lambda: False)()
            self._lines = not (tty or in_notebook())
            self._tqdm = None if self._lines else bar_class()
            if self._lines:
                self._say(f"{self._what()}, estimated {_duration(self.estimate_s)}"
                          if self.estimate_s is not None else self._what())
                if LINE_INTERVAL_S > 0:
                    self._ticker = threading.Thread(target=self._tick, name="dualrotor-progress", daemon=True)
                    self._ticker.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        if self._ticker is not None:
            self._ticker.join()
        with self._lock:
            self._end_compile()
            if self._bar is not None:
                self._bar.close()
            seconds = time.perf_counter() - self._start
            if self._lines and exc[0] is None:
                self._say(f"{self.desc}: {self.done:.0f}/{self.total} speed steps, done in {_duration(seconds)}")
        if exc[0] is None:
            LOG.info("%s: %d chunk(s) of %s members x %d speed steps in %.1f s", self.desc, self.n_chunks,
                     self.members if self.members is not None else "?", self.speed_steps, seconds)
        return False

    def _what(self) -> str:
        members = f" of {self.members} members" if self.members is not None else ""
        return f"{self.desc}: {self.n_chunks} chunk(s){members} x {self.speed_steps} speed steps"

    def _say(self, text: str) -> None:
        print(text, file=self._file, flush=True)

    def _tick(self) -> None:
        """A line whenever :data:`LINE_INTERVAL_S` passed without one."""
        while not self._stop.wait(max(0.0, self._last_line + LINE_INTERVAL_S - time.perf_counter())):
            if time.perf_counter() - self._last_line >= LINE_INTERVAL_S:
                self._line()

    def _line(self) -> None:
        with self._lock:
            self._last_line = time.perf_counter()
            elapsed = time.perf_counter() - self._start
            pct = 100.0 * self.done / max(1, self.total)
            self._say(f"{self.desc}: {self.done:.0f}/{self.total} speed steps ({pct:.0f} %), "
                      f"{_duration(elapsed)} elapsed, ETA {_duration(self.eta())}")

    def eta(self) -> float | None:
        """Seconds left: from the integration's rate so far, else the estimate."""
        if self.done > 0:
            rate = self.done / max(1e-9, time.perf_counter() - self._integration_start)
            return (self.total - self.done) / rate
        if self.estimate_s is not None:
            return max(0.0, self.estimate_s - (time.perf_counter() - self._start))
        return None

    def _advance(self, count: float) -> None:
        self._end_compile()
        self.done = min(float(self.total), self.done + count)
        if self._bar is None and not self._lines and self.enabled:
            self._bar = self._tqdm(total=self.total, desc=self.desc, unit="speed", file=self._file,
                                   dynamic_ncols=True, mininterval=BAR_INTERVAL_S, bar_format=_BAR)
        if self._lines and count and time.perf_counter() - self._last_line >= LINE_INTERVAL_S:
            self._line()
        if self._bar is not None:
            self._bar.set_postfix_str(f"chunk {min(self.chunks_done + 1, self.n_chunks)}/{self.n_chunks}", refresh=False)
            self._bar.update(count)

    def update(self, chunks: int = 1) -> None:
        """``chunks`` chunks finished (taken from a checkpoint, or just integrated)."""
        with self._lock:
            for _ in range(int(chunks)):
                self.chunks_done += 1
                # what was not reported per speed; chunks integrated side by side report
                # their speeds together, and the later ones' reports carry over
                missing = max(0.0, self.speed_steps - self._reported)
                self._reported = max(0.0, self._reported - self.speed_steps)
                LOG.debug("%s: chunk %d/%d done", self.desc, self.chunks_done, self.n_chunks)
                self._advance(missing)

    # -- the engine's reports (Reporter) ------------------------------------------------
    def compile_started(self) -> None:
        with self._lock:
            if not self.enabled or self._compiling:
                return
            self._compiling = True
            if self._lines:
                self._say("compile: building the programs")
            elif self._compile_bar is None:
                self._compile_bar = self._tqdm(total=1, desc="compile: building the programs", file=self._file,
                                               bar_format="{desc} [{elapsed}]")

    def compile_finished(self, seconds: float) -> None:
        with self._lock:
            self._compile_s += seconds
            self._compiling = False
            self._integration_start = time.perf_counter()  # the integration's clock starts now

    def _end_compile(self) -> None:
        """One line for every compile before the integration's first step."""
        if self._compile_s <= 0 or not self.enabled:
            return
        text = f"compile: done in {self._compile_s:.1f} s"
        self._compile_s = 0.0
        if self._compile_bar is not None:
            self._compile_bar.n = 1  # drawn once, by close
            self._compile_bar.set_description_str(text, refresh=False)
            self._compile_bar.close()
            self._compile_bar = None
        elif self._lines:
            self._say(text)

    def speeds_done(self, count: float) -> None:
        with self._lock:
            running = self.n_chunks - self.chunks_done  # at most every chunk not yet done
            if self._reported + count <= running * self.speed_steps + 1e-9:
                self._reported += count
                self._advance(count)
