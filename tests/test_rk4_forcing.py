"""The RK4 solver's carried forcing (``RK4(forcing=...)``, #16): a function of time alone
evaluated once per step and carried to the next step's stages gives the stages exactly
the values at their own times, so the solver integrates what it integrates when the
field evaluates the function itself; and the engine's windows, which carry the unbalance
angles' sines, agree with a window whose stages compute them."""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import dualrotor_jax as dj
from dualrotor_jax._engine import speed_scan
from dualrotor_jax._engine.rk4 import Forced, RK4
from dualrotor_jax._engine.steps import UnitSteps
from dualrotor_jax._physics.rotor import speed_case

OMEGA, ZETA, N = 0.7, 0.05, 400  # a damped oscillator forced at 0.7 rad per step


def _forcing(t, args):
    return jnp.cos(OMEGA * t)


def _oscillator(t, y, args):
    """y'' + 2 zeta y' + y = cos(omega t); the force from the solver's forcing, or
    computed here where args carries none."""
    force = args[1] if isinstance(args, tuple) else jnp.cos(OMEGA * t)
    if isinstance(y, Forced):  # diffrax's structure checks see the carried state whole
        return Forced(_oscillator(t, y.y, args), jnp.zeros_like(y.forcing))
    return jnp.stack([y[1], -y[0] - 2 * ZETA * y[1] + force])


def _solve(solver, y0, t1):
    return diffrax.diffeqsolve(diffrax.ODETerm(_oscillator), solver, 0.0, t1, None, y0, args=None,
                               stepsize_controller=UnitSteps(), adjoint=diffrax.ForwardMode(), max_steps=None)


def test_carried_forcing_is_the_forcing_at_each_stage():
    """With the forcing carried, the end state equals the plain RK4's (the field computing
    cos itself) to rounding, and the carried values are the forcing at the next step's
    stage times exactly (cos at whole and half steps, computed as the solver does)."""
    with jax.enable_x64(True):
        y0 = jnp.array([1.0, 0.0])
        plain = _solve(RK4(), y0, float(N)).ys[-1]
        solver = RK4(forcing=_forcing)
        carried = _solve(solver, Forced(y0, solver.stage_forcing(jnp.zeros(()), None)), float(N)).ys
        np.testing.assert_allclose(np.asarray(carried.y[-1]), np.asarray(plain), rtol=1e-13, atol=1e-13)
        expected = np.cos(OMEGA * (N + np.array([0.0, 0.5, 1.0])))
        np.testing.assert_allclose(np.asarray(carried.forcing[-1]), expected, rtol=0, atol=1e-15)


def test_carried_forcing_keeps_fourth_order():
    """Against the exact steady-state-plus-transient solution of the forced oscillator
    (integrated by Dopri8 at tight tolerance), the carried-forcing RK4 converges at
    order 4 as the step is halved (time rescaled: steps of one unit of h)."""
    with jax.enable_x64(True):
        exact = diffrax.diffeqsolve(diffrax.ODETerm(_oscillator), diffrax.Dopri8(), 0.0, 20.0, 1e-3,
                                    jnp.array([1.0, 0.0]), args=None, max_steps=None,
                                    stepsize_controller=diffrax.PIDController(rtol=1e-13, atol=1e-13)).ys[-1]
        errs, hs = [], [0.4, 0.2, 0.1, 0.05]
        for h in hs:
            def field(tau, y, args, h=h):
                if isinstance(y, Forced):
                    return Forced(field(tau, y.y, args), jnp.zeros_like(y.forcing))
                force = args[1] if isinstance(args, tuple) else jnp.cos(OMEGA * tau * h)
                return h * jnp.stack([y[1], -y[0] - 2 * ZETA * y[1] + force])

            solver = RK4(forcing=lambda tau, args, h=h: jnp.cos(OMEGA * tau * h))
            y0 = Forced(jnp.array([1.0, 0.0]), solver.stage_forcing(jnp.zeros(()), None))
            sol = diffrax.diffeqsolve(diffrax.ODETerm(field), solver, 0.0, 20.0 / h, None, y0, args=None,
                                      stepsize_controller=UnitSteps(), adjoint=diffrax.ForwardMode(), max_steps=None)
            errs.append(float(jnp.linalg.norm(sol.ys.y[-1] - exact)))
        slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
        assert 3.8 < slope < 4.2, (errs, slope)


@pytest.mark.slow  # two engine windows compiled (18 s); the two tests above check the solver itself
def test_engine_window_agrees_with_sines_in_every_stage():
    """A settle window of the engine (unbalance sines carried) and the same window with
    a solver that carries none (every stage computes them) integrate the same steps:
    end states agree to rounding."""
    with jax.enable_x64(True):
        p = dj.default_params()
        y0, phase, _ = speed_scan.start_state(p, 24)
        phase = jnp.array([0.3, 1.1, 2.5])
        case = speed_case(p, 700.0, phase, 24)
        carried = speed_scan._window(speed_scan.state_field, y0, 3000.0, 2e-5, case)[0]
        staged = speed_scan._window(speed_scan.state_field, y0, 3000.0, 2e-5, case, solver=RK4())[0]
        scale = np.max(np.abs(np.asarray(staged)))
        np.testing.assert_allclose(np.asarray(carried), np.asarray(staged), rtol=0, atol=1e-12 * scale)
