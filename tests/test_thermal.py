"""The thermal half of the model, Eqs. (4)-(15): physics checks.

Pure functions run under ``jax.enable_x64(True)``; ``thermal_response`` does so
itself. Fast tests use small synthetic sweep datasets (dynamic load and stressed
rollers chosen by hand); the Fig. 10/11 checks use the real default sweep
(``default_sweep_coarse``, conftest.py).
"""

from __future__ import annotations

import dataclasses
import doctest
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

import dualrotor_jax as dj
from dualrotor_jax._thermal import friction as _friction
from dualrotor_jax._thermal import network as _network
from dualrotor_jax._thermal import resistances as _resistances
from dualrotor_jax._thermal import response as _thermal_response
from dualrotor_jax._engine.config import SweepConfig
from dualrotor_jax._thermal.friction import friction_heat, viscous_friction_torque
from dualrotor_jax._thermal.network import NODES, gauss_seidel, network_system, solve_network
from dualrotor_jax._thermal.resistances import (
    ThermalOptions,
    ThermalResistances,
    gazley_nusselt,
    seat_nusselt,
    thermal_resistances,
)
from dualrotor_jax._results.dataset import provenance_attrs
from dualrotor_jax._thermal.response import THERMAL_VARIABLES, ThermalFlag, thermal_response

DEFAULTS = dj.default_params()


def network_temperatures(F_b, n_b, omega_1, lam=1.2, *, method="direct", max_iterations=200_000, **thermal):
    """Node temperatures (..., 6), heats and resistances by the pure functions, at the
    default bearing and the default thermal set with ``thermal`` replaced."""
    b = DEFAULTS.bearing
    t = dataclasses.replace(DEFAULTS.thermal, **thermal) if thermal else DEFAULTS.thermal
    omega_2 = lam * omega_1
    heat = friction_heat(F_b, omega_1, omega_2, f_l=t.f_l, f_v=t.f_v, nu=t.nu, D_m=b.D_m)
    R, _ = thermal_resistances(F_b, n_b, omega_1, omega_2, b, t)
    A, B = network_system(R, heat.Q_r, heat.Q_i, heat.Q_o, t.T_inf)
    T0 = jnp.broadcast_to(jnp.asarray(t.T_inf)[..., None], B.shape)
    T, converged = solve_network(A, B, method=method, max_iterations=max_iterations, T0=T0)
    return np.asarray(T), heat, R, np.asarray(converged)


def fake_sweep(params, speeds, F_b, n_b):
    """A dataset shaped like ``sweep(..., thermal=False)`` with hand-chosen loads."""
    F_b = np.asarray(F_b, dtype=np.float64)
    dims = ("member", "direction", "speed") if F_b.ndim == 3 else ("direction", "speed")
    ds = xr.Dataset(
        {
            "dynamic_load": (dims, F_b, {"units": "N"}),
            "stressed_rollers": (dims, np.broadcast_to(n_b, F_b.shape).astype(np.float64)),
            "status": (dims, np.zeros(F_b.shape, np.int32)),
        },
        coords={"speed": ("speed", np.asarray(speeds, np.float64)), "direction": ["up", "down"]},
    )
    if F_b.ndim == 3:
        ds = ds.assign_coords(member=np.arange(F_b.shape[0]))
    ds.attrs.update(provenance_attrs(params, SweepConfig()))
    return ds


SPEEDS = np.arange(400.0, 1401.0, 100.0)
LOADS = np.stack([np.linspace(0.0, 900.0, SPEEDS.size), np.linspace(40.0, 1500.0, SPEEDS.size)])


# -- docstring examples: hand-computed values ----------------------------------------
@pytest.mark.parametrize("module", [_friction, _resistances, _network, _thermal_response])
def test_docstring_examples(module):
    with jax.enable_x64(True):
        result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    assert result.attempted > 0


