"""Shared fixtures. Sweeps are expensive: the coarse default sweep is computed once
per test session and shared by every module that needs real dynamics."""

from __future__ import annotations

import os

import numpy as np
import pytest

import dualrotor_jax as dj

# The command line turns the persistent compilation cache on by default; the suite
# (in-process CLI calls and the subprocesses it starts) leaves the user's cache alone.
# tests/test_compile_cache.py runs it on purpose, in a temporary directory.
os.environ["DUALROTOR_NO_CACHE"] = "1"

#: A coarse but converged-enough setting for the suite: 20 rad/s speed steps, the
#: default step rule and windows.
COARSE_SPEEDS = np.arange(400.0, 1401.0, 20.0)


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
