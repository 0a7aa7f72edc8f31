"""Eq. (2): the bearing force against a direct loop, its symmetries and its gradient."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import dualrotor_jax as dj
from helpers import bearing_force_loop

KB, DELTA0 = 1e8, 1e-5


def force(X, Y, phi, Nb, n_max=24, Kb=KB, delta0=DELTA0):
    with jax.enable_x64(True):
        rollers = dj.roller_geometry(Nb, n_max)
        out = dj.bearing_force(jnp.float64(X), jnp.float64(Y), jnp.float64(phi), Kb, delta0, rollers)
        return tuple(float(v) for v in out)


@pytest.mark.parametrize("Nb", [3, 12, 16, 24])
def test_zero_inside_clearance(Nb):
    rng = np.random.default_rng(Nb)
    for _ in range(20):
        r = rng.uniform(0, DELTA0)
        a, phi = rng.uniform(0, 2 * np.pi, 2)
        assert force(r * np.cos(a), r * np.sin(a), phi, Nb) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("Nb", [5, 12, 20, 24])
def test_equals_direct_loop(Nb):
    rng = np.random.default_rng(100 + Nb)
    for _ in range(25):
        r = rng.uniform(0, 4 * DELTA0)
        a, phi = rng.uniform(-10, 10, 2)
        X, Y = r * np.cos(a), r * np.sin(a)
        got = force(X, Y, phi, Nb, n_max=24)
        ref = bearing_force_loop(X, Y, phi, KB, DELTA0, Nb)
        scale = max(1.0, abs(ref[0]) + abs(ref[1]))
        assert abs(got[0] - ref[0]) <= 1e-12 * scale
        assert abs(got[1] - ref[1]) <= 1e-12 * scale
        assert got[2] == ref[2]


def test_rotation_equivariance():
    """Rotating the relative displacement and the cage together rotates the force."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        X, Y = rng.uniform(-3e-5, 3e-5, 2)
        phi, beta = rng.uniform(0, 2 * np.pi, 2)
        Fx, Fy, n = force(X, Y, phi, 24)
        c, s = np.cos(beta), np.sin(beta)
        Gx, Gy, m = force(c * X - s * Y, s * X + c * Y, phi + beta, 24)
        assert np.allclose([Gx, Gy], [c * Fx - s * Fy, s * Fx + c * Fy], rtol=1e-10, atol=1e-9)
        assert n == m


def test_padding_does_not_change_force():
    rng = np.random.default_rng(3)
    X, Y = rng.uniform(-3e-5, 3e-5, 2)
    assert np.allclose(force(X, Y, 0.3, 12, n_max=12), force(X, Y, 0.3, 12, n_max=24), rtol=1e-14)


def test_finite_gradient_at_contact_onset():
    """At delta_k = 0 exactly (roller 1 at theta = 0, X = delta0) the 10/9 power is
    evaluated safely: gradients are finite, and equal the one-sided analytic limit."""
    with jax.enable_x64(True):
        rollers = dj.roller_geometry(24, 24)

        def fx(X, Y):
            return dj.bearing_force(X, Y, 0.0, KB, DELTA0, rollers)[0]

        g = jax.grad(fx, argnums=(0, 1))(jnp.float64(DELTA0), jnp.float64(0.0))
        assert all(np.isfinite(float(v)) for v in g)
        assert float(g[0]) == 0.0  # (10/9) delta^(1/9) -> 0 at onset
        # just inside contact the gradient is positive and small
        g2 = jax.grad(fx)(jnp.float64(DELTA0 * (1 + 1e-9)), jnp.float64(0.0))
        assert 0 < float(g2) < KB * 10 / 9 * (DELTA0 * 1e-9) ** (1 / 9) * 1.01
        # deep out of contact: value and gradient exactly zero, no NaN
        val, grad = jax.value_and_grad(fx)(jnp.float64(0.0), jnp.float64(0.0))
        assert float(val) == 0.0 and float(grad) == 0.0


def test_hertz_power_matches_pow_over_the_whole_range():
    """The exp/log-free 10/9 power agrees with ``pow`` to a few ulp, from sub-nanometre
    to metre deflections (a diverging member), with the exact derivative."""
    from dualrotor_jax._physics.bearing import hertz_power

    with jax.enable_x64(True):
        x = jnp.asarray(np.geomspace(1e-200, 1e3, 20001))
        ref = x ** (10 / 9)
        got = hertz_power(x)
        assert float(jnp.max(jnp.abs(got - ref) / ref)) < 5e-14
        d = jax.vmap(jax.grad(hertz_power))(x)
        dref = (10 / 9) * x ** (1 / 9)
        assert float(jnp.max(jnp.abs(d - dref) / dref)) < 5e-14


def test_physics_functions_follow_a_32_bit_session():
    """Outside the package's entry points the pure functions use the caller's
    precision: float32 works (less accurately), it does not raise."""
    from dualrotor_jax._physics.bearing import hertz_power

    x = jnp.asarray(np.geomspace(1e-12, 1e-3, 50), dtype=jnp.float32)
    got = hertz_power(x)
    assert got.dtype == jnp.float32
    np.testing.assert_allclose(np.asarray(got), np.asarray(x, np.float64) ** (10 / 9), rtol=1e-5)


def test_rk4_is_fourth_order():
    """The window solver converges at order 4 on a linear oscillator (slope of
    log-error against log-step)."""
    import diffrax

    with jax.enable_x64(True):
        term = diffrax.ODETerm(lambda t, y, a: jnp.stack([y[1], -y[0] - 0.1 * y[1]]))
        errs, hs = [], [0.2, 0.1, 0.05, 0.025]
        exact = diffrax.diffeqsolve(term, diffrax.Dopri8(), 0.0, 10.0, 1e-3, jnp.array([1.0, 0.0]),
                                    stepsize_controller=diffrax.PIDController(rtol=1e-13, atol=1e-13)).ys[-1]
        for h in hs:
            y = diffrax.diffeqsolve(term, dj.RK4(), 0.0, 10.0, h, jnp.array([1.0, 0.0]), max_steps=None,
                                    adjoint=diffrax.ForwardMode()).ys[-1]
            errs.append(float(jnp.linalg.norm(y - exact)))
        slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
        assert 3.8 < slope < 4.2
