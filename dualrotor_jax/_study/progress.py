"""Progress bars of sweeps and studies (``tqdm``), and their log lines.

A run shows two phases: the compile of the sweep program (10-20 s, once per study
shape) as a bar of its own, then the integration, one step per speed and direction
of every chunk, reported from inside the compiled scan (:mod:`.._engine.progress`).
The integration bar starts when the compile ends, so its rate and ETA are those of the
integration alone. Chunks run on Dask workers cannot report their speeds; the bar then
advances by whole chunks.

Off unless asked (``progress=True``); the command line asks when stderr is a terminal.
Bars go to ``sys.stderr`` as it is when the run starts (a notebook's stream, a
terminal, a captured stream). In Jupyter with ``ipywidgets`` they are widgets
(``tqdm.notebook``); otherwise text bars, never tqdm's ``IProgress not found`` warning.
What ran and how long it took also goes to the ``dualrotor_jax`` logger (INFO).
"""

from __future__ import annotations

import logging
import sys
import time

from .._engine import progress as engine_progress

__all__ = ["StudyProgress", "bar_class"]

#: tqdm's default bar with whole speed counts (reports of shards are fractions).
_BAR = "{l_bar}{bar}| {n:.0f}/{total_fmt} [{elapsed}<{remaining}, {rate_fmt}{postfix}]"

LOG = logging.getLogger(__name__)


def bar_class():
    """``tqdm.notebook.tqdm`` inside a Jupyter kernel that has ipywidgets, else the
    plain text ``tqdm``."""
    try:
        from IPython import get_ipython

        shell = get_ipython()
        if shell is not None and "IPKernelApp" in shell.config:
            import ipywidgets  # noqa: F401  (the widget bar needs it)
            from tqdm.notebook import tqdm

            return tqdm
    except Exception:  # not in IPython, or no widgets: text bars
        pass
    from tqdm.std import tqdm

    return tqdm


class StudyProgress(engine_progress.Reporter):
    """Bars and log lines of one run: ``n_chunks`` chunks of ``speed_steps`` speed
    steps each (speeds x 2 directions). Use as a context manager around the
    integration; :meth:`update` counts finished chunks."""

    def __init__(self, n_chunks: int, speed_steps: int, *, enabled: bool, desc: str = "dynamics",
                 members: int | None = None):
        self.n_chunks, self.speed_steps, self.enabled, self.desc = int(n_chunks), int(speed_steps), bool(enabled), desc
        self.members = members
        self.chunks_done = 0
        self._reported = 0.0  # speed steps reported by the chunks now running
        self._bar = None
        self._compile_bar = None
        self._file = sys.stderr
        self._tqdm = bar_class() if self.enabled else None
        self._start = time.perf_counter()
        self._context = None

    # -- the run ------------------------------------------------------------------------
    def __enter__(self):
        self._start = time.perf_counter()
        if self.enabled:
            self._context = engine_progress.reporting(self)
            self._context.__enter__()
        return self

    def __exit__(self, *exc):
        if self._context is not None:
            self._context.__exit__(*exc)
        for bar in (self._compile_bar, self._bar):
            if bar is not None:
                bar.close()
        seconds = time.perf_counter() - self._start
        if exc[0] is None:
            LOG.info("%s: %d chunk(s) of %s members x %d speed steps in %.1f s", self.desc, self.n_chunks,
                     self.members if self.members is not None else "?", self.speed_steps, seconds)
        return False

    def _integration_bar(self):
        if self._bar is None and self.enabled:
            self._bar = self._tqdm(total=self.n_chunks * self.speed_steps, desc=self.desc, unit="speed",
                                   file=self._file, dynamic_ncols=True, mininterval=0.5, bar_format=_BAR)
            self._bar.set_postfix_str(f"chunk {min(self.chunks_done + 1, self.n_chunks)}/{self.n_chunks}", refresh=False)
            if self.chunks_done:
                self._bar.update(self.chunks_done * self.speed_steps)
        return self._bar

    def update(self, chunks: int = 1) -> None:
        """``chunks`` chunks finished (taken from a checkpoint, or just integrated)."""
        for _ in range(int(chunks)):
            self.chunks_done += 1
            # what was not reported per speed; chunks integrated side by side report
            # their speeds together, and the later ones' reports carry over
            missing = max(0.0, self.speed_steps - self._reported)
            self._reported = max(0.0, self._reported - self.speed_steps)
            LOG.debug("%s: chunk %d/%d done", self.desc, self.chunks_done, self.n_chunks)
            bar = self._integration_bar()
            if bar is not None:
                bar.set_postfix_str(f"chunk {min(self.chunks_done + 1, self.n_chunks)}/{self.n_chunks}", refresh=False)
                bar.update(missing)

    # -- the engine's reports (Reporter) ------------------------------------------------
    def compile_started(self) -> None:
        if self.enabled and self._compile_bar is None:
            self._compile_bar = self._tqdm(total=1, desc="compile: building the sweep program", file=self._file,
                                           bar_format="{desc} [{elapsed}]")

    def compile_finished(self, seconds: float) -> None:
        if self._compile_bar is not None:
            self._compile_bar.set_description_str(f"compile: done in {seconds:.1f} s", refresh=False)
            self._compile_bar.n = 1  # no refresh here: close() prints the final line, once
            self._compile_bar.close()
            self._compile_bar = None
        self._integration_bar()  # the integration's clock starts now

    def speeds_done(self, count: float) -> None:
        bar = self._integration_bar()
        running = self.n_chunks - self.chunks_done  # at most every chunk not yet done
        if bar is not None and self._reported + count <= running * self.speed_steps + 1e-9:
            self._reported += count
            bar.update(count)
