"""The step-size controller of every window: steps of exactly one unit of step time.

Windows count time in steps (``tau = t / dt``, :mod:`.speed_scan`), so every step
is one unit long and every step starts and ends on a whole number, exactly
(``tau + 1`` is exact in floating point below 2^53). Diffrax's
``ConstantStepSize`` forms the step ends as fractions of the window
(``t0 + (t1 - t0) k / n``), which differ from whole numbers by an ulp in a way that
depends on the window's length ``n``: a member held after its own steps inside a
longer window of its batch (:class:`~.rk4.RK4`'s ``until``) would then see other
step times than alone. :class:`UnitSteps` takes no ``dt0`` either: diffrax checks
a traced ``dt0`` at run time with ``eqx.error_if``, a host callback, and XLA
programs with host callbacks are never written to JAX's persistent compilation
cache (``enable_compilation_cache``). Use ``diffeqsolve(..., dt0=None,
stepsize_controller=UnitSteps())``.
"""

from __future__ import annotations

import diffrax
import jax.numpy as jnp

__all__ = ["UnitSteps"]


class UnitSteps(diffrax.AbstractStepSizeController):
    """Constant steps of 1 (in the window's own time unit), ending on whole numbers;
    use with ``dt0=None``. Diffrax clips the last step to the window's end."""

    def wrap(self, direction):
        return self

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        if dt0 is not None:
            raise ValueError("UnitSteps takes steps of 1: pass dt0=None.")
        return t0 + jnp.ones((), jnp.result_type(t0, t1)), None

    def adapt_step_size(self, t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state):
        return True, t1, t1 + 1, False, controller_state, diffrax.RESULTS.successful
