"""Invariants of the batched sweep: a batch equals its members run alone, bitwise
(each member its own steps and the same arithmetic in any batch), splitting it over
threads changes nothing, one compilation per study shape, results labelled and
recorded."""

import json

import jax
import numpy as np
import pytest

import dualrotor_jax as dj
from dualrotor_jax._engine import batched as _sweep
from dualrotor_jax._engine.schedule import make_schedule

# Below the first resonance the response is periodic, so roundoff is not amplified.
LOW_SPEEDS = np.array([400.0, 420.0, 440.0])
CHEAP = dj.SweepConfig(settle_time=0.1, record_revolutions=5)


@pytest.fixture(scope="module")
def members():
    base = dj.default_params()
    return [base, base.replace(Nb=16, e1=4e-6), base.replace(Nb=12, lam=1.25, delta0=8e-6)]


@pytest.fixture(scope="module")
def batch_result(members):
    return dj.sweep(members, LOW_SPEEDS, config=CHEAP, thermal=False)


def _engine(members, *, config=CHEAP, **options):
    """The engine's outputs for a list of members (through its private seams)."""
    with jax.enable_x64(True):
        batch = dj.stack_params(members)
        schedule = make_schedule(batch, LOW_SPEEDS, config)
        return _sweep.integrate_batch(batch, schedule, config, **options)


_OUTPUTS = ("dynamic_load", "amplitude_lp", "amplitude_hp", "mean_force_x", "mean_force_y", "stressed_rollers",
            "window_variation", "status", "num_steps", "end_state", "order_amplitude_lp", "order_phase_force")


def test_batch_equals_loop(members):
    """A batch mixing roller numbers and speed ratios (so each member has its own
    steps) equals its members run alone, bitwise: a member's steps and arithmetic do
    not depend on its companions."""
    batch_result = _engine(members)
    for i, m in enumerate(members):
        alone = _engine([m])
        for var in _OUTPUTS:
            np.testing.assert_array_equal(batch_result[var][i], alone[var][0], err_msg=f"{var}, member {i}")


@pytest.fixture(scope="module")
def lone_target(members):
    """``members[2]`` swept alone through ``dj.sweep`` (a vmap of one)."""
    return dj.sweep(members[2], LOW_SPEEDS, config=CHEAP, thermal=False)


# shards over the default threads (2 here): 2 members as two shards of one; 17 as
# 9 + 8 (padded), the member last; under -m slow also 5 as 3 + 2 (the member first)
# and 40 as two full shards of 20
@pytest.mark.parametrize("n, pos", [(2, 1), (17, 16), pytest.param(5, 0, marks=pytest.mark.slow),
                                    pytest.param(40, 23, marks=pytest.mark.slow)])
def test_a_member_does_not_depend_on_its_batch(members, lone_target, n, pos):
    """The same member at different positions of batches of different sizes and
    alone: bitwise equal."""
    batch = [members[0].replace(e1=e) for e in np.linspace(2e-6, 6e-6, 40)][:n]
    batch[pos] = members[2]
    out = _engine(batch)
    for var in ("dynamic_load", "amplitude_hp", "end_state"):
        np.testing.assert_array_equal(out[var][pos], lone_target[var].values, err_msg=f"{var}, batch {n}")


def test_batch_invariance_is_opted_out_only_on_request(members, lone_target):
    """The one exception is opt-in: ``batch_invariant=False`` integrates a lone member
    by a faster program that agrees to rounding only."""
    fast = dj.sweep(members[2], LOW_SPEEDS, config=CHEAP, thermal=False, batch_invariant=False)
    assert fast.attrs["batch_invariant"] == "false" and lone_target.attrs["batch_invariant"] == "true"
    np.testing.assert_allclose(fast.dynamic_load, lone_target.dynamic_load, rtol=1e-9)


def _threads_batch(members):
    """35 members: shards of 18 + 17 on 2 threads, 12 + 12 + 11 on 3 (the last padded)."""
    return members * 11 + members[:2]


_SPLIT_ANY_BATCH = {"min_members_per_thread": 1}


@pytest.fixture(scope="module")
def one_thread(members):
    """:func:`_threads_batch` on one thread."""
    return _engine(_threads_batch(members), threads=1, **_SPLIT_ANY_BATCH)


