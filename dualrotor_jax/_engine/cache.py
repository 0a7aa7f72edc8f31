"""Warm starts: JAX's persistent compilation cache in a per-user directory.

Compiling the sweep takes seconds (about 10 s for the main job on 2 cores); with the
cache on, a later process that integrates a study of the same shape (members per
chunk, speeds, roller padding) loads the compiled programs from disk instead. The
library never turns it on by itself (it is the user's JAX session): call
:func:`enable_compilation_cache`; the ``dualrotor`` command line does, unless
``--no-cache`` or ``DUALROTOR_NO_CACHE=1``.

Programs with host callbacks are never written to the cache (JAX refuses them): the
sweep program is built without one (``_engine/steps.py``), but the one with
per-speed progress bars (``progress=True``, :mod:`.progress`) holds a callback per
speed and is compiled afresh in every process.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import tempfile
from collections.abc import Iterator

import jax
from jax.experimental.compilation_cache import compilation_cache as _jax_cache

__all__ = ["enable_compilation_cache", "default_cache_dir", "compilation_cache", "cache_opted_out", "active_cache_dir"]

#: Programs that compile faster than this (s) are not written to the cache: JAX's
#: own default is 1 s, which would leave out the start-state and thermal programs
#: (fractions of a second each, seconds together).
MIN_COMPILE_TIME_S = 0.1

#: The directory :func:`enable_compilation_cache` turned on last (None: never, or
#: :func:`compilation_cache` has turned it off again).
_ACTIVE: pathlib.Path | None = None


def active_cache_dir() -> pathlib.Path | None:
    """The directory :func:`enable_compilation_cache` turned on, or None. (The saved
    traces of :mod:`.traces` live in it, and only while JAX still uses it.)"""
    return _ACTIVE


def _home() -> str:
    """The user's home: ``$HOME`` where it is an absolute path, else the password
    database's entry (an empty or relative ``HOME`` never puts the cache in ``/``
    or in the working directory)."""
    home = os.environ.get("HOME", "")
    if os.path.isabs(home) and home != "/":
        return home
    try:
        import pwd

        home = pwd.getpwuid(os.getuid()).pw_dir
    except (ImportError, KeyError):  # pragma: no cover - no password database
        home = ""
    if os.path.isabs(home) and home != "/":
        return home
    return os.path.join(tempfile.gettempdir(), f"dualrotor-jax-{os.getuid()}")


def default_cache_dir() -> pathlib.Path:
    """``$XDG_CACHE_HOME/dualrotor-jax/jax`` (an absolute path), else
    ``~/.cache/dualrotor-jax/jax``."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = xdg if os.path.isabs(xdg) else os.path.join(_home(), ".cache")
    return pathlib.Path(base) / "dualrotor-jax" / "jax"


def enable_compilation_cache(path=None) -> pathlib.Path:
    """Turn on JAX's persistent compilation cache for this process, in ``path``
    (default :func:`default_cache_dir`, created if missing); returns the directory.

    Sets JAX's ``jax_compilation_cache_dir`` (and writes programs that took at least
    :data:`MIN_COMPILE_TIME_S` to compile). The cache is keyed by the program, the
    JAX version and the machine's compile options, so an upgrade or another CPU
    simply compiles again. The sweep's traced programs are kept beside them
    (``traces/``, :mod:`.traces`), so that a later run skips tracing too. Like any
    compilation cache it is trusted code: keep it in a directory only you can write
    to. Delete the directory to empty it.
    """
    global _ACTIVE
    path = pathlib.Path(default_cache_dir() if path is None else path).expanduser().resolve()
    path.mkdir(parents=True, exist_ok=True)
    if jax.config.jax_compilation_cache_dir != str(path):
        _jax_cache.reset_cache()  # a cache already opened elsewhere is closed first
        jax.config.update("jax_compilation_cache_dir", str(path))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", MIN_COMPILE_TIME_S)
    _ACTIVE = path
    return path


def cache_opted_out() -> bool:
    """``DUALROTOR_NO_CACHE`` is set to anything but ``""`` or ``"0"``."""
    return os.environ.get("DUALROTOR_NO_CACHE", "") not in ("", "0")


@contextlib.contextmanager
def compilation_cache(path=None) -> Iterator[pathlib.Path | None]:
    """The cache on inside (:func:`enable_compilation_cache`), JAX's settings as they
    were afterwards (the command line, which may run inside a test or a notebook).
    Yields the directory, or None where it cannot be made (a read-only home: the run
    goes on without the cache)."""
    global _ACTIVE
    before = {k: getattr(jax.config, k) for k in ("jax_compilation_cache_dir", "jax_persistent_cache_min_compile_time_secs")}
    active_before = _ACTIVE
    try:
        path = enable_compilation_cache(path)
    except OSError:
        path = None
    try:
        yield path
    finally:
        if jax.config.jax_compilation_cache_dir != before["jax_compilation_cache_dir"]:
            _jax_cache.reset_cache()
        for key, value in before.items():
            jax.config.update(key, value)
        _ACTIVE = active_before
