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

__all__ = ["RK4", "TallyRK4", "Forced", "STAGE_TIMES"]

#: The stage times of a classical RK4 step from ``t0`` of length ``h``, in steps: ``t0 +
#: h * STAGE_TIMES`` (the second and third stages share the midpoint).
STAGE_TIMES = (0.0, 0.5, 1.0)


def _axpy(y, *terms):
    """``y + sum(c * k)`` over pytrees, for ``terms = ((c, k), ...)``."""
    out = y
    for c, k in terms:
        out = jax.tree.map(lambda a, b, c=c: a + c * b, out, k)
    return out


def _at_stage(forcing, j: int):
    """The forcing's value at stage time ``STAGE_TIMES[j]`` (a :class:`Forced`'s ``forcing``)."""
    return jax.tree.map(lambda g: g[j], forcing)


class Forced(eqx.Module):
    """The state of a window whose vector field needs a function of time alone (a
    *forcing*, e.g. the sines and cosines of phases linear in time): ``y``, the state
    the solver integrates, and ``forcing``, the forcing at the current step's stage
    times (leading axis :data:`STAGE_TIMES`), carried from step to step (see
    :class:`RK4`)."""

    y: object
    forcing: object


class RK4(AbstractSolver):
    """Classical 4th-order Runge-Kutta method (4 stages, fixed step only).

    ``forcing`` (optional, static): ``forcing(t, args)``, a function of time alone
    that the vector field needs, evaluated at an array of times ``t`` (a pytree of
    arrays with ``t``'s axis first). The state is then a :class:`Forced` (start it
    with the forcing at ``t0 + STAGE_TIMES``); each stage calls the field with args
    ``(args, forcing at the stage's time)``, and each step evaluates the forcing once,
    for the next step's stages, where the field would evaluate it in every stage.
    Carried in the state, the values reach the stages as inputs: XLA:CPU would
    otherwise recompute an elementwise function (the sines and cosines of the
    sweep's phases) inside every kernel that uses it, one per stage or more.
    The values are those of the forcing at each stage's time, exactly as a field
    evaluating it itself would see, for steps of one unit (the next step's stage
    times are ``t1 + STAGE_TIMES``): use it with
    :class:`~dualrotor_jax._engine.steps.UnitSteps` and whole step counts, as every
    window does.
    """

    forcing: Callable | None = eqx.field(static=True, default=None)

    term_structure: ClassVar = AbstractTerm
    interpolation_cls: ClassVar[Callable[..., LocalLinearInterpolation]] = LocalLinearInterpolation

    def order(self, terms):
        del terms
        return 4

    def init(self, terms, t0, t1, y0, args):
        return None

    @staticmethod
    def _stages(terms, t0, t1, y0, args, f0=None, forcing=None):
        """One classical RK4 step: ``(y1, k1)``; ``f0``, where given, is the vector
        field at ``(t0, y0)``, evaluated already; ``forcing``, where given, the
        forcing at the stage times (the field's args are then ``(args, its value)``)."""
        h = terms.contr(t0, t1)
        half = t0 + 0.5 * (t1 - t0)
        if forcing is None:
            a0 = a_half = a1 = args
        else:
            a0, a_half, a1 = ((args, _at_stage(forcing, j)) for j in range(len(STAGE_TIMES)))
        k1 = terms.vf_prod(t0, y0, a0, h) if f0 is None else jax.tree.map(lambda v: h * v, f0)
        k2 = terms.vf_prod(half, _axpy(y0, (0.5, k1)), a_half, h)
        k3 = terms.vf_prod(half, _axpy(y0, (0.5, k2)), a_half, h)
        k4 = terms.vf_prod(t1, _axpy(y0, (1.0, k3)), a1, h)
        return _axpy(y0, (1 / 6, k1), (1 / 3, k2), (1 / 3, k3), (1 / 6, k4)), k1

    def _next_forcing(self, t1, forcing, args):
        """The forcing at the next step's stage times: its first from this step's
        last, the others evaluated (steps of one unit: ``t1 + STAGE_TIMES``)."""
        times = t1 + jnp.asarray(STAGE_TIMES[1:], jnp.result_type(t1))
        new = self.forcing(times, args)
        return jax.tree.map(lambda old, g: jnp.concatenate([old[-1:], g]), forcing, new)

    def stage_forcing(self, t0, args):
        """The forcing at the stage times of a step from ``t0`` (a window's start)."""
        return self.forcing(t0 + jnp.asarray(STAGE_TIMES, jnp.result_type(t0)), args)

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        del solver_state, made_jump
        if self.forcing is None:
            y1, _ = self._stages(terms, t0, t1, y0, args)
        else:
            y, _ = self._stages(terms, t0, t1, y0.y, args, forcing=y0.forcing)
            y1 = Forced(y, self._next_forcing(t1, y0.forcing, args))
        return y1, None, dict(y0=y0, y1=y1), None, RESULTS.successful

    def func(self, terms, t0, y0, args):
        if self.forcing is None:
            return terms.vf(t0, y0, args)
        return Forced(terms.vf(t0, y0.y, (args, _at_stage(y0.forcing, 0))),
                      jax.tree.map(jnp.zeros_like, y0.forcing))


class TallyRK4(RK4):
    """RK4 on the first part of a state ``(y, tally)``, with ``tally`` summed by the
    rectangle rule from the start of each step: ``f0, rate = tally_rate(t0, y0, args)``
    gives the vector field at the step's start (the first stage, so that the field is
    evaluated once for both) and the tally's rate, and ``tally += rate``. For integrals
    that need no RK4 accuracy and would otherwise cost four stages each (the record
    window's statistics and order tracking); ``y`` is integrated exactly as by
    :class:`RK4`. With a ``forcing``, the state is ``Forced((y, tally), forcing)``
    and ``tally_rate`` receives args ``(args, forcing at t0)``, as the first stage.
    """

    tally_rate: Callable = eqx.field(static=True, default=None)

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        del solver_state, made_jump
        if self.forcing is None:
            y, tally = y0
            f0, rate = self.tally_rate(t0, y, args)
            y1, _ = self._stages(terms, t0, t1, y, args, f0=f0)
            out = (y1, tally + rate)
        else:  # the tally's rate sees the forcing at the step's start, as the first stage
            (y, tally), forcing = y0.y, y0.forcing
            f0, rate = self.tally_rate(t0, y, (args, _at_stage(forcing, 0)))
            y1, _ = self._stages(terms, t0, t1, y, args, f0=f0, forcing=forcing)
            out = Forced((y1, tally + rate), self._next_forcing(t1, forcing, args))
        return out, None, dict(y0=y0, y1=out), None, RESULTS.successful
