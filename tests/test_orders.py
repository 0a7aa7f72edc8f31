"""Order tracking: the amplitude and phase of each order p omega1 + q omega2 of the
orbits and of the bearing force, integrated over the record window of every sweep.

Physics: in the linear limit (Kb = 0, g = 0) the rotors decouple and each responds
to its own unbalance only, at its own speed, so the LP rotor's 1xLP order is its
whole steady orbit (the analytic complex frequency response) and its 1xHP order and
every other order vanish, although the HP unbalance acts (e2 > 0).
"""

import jax
import numpy as np
import pytest

import dualrotor_jax as dj
from dualrotor_jax._engine.batched import integrate_batch
from dualrotor_jax._engine.schedule import make_schedule
from dualrotor_jax._params.batch import as_batch
from helpers import linear_rotor_matrices

SPEEDS = np.array([300.0, 520.0, 545.0, 560.0, 650.0, 900.0])
USER = ((-1, 2),)  # 2 omega2 - omega1


@pytest.fixture(scope="module")
def linear_sweep():
    p = dj.default_params(Kb=0.0, g=0.0)
    assert float(p.operating.e2) > 0  # both unbalances act
    # long settle, as in test_linear_limit: the comparison is with the steady state
    cfg = dj.SweepConfig(settle_time=1.5, record_revolutions=20, orders=USER)
    return p, dj.sweep(p, SPEEDS, config=cfg, thermal=False)


def _frf(p, rotor, omega):
    """Complex amplitudes (X, Y) of the steady unbalance response, x = Re(X e^{i theta})."""
    M, CG, K, F = linear_rotor_matrices(p, rotor, omega)
    Q = np.linalg.solve(-(omega**2) * M + 1j * omega * CG + K, F)
    return Q[0], Q[1]


def _lag_degrees(X):
    return np.degrees(-np.angle(X)) % 360.0


