"""The step-size controller of every window: steps of exactly one unit of step time.

Windows count time in steps (``tau = t / dt``, :mod:`.continuation`), so every step
is one unit long. :class:`UnitSteps` says so without a ``dt0``: diffrax checks a
traced ``dt0`` at run time with ``eqx.error_if``, a host callback, and XLA programs
with host callbacks are never written to JAX's persistent compilation cache
(``enable_compilation_cache``). ``diffeqsolve(..., dt0=None,
stepsize_controller=UnitSteps())`` takes exactly the steps of
``ConstantStepSize()`` with ``dt0 = 1`` (the same step ends, computed the same way
as fractions of the window, so results are bitwise those of ``ConstantStepSize``),
with no callback in the program.
"""

from __future__ import annotations

import diffrax
import jax.numpy as jnp

__all__ = ["UnitSteps"]


class UnitSteps(diffrax.AbstractStepSizeController):
    """Constant steps of 1 (in the window's own time unit); use with ``dt0=None``."""

    def wrap(self, direction):
        return self

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        if dt0 is not None:
            raise ValueError("UnitSteps takes steps of 1: pass dt0=None.")
        one = jnp.ones((), jnp.result_type(t0, t1))
        return diffrax.ConstantStepSize().init(terms, t0, t1, y0, one, args, func, error_order)

    def adapt_step_size(self, t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state):
        return diffrax.ConstantStepSize().adapt_step_size(
            t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state
        )
