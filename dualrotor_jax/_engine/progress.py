"""The engine's side of progress reporting: a host callback per finished speed.

The continuation (a ``lax.scan`` over speeds, compiled) can only tell the host that a
speed is done through a host callback. :func:`speed_done` puts one
(``jax.debug.callback``) into the scan body **only** while a program is traced inside
:func:`tracing_reports`; every other program is traced without it, so a run without
progress compiles exactly the program it always did: the same results, bitwise, and
no cost. The callback carries no data back into the computation, so a program with
reports computes the same numbers too (tested).

At run time the callback calls the reporter installed by :func:`reporting` (the bars
of :mod:`dualrotor_jax._study.progress`), with the fraction of one speed step it
stands for: a batch split into ``n`` shards, or vmapped over ``n`` members (the
callback then runs once per member), reports every speed ``n`` times. Compilation is reported as its own phase
(:func:`compiling`), so that an ETA can be taken from integration alone.

With a persistent compilation cache in use (:mod:`.cache`) no program with callbacks
is built (JAX would not cache it): the bars then advance per chunk, as for chunks run
on Dask workers.

Callbacks may arrive from several threads (shards integrated concurrently); the
reporter is called under a lock. No reporter installed: the callback does nothing.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Iterator

import jax

from . import cache

__all__ = ["Reporter", "speed_done", "tracing_reports", "reporting", "reports_wanted", "compiling", "chunk_weight"]


class Reporter:
    """What the engine tells a progress display; every method may be a no-op."""

    def compile_started(self) -> None: ...

    def compile_finished(self, seconds: float) -> None: ...

    def speeds_done(self, count: float) -> None: ...


LOG = logging.getLogger(__name__)

_TRACE = threading.local()
_LOCK = threading.Lock()
_REPORTER: Reporter | None = None
_WEIGHT = 1.0


def _tracing() -> bool:
    return getattr(_TRACE, "on", False)


@contextlib.contextmanager
def tracing_reports(on: bool = True) -> Iterator[None]:
    """Trace the programs built inside with (``on``) or without the speed callback."""
    before = _tracing()
    _TRACE.on = bool(on)
    try:
        yield
    finally:
        _TRACE.on = before


def _host_speed_done(_token) -> None:
    with _LOCK:
        if _REPORTER is not None:
            _REPORTER.speeds_done(_WEIGHT)


def speed_done(token):
    """Call in the scan body over speeds, with a value the step computes (so that
    the callback follows it); returns ``token`` unchanged."""
    if _tracing():
        jax.debug.callback(_host_speed_done, token, ordered=False)
    return token


def reports_wanted() -> bool:
    """Whether a reporter is installed (so a program with callbacks should run) and
    no persistent compilation cache is in use: JAX never writes a program with host
    callbacks to it, so with the cache on (``enable_compilation_cache``, the command
    line's default) the cacheable program runs and the bars advance per chunk."""
    return _REPORTER is not None and cache.package_folder() is None


@contextlib.contextmanager
def reporting(reporter: Reporter | None) -> Iterator[None]:
    """Install ``reporter`` for the integrations run inside (None: none)."""
    global _REPORTER
    with _LOCK:
        before, _REPORTER = _REPORTER, reporter
    try:
        yield
    finally:
        with _LOCK:
            _REPORTER = before


@contextlib.contextmanager
def chunk_weight(reports_per_speed: int, chunks: int = 1) -> Iterator[None]:
    """Each callback inside stands for ``chunks / reports_per_speed`` of a chunk's speed
    step (a batch of ``chunks`` chunks side by side reports every speed once for all)."""
    global _WEIGHT
    with _LOCK:
        before, _WEIGHT = _WEIGHT, max(1, int(chunks)) / max(1, int(reports_per_speed))
    try:
        yield
    finally:
        with _LOCK:
            _WEIGHT = before


@contextlib.contextmanager
def compiling() -> Iterator[None]:
    """Mark a compilation: the reporter hears when it starts and how long it took,
    and the log (INFO) too."""
    reporter = _REPORTER
    if reporter is not None:
        reporter.compile_started()
    start = time.perf_counter()
    try:
        yield
    finally:
        seconds = time.perf_counter() - start
        LOG.info("compiled the sweep program in %.1f s", seconds)
        if reporter is not None:
            reporter.compile_finished(seconds)
