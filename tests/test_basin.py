"""basin_stability: the probability of each branch of a bistable interval.

References: the Wilson interval's coverage computed from the binomial distribution;
a damped double well (symmetric: one half each; tilted: against a fine-grid basin
map computed here) integrated in the test, classified and counted by the package's
statistics layer; the defaults' two loops (outside them one branch, inside both);
a sample run alone (bitwise)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import dualrotor_jax as dj
from dualrotor_jax._analysis.basin import OUTCOMES, classify_samples, outcome_probabilities
from dualrotor_jax._analysis.ensemble import wilson_interval
from dualrotor_jax._study.basin import DEFAULT_BOX

# the defaults: below region A, in A (665-690 rad/s), in B (825-895), above B
SPEEDS = [600.0, 680.0, 860.0, 1000.0]
SAMPLES = 24
SEED = 3


@pytest.fixture(scope="module")
def basin():
    return dj.basin_stability(dj.default_params(), SPEEDS, samples=SAMPLES, seed=SEED)


# -- the statistics layer ----------------------------------------------------------------
def test_wilson_interval_limits_and_coverage():
    """k = 0 gives [0, z^2 / (n + z^2)]; the interval is symmetric under k -> n - k; and
    over the binomial distribution it covers the true p at least ~93 % of the time."""
    lo, hi = wilson_interval(0, 10)
    z2 = 1.959963984540054 ** 2
    assert lo == 0.0 and hi == pytest.approx(z2 / (10 + z2))
    lo3, hi3 = wilson_interval(3, 20)
    lo17, hi17 = wilson_interval(17, 20)
    assert lo3 == pytest.approx(1 - hi17) and hi3 == pytest.approx(1 - lo17)
    for n, p in ((20, 0.5), (50, 0.3), (200, 0.05)):
        k = np.arange(n + 1)
        pmf = np.array([math.comb(n, int(j)) * p ** j * (1 - p) ** (n - j) for j in k])
        lo, hi = wilson_interval(k, np.full(k.shape, n))
        coverage = pmf[(lo <= p) & (p <= hi)].sum()
        assert 0.92 <= coverage <= 0.995, (n, p, coverage)


def _double_well(x0, v0, tilt, c=0.25, t_end=40.0, dt=0.02):
    """x'' + c x' - x + x^3 = tilt, classical RK4 over an array of starts; the final x."""
    def f(x, v):
        return v, -c * v + x - x ** 3 + tilt

    x, v = np.array(x0, float), np.array(v0, float)
    for _ in range(int(t_end / dt)):
        k1 = f(x, v)
        k2 = f(x + 0.5 * dt * k1[0], v + 0.5 * dt * k1[1])
        k3 = f(x + 0.5 * dt * k2[0], v + 0.5 * dt * k2[1])
        k4 = f(x + dt * k3[0], v + dt * k3[1])
        x = x + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return x


def _wells(tilt):
    """The two stable equilibria of the tilted well (roots of x^3 - x - tilt)."""
    roots = np.sort(np.roots([1.0, 0.0, -1.0, -tilt]).real)
    return roots[2], roots[0]


@pytest.mark.parametrize("tilt", [0.0, 0.15])
def test_a_double_well_gives_its_basins_within_the_wilson_interval(tilt):
    """Starts uniform in [-2, 2]^2 of a damped double well, classified by their settled
    position (+3: positive statistics) onto the two wells: the fraction reaching the
    right well lies within the 95 % interval of the exact basin fraction (1/2 by
    symmetry; tilted, the fraction of a 120 x 120 grid of starts, which a 200 x 200
    grid at half the step moves by 5e-4)."""
    rng = np.random.default_rng(11)
    n = 400
    start = rng.uniform(-2.0, 2.0, (2, n))
    final = _double_well(start[0], start[1], tilt)
    right, left = _wells(tilt)
    stats = (final + 3.0)[:, None]
    outcome, bistable = classify_samples(stats, np.array([right + 3.0]), np.array([left + 3.0]))
    assert bool(bistable) and not np.any(outcome == OUTCOMES.index("neither"))
    p, lo, hi = outcome_probabilities(outcome)
    if tilt == 0.0:
        exact = 0.5
    else:
        g = np.linspace(-2.0, 2.0, 120)
        gx, gv = np.meshgrid(g, g)
        exact = float(np.mean(_double_well(gx.ravel(), gv.ravel(), tilt) > 0.0))
        assert exact > 0.55  # the tilt favours the right well
    up = OUTCOMES.index("upper")
    assert lo[up] <= exact <= hi[up]
    assert p[up] + p[OUTCOMES.index("lower")] == pytest.approx(1.0)


def test_one_branch_and_no_match():
    """Branches that agree make one outcome ("single"); a sample far from both, or failed, is "neither"."""
    up, down = np.array([100.0, 1e-5, 2e-5]), np.array([105.0, 1.05e-5, 2e-5])
    samples = np.array([[101.0, 1e-5, 2e-5], [300.0, 1e-5, 2e-5], [100.0, 1e-5, 2e-5]])
    outcome, bistable = classify_samples(samples, up, down, status=np.array([0, 0, 4]))
    assert not bool(bistable)
    assert [OUTCOMES[k] for k in outcome] == ["single", "neither", "neither"]


# -- the engine's defaults -------------------------------------------------------------
def test_outside_the_loops_one_branch_inside_both(basin):
    p = basin.probability
    for speed in (600.0, 1000.0):
        assert not bool(basin.bistable.sel(speed=speed))
        assert float(p.sel(speed=speed, basin="single")) == 1.0
    for speed in (680.0, 860.0):
        assert bool(basin.bistable.sel(speed=speed))
        assert float(p.sel(speed=speed, basin="upper")) > 0 and float(p.sel(speed=speed, basin="lower")) > 0
    assert np.allclose(p.sum("basin"), 1.0)
    assert np.all(basin.probability_lo <= p) and np.all(p <= basin.probability_hi)


