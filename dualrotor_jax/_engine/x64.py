"""How the package guarantees float64 without changing the user's JAX session.

Displacements of micrometres against a 10 um clearance, and phases carried over
thousands of revolutions, need float64. Every public entry point (``sweep``,
``thermal_response``, ``run_study``, ...) runs inside ``jax.enable_x64(True)``, a
context manager that switches 64-bit mode on for that call alone and restores the
caller's setting afterwards; results come back as NumPy float64 arrays in xarray
datasets, so no 64-bit JAX array leaks into a 32-bit session. The pure physics
functions (``bearing_force``, ``rotor_vector_field``, ...) follow the caller's
setting: call them under ``jax.enable_x64(True)`` (or with x64 enabled globally) to
get float64.
"""

from __future__ import annotations

import functools

import jax

__all__ = ["float64"]


def float64(fn):
    """Decorator: run ``fn`` with JAX's 64-bit mode on, restoring it afterwards."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with jax.enable_x64(True):
            return fn(*args, **kwargs)

    return wrapper
