"""The phases' sine and cosine (``_physics.trig.sincos``) against NumPy's libm."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import dualrotor_jax as dj
from dualrotor_jax._physics.trig import MAX_ARGUMENT, sincos


@pytest.mark.parametrize("bound", [np.pi / 4, 10.0, 1e3, 1e5, MAX_ARGUMENT])
def test_sincos_within_two_ulp_of_libm(bound):
    x = np.random.default_rng(7).uniform(-bound, bound, 200_000)
    with jax.enable_x64(True):
        s, c = jax.jit(sincos)(jnp.asarray(x))
    s, c = np.asarray(s), np.asarray(c)
    ref_s, ref_c = np.sin(x), np.cos(x)
    ulp = lambda v: np.spacing(np.maximum(np.abs(v), 1e-300))  # noqa: E731
    assert np.max(np.abs(s - ref_s) / ulp(ref_s)) <= 2.0
    assert np.max(np.abs(c - ref_c) / ulp(ref_c)) <= 2.0
    # absolute error: what the phases need
    assert np.max(np.abs(s - ref_s)) <= 2.3e-16 and np.max(np.abs(c - ref_c)) <= 2.3e-16


def test_sincos_at_quadrant_boundaries():
    k = np.arange(-8, 9)
    x = k * (np.pi / 2)
    with jax.enable_x64(True):
        s, c = sincos(jnp.asarray(x))
    np.testing.assert_allclose(np.asarray(s), np.sin(x), atol=1e-15)
    np.testing.assert_allclose(np.asarray(c), np.cos(x), atol=1e-15)


def test_windows_beyond_the_phase_range_are_refused_before_compiling():
    p = dj.default_params().replace(allow_out_of_bounds=True)  # 1e6 rad/s is beyond the speed bounds too
    with pytest.raises(ValueError, match="phases reach"):
        dj.sweep(p, [1e6], config=dj.SweepConfig(settle_time=10.0), thermal=False)
