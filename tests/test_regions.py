"""Physical region names (issue 14, item 3): A is the loop the HP unbalance drives
through the contact mode, B the loop the LP unbalance drives; an absent region is NaN,
never relabelled."""

from __future__ import annotations

import json
import warnings

import jax
import numpy as np
import pytest
import xarray as xr

import dualrotor_jax as dj
from dualrotor_jax._analysis.regions import whirl_contact_stiffness

SPEEDS = np.arange(400.0, 1401.0, 10.0)
DEFAULTS = json.dumps(dj.default_params().to_dict())


@pytest.fixture
def slow_selected(request):
    """Slow checks run only where selected (``-m slow``), as the marker says."""
    if "slow" not in (request.config.getoption("markexpr") or ""):
        pytest.skip("slow: run with -m slow")


def synthetic(loops, parameters=DEFAULTS):
    """A sweep-like dataset with one hysteresis loop per ``(lo, hi)`` (rad/s): the
    run-up climbs to 500 N up to ``hi`` and drops; the run-down joins below ``lo``."""
    base = np.full(SPEEDS.shape, 60.0)
    up, down = base.copy(), base.copy()
    for lo, hi in loops:
        flank = 60.0 + 440.0 * np.exp((SPEEDS - hi) / 60.0)
        on = (SPEEDS <= hi) & (SPEEDS > hi - 250.0)
        up = np.where(on, np.maximum(up, flank), up)
        down = np.where(on & (SPEEDS < lo), np.maximum(down, flank), down)
    da = xr.DataArray(np.stack([up, down]), dims=("direction", "speed"),
                      coords={"direction": ["up", "down"], "speed": SPEEDS}, attrs={"units": "N"})
    ds = xr.Dataset({"dynamic_load": da})
    if parameters is not None:
        ds.attrs["parameters"] = parameters
    return ds


def test_contact_stiffness_is_the_cage_average_of_eq2():
    """The secant stiffness of a circular whirl equals the package's own Eq. (2)
    (dj.bearing_force) averaged over the cage angle, divided by the radius."""
    Kb, Nb, d0, pen = 1e8, 24, 1e-5, 5e-6
    with jax.enable_x64(True):
        cage = np.linspace(0.0, 2 * np.pi / Nb, 4001)[:-1]
        Fx, _, _ = dj.bearing_force(d0 + pen, 0.0, cage, Kb, d0, dj.roller_geometry(Nb, Nb))
    ref = float(np.mean(np.asarray(Fx))) / (d0 + pen)
    assert whirl_contact_stiffness(Kb, Nb, d0, pen) == pytest.approx(ref, rel=1e-4)
    assert whirl_contact_stiffness(Kb, Nb, d0, 0.0) == 0.0


@pytest.mark.parametrize(
    "loops,named",
    [
        ([(670.0, 690.0), (840.0, 890.0)], {"A": (670.0, 690.0), "B": (840.0, 890.0)}),
        ([(840.0, 890.0)], {"B": (840.0, 890.0)}),  # the case: only the upper loop
        ([(670.0, 690.0)], {"A": (670.0, 690.0)}),
        ([(900.0, 940.0)], {"B": (900.0, 940.0)}),  # a small clearance: B alone, higher
    ],
)
def test_loops_are_named_after_the_critical_speed_they_lie_nearer(loops, named):
    j = dj.find_jumps(synthetic(loops))
    assert list(j.region.values) == ["A", "B"]
    wA, wB = j.critical_speed.sel(region="A").item(), j.critical_speed.sel(region="B").item()
    assert 650 < wA < 720 and 840 < wB < 910  # the contact mode on the 1xHP and 1xLP lines
    assert j.region_boundary.item() == pytest.approx(np.sqrt(wA * wB))
    for r in "AB":
        got = j.sel(region=r)
        if r in named:
            assert (got.differ_lo.item(), got.differ_hi.item()) == named[r]
        else:  # absent: NaN, not filled by the other loop
            assert all(np.isnan(got[v].item()) for v in ("omega_up", "omega_down", "differ_lo", "jump_up"))
    assert json.loads(j.attrs["jump_detection"])["regions"] == "physical"


