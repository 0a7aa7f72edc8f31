"""Shared fixtures, and one compilation cache for the whole run.

Most of the suite's time is compiling. The package's persistent compilation cache is
on for every test, in one temporary folder made per run by the controlling process
and shared by its xdist workers and every subprocess they start (the command line
finds it as its per-user cache: ``XDG_CACHE_HOME`` points into the folder). So a
program shape compiled by one worker is loaded by the others, and the user's own
cache is never touched. Tests that study the cache itself run with it off: see
:data:`OWN_CACHE`.

Sweeps are expensive: the coarse default sweep is computed once per worker and shared
by every module that needs real dynamics.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import shutil
import tempfile

import numpy as np
import pytest

import dualrotor_jax as dj

#: The environment variable that hands the run's cache folder to the xdist workers.
SUITE_CACHE_ENV = "DUALROTOR_TEST_CACHE"

#: Test files that switch the compilation cache on and off themselves: the suite's
#: cache is off in them.
OWN_CACHE = {"test_compile_cache.py", "test_traces.py"}

#: A coarse but converged-enough setting for the suite: 20 rad/s speed steps, the
#: default step rule and windows.
COARSE_SPEEDS = np.arange(400.0, 1401.0, 20.0)


def pytest_configure(config):
    """The controller makes the run's cache folder; workers inherit its path. Every
    process of the run (workers, the command lines they start) uses it."""
    if not hasattr(config, "workerinput"):  # the controller, or a run without xdist
        folder = tempfile.mkdtemp(prefix="dualrotor-test-cache-")
        os.environ[SUITE_CACHE_ENV] = folder
        config._dualrotor_cache_owner = folder
    folder = os.environ[SUITE_CACHE_ENV]
    os.environ["XDG_CACHE_HOME"] = folder  # the command line's per-user cache is the run's
    os.environ.pop("DUALROTOR_NO_CACHE", None)


def pytest_unconfigure(config):
    folder = getattr(config, "_dualrotor_cache_owner", None)
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)
        os.environ.pop(SUITE_CACHE_ENV, None)


@contextlib.contextmanager
def _jax_cache_off():
    """JAX's persistent cache off inside, as it was afterwards."""
    import jax
    from jax.experimental.compilation_cache import compilation_cache as jax_cache

    before = jax.config.jax_compilation_cache_dir
    if before is None:
        yield
        return
    jax_cache.reset_cache()
    jax.config.update("jax_compilation_cache_dir", None)
    try:
        yield
    finally:
        jax_cache.reset_cache()
        jax.config.update("jax_compilation_cache_dir", before)


@pytest.fixture(scope="session", autouse=True)
def suite_compilation_cache():
    """The package's compilation cache on, in the run's folder, for the whole session."""
    from dualrotor_jax._engine.cache import compilation_cache

    with compilation_cache(pathlib.Path(os.environ[SUITE_CACHE_ENV]) / "dualrotor-jax" / "jax") as folder:
        yield folder


@pytest.fixture(scope="module", autouse=True)
def _own_cache_modules(request, suite_compilation_cache):
    """No cache in the files of :data:`OWN_CACHE`: JAX's off and the package's opted
    out (``DUALROTOR_NO_CACHE=1``), as they were in a process that asked for none."""
    if pathlib.Path(str(request.fspath)).name not in OWN_CACHE:
        yield
        return
    with pytest.MonkeyPatch.context() as env, _jax_cache_off():
        env.setenv("DUALROTOR_NO_CACHE", "1")
        yield


@pytest.fixture(scope="session")
def default_sweep_coarse():
    """The default run-up / run-down at 20 rad/s steps, dynamics only."""
    return dj.sweep(dj.default_params(), COARSE_SPEEDS, thermal=False)


@pytest.fixture
def compiled_programs(monkeypatch):
    """A fresh registry of the package's compiled programs for one test: what the
    test compiled (``len``, ``stats``), as a new process would start."""
    from dualrotor_jax._engine import programs

    registry = programs.ProgramRegistry()
    monkeypatch.setattr(programs, "PROGRAMS", registry)
    return registry


def pytest_collection_modifyitems(config, items):
    """``slow`` tests run only when asked for (``pytest -m slow``): the default suite
    stays within the CI budget, as pyproject.toml's marker says."""
    if "slow" in (config.getoption("-m") or ""):
        return
    skip = pytest.mark.skip(reason="slow: run with -m slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