def _angle_difference(a, b):
    return abs((a - b + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize("direction", ["up", "down"])
def test_linear_1x_orders_equal_the_frequency_response(linear_sweep, direction):
    p, ds = linear_sweep
    lam = float(p.operating.lam)
    assert list(ds.order.values) == ["1xLP", "1xHP", "2xHP-1xLP"]
    for w in SPEEDS:
        got = ds.sel(direction=direction, speed=w)
        for rotor, order, omega in (("lp", "1xLP", w), ("hp", "1xHP", lam * w)):
            X, Y = _frf(p, rotor, omega)
            amplitude = float(got[f"order_amplitude_{rotor}"].sel(order=order))
            phase = float(got[f"order_phase_{rotor}"].sel(order=order))
            assert amplitude == pytest.approx(np.sqrt((abs(X) ** 2 + abs(Y) ** 2) / 2), rel=5e-3), (rotor, w)
            # a pure 1x orbit: the order amplitude is the whole RMS amplitude
            assert amplitude == pytest.approx(float(got[f"amplitude_{rotor}"]), rel=5e-3), (rotor, w)
            assert _angle_difference(phase, _lag_degrees(X)) < 1.0, (rotor, w, phase, _lag_degrees(X))
        # the LP rotor never sees the HP unbalance with the bearing open
        lp = got.order_amplitude_lp
        assert float(lp.sel(order="1xHP")) < 1e-9 * float(got.amplitude_lp), w
        assert float(lp.sel(order="2xHP-1xLP")) < 1e-9 * float(got.amplitude_lp), w
    assert np.all(ds.order_amplitude_force.values == 0.0)  # Kb = 0: no bearing force at any order


def test_the_1xlp_phase_passes_90_degrees_at_the_lp_critical_speed(linear_sweep):
    """The lag rises through 90 degrees across the LP resonance (peak near 545-560 rad/s)."""
    _, ds = linear_sweep
    phase = ds.order_phase_lp.sel(order="1xLP", direction="up")
    assert float(phase.sel(speed=300.0)) < 30 and float(phase.sel(speed=900.0)) > 150
    assert float(phase.sel(speed=520.0)) < 90 < float(phase.sel(speed=650.0))


CHEAP = dj.SweepConfig(settle_time=0.05, record_revolutions=4)
SHORT = np.array([400.0, 600.0, 800.0])


def _members():
    return [dj.default_params(delta0=d, e1=e) for d in (8e-6, 1e-5) for e in (3e-6, 5e-6, 8e-6, 1.2e-5)]


@pytest.mark.parametrize("members", [1, pytest.param(8, marks=pytest.mark.slow)],
                         ids=["one member (vmap)", "8 members (members last)"])
def test_order_tracking_changes_no_other_output_bitwise(members):
    """The sweep's own outputs are bitwise those of the program without order
    tracking, and extra user orders change neither them nor the default orders."""
    with jax.enable_x64(True):  # as every public entry point runs
        batch, _ = as_batch(dj.default_params() if members == 1 else _members())
        schedule = make_schedule(batch, SHORT, CHEAP)
        bare = integrate_batch(batch, schedule, CHEAP, orders=())
        tracked = integrate_batch(batch, schedule, CHEAP)
        extra = integrate_batch(batch, schedule, CHEAP, orders=((1, 0), (0, 1), (-1, 2), (2, 0)))
    assert "order_amplitude_lp" not in bare
    for name, value in bare.items():
        assert np.array_equal(tracked[name], value), name
        assert np.array_equal(extra[name], value), name
    for name in tracked:
        if name.startswith("order_"):
            assert tracked[name].shape[-1] == 2 and extra[name].shape[-1] == 4
            assert np.array_equal(extra[name][..., :2], tracked[name]), name


def test_orders_store_no_trajectory():
    ds = dj.sweep(_members()[:2], SHORT, config=dj.SweepConfig(settle_time=0.05, record_revolutions=4, orders=USER), thermal=False)
    # no time dim: the only extra dims are the orders and the 19 components of the
    # stored end state (one state per speed, what a branch continues from)
    assert set(ds.dims) == {"member", "direction", "speed", "order", "state", "parameter_set"}
    assert ds.sizes["state"] == 19
    assert ds.sizes["order"] == 3
    for name in ("order_amplitude_lp", "order_phase_lp", "order_amplitude_hp", "order_phase_hp",
                 "order_amplitude_force", "order_phase_force"):
        assert ds[name].dims == ("member", "order", "direction", "speed")
        assert ds[name].attrs["units"] in ("m", "N", "degree")
    assert list(ds.order_p.values) == [1, 0, -1] and list(ds.order_q.values) == [0, 1, 2]
    phase = ds.order_phase_lp.values
    assert np.all((phase >= 0) & (phase < 360))


@pytest.mark.parametrize(
    "orders, match",
    [(((0, 0),), "non-zero"), (((1, 0),), "tracked already"), (((0, -1),), "tracked already"),
     (((2, 1), (2, 1)), "tracked already"), (((1.5, 0),), "pair of integers"), (((True, 1),), "pair of integers"),
     (((1, 2, 3),), "pair of integers"), (((30, 1),), "<= 20"), (5, "list of")],
)
def test_bad_orders_are_refused(orders, match):
    with pytest.raises(dj.InputError, match=match):
        dj.SweepConfig(orders=orders)


def test_orders_travel_through_a_study_file_and_its_result_file(tmp_path):
    study_file = tmp_path / "s.toml"
    study_file.write_text(
        '[study]\nname = "orders"\n[grid]\ne1 = ["3 um", "5 um"]\n[speeds]\nvalues = [400, 600]\n'
        '[solver]\nsettle_time = "0.05 s"\nrecord_revolutions = 4\norders = [[-1, 2], [2, 0]]\n'
    )
    study = dj.read_study(study_file)
    assert study.config.orders == ((-1, 2), (2, 0))
    assert dj.StudyDefinition.from_record(study.to_record()).digest() == study.digest()
    out = dj.run_study(study, output=tmp_path / "out.h5")
    assert list(out.order.values) == ["1xLP", "1xHP", "2xHP-1xLP", "2xLP"]
    assert out.order_amplitude_lp.dims == ("e1", "order", "direction", "speed")
    back = dj.load(tmp_path / "out.h5")
    for name in out.data_vars:
        assert np.array_equal(back[name].values, out[name].values), name
    assert list(back.order.values) == list(out.order.values)
    bad = tmp_path / "bad.toml"
    bad.write_text(study_file.read_text().replace("[[-1, 2], [2, 0]]", "[[-1.5, 2]]"))
    with pytest.raises(dj.InputError, match=r"\[solver\] orders"):
        dj.read_study(bad)


def test_bode_polar_and_order_map_render_and_the_cli_draws_them(linear_sweep, tmp_path):
    import matplotlib

    from dualrotor_jax._cli.main import main

    _, ds = linear_sweep
    for fig in (dj.plot_bode(ds, "1xLP", "lp", tmp_path / "b.png"), dj.plot_polar(ds, "1xHP", "hp", tmp_path / "p.png"),
                dj.plot_order_map(ds, "lp", tmp_path / "m.png", direction=None)):
        assert isinstance(fig.canvas, matplotlib.backends.backend_agg.FigureCanvasAgg)
    assert all((tmp_path / f).stat().st_size > 5000 for f in ("b.png", "p.png", "m.png"))
    # the Bode phase is unwrapped from the first speed: the lag of the linear LP rotor
    # rises through 90 degrees once across its critical speed, without a 360 jump
    bode_phase = dj.plot_bode(ds, "1xLP", "lp").axes[1].lines[0].get_ydata()
    assert np.all(np.diff(bode_phase) > 0) and bode_phase[0] < 90 < bode_phase[-1] < 180
    figure = dj.sweep_figure(ds, "order_amplitude_lp")
    lines = figure.axes[0].lines  # one curve per order and direction, named in the legend
    legend = [text.get_text() for lg in figure.legends for text in lg.get_texts()]
    assert len(lines) == 2 * ds.sizes["order"] and any("1xLP" in text for text in legend)
    with pytest.raises(ValueError, match="not tracked"):
        dj.plot_bode(ds, "3xLP")
    path = dj.save(ds, tmp_path / "lin.h5")
    assert main(["plot", str(path), "--bode", "1xLP", "--polar", "1xLP", "--order-map", "-o", str(tmp_path / "figs")]) == 0
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == ["lin_bode_1xLP_lp.png", "lin_order_map_lp.png",
                                                                     "lin_polar_1xLP_lp.png"]
