"""The fixed-step explicit solver used for every window: classical Runge-Kutta 4.

Diffrax ships no classical RK4, so it is defined here as a lean
:class:`diffrax.AbstractSolver` in the shape of diffrax's own ``Euler``: four
stages, no embedded error estimate and linear dense output, because every window is
integrated with a constant step fixed by the sweep's convergence rule
(:class:`~dualrotor_jax.SweepConfig`), never by an error controller. (Diffrax's
generic Runge-Kutta machinery, with a zero error tableau, also stores the stages for
Hermite dense output and forms an error estimate every step: measurable work on the
augmented record-window state, which this solver does not do.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from diffrax import RESULTS, AbstractSolver, AbstractTerm, LocalLinearInterpolation

__all__ = ["RK4", "TallyRK4"]


def _axpy(y, *terms):
    """``y + sum(c * k)`` over pytrees, for ``terms = ((c, k), ...)``."""
    out = y
    for c, k in terms:
        out = jax.tree.map(lambda a, b, c=c: a + c * b, out, k)
    return out


class RK4(AbstractSolver):
    """Classical 4th-order Runge-Kutta method (4 stages, fixed step only).

    ``until`` (optional; members last, shape ``(*batch,)``): each member's own step
    count. A window of a batch then runs to the largest; a member's step from
    ``t0 >= until`` leaves its state as it is (a select, so its steps before are
    exactly those it would take alone), so that members of one batch can take
    different numbers of steps of different sizes.
    """

    until: jax.Array | None = None

    term_structure: ClassVar = AbstractTerm
    interpolation_cls: ClassVar[Callable[..., LocalLinearInterpolation]] = LocalLinearInterpolation

    def order(self, terms):
        del terms
        return 4

    def init(self, terms, t0, t1, y0, args):
        return None

    @staticmethod
    def _stages(terms, t0, t1, y0, args, f0=None):
        """One classical RK4 step: ``(y1, k1)``; ``f0``, where given, is the vector
        field at ``(t0, y0)``, evaluated already."""
        h = terms.contr(t0, t1)
        half = t0 + 0.5 * (t1 - t0)
        k1 = terms.vf_prod(t0, y0, args, h) if f0 is None else jax.tree.map(lambda v: h * v, f0)
        k2 = terms.vf_prod(half, _axpy(y0, (0.5, k1)), args, h)
        k3 = terms.vf_prod(half, _axpy(y0, (0.5, k2)), args, h)
        k4 = terms.vf_prod(t1, _axpy(y0, (1.0, k3)), args, h)
        return _axpy(y0, (1 / 6, k1), (1 / 3, k2), (1 / 3, k3), (1 / 6, k4)), k1

    def _held(self, t0, y1, y0):
        """``y1``, except where a member's own steps are done (``t0 >= until``)."""
        if self.until is None:
            return y1
        return jax.tree.map(lambda a, b: jnp.where(t0 < self.until, a, b), y1, y0)

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        del solver_state, made_jump
        y1, _ = self._stages(terms, t0, t1, y0, args)
        y1 = self._held(t0, y1, y0)
        return y1, None, dict(y0=y0, y1=y1), None, RESULTS.successful

    def func(self, terms, t0, y0, args):
        return terms.vf(t0, y0, args)


class TallyRK4(RK4):
    """RK4 on the first part of a state ``(y, tally)``, with ``tally`` summed by the
    rectangle rule from the start of each step: ``f0, rate = tally_rate(t0, y0, args)``
    gives the vector field at the step's start (the first stage, so that the field is
    evaluated once for both) and the tally's rate, and ``tally += rate``. For integrals
    that need no RK4 accuracy and would otherwise cost four stages each (the record
    window's statistics and order tracking); ``y`` is integrated exactly as by
    :class:`RK4`.
    """

    tally_rate: Callable = eqx.field(static=True, default=None)

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        del solver_state, made_jump
        y, tally = y0
        f0, rate = self.tally_rate(t0, y, args)
        y1, _ = self._stages(terms, t0, t1, y, args, f0=f0)
        out = self._held(t0, (y1, tally + rate), y0)
        return out, None, dict(y0=y0, y1=out), None, RESULTS.successful
