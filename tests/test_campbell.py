"""Campbell diagram and critical speeds (issue 14, item 1) against independent
references: eigen-solves of the rotors' hand-assembled matrices, the gyroscopic
splitting of forward and backward whirl, the Hertz tangent stiffness of the static
contact, and the linear limit's unbalance-response peak from the sweep."""

from __future__ import annotations

import json
import warnings

import equinox as eqx
import numpy as np
import pytest
import scipy.linalg

import dualrotor_jax as dj
from dualrotor_jax._analysis.linearise import bearing_geometry, linearise
from helpers import linear_rotor_matrices

SPEEDS = np.arange(0.0, 1401.0, 20.0)


def _set(params, **values):
    """``params`` with rotor fields set without re-validation (Jp = 0 and c = 0 are
    outside the package's parameter rules but are the textbook checks here)."""
    for name, v in values.items():
        params = eqx.tree_at(lambda p, n=name: getattr(p.rotor, n), params, np.float64(v))
    return params


def _undamped_frequencies(params, rotor):
    M, _, K, _ = linear_rotor_matrices(params, rotor, 0.0)
    w2 = scipy.linalg.eig(K, M, right=False).real
    return np.sqrt(np.clip(w2, 0.0, None))


def test_open_without_gyroscopics_is_speed_independent_and_matches_the_rotors():
    """Bearing open, Jp = 0 (and c = 0): two 4-DOF rotors, K q = w^2 M q each."""
    p = _set(dj.default_params(), Jp1=0.0, Jp2=0.0, c1=0.0, c2=0.0, c3=0.0)
    ds = dj.campbell(p, [0.0, 300.0, 700.0, 1400.0], bearing="open")
    ref = np.sort(np.concatenate([_undamped_frequencies(p, "lp"), _undamped_frequencies(p, "hp")]))
    assert ref[0] == ref[1] == 0.0 or ref[1] < 1e-3  # the HP's pivot about support 3 (x and y)
    for w in ds.speed.values:
        got = np.sort(ds.natural_frequency.sel(speed=w).values)
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-3)
    f = ds.natural_frequency.values
    np.testing.assert_allclose(f, f[:1].repeat(f.shape[0], 0), rtol=1e-9, atol=1e-3)  # tracked, constant


@pytest.mark.parametrize("omega1", [250.0, 900.0])
def test_open_with_gyroscopics_and_damping_matches_state_space_eigenvalues(omega1):
    """The eigenvalues of each rotor's state matrix [[0, I], [-M^-1 K, -M^-1 (C + G)]]
    at its own speed (HP at lam omega1), assembled from Eq. (1) by hand."""
    p = dj.default_params()
    ds = dj.campbell(p, [omega1], bearing="open")
    lam = float(p.operating.lam)
    ref = []
    for rotor, w in (("lp", omega1), ("hp", lam * omega1)):
        M, CG, K, _ = linear_rotor_matrices(p, rotor, w)
        Minv = np.linalg.inv(M)
        A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ K, -Minv @ CG]])
        s = np.linalg.eigvals(A)
        ref += [abs(v) for v in s if v.imag > 1e-6]
    ref = np.sort(ref)
    got = np.sort(ds.natural_frequency.values[0])
    got = got[got > 0]  # the HP's precession about support 3 stays at zero frequency
    np.testing.assert_allclose(got, ref, rtol=1e-9)
    zeta = ds.damping_ratio.values[0]
    assert np.all((zeta[np.isfinite(zeta)] > 0) & (zeta[np.isfinite(zeta)] < 0.2))