@pytest.mark.parametrize("threads", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_threads_change_no_result(members, one_thread, threads):
    """The batch split into shards run concurrently (the last shard padded) gives
    bitwise the same outputs, and its first members bitwise the results of the
    smaller batch."""
    split = _engine(_threads_batch(members), threads=threads, **_SPLIT_ANY_BATCH)
    for var in one_thread:
        np.testing.assert_array_equal(split[var], one_thread[var], err_msg=f"{var}, {threads} threads")
    small = _engine(members, **_SPLIT_ANY_BATCH)
    for var in ("dynamic_load", "amplitude_lp", "status"):
        np.testing.assert_array_equal(one_thread[var][:3], small[var])


def test_one_compilation_per_study_shape(members, compiled_programs):
    """Changing parameter values and speeds of a study of the same shape reuses the
    compiled programs (the start state and the speed scan's segment)."""
    other = [m.replace(e2=3e-6, Kb=1.2e8) for m in members]
    dj.sweep(other, LOW_SPEEDS + 5.0, config=CHEAP, thermal=False)
    dj.sweep(members, LOW_SPEEDS + 10.0, config=dj.SweepConfig(settle_time=0.05, record_revolutions=5), thermal=False)
    assert compiled_programs.stats["compiled"] == 2


def test_dataset_labels_and_provenance(batch_result):
    ds = batch_result
    assert ds.dynamic_load.dims == ("member", "direction", "speed")
    assert list(ds.direction.values) == ["up", "down"]
    for name in ("amplitude_lp", "amplitude_hp", "dynamic_load", "mean_force_x", "mean_force_y", "stressed_rollers", "status", "steps_per_speed"):
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
    assert ds.speed.attrs["units"] == "rad/s"
    params = json.loads(ds.attrs["parameters"])
    assert params["m1"]["source"].startswith("calibrated")
    assert params["Kb"]["source"] == "paper, Table 1"
    assert params["Nb"]["value"] == [24, 16, 12]
    solver = json.loads(ds.attrs["solver"])
    assert solver["settle_time_s"] == 0.1
    assert ds.attrs["dualrotor_jax_version"] == dj.__version__
    assert list(ds.Nb.values) == [24, 16, 12]  # varying parameters become member coords
    assert np.all(ds.status.values == 0)


def test_steps_follow_the_step_rule(batch_result):
    """Each member's steps follow the rule for its own roller-passing frequency
    (docs/model.md section 3), not its batch's fastest."""
    ds = batch_result
    w = ds.speed.values
    ri, ro = 0.0565, 0.0685
    for i, (Nb, lam) in enumerate(((24, 1.2), (16, 1.2), (12, 1.25))):
        fastest = Nb * (w * ri + lam * w * ro) / (ri + ro)
        dt_rule = np.minimum(5e-5, 2 * np.pi / (16 * fastest))
        record = 5 * 2 * np.pi / w
        dt = ds.dt_record.values[i]
        assert np.all(dt <= dt_rule * (1 + 1e-12)) and np.all(dt > dt_rule * (1 - 1e-2)), i
        n = np.ceil(0.1 / dt_rule - 1e-9) + 2 * np.ceil(record / (2 * dt_rule) - 1e-9)  # record: two equal halves
        np.testing.assert_array_equal(ds.steps_per_speed.values[i], n)


@pytest.mark.parametrize(
    "speeds,match",
    [([], "non-empty"), ([400.0, 300.0], "strictly increasing"), ([400.0, 400.0], "strictly increasing"),
     ([-10.0, 400.0], "> 0"), ([400.0, np.nan], "finite"), ([[400.0, 500.0]], "1-D")],
)
def test_bad_speeds_are_refused_before_compiling(speeds, match, compiled_programs):
    with pytest.raises(ValueError, match=match):
        dj.sweep(dj.default_params(), speeds)
    assert not len(compiled_programs)


def test_bad_config_is_refused():
    with pytest.raises(ValueError, match="steps_per_period"):
        dj.SweepConfig(steps_per_period=2)
    with pytest.raises(ValueError, match="settle_time"):
        dj.SweepConfig(settle_time=-1.0)


def test_float64_does_not_leak_into_the_callers_session():
    import jax
    import jax.numpy as jnp

    before = jax.config.jax_enable_x64
    dj.sweep(dj.default_params(), [400.0], config=CHEAP, thermal=False)
    assert jax.config.jax_enable_x64 == before
    if not before:
        assert jnp.zeros(1).dtype == jnp.float32