def test_the_result_records_seed_box_and_windows(basin):
    record = json.loads(basin.attrs["basin_stability"])
    assert record["seed"] == SEED and record["samples"] == SAMPLES
    assert record["box"] == DEFAULT_BOX.tolist() and "clearances" in record["box_units"]
    assert basin.dynamic_load.dims == ("speed", "sample")
    assert basin.steps_per_speed.dims == ("speed",) and basin.dt_settle.attrs["units"] == "s"
    # the starts lie in the documented box about the equilibrium: centres within 3 clearances
    import jax

    with jax.enable_x64(True):
        eq = np.asarray(dj.gravity_equilibrium(dj.default_params(), 24)[0])
    moved = basin.initial_state.values[..., :16] - eq
    delta0 = float(dj.default_params().bearing.delta0)
    assert np.all(np.abs(moved[..., [0, 1, 4, 5]]) <= 3 * delta0 + 1e-15)
    assert np.all(np.abs(moved[..., [2, 3, 6, 7]]) <= 1e-14)  # tilts at equilibrium
    speed = basin.speed.values[:, None]
    assert np.all(np.abs(moved[..., [8, 9, 12, 13]]) <= 3 * delta0 * speed[..., None] * (1 + 1e-12))
    assert not np.any(basin.initial_state.values[..., 16:])  # phases zero


def test_a_sample_alone_is_bitwise_the_sample_in_the_batch_and_the_seed_repeats(basin):
    """The same call again gives the same result; two of the samples given as
    ``initial_states`` give bitwise their statistics (the engine's batch invariance)."""
    again = dj.basin_stability(dj.default_params(), SPEEDS, samples=SAMPLES, seed=SEED)
    for name in ("dynamic_load", "amplitude_lp", "branch", "probability"):
        np.testing.assert_array_equal(again[name].values, basin[name].values, err_msg=name)
    picked = [5, 17]
    given = basin.initial_state.sel(speed=680.0).values[picked]
    alone = dj.basin_stability(dj.default_params(), SPEEDS, initial_states=given)
    for name in ("dynamic_load", "amplitude_lp", "amplitude_hp", "window_variation"):
        np.testing.assert_array_equal(alone[name].sel(speed=680.0).values,
                                      basin[name].sel(speed=680.0).values[picked], err_msg=name)
    assert json.loads(alone.attrs["basin_stability"])["initial_states"] == "given"


@pytest.mark.parametrize("kwargs, match", [
    ({"samples": 0}, "samples"), ({"samples": -4}, "samples"), ({"samples": 10**9}, "samples"),
    ({"samples": 2.5}, "samples"), ({"box": np.ones(8)}, "box"), ({"box": -np.ones(16)}, "box"),
    ({"initial_states": np.full((3, 16), np.nan)}, "finite"), ({"initial_states": np.zeros((3, 12))}, "shape"),
    ({"samples": 2, "initial_states": np.zeros((3, 16))}, "holds 3"), ({"seed": -1}, "seed"),
    ({"samples": 4_000_000}, "GB"),
])
def test_bad_input_is_refused_before_compiling(kwargs, match):
    with pytest.raises(dj.InputError, match=match):
        dj.basin_stability(dj.default_params(), SPEEDS, **kwargs)


def test_cli_writes_the_result_and_its_figures(tmp_path, capsys, basin):
    """``dualrotor basin`` over the same speeds and samples: the table, the file, the figure."""
    from dualrotor_jax._cli.main import main

    study = tmp_path / "b.toml"
    study.write_text(f"[speeds]\nvalues = {SPEEDS}\n")
    out = tmp_path / "b.h5"
    assert main(["basin", str(study), "--samples", str(SAMPLES), "--seed", str(SEED), "-o", str(out),
                 "--plot", str(tmp_path / "figs")]) == 0
    text = capsys.readouterr().out
    assert "basin stability over 24 samples" in text and "upper" in text
    back = dj.load(out)
    np.testing.assert_array_equal(back.probability.values, basin.probability.values)
    assert (tmp_path / "figs" / "b_upper_probability.png").stat().st_size > 0
    assert main(["basin", str(study), "--samples", "0"]) == 2


def test_the_map_over_a_grid_parameter(tmp_path, basin):
    from dualrotor_jax._plot.basin import save_basin_figures

    grid = basin.expand_dims(delta0=[8e-6, 1e-5]).transpose("delta0", ...)
    grid["delta0"].attrs["units"] = "m"
    paths = save_basin_figures(grid, tmp_path, stem="g")
    assert [p.name for p in paths] == ["g_upper_probability.png", "g_map.png"]


@pytest.mark.slow
def test_a_study_grid_is_one_call():
    """A product study over delta0 gives (delta0, speed, sample); each grid point is
    bitwise the same point computed alone."""
    study = dj.define_study({"delta0": ["8 um", "10 um"]}, [680.0])
    grid = dj.basin_stability(study, [680.0], samples=4, seed=1)
    assert grid.dynamic_load.dims == ("delta0", "speed", "sample")
    assert grid.delta0.attrs["units"] == "m"
    alone = dj.basin_stability(dj.default_params(delta0="8 um"), [680.0], samples=4, seed=1)
    np.testing.assert_array_equal(grid.dynamic_load.isel(delta0=0).values, alone.dynamic_load.values)