@pytest.mark.parametrize("bearing", ["open", 3e7])
def test_forward_modes_rise_and_backward_modes_fall(bearing):
    """Gyroscopic stiffening: with an isotropic bearing every mode keeps one whirl
    direction through the speed range (forward and backward do not couple), forward
    frequencies rise with speed and backward fall; and tracking keeps crossing modes
    apart (frequency order changes while whirl does not)."""
    ds = dj.campbell(dj.default_params(), SPEEDS, bearing=bearing)
    moving = ds.sel(speed=slice(20.0, None))
    for m in ds.mode.values:
        whirl = set(moving.whirl.sel(mode=m).values.tolist())
        f = moving.natural_frequency.sel(mode=m).values
        if whirl == {"-"}:
            assert np.all(f == 0)  # the pivot (precession) of the open HP rotor
            continue
        assert len(whirl) == 1, (m, whirl)
        rise = f[-1] - f[0]
        assert rise > 0 if whirl == {"forward"} else rise < 0, (m, whirl, f[0], f[-1])
    ranks = np.argsort(np.argsort(moving.natural_frequency.values, axis=1), axis=1)
    assert np.any(ranks != ranks[:1])  # some modes cross: identity kept by shape, not by sorting


def test_static_bearing_is_the_hertz_tangent_stiffness_of_the_loaded_rollers():
    """bearing="static": the bearing's part of the Jacobian equals
    G^T [sum_k (10/9) Kb delta_k^(1/9) n_k n_k^T] G at the gravity equilibrium, cage
    angle 0 (Eq. 2 differentiated by hand)."""
    p = dj.default_params()
    _, info = linearise(p, np.array([0.0, 500.0]), "static")
    q = info["static_state"]
    G = bearing_geometry(p)
    X, Y = G @ q
    Nb, Kb, d0 = int(p.bearing.Nb), float(p.bearing.Kb), float(p.bearing.delta0)
    theta = 2 * np.pi * np.arange(Nb) / Nb
    delta = X * np.cos(theta) + Y * np.sin(theta) - d0
    k2 = np.zeros((2, 2))
    for th, d in zip(theta, delta):
        if d > 0:
            n = np.array([np.cos(th), np.sin(th)])
            k2 += (10 / 9) * Kb * d ** (1 / 9) * np.outer(n, n)
    assert info["static_loaded_rollers"] == int(np.sum(delta > 0)) >= 1
    np.testing.assert_allclose(info["bearing_stiffness"], G.T @ k2 @ G, rtol=1e-9, atol=1e-6 * k2.max())
    assert k2[0, 0] > 10 * k2[1, 1]  # loaded from below: stiff vertically, nearly free across


def test_static_without_contact_is_the_open_bearing_and_says_so():
    p = dj.default_params(g=0.0)
    with pytest.warns(UserWarning, match="no loaded roller"):
        static = dj.campbell(p, [0.0, 600.0], bearing="static")
    open_ = dj.campbell(p, [0.0, 600.0], bearing="open")
    np.testing.assert_allclose(static.natural_frequency, open_.natural_frequency, rtol=1e-12)
    assert "open bearing" in static.attrs["bearing_note"]


def test_critical_speeds_meet_the_lines():
    ds = dj.campbell(dj.default_params(), SPEEDS, bearing=3e7)
    crit = dj.critical_speeds(ds, roller_passing=True)
    ratio = {"1xLP": 1.0, "1xHP": 1.2, "roller passing": ds.attrs["roller_passing_ratio"]}
    assert set(crit.excitation.values) == set(ratio)
    for i in range(crit.sizes["critical"]):
        c = crit.isel(critical=i)
        r = ratio[str(c.excitation.values)]
        assert float(c.frequency) == pytest.approx(r * float(c.speed), rel=2e-3)
    assert np.all(np.diff(crit.speed.values) >= 0)
    # roller passing, Nb omega_c = 24 x 1.11 omega_1, meets the modes only at low speed
    assert np.all(crit.speed.values[crit.excitation.values == "roller passing"] < 200.0)


