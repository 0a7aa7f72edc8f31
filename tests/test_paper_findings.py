"""The paper's findings (docs/model.md section 8) that the calibrated defaults reproduce
(section 9), on a coarse one-at-a-time study around the two resonance regions.

The full study is ``studies/paper.toml`` (``dualrotor run studies/paper.toml``); the
README's table compares all its findings with the paper's.
"""

import numpy as np
import pytest

import dualrotor_jax as dj

SPEEDS = np.arange(600.0, 961.0, 20.0)
GRID = {
    "lam": [1.1, 1.2, 1.25],
    "e1": ["3 um", "6 um"],
    "e2": ["2 um", "4 um"],
    "delta0": ["3 um", "10 um"],
    "Nb": [16, 24],
    "nu": ["2 cSt", "5 cSt", "10 cSt"],
    "T_inf": ["20 degC", "40 degC"],
}


@pytest.fixture(scope="module")
def paper():
    return dj.run_study(GRID, SPEEDS, mode="one-at-a-time")


def jumps(tree, axis, var="dynamic_load", **sel):
    ds = tree[axis].to_dataset()
    j = dj.find_jumps(ds, var)
    return j.sel(**sel) if sel else j


def run_up_peak(ds, lo, hi):
    """Largest run-up dynamic load in [lo, hi] rad/s and its speed: the top of the
    high branch just before the run-up jump."""
    band = ds.sel(speed=slice(lo, hi), direction="up").dynamic_load
    i = int(np.argmax(band.values))
    return float(band[i]), float(band.speed[i])


def test_integrates_only_the_dynamic_members(paper):
    # lam: 2 new, e1: 1, e2: 1, delta0: 1, Nb: 1, plus the base; nu and T_inf none
    assert paper.attrs["integrated_members"] == 7


@pytest.mark.parametrize("axis,low,high,acts,spared", [
    ("e2", 2e-6, 4e-6, (640, 740), (800, 960)),  # the HP unbalance drives region A
    ("e1", 3e-6, 6e-6, (800, 960), (640, 740)),  # the LP unbalance drives region B
])
def test_each_unbalance_acts_on_its_own_region(paper, axis, low, high, acts, spared):
    ds = paper[axis].to_dataset()
    (F_lo, w_lo), (F_hi, w_hi) = run_up_peak(ds.sel({axis: low}), *acts), run_up_peak(ds.sel({axis: high}), *acts)
    assert F_hi > 1.5 * F_lo  # jump amplitude up
    assert w_hi > w_lo  # jump frequency up
    (G_lo, _), (G_hi, _) = run_up_peak(ds.sel({axis: low}), *spared), run_up_peak(ds.sel({axis: high}), *spared)
    assert G_hi == pytest.approx(G_lo, rel=0.25)  # the other region barely moves


def test_small_clearance_removes_the_jumps(paper):
    j = jumps(paper, "delta0")
    assert int(j.n_regions.sel(delta0=1e-5)) == 2
    assert int(j.n_regions.sel(delta0=3e-6)) == 0


def test_fewer_rollers_do_not_raise_the_jump_speeds_and_lower_the_jump(paper):
    """Nb up raises the jump frequencies (the paper): at these defaults the effect on
    the jump speeds is about one 10 rad/s step (the full study: omega_up B 885 at
    Nb = 16, 895 at 24), below this coarse grid's resolution, so the test holds the
    order and the clearer drop of region B's run-up peak with fewer rollers."""
    j = jumps(paper, "Nb", region="B")
    for v in ("omega_up", "omega_down"):
        assert float(j[v].sel(Nb=16)) <= float(j[v].sel(Nb=24))
    ds = paper["Nb"].to_dataset()
    assert run_up_peak(ds.sel(Nb=16), 800, 960)[0] < 0.95 * run_up_peak(ds.sel(Nb=24), 800, 960)[0]


def test_refined_jump_speeds_rise_with_the_roller_number(paper):
    """Refined to 2 rad/s (refine_jumps, from the stored end states), the run-up jump of
    region B rises with Nb by more than the uncertainties: the trend the 20 rad/s grid
    cannot resolve (the full study at 1 rad/s: 880.5 at Nb = 16, 890.5 at 24)."""
    refined = dj.refine_jumps(paper["Nb"].to_dataset(), "2 rad/s").sel(region="B")
    up, u = refined.omega_up, refined.omega_up_uncertainty
    assert float(u.max()) <= 1.0 + 1e-12
    assert float(up.sel(Nb=24) - up.sel(Nb=16)) > float(u.sel(Nb=24) + u.sel(Nb=16))


def test_speed_ratio_moves_region_A(paper):
    """lambda up: omega_A down (the HP unbalance drives A). At lam = 1.1 this coarse grid
    finds one loop, at 820-840 rad/s, which the LP unbalance drives (doubling e1 moves
    it up, doubling e2 does not): region B, so A is NaN there (physical names; by
    order of speed it used to be called A). The contact mode's 1xHP critical speed,
    where A sits, falls with lambda at every value."""
    j = jumps(paper, "lam", region="A")
    w = [float(j.omega_up.sel(lam=v)) for v in (1.1, 1.2, 1.25)]
    assert w[1] > w[2]
    assert np.isnan(w[0]) or w[0] > w[1]
    crit = [float(j.critical_speed.sel(lam=v)) for v in (1.1, 1.2, 1.25)]
    assert crit[0] > crit[1] > crit[2]


