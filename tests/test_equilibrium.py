"""The gravity equilibrium a run-up starts from (Eq. 1 with all derivatives zero)."""

import jax
import numpy as np
import pytest

import dualrotor_jax as dj
from helpers import bearing_force_loop


@pytest.mark.parametrize("overrides", [{}, {"Nb": 12}, {"delta0": 3e-6}, {"Kb": 2e8, "l4": 0.25}, {"delta0": 0.0}])
def test_hp_weight_balanced_by_k3_and_bearing(overrides):
    p = dj.default_params(**overrides)
    with jax.enable_x64(True):
        y0, ok = jax.jit(dj.gravity_equilibrium, static_argnums=1)(p, 24)  # one program, not op by op
    assert bool(ok)
    q = np.asarray(y0[:8])
    x1, y1, tx, ty, x2, y2, px, py = q
    r, b = p.rotor, p.bearing
    f = lambda v: float(v)  # noqa: E731
    X = x1 + ty * (f(r.l2) - f(r.l5)) - x2 - py * f(r.l4)
    Y = y1 - tx * (f(r.l2) - f(r.l5)) - y2 + px * f(r.l4)
    Fx, Fy, n = bearing_force_loop(X, Y, 0.0, f(b.Kb), f(b.delta0), int(b.Nb))
    W2 = f(r.m2) * f(r.g)
    assert n >= 1 and Fx > 0  # the LP carries part of the HP's weight
    support = f(r.k3) * (x2 - py * f(r.l3))
    # vertical force balance of the HP rotor: k3 and the bearing carry its weight
    assert abs(-support + Fx - W2) <= 1e-8 * W2
    # moment balance about the HP disk (Eq. 1h, static)
    assert abs(support * f(r.l3) + Fx * f(r.l4)) <= 1e-8 * W2 * f(r.l4)
    # the LP rotor carries its own weight plus the bearing's reaction (Eq. 1a, 1d)
    k1, k2, l1, l2, s = f(r.k1), f(r.k2), f(r.l1), f(r.l2), f(r.l2) - f(r.l5)
    W1 = f(r.m1) * f(r.g)
    fx1 = k1 * (x1 - ty * l1) + k2 * (x1 + ty * l2)
    assert abs(fx1 + Fx + W1) <= 1e-8 * (W1 + W2)
    m1 = -k1 * l1 * (x1 - ty * l1) + k2 * l2 * (x1 + ty * l2)
    assert abs(m1 + Fx * s) <= 1e-8 * (W1 + W2) * l2
    # horizontal: nothing pushes sideways
    assert abs(Fy) <= 1e-8 * W2


def test_kb_zero_with_gravity_has_no_equilibrium():
    p = dj.default_params(Kb=0.0)
    with jax.enable_x64(True):
        _, ok = dj.gravity_equilibrium(p, 24)
    assert not bool(ok)
    with pytest.raises(ValueError, match="no tilt stiffness"):
        dj.sweep(p, [400.0, 500.0], thermal=False)
