"""find_jumps / jump_table: synthetic hysteresis loops with known jumps, and the
default sweep's regions A and B (docs/model.md sections 8-9)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import xarray as xr

from dualrotor_jax._analysis.jumps import find_jumps, jump_table

H = 10.0  # rad/s, speed step of the synthetic grids
SPEEDS = np.arange(400.0, 1401.0, H)
BASE = 60.0  # N, level off resonance


def _index(s):
    return int(np.flatnonzero(np.isclose(SPEEDS, s))[0])


def loop_curves(loops, *, noise=15.0, seed=0):
    """Run-up and run-down with a hysteresis loop per ``(lo, hi, peak)``: both branches
    climb the same resonance flank towards ``hi``; the run-up stays on it up to ``hi``
    and drops to BASE at the next speed; the run-down stays at BASE down to ``lo`` and
    jumps onto the flank at the speed below. Above 950 rad/s each branch gets its own
    uniform scatter of +-``noise`` (the roller-passing scatter of the real sweep)."""
    up = np.full(SPEEDS.shape, BASE)
    down = np.full(SPEEDS.shape, BASE)
    for lo, hi, peak in loops:
        flank = BASE + (peak - BASE) * np.exp((SPEEDS - hi) / 60.0)
        on = (SPEEDS <= hi) & (SPEEDS > hi - 250.0)
        up = np.where(on, np.maximum(up, flank), up)
        down = np.where(on & (SPEEDS < lo), np.maximum(down, flank), down)
    rng = np.random.default_rng(seed)
    hi_speed = SPEEDS > 950.0
    up = up + np.where(hi_speed, rng.uniform(-noise, noise, SPEEDS.size), 0.0)
    down = down + np.where(hi_speed, rng.uniform(-noise, noise, SPEEDS.size), 0.0)
    return up, down


def as_dataset(up, down, units="N", extra_dims=None):
    """A sweep-like dataset; ``extra_dims``: ``{dim: coords}`` leading the curves."""
    extra_dims = extra_dims or {}
    data = np.stack([up, down], axis=-2)
    da = xr.DataArray(
        data,
        dims=(*extra_dims, "direction", "speed"),
        coords={**extra_dims, "direction": ["up", "down"], "speed": SPEEDS},
        name="dynamic_load",
    )
    if units is not None:
        da.attrs["units"] = units
    da["speed"].attrs["units"] = "rad/s"
    return xr.Dataset({"dynamic_load": da}, attrs={"title": "synthetic"})


LOOPS = [(670.0, 690.0, 450.0), (840.0, 890.0, 560.0)]


def expected(up, down, lo, hi):
    """The jump amplitudes as constructed: the run-up's drop leaving ``hi``, the
    run-down's rise leaving ``lo``."""
    i, j = _index(hi), _index(lo)
    return up[i] - up[i + 1], down[j - 1] - down[j]


def test_two_loops_recovered():
    up, down = loop_curves(LOOPS)
    jumps = find_jumps(as_dataset(up, down))
    assert list(jumps["region"].values) == ["A", "B"]
    assert int(jumps["n_regions"]) == 2
    for r, (lo, hi, _) in zip("AB", LOOPS):
        j = jumps.sel(region=r)
        # midpoint convention: the jump lies half a step outside the last differing speed
        assert float(j["omega_up"]) == pytest.approx(hi + H / 2)
        assert float(j["omega_down"]) == pytest.approx(lo - H / 2)
        assert float(j["bistable_width"]) == pytest.approx(hi - lo + H)
        assert float(j["differ_lo"]) == lo and float(j["differ_hi"]) == hi
        d_up, d_down = expected(up, down, lo, hi)
        assert float(j["jump_up"]) == pytest.approx(d_up)
        assert float(j["jump_down"]) == pytest.approx(d_down)
        assert float(j["jump_up"]) > 0 and float(j["jump_down"]) > 0
    last = find_jumps(as_dataset(up, down), jump_speed="last")
    np.testing.assert_allclose(last["omega_up"], [lo_hi[1] for lo_hi in LOOPS])
    np.testing.assert_allclose(last["omega_down"], [lo_hi[0] for lo_hi in LOOPS])
    np.testing.assert_allclose(last["jump_up"], jumps["jump_up"])