# -- energy balance -------------------------------------------------------------------
@settings(max_examples=50, deadline=None)
@given(
    F_b=st.floats(0.0, 5000.0),
    n_b=st.floats(0.0, 24.0),
    omega_1=st.floats(50.0, 3000.0),
    lam=st.one_of(st.floats(1.05, 2.0), st.floats(-2.0, -1.05)),
    nu_cst=st.floats(1.0, 100.0),
    T_inf=st.floats(-50.0, 150.0),
    L_LP=st.floats(0.02, 0.3),
)
def test_energy_balance(F_b, n_b, omega_1, lam, nu_cst, T_inf, L_LP):
    """All friction heat leaves through the seats: G_LP (T_LP - T_inf) + G_HP (T_HP -
    T_inf) = Q (Eq. 7 summed over the nodes)."""
    with jax.enable_x64(True):
        T, heat, R, _ = network_temperatures(
            F_b, n_b, omega_1, lam, nu=nu_cst * 1e-6, T_inf=T_inf, L_LP=L_LP
        )
        out = (T[3] - T_inf) / float(R.R_LP) + (T[4] - T_inf) / float(R.R_HP)
        assert abs(out - float(heat.Q)) <= 1e-10 * float(heat.Q)
        assert T.min() > T_inf  # every node is heated above ambient


# -- solvers --------------------------------------------------------------------------
def _realistic_points(n=300, seed=0):
    rng = np.random.default_rng(seed)
    return dict(
        F_b=rng.uniform(0.0, 3000.0, n),
        n_b=rng.uniform(0.0, 24.0, n),
        omega_1=rng.uniform(400.0, 1400.0, n),
        lam=rng.uniform(1.1, 1.3, n),
        nu=rng.uniform(2e-6, 10e-6, n),
        T_inf=rng.uniform(20.0, 50.0, n),
    )


def test_gauss_seidel_agrees_with_direct():
    """The paper's Gauss-Seidel (stop at max change <= 1e-12 K) and LU agree to 1e-9 K
    over the paper's operating range (measured: ~3e-10 K)."""
    p = _realistic_points()
    with jax.enable_x64(True):
        args = (p["F_b"], p["n_b"], p["omega_1"], p["lam"])
        T_direct, *_ = network_temperatures(*args, nu=p["nu"], T_inf=p["T_inf"])
        T_gs, _, _, converged = network_temperatures(
            *args, method="gauss-seidel", nu=p["nu"], T_inf=p["T_inf"]
        )
    assert converged.all()
    assert np.abs(T_gs - T_direct).max() < 1e-9


def test_gauss_seidel_reports_non_convergence():
    with jax.enable_x64(True):
        A, B = network_system(
            ThermalResistances(*([1.0] * 9)), 0.5, 0.25, 0.25, 20.0
        )
        _, ok, n = gauss_seidel(A, B, max_iterations=3)
        _, ok_full, n_full = gauss_seidel(A, B)
    assert not bool(ok) and int(n) == 3
    assert bool(ok_full) and int(n_full) > 3

    ds = fake_sweep(DEFAULTS, SPEEDS, LOADS, 6.0)
    capped = thermal_response(ds, method="gauss-seidel", max_iterations=5)
    assert np.all(capped.status.values & int(dj.Status.THERMAL_NOT_CONVERGED))
    assert np.all(capped.thermal_flags.values & int(ThermalFlag.GAUSS_SEIDEL_NOT_CONVERGED))
    full = thermal_response(ds, method="gauss-seidel")
    assert not np.any(full.status.values)
    assert not np.any(full.thermal_flags.values & int(ThermalFlag.GAUSS_SEIDEL_NOT_CONVERGED))
    assert json.loads(full.attrs["thermal_solver"])["method"] == "gauss-seidel"
    direct = thermal_response(ds)
    assert float(abs(full.T_r - direct.T_r).max()) < 1e-9