def test_thermal_parameters_shift_temperatures_only(paper):
    for axis, lo, hi in (("nu", 2e-6, 1e-5), ("T_inf", 20.0, 40.0)):
        ds = paper[axis].to_dataset()
        assert "nu" not in ds.dynamic_load.dims and "T_inf" not in ds.dynamic_load.dims
        assert np.all(ds.T_r.sel({axis: hi}).values > ds.T_r.sel({axis: lo}).values)
        j = dj.find_jumps(ds, "T_r")
        np.testing.assert_array_equal(j.omega_up.sel({axis: lo}).values, j.omega_up.sel({axis: hi}).values)


def test_temperatures_ordered_and_jump_with_the_load(paper):
    ds = paper["lam"].to_dataset().sel(lam=1.2)
    assert np.all(ds.T_r > ds.T_i) and np.all(ds.T_i > ds.T_o)
    # temperature jumps are a few kelvin on a 40 K rise: thresholds in kelvin
    jT = dj.find_jumps(ds, "T_r", rtol=0.02, atol=0.2, jump_rtol=0.02)
    jF = dj.find_jumps(ds, "dynamic_load")
    # the run-up jumps of T_r are those of F_b (only Q_l jumps, Fig. 10/11); the
    # run-down's are masked at 20 rad/s steps by T_r's own rise with speed
    np.testing.assert_array_equal(jT.omega_up.values, jF.omega_up.values)
    assert np.all(jT.jump_up.values > 1.0)


# -- verdicts with their spread (studies/paper_findings.py) ------------------------------
def _paper_findings():
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[1] / "studies" / "paper_findings.py"
    spec = importlib.util.spec_from_file_location("paper_findings", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("lo, mid, hi, sign, verdict", [
    ([0, 10, 20], [1, 11, 21], [2, 12, 22], +1, "yes"),  # ends disjoint, every step the right way
    ([0, 1, 2], [2, 3, 4], [4, 5, 6], +1, "no (within the spread)"),  # the ends' intervals overlap
    ([0, 10, 20], [1, 11, 21], [2, 12, 22], -1, "no (against)"),
    ([0, 20, 10, 30], [1, 21, 11, 31], [2, 22, 12, 32], +1, "no (against)"),  # a step back beyond the spread
    ([0, 9, 8, 30], [1, 10, 9, 31], [2, 11, 10, 32], +1, "yes"),  # a step back within the spread
    ([0, np.nan], [1, np.nan], [2, np.nan], +1, "n/a"),
])
def test_a_trend_is_judged_by_the_ends_intervals(lo, mid, hi, sign, verdict):
    assert _paper_findings().spread_trend(lo, mid, hi, sign) == verdict


def test_replica_intervals_are_quantiles_widened_by_the_fine_step():
    import xarray as xr

    pf = _paper_findings()
    values = np.arange(1.0, 21.0)  # 20 replicas of one jump speed
    j = xr.Dataset({"omega_up": (("Nb", "replica"), values[None]),
                    "omega_up_uncertainty": (("Nb", "replica"), np.full((1, 20), 0.5))})
    lo, mid, hi = pf.intervals(j, "omega_up")
    assert mid[0] == 10.5 and lo[0] == pytest.approx(np.quantile(values, 0.05) - 0.5)
    assert hi[0] == pytest.approx(np.quantile(values, 0.95) + 0.5)
    single = xr.Dataset({"omega_up": ("Nb", [7.0]), "omega_up_uncertainty": ("Nb", [0.5])})
    assert [float(x[0]) for x in pf.intervals(single, "omega_up")] == [6.5, 7.0, 7.5]


def test_the_page_says_which_findings_are_real():
    pf = _paper_findings()
    rows = [{"finding": "Kb ↑ narrows the intervals (Fig. 16)", "engine": "…", "holds": "A frequency yes, interval yes"},
            {"finding": "Nb ↑ narrows the intervals (Fig. 17)", "engine": "…",
             "holds": "A frequency yes, interval no (within the spread)"},
            {"finding": "e1 acts on region B only", "engine": "…", "holds": "frequency yes; A still: no (A moves 5.0)"}]
    text = pf.page(rows, [4, 32, None], None, {"jump refinement": "1 rad/s, 32 replica(s), seed 0"})
    real = next(line for line in text.splitlines() if line.startswith("- **real**"))
    spread = next(line for line in text.splitlines() if line.startswith("- **within the spread**"))
    against = next(line for line in text.splitlines() if line.startswith("- **against**"))
    assert "Kb" in real and "Nb" in spread and "e1" in against
    assert "| 32 |" in text and "32 replica(s)" in text
