"""The defaults show the paper's phenomenon (docs/model.md sections 8-9): two resonance
regions, each with a bi-stable interval bounded by abrupt jumps, and the two
branches agreeing outside the loops."""

import numpy as np
import pytest

# Windows of docs/model.md section 9 (an independent fixed-step RK4 run of the defaults).
REGIONS = {"A": (640.0, 720.0), "B": (800.0, 920.0)}


def branches(ds, var):
    return ds[var].sel(direction="up").values, ds[var].sel(direction="down").values


@pytest.mark.parametrize("region", ["A", "B"])
def test_bistable_interval_with_jumps(default_sweep_coarse, region):
    ds = default_sweep_coarse
    lo, hi = REGIONS[region]
    w = ds.speed.values
    up, down = branches(ds, "dynamic_load")
    inside = (w >= lo) & (w <= hi)
    rel = np.abs(up - down) / np.minimum(up, down)
    differ = inside & (rel > 0.3)
    # A branch whose window halves differ by more than 30 % at a speed holds the
    # jump's transient itself (not settled within the window; its statistics depend
    # on rounding), so that speed does not place that branch's jump, nor is the jump
    # measured from it: each jump is measured between the settled speeds on its sides.
    up_settled, down_settled = ds.window_variation.values < 0.3
    assert differ.any(), f"region {region}: run-up and run-down never differ by 30 %"
    # the run-up is the high branch there: it jumps down at the top of the interval
    top = np.flatnonzero(differ & up_settled)[-1]
    assert up[top] > down[top]
    after = top + 1 + np.flatnonzero(up_settled[top + 1:])[0]
    drop = up[top] - up[after]
    assert drop > 0.3 * up[top] and drop > 100.0, f"region {region}: no abrupt run-up jump ({drop:.0f} N)"
    # the run-down is the low branch: it jumps up at the bottom of the interval
    bottom = np.flatnonzero(differ & down_settled)[0]
    before = np.flatnonzero(down_settled[:bottom])[-1]
    rise = down[before] - down[bottom]
    assert rise > 0.3 * down[before] and rise > 100.0, f"region {region}: no abrupt run-down jump ({rise:.0f} N)"
    # within the region, each across at most two unsettled speeds: the jump's own
    # transient, and where the low branch rattles next to it, a speed whose window
    # halves differ by a little over 30 % (at the defaults B's run-down low branch
    # scatters by 20-38 % at 820-940 rad/s; which speed crosses 30 % is rounding)
    assert w[bottom] < w[top] + 1e-9 and lo <= w[before] and w[after] <= hi
    assert after - top <= 3 and bottom - before <= 3


def test_branches_agree_outside_the_loops(default_sweep_coarse):
    """Outside the loops the two LP amplitudes agree to 1 % where the response is
    regular. Where the bearing rattles (``window_variation`` above 5 %: the low
    speeds, and above ~950 rad/s, where roller passing excites the rotors; docs/model.md
    section 9) the window statistics of the two branches scatter (rounding alone
    moves them by per cents), so they are given a tolerance: 8 % in amplitude, tens
    of newtons in dynamic load."""
    ds = default_sweep_coarse
    w = ds.speed.values
    margin = 30.0  # the branches re-join within a step or two of a jump
    outside = np.ones(w.size, bool)
    for lo, hi in REGIONS.values():
        outside &= (w < lo - margin) | (w > hi + margin)
    regular = np.all(ds.window_variation.values < 0.05, axis=0)
    up, down = branches(ds, "amplitude_lp")
    Fu, Fd = branches(ds, "dynamic_load")
    calm = outside & regular & (w < 950)
    assert calm.sum() >= 4
    np.testing.assert_allclose(up[calm], down[calm], rtol=0.01)
    # below the resonances the load is small (30-130 N) and rolls with the contact
    # pattern: the branches agree to about ten newtons there
    assert np.max(np.abs(Fu[calm] - Fd[calm])) < 15.0
    rattling = outside & ~calm
    np.testing.assert_allclose(up[rattling], down[rattling], rtol=0.08)
    assert np.max(np.abs(Fu[rattling] - Fd[rattling])) < 50.0


def test_lp_linear_resonance_is_the_largest_amplitude(default_sweep_coarse):
    """The largest LP amplitude (~52 um near 550 rad/s) is a linear resonance of the
    LP rotor, the same up and down (docs/model.md section 9)."""
    ds = default_sweep_coarse
    up, down = branches(ds, "amplitude_lp")
    i = int(np.argmax(up))
    assert 500 <= ds.speed.values[i] <= 600
    assert 40e-6 < up[i] < 65e-6
    assert up[i] == pytest.approx(down[i], rel=1e-2)


def test_all_points_ok(default_sweep_coarse):
    assert np.all(default_sweep_coarse.status.values == 0)