def test_lp_unbalance_peak_sits_at_a_1x_critical_speed():
    """Kb = 0, g = 0: the sweep's LP amplitude peak (the ~550 rad/s resonance) is the
    1xLP critical speed of an LP mode, within 2 %."""
    p = dj.default_params(Kb=0.0, g=0.0)
    speeds = np.arange(500.0, 581.0, 5.0)
    ds = dj.sweep(p, speeds, config=dj.SweepConfig(settle_time=0.3, record_revolutions=5), thermal=False)
    amp = ds.amplitude_lp.sel(direction="up").values
    i = int(np.argmax(amp))
    assert 0 < i < speeds.size - 1
    a, b, c = amp[i - 1 : i + 2]  # vertex of the parabola through the top three speeds
    peak = speeds[i] + 0.5 * 5.0 * (a - c) / (a - 2 * b + c)
    camp = dj.campbell(p, np.arange(0.0, 1001.0, 10.0), bearing="open")
    crit = dj.critical_speeds(camp)
    lp_modes = [int(m) for m in camp.mode.values if float(camp.lp_fraction.sel(mode=m).mean()) > 0.5]
    on_line = [float(crit.speed[k]) for k in range(crit.sizes["critical"])
               if str(crit.excitation.values[k]) == "1xLP" and int(crit["mode"][k]) in lp_modes]
    nearest = min(on_line, key=lambda w: abs(w - peak))
    assert nearest == pytest.approx(peak, rel=0.02)


def test_result_records_what_was_computed():
    ds = dj.campbell(dj.default_params(), [0.0, 100.0], bearing="open")
    assert ds.natural_frequency.dims == ("speed", "mode") and ds.sizes["mode"] == 8
    assert ds.natural_frequency.attrs["units"] == "rad/s" and ds.damping_ratio.attrs["units"] == "1"
    assert set(np.unique(ds.whirl.values)) <= {"forward", "backward", "-"}
    for key in ("parameters", "dualrotor_jax_version", "bearing", "bearing_note", "lam"):
        assert key in ds.attrs


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(speeds=[100.0, 50.0]), "strictly increasing"),
        (dict(speeds=[-1.0, 5.0]), ">= 0"),
        (dict(speeds=[[1.0, 2.0]]), "1-D"),
        (dict(bearing="hertz"), "bearing"),
        (dict(bearing=-1.0), "bearing"),
        (dict(bearing=float("nan")), "bearing"),
    ],
)
def test_bad_input_is_one_clear_error(kwargs, match):
    args = dict(speeds=[0.0, 100.0], bearing="open") | kwargs
    with pytest.raises(ValueError, match=match):
        dj.campbell(dj.default_params(), args["speeds"], bearing=args["bearing"])


def test_bad_params_are_refused():
    with pytest.raises(TypeError, match="params"):
        dj.campbell({"lam": 1.2}, [0.0, 1.0])
    with pytest.raises(ValueError, match="batch"):
        dj.campbell(dj.stack_params([dj.default_params()] * 2), [0.0, 1.0])
    with pytest.raises(ValueError, match="no static equilibrium"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dj.campbell(dj.default_params(Kb=0.0), [0.0, 1.0], bearing="static")


def test_cli_campbell(tmp_path, capsys):
    from dualrotor_jax._cli.main import main

    study = tmp_path / "s.toml"
    study.write_text('[study]\nname = "s"\n[grid]\n[speeds]\nvalues = [400, 800]\n[params]\nlam = 1.25\n')
    rc = main(["campbell", str(study), "--param", "Kb=2e8", "--bearing", "30 MN/m", "--speeds", "0:1000:50",
               "--plot", str(tmp_path / "figs"), "-o", str(tmp_path / "c.h5")])
    out = capsys.readouterr().out
    assert rc == 0 and "isotropic linear bearing spring k = 3e+07 N/m" in out and "1xHP" in out
    assert (tmp_path / "figs" / "s_campbell.png").stat().st_size > 5000
    saved = dj.load(tmp_path / "c.h5")
    assert json.loads(saved.attrs["parameters"])["lam"]["value"] == 1.25
    assert json.loads(saved.attrs["parameters"])["Kb"]["value"] == 2e8
    crit = dj.critical_speeds(saved)
    assert crit.sizes["critical"] > 0
    for bad in (["--bearing", "soft"], ["--speeds", "0:100"], ["--param", "lam"], ["--param", "Nb=2"]):
        assert main(["campbell", *bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("dualrotor: error:"), err