# -- invariances and monotonicity ------------------------------------------------------
def test_shift_invariance():
    """The network is linear with ambient as its only reference: T - T_inf does not
    depend on T_inf."""
    w = np.linspace(400.0, 1400.0, 11)[:, None]
    F = np.linspace(0.0, 2000.0, 9)[None, :]
    with jax.enable_x64(True):
        rises = [network_temperatures(F, 7.0, w, T_inf=T)[0] - T for T in (-40.0, 20.0, 150.0)]
    assert np.abs(rises[1] - rises[0]).max() < 1e-9
    assert np.abs(rises[2] - rises[0]).max() < 1e-9


@pytest.mark.parametrize("n_b", [0.0, 1.0, 6.0, 24.0])
def test_temperatures_rise_with_load(n_b):
    w = np.linspace(400.0, 1400.0, 11)[:, None]
    F = np.linspace(0.0, 3000.0, 61)[None, :]
    with jax.enable_x64(True):
        T, *_ = network_temperatures(F, n_b, w)
    assert np.all(np.diff(T, axis=1) > 0)


def test_temperatures_rise_with_viscosity_and_ambient():
    """nu raises every temperature where Palmgren's viscous torque grows with it
    (nu Delta n >= 2000 cSt rpm, Eq. 4c). Below that the heat does not depend on nu,
    so the seats lose a fixed total and a thicker oil only redistributes it: T_r,
    T_i, T_L, T_LP still rise, T_o and T_HP fall by a few mK (measured <= 2.5 mK per
    1 cSt)."""
    w = np.linspace(400.0, 1400.0, 11)[:, None]
    nu = np.linspace(1e-6, 50e-6, 50)[None, :]  # crosses the 4c breakpoint at low speed
    T_inf = np.linspace(-20.0, 80.0, 11)[None, :]
    with jax.enable_x64(True):
        T_nu, *_ = network_temperatures(500.0, 8.0, w, nu=nu)
        T_amb, *_ = network_temperatures(500.0, 8.0, w, T_inf=T_inf)
    step = np.diff(T_nu, axis=1)
    delta_n = 60 / (2 * np.pi) * 0.2 * w
    upper_branch = np.broadcast_to(nu[:, :-1] * 1e6 * delta_n >= 2000.0, step.shape[:2])
    assert upper_branch.any() and not upper_branch.all()
    assert np.all(step[upper_branch] > 0)
    rising = [NODES.index(n) for n in ("T_r", "T_i", "T_L", "T_LP")]
    assert np.all(step[..., rising] > 0)
    assert step.min() > -0.005
    assert np.all(np.diff(T_amb, axis=1) > 0)


# -- piecewise correlations at their breakpoints -----------------------------------------
def _jump(f, x0, rel=1e-9):
    below, above = float(f(x0 * (1 - rel))), float(f(x0 * (1 + rel)))
    return (above - below) / below


def test_breakpoints_close_to_continuous():
    """Jumps measured at each breakpoint are those of the published coefficients:
    Eq. 4c 0.787 % (160 vs 2000^(2/3) = 158.74); Eq. 14 at Ta = 100 0.09 %; Eq. 15 at
    Re = 7300 0.13 % and at Re = 9600 1.3 %. Eq. 14 at Ta = 41 jumps from 2 to
    2.1654 Pr^0.4 (8.3 % at Pr = 1): its laminar branch has no Pr factor."""
    with jax.enable_x64(True):
        # 4c: nu * Delta n = 2000 cSt rpm, approached by varying nu at 1000 rpm.
        jump_4c = _jump(lambda nu: viscous_friction_torque(nu, 1000.0, 2.0, 0.125), 2e-6)
        jump_ta41 = _jump(lambda ta: gazley_nusselt(ta, 1.0)[0], 41.0)
        jump_ta41_oil = _jump(lambda ta: gazley_nusselt(ta, 63.58)[0], 41.0)
        jump_ta100 = _jump(lambda ta: gazley_nusselt(ta, 63.58)[0], 100.0)
        jump_re7300 = _jump(lambda re: seat_nusselt(re)[0], 7300.0)
        jump_re9600 = _jump(lambda re: seat_nusselt(re)[0], 9600.0)
    assert jump_4c == pytest.approx(2000 ** (2 / 3) / 160 - 1, abs=1e-8)  # -0.787 %
    assert abs(jump_4c) < 0.008
    assert jump_ta41 == pytest.approx(0.167 * 41**0.69 / 2 - 1, abs=1e-8)  # +8.3 %
    assert abs(jump_ta41) < 0.09
    assert jump_ta41_oil == pytest.approx(0.167 * 41**0.69 * 63.58**0.4 / 2 - 1, abs=1e-8)
    assert abs(jump_ta100) < 0.001
    assert abs(jump_re7300) < 0.0015
    assert abs(jump_re9600) < 0.014


