"""Warm starts: JAX's persistent compilation cache for the package's programs.

Compiling a sweep takes seconds (10-20 s per program shape on 2 cores). The
package's own programs (:mod:`.programs`) are therefore compiled through JAX's
persistent compilation cache, from Python and from the command line alike, so that a
later process that runs a shape compiled before loads it from disk instead:

- where the user has configured a JAX cache of their own
  (``jax.config.jax_compilation_cache_dir``, e.g. through
  :func:`enable_compilation_cache`), the package uses it;
- else the package's per-user folder, :func:`default_cache_dir`;
- none where ``DUALROTOR_NO_CACHE`` is set (to anything but ``""`` or ``"0"``), or
  where the folder cannot be made (a read-only home).

JAX's cache settings are changed only around the package's own compiles
(:func:`package_cache`) and restored after, so a user's own programs are cached
only if they asked for it. :func:`enable_compilation_cache` turns the cache on for
the whole session (every program of the process, the package's among them); the
``dualrotor`` command line does so for the command's duration (:func:`compilation_cache`),
unless ``--no-cache`` or ``DUALROTOR_NO_CACHE=1``.

The cache is keyed by the program, the JAX version and the machine's compile
options, so an upgrade or another CPU simply compiles again. Like any compilation
cache it is trusted code: keep it in a directory only you can write to; delete the
directory to empty it.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import tempfile
import threading
from collections.abc import Iterator

import jax
from jax.experimental.compilation_cache import compilation_cache as _jax_cache

__all__ = ["enable_compilation_cache", "default_cache_dir", "compilation_cache", "package_cache", "package_folder", "cache_opted_out",
           "without_cache"]

#: Programs that compile faster than this (s) are not written to the cache: JAX's
#: own default is 1 s, which would leave out the start-state and thermal programs
#: (fractions of a second each, seconds together).
MIN_COMPILE_TIME_S = 0.1

#: JAX settings :func:`package_cache` and :func:`compilation_cache` set, and restore.
_SETTINGS = ("jax_compilation_cache_dir", "jax_persistent_cache_min_compile_time_secs",
             "jax_persistent_cache_min_entry_size_bytes")

_SWITCH = threading.Lock()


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


def cache_opted_out() -> bool:
    """``DUALROTOR_NO_CACHE`` is set to anything but ``""`` or ``"0"``."""
    return os.environ.get("DUALROTOR_NO_CACHE", "") not in ("", "0")


def _use(path: str | None, min_compile_time) -> None:
    """Point JAX's cache at ``path`` (closing the one opened before where it differs)."""
    if jax.config.jax_compilation_cache_dir != path:
        _jax_cache.reset_cache()
        jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", min_compile_time)


def enable_compilation_cache(path=None) -> pathlib.Path:
    """Turn on JAX's persistent compilation cache for this process, for every
    program, in ``path`` (default :func:`default_cache_dir`, created if missing);
    returns the directory.

    Sets JAX's ``jax_compilation_cache_dir`` (and writes programs that took at least
    :data:`MIN_COMPILE_TIME_S` to compile). The package's own programs and their
    saved traces (``traces/``, :mod:`.traces`) use this directory from then on. The
    package's programs are cached without it too (:func:`package_cache`); call it
    to cache the rest of the session's programs, or to choose the folder.
    """
    path = pathlib.Path(default_cache_dir() if path is None else path).expanduser().resolve()
    path.mkdir(parents=True, exist_ok=True)
    with _SWITCH:
        _use(str(path), MIN_COMPILE_TIME_S)
    return path


@contextlib.contextmanager
def _restored() -> Iterator[None]:
    """JAX's cache settings as they were before, afterwards."""
    before = {k: getattr(jax.config, k) for k in _SETTINGS}
    try:
        yield
    finally:
        if jax.config.jax_compilation_cache_dir != before["jax_compilation_cache_dir"]:
            _jax_cache.reset_cache()
        for key, value in before.items():
            jax.config.update(key, value)


@contextlib.contextmanager
def compilation_cache(path=None) -> Iterator[pathlib.Path | None]:
    """The cache on inside (:func:`enable_compilation_cache`), JAX's settings as they
    were afterwards (the command line, which may run inside a test or a notebook).
    Yields the directory, or None where it cannot be made (a read-only home: the run
    goes on without the cache)."""
    with _restored():
        try:
            path = enable_compilation_cache(path)
        except OSError:
            path = None
        yield path


def package_folder() -> pathlib.Path | None:
    """The directory :func:`package_cache` uses now, or None (no cache)."""
    if cache_opted_out():
        return None
    own = jax.config.jax_compilation_cache_dir
    if own:
        return pathlib.Path(own)
    path = default_cache_dir()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return path


@contextlib.contextmanager
def package_cache() -> Iterator[pathlib.Path | None]:
    """Inside, JAX's compilation cache is the package's (see the module docstring):
    yields its directory, or None where no cache is used (``DUALROTOR_NO_CACHE``, a
    folder that cannot be made). JAX's cache settings are restored afterwards;
    a user's own cache directory is used as it is."""
    folder = package_folder()
    if folder is None:
        yield None
        return
    with _SWITCH, _restored():
        _use(str(folder), MIN_COMPILE_TIME_S)
        yield folder


@contextlib.contextmanager
def without_cache() -> Iterator[None]:
    """No compilation cache for the package's programs inside (``DUALROTOR_NO_CACHE=1``
    for the duration: the command line's ``--no-cache``; worker processes started
    inside inherit it)."""
    before = os.environ.get("DUALROTOR_NO_CACHE")
    os.environ["DUALROTOR_NO_CACHE"] = "1"
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("DUALROTOR_NO_CACHE", None)
        else:
            os.environ["DUALROTOR_NO_CACHE"] = before