def test_attrs_and_units():
    up, down = loop_curves(LOOPS)
    jumps = find_jumps(as_dataset(up, down))
    for name in ("omega_up", "omega_down", "bistable_width", "differ_lo", "differ_hi"):
        assert jumps[name].attrs["units"] == "rad/s"
        assert jumps[name].attrs["long_name"]
    for name in ("jump_up", "jump_down"):
        assert jumps[name].attrs["units"] == "N"
        assert "dynamic_load" in jumps[name].attrs["long_name"]
    assert jumps.attrs["title"] == "synthetic"
    assert "rtol" in jumps.attrs["jump_detection"]
    no_units = find_jumps(as_dataset(up, down, units=None))
    assert "units" not in no_units["jump_up"].attrs
    assert no_units["omega_up"].attrs["units"] == "rad/s"
    xr.testing.assert_equal(no_units["jump_up"], jumps["jump_up"])


def test_smeared_jump_is_one_jump():
    # The reference run's region A (defaults-reference.png): the run-up falls over two
    # steps, 445 -> 308 -> 88 N; that is one jump of 357 N starting at 680 rad/s.
    up, down = loop_curves([(670.0, 680.0, 445.0)], noise=0.0)
    up[_index(690.0)] = 308.0
    jumps = find_jumps(as_dataset(up, down), jump_speed="last")
    a = jumps.sel(region="A")
    assert float(a["omega_up"]) == 680.0
    assert float(a["jump_up"]) == pytest.approx(445.0 - BASE)
    assert float(a["differ_hi"]) == 690.0  # the intermediate point still differs
    assert float(a["omega_down"]) == 670.0


def test_no_loop_gives_nan():
    up, down = loop_curves([], noise=15.0)
    # a resonance peak that both branches share is no loop
    peak = 400.0 * np.exp(-(((SPEEDS - 550.0) / 30.0) ** 2))
    jumps = find_jumps(as_dataset(up + peak, down + peak))
    assert int(jumps["n_regions"]) == 0
    for name in ("omega_up", "omega_down", "jump_up", "jump_down", "bistable_width"):
        assert np.all(np.isnan(jumps[name].values))


def test_lag_on_steep_flank_is_not_a_loop():
    # The run-up, arriving from below, lags at one speed on a steep flank: the branches
    # differ there but neither jumps the hysteresis way (docs/model.md section 9, delta0 = 3 um).
    flank = BASE + 500.0 * np.exp((SPEEDS - 880.0) / 30.0) * (SPEEDS <= 880.0)
    up, down = flank.copy(), flank.copy()
    up[_index(870.0)] = 0.6 * flank[_index(870.0)]
    jumps = find_jumps(as_dataset(up, down))
    assert int(jumps["n_regions"]) == 0
    kept = find_jumps(as_dataset(up, down), require_jump=False)
    assert int(kept["n_regions"]) == 1
    assert float(kept["differ_lo"].sel(region="A")) == 870.0
    assert np.isnan(float(kept["omega_up"].sel(region="A")))


def test_grid_dims_each_point_its_own_loops():
    # delta0 moves the loops (cf. docs/model.md section 9); delta0 = 3 um has none.
    delta0 = np.array([3e-6, 5e-6, 10e-6])
    shifts = {5e-6: 30.0, 10e-6: 0.0}
    ups, downs = [], []
    for k, d0 in enumerate(delta0):
        loops = [] if d0 == 3e-6 else [(lo + shifts[d0], hi + shifts[d0], p) for lo, hi, p in LOOPS]
        u, d = loop_curves(loops, seed=k)
        ups.append(u)
        downs.append(d)
    ds = as_dataset(np.array(ups), np.array(downs), extra_dims={"delta0": delta0})
    ds["delta0"].attrs["units"] = "m"
    ds = ds.transpose("speed", "direction", "delta0")  # dim order must not matter
    jumps = find_jumps(ds)
    assert jumps["omega_up"].dims == ("delta0", "region")
    np.testing.assert_array_equal(jumps["delta0"].values, delta0)
    np.testing.assert_array_equal(jumps["n_regions"].values, [0, 2, 2])
    assert np.all(np.isnan(jumps["omega_up"].sel(delta0=3e-6)))
    for d0, shift in shifts.items():
        np.testing.assert_allclose(jumps["omega_up"].sel(delta0=d0), [hi + shift + H / 2 for _, hi, _ in LOOPS])
        np.testing.assert_allclose(jumps["omega_down"].sel(delta0=d0), [lo + shift - H / 2 for lo, _, _ in LOOPS])
    text = jump_table(jumps)
    lines = text.splitlines()
    assert len(lines) == 1 + 3 * 2
    assert "delta0 [m]" in lines[0] and "jump_up [N]" in lines[0]
    assert lines[1].split()[:2] == ["3e-06", "A"] and lines[1].split()[2] == "-"
    assert len(jump_table(jumps, skip_empty=True).splitlines()) == 1 + 2 * 2