def test_validity_flags_fire_outside_their_ranges():
    with jax.enable_x64(True):
        # Fand: Re = V_rel d_r / nu = 1.0e6 at 1400 rad/s with nu = 0.1 cSt (> 1e5).
        _, flags = thermal_resistances(
            500.0, 8.0, 1400.0, 1680.0, DEFAULTS.bearing,
            dataclasses.replace(DEFAULTS.thermal, nu=1e-7),
        )
        assert bool(flags.fand) and not bool(flags.contact_inner)
        # ... and Re = 0.015 (< 0.1) at a speed difference of 2e-4 rad/s.
        _, flags = thermal_resistances(500.0, 8.0, 1e-3, 1.2e-3, DEFAULTS.bearing, DEFAULTS.thermal)
        assert bool(flags.fand)
        _, flags = thermal_resistances(500.0, 8.0, 675.0, 810.0, DEFAULTS.bearing, DEFAULTS.thermal)
        assert not any(bool(getattr(flags, f.name)) for f in dataclasses.fields(flags))
        # Contact: a slow inner race has a low Peclet number.
        _, flags = thermal_resistances(1.0, 1.0, 1.0, 1.2, DEFAULTS.bearing, DEFAULTS.thermal)
        assert bool(flags.contact_inner) and bool(flags.contact_outer)
        # Gazley and seats: finite upper limits flag extrapolation.
        opts = ThermalOptions(gazley_ta_range=(0.0, 100.0), seat_re_range=(0.0, 9600.0))
        _, flags = thermal_resistances(
            500.0, 8.0, 675.0, 810.0, DEFAULTS.bearing, DEFAULTS.thermal, opts
        )
        assert all(bool(getattr(flags, f)) for f in ("gazley_inner", "gazley_outer", "seat_lp", "seat_hp"))
    ds = fake_sweep(DEFAULTS, SPEEDS, LOADS, 6.0)
    out = thermal_response(ds, options=opts)
    assert np.all(out.thermal_flags.values & int(ThermalFlag.SEAT_HP))
    assert not np.any(out.status.values)  # validity flags are not failures


# -- the public entry point --------------------------------------------------------------
def test_thermal_response_dataset_contract(compiled_programs):
    ds = fake_sweep(DEFAULTS, SPEEDS, LOADS, 6.0)
    before = ds.copy(deep=True)
    out = thermal_response(ds)
    xr.testing.assert_identical(ds, before)  # input untouched
    for name, (units, _) in THERMAL_VARIABLES.items():
        assert out[name].dims == ("direction", "speed")
        assert out[name].attrs["units"] == units and out[name].attrs["long_name"]
    assert "flag_meanings" in out.thermal_flags.attrs
    assert json.loads(out.attrs["thermal_solver"]) == {"method": "direct"}
    np.testing.assert_allclose(out.heat_total.values, out.heat_load.values + out.heat_viscous.values, rtol=1e-15)  # Eq. (6), to the last bit

    # Overrides by name with units; recorded so that the dataset rebuilds them.
    hot = thermal_response(ds, nu="8 cSt", T_inf="30 degC")
    recorded = dj.params_from_dataset(hot).thermal
    assert float(recorded.nu) == pytest.approx(8e-6) and float(recorded.T_inf) == 30.0
    assert np.all(hot.T_r.values > out.T_r.values)
    with pytest.raises(ValueError, match="dynamics"):
        thermal_response(ds, lam=1.1)
    with pytest.raises(ValueError, match="unknown parameter"):
        thermal_response(ds, viscosity=1.0)
    assert not len(compiled_programs), "thermal_response must not integrate dynamics"