def test_order_labels_remain_available_and_are_ordinal():
    j = dj.find_jumps(synthetic([(840.0, 890.0)]), regions="order")
    assert j.differ_lo.sel(region="A").item() == 840.0  # ordinal: the only loop is "A"
    assert "critical_speed" not in j
    assert dj.find_jumps(synthetic([(840.0, 890.0)], parameters=None)).differ_lo.sel(region="A").item() == 840.0


def test_two_loops_on_one_side_keep_the_larger():
    ds = synthetic([(840.0, 890.0), (1100.0, 1130.0)])
    ds["dynamic_load"] = ds.dynamic_load.where(ds.speed < 1000.0, ds.dynamic_load * 0.6 + 20.0)
    with pytest.warns(UserWarning, match="shared a side"):
        j = dj.find_jumps(ds)
    assert int(j.n_regions) == 2
    assert j.differ_lo.sel(region="B").item() == 840.0 and np.isnan(j.omega_up.sel(region="A").item())


def test_bad_region_options():
    with pytest.raises(ValueError, match="regions"):
        dj.find_jumps(synthetic([]), regions="speed")
    with pytest.raises(ValueError, match="records"):
        dj.find_jumps(synthetic([])["dynamic_load"], regions="physical")
    with pytest.raises(ValueError, match="max_regions"):
        dj.find_jumps(synthetic([]), max_regions=3)


def test_defaults_name_the_loops_at_their_critical_speeds(default_sweep_coarse):
    """At the defaults the physical names are the ordinal ones (both loops found) and
    the contact mode's critical speeds lie on the loops; with the lower loop removed
    (the run-down made equal to the run-up below 760 rad/s), the upper loop stays B
    with identical values and A is NaN, where ordinal labels called it A."""
    ds = default_sweep_coarse
    phys = dj.find_jumps(ds)
    order = dj.find_jumps(ds, regions="order")
    for v in ("omega_up", "omega_down", "differ_lo", "differ_hi", "jump_up", "jump_down"):
        xr.testing.assert_equal(phys[v], order[v])
    for r in "AB":
        lo, hi = phys.differ_lo.sel(region=r).item(), phys.differ_hi.sel(region=r).item()
        assert lo - 30.0 <= phys.critical_speed.sel(region=r).item() <= hi + 30.0, r
    cut = ds.copy()
    below = ds.speed < 760.0
    cut["dynamic_load"] = ds.dynamic_load.where(~below | (ds.direction == "up"), ds.dynamic_load.sel(direction="up"))
    j = dj.find_jumps(cut)
    assert int(j.n_regions) == 1 and np.isnan(j.omega_up.sel(region="A").item())
    for v in ("omega_up", "omega_down", "jump_up", "jump_down"):
        assert j[v].sel(region="B").item() == phys[v].sel(region="B").item()
    assert dj.find_jumps(cut, regions="order").omega_up.sel(region="A").item() == phys.omega_up.sel(region="B").item()


@pytest.mark.slow
def test_labels_are_stable_across_a_clearance_unbalance_grid(slow_selected):
    """delta0 x e1 at the defaults (about 40 s): the loop that moves with e1 (the LP
    unbalance drives it) is B at every grid point, also at delta0 = 4 um where it is
    the only loop found (A NaN there); the loop that does not move with e1 is A."""
    study = dj.run_study({"delta0": ["4 um", "10 um"], "e1": ["1.5 um", "3 um"]}, np.arange(600.0, 981.0, 20.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        j = dj.find_jumps(study)
    B = j.omega_up.sel(region="B")
    A = j.omega_up.sel(region="A")
    for d0 in (4e-6, 1e-5):
        assert B.sel(delta0=d0, e1=3e-6).item() > B.sel(delta0=d0, e1=1.5e-6).item() + 20.0  # e1 drives B
    assert np.all(np.isnan(A.sel(delta0=4e-6).values))  # B alone at the small clearance
    assert abs(A.sel(delta0=1e-5, e1=3e-6).item() - A.sel(delta0=1e-5, e1=1.5e-6).item()) <= 20.0