def test_nan_members_and_speeds():
    up, down = loop_curves(LOOPS)
    good = find_jumps(as_dataset(up, down))
    # member 1 failed entirely; member 2 lost a speed far from the loops
    u2, d2 = up.copy(), down.copy()
    u2[_index(1200.0)] = np.nan
    ups = np.array([up, np.full_like(up, np.nan), u2])
    downs = np.array([down, np.full_like(down, np.nan), d2])
    ds = as_dataset(ups, downs, extra_dims={"member": np.arange(3)})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from all-NaN members
        jumps = find_jumps(ds)
    assert int(jumps["n_regions"].sel(member=1)) == 0
    assert np.all(np.isnan(jumps["omega_up"].sel(member=1)))
    for m in (0, 2):
        xr.testing.assert_allclose(jumps["omega_up"].sel(member=m, drop=True), good["omega_up"])
        xr.testing.assert_allclose(jumps["jump_down"].sel(member=m, drop=True), good["jump_down"])


def test_dataarray_input():
    up, down = loop_curves(LOOPS)
    ds = as_dataset(up, down)
    from_da = find_jumps(ds["dynamic_load"])
    from_ds = find_jumps(ds)
    for name in ("omega_up", "omega_down", "jump_up", "jump_down"):
        xr.testing.assert_identical(from_da[name], from_ds[name])


def test_extra_regions_dropped_with_warning():
    loops = LOOPS + [(1100.0, 1130.0, 500.0)]
    up, down = loop_curves(loops, noise=0.0)
    with pytest.warns(UserWarning, match="max_regions"):
        two = find_jumps(as_dataset(up, down))
    assert int(two["n_regions"]) == 3 and two.sizes["region"] == 2
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        three = find_jumps(as_dataset(up, down), max_regions=3)
    assert list(three["region"].values) == ["A", "B", "C"]
    assert float(three["omega_up"].sel(region="C")) == pytest.approx(1130.0 + H / 2)
    xr.testing.assert_equal(three["omega_up"].isel(region=[0, 1]), two["omega_up"])


def test_bad_input():
    up, down = loop_curves(LOOPS)
    ds = as_dataset(up, down)
    with pytest.raises(ValueError, match="no variable"):
        find_jumps(ds, "T_r")
    with pytest.raises(ValueError, match="direction"):
        find_jumps(ds["dynamic_load"].sel(direction="up"))
    with pytest.raises(ValueError, match="jump_speed"):
        find_jumps(ds, jump_speed="first")


def test_default_sweep_regions_a_and_b(default_sweep_coarse):
    """docs/model.md section 9: loop A about 670-690 rad/s, B about 840-890 rad/s, the
    run-up jumping down above the run-down's jump up, jumps of hundreds of newtons."""
    jumps = find_jumps(default_sweep_coarse)
    print("\n" + jump_table(jumps))
    assert int(jumps["n_regions"]) == 2
    a, b = jumps.sel(region="A"), jumps.sel(region="B")
    assert 640.0 <= float(a["omega_down"]) < float(a["omega_up"]) <= 720.0
    assert 800.0 <= float(b["omega_down"]) < float(b["omega_up"]) <= 920.0
    for r in (a, b):
        assert float(r["jump_up"]) > 100.0
        assert float(r["jump_down"]) > 100.0