def test_thermal_response_batched_members():
    members = [DEFAULTS, DEFAULTS.replace(nu="8 cSt"), DEFAULTS.replace(lam=1.1)]
    ds = fake_sweep(dj.stack_params(members), SPEEDS, np.stack([LOADS] * 3), 6.0)
    out = thermal_response(ds)
    assert out.T_r.dims == ("member", "direction", "speed")
    for i, member in enumerate(members):
        single = thermal_response(fake_sweep(member, SPEEDS, LOADS, 6.0))
        np.testing.assert_allclose(out.T_r.isel(member=i).values, single.T_r.values, rtol=1e-13)

    # Thermal parameters batched along member broadcast against the dataset.
    tp = dataclasses.replace(DEFAULTS.thermal, T_inf=np.array([20.0, 30.0, 40.0]))
    amb = thermal_response(ds, tp)
    rise = (amb.T_r - amb.T_inf).isel(member=[0, 1]).values
    np.testing.assert_allclose(rise[0], rise[1], rtol=0, atol=1e-9)  # same nu, lam now
    assert json.loads(amb.attrs["parameters"])["T_inf"]["value"] == [20.0, 30.0, 40.0]
    assert "nu" not in amb.coords  # nu is uniform again
    with pytest.raises(ValueError, match="members"):
        thermal_response(ds, dataclasses.replace(DEFAULTS.thermal, T_inf=np.array([20.0, 30.0])))


# -- the real default sweep: Figs. 10 and 11 -----------------------------------------
@pytest.fixture(scope="module")
def default_thermal(default_sweep_coarse):
    return thermal_response(default_sweep_coarse)


def test_fig10_roller_hotter_than_inner_hotter_than_outer(default_thermal):
    """Fig. 10: T_r > T_i > T_o on both branches at every speed (a 25 rad/s default
    sweep gave margins of at least 0.37 K and 0.21 K), every correlation in range."""
    th = default_thermal
    assert np.all(th.T_r.values > th.T_i.values)
    assert np.all(th.T_i.values > th.T_o.values)
    assert not np.any(th.thermal_flags.values)


def test_fig11_only_load_heat_jumps(default_thermal):
    th = default_thermal
    speeds = th.speed.values
    for direction in ("up", "down"):
        d = th.sel(direction=direction)
        F, Ql, Qv = (d[v].values for v in ("dynamic_load", "heat_load", "heat_viscous"))
        k = int(np.argmax(np.abs(np.diff(F))))  # the largest jump of the dynamic load
        rel = lambda x: np.abs(np.diff(x)) / x[:-1]  # noqa: E731
        assert rel(F)[k] > 0.2, f"{direction}: no jump in F_b near {speeds[k]} rad/s"
        # Q_l follows the jump; Q_v changes there only as it does at every speed step.
        assert rel(Ql)[k] > 10 * rel(Qv)[k]
        assert rel(Qv)[k] < 0.06
        if k > 0:  # Q_v ~ (Delta omega)^(5/3): its step-to-step change only shrinks with speed
            assert rel(Qv)[k] <= rel(Qv)[k - 1]
        # Q_v is a function of speed alone: the same on both branches.
    np.testing.assert_allclose(
        th.heat_viscous.sel(direction="up"), th.heat_viscous.sel(direction="down"), rtol=1e-14
    )
    # The temperatures carry the jumps of F_b (Fig. 10): the branches differ somewhere.
    assert float(abs(th.T_r.sel(direction="up") - th.T_r.sel(direction="down")).max()) > 0.5
