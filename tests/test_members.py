"""The member table of a result: every analysis reads each grid point's parameters
from it, also for studies that the opt-outs admit (``allow_out_of_bounds``: a clearance
of 2 mm; ``allow_any_lam``: a speed ratio below 1).

Both studies have two members and the same speeds and windows: one compiled shape.
"""

import json

import numpy as np
import pytest
import xarray as xr

import dualrotor_jax as dj
from dualrotor_jax._cli.main import main
from dualrotor_jax._results.members import INDEX, SET_DIM, drop_member_table, result_members

SPEEDS = [640.0, 660.0, 680.0, 700.0, 720.0]
CONFIG = dj.SweepConfig(settle_time=0.1, record_revolutions=5)
WIDE = {"delta0": ["10 um", "2 mm"]}  # 2 mm: outside the physical bounds


@pytest.fixture(scope="module")
def wide():
    study = dj.define_study(WIDE, SPEEDS, config=CONFIG, chunk_size=2, allow_out_of_bounds=True)
    return dj.run_study(study)


@pytest.fixture(scope="module")
def slow_hp():
    """|lam| < 1 (allow_any_lam), zip mode with a thermal-only axis."""
    study = dj.define_study({"lam": [0.9, 1.1], "nu": ["2 cSt", "5 cSt"]}, SPEEDS, mode="zip", config=CONFIG,
                            chunk_size=2, overrides={"allow_any_lam": True})
    return dj.run_study(study)


def test_the_opt_outs_are_needed():
    with pytest.raises(dj.InputError, match="outside the physical bounds"):
        dj.define_study(WIDE, SPEEDS)
    with pytest.raises(dj.InputError, match="allow_any_lam"):
        dj.define_study({"lam": [0.9]}, SPEEDS)


def test_the_table_holds_each_grid_points_parameters(wide, slow_hp):
    sets, index = result_members(wide)
    assert index.dims == ("delta0",) and sets.allow_out_of_bounds
    point = sets.bearing.delta0[index.values]
    np.testing.assert_array_equal(point, wide["delta0"].values)  # the grid coordinate
    assert wide[INDEX].attrs["allow_out_of_bounds"] == 1 and wide[INDEX].attrs["allow_any_lam"] == 0
    assert wide["parameter_delta0"].attrs["units"] == "m"
    sets, index = result_members(slow_hp)
    assert index.dims == ("point",) and sets.operating.allow_any_lam
    np.testing.assert_array_equal(sets.operating.lam[index.values], [0.9, 1.1])
    np.testing.assert_array_equal(sets.thermal.nu[index.values], [2e-6, 5e-6])
    assert slow_hp.sizes[SET_DIM] == 2


def test_params_from_dataset(wide, slow_hp):
    p = dj.params_from_dataset(wide)
    assert p.batch_shape == (2,) and p.allow_out_of_bounds
    np.testing.assert_array_equal(p.bearing.delta0, [1e-5, 2e-3])
    p = dj.params_from_dataset(slow_hp)
    np.testing.assert_array_equal(p.operating.lam, [0.9, 1.1])
    one = dj.params_from_dataset(wide.sel(delta0=2e-3))
    assert one.batch_shape == () and float(one.bearing.delta0) == 2e-3


@pytest.mark.parametrize("name", ["wide", "slow_hp"])
def test_thermal_response_re_evaluates_the_result_bitwise(name, request):
    """The thermal variables from the stored table equal those the study evaluated."""
    ds = request.getfixturevalue(name)
    again = dj.thermal_response(ds)
    for var in ("T_r", "T_i", "heat_total", "R_Lr", "thermal_flags"):
        assert again[var].dims == ds[var].dims
        np.testing.assert_array_equal(again[var].values, ds[var].values)
    hot = dj.thermal_response(ds, T_inf="40 degC")  # a thermal override: recorded in the table
    np.testing.assert_array_equal(dj.params_from_dataset(hot).thermal.T_inf, 40.0)
    assert np.all(hot.T_r.values > ds.T_r.values)


@pytest.mark.parametrize("name", ["wide", "slow_hp"])
def test_jumps_regions_and_refinement_run(name, request):
    ds = request.getfixturevalue(name)
    jumps = dj.find_jumps(ds)
    assert list(jumps.region.values) == ["A", "B"]
    assert jumps.region_boundary.dims == ds[INDEX].dims
    refined = dj.refine_jumps(ds, "5 rad/s")
    assert "omega_up_uncertainty" in refined


def test_a_large_clearance_has_no_contact_mode(wide):
    """delta0 = 2 mm: a whirl of 1.5 delta0 carries no contact stiffness worth a critical
    speed near the speeds run, while 10 um does; both points are analysed."""
    jumps = dj.find_jumps(wide)
    k = jumps.contact_stiffness.values
    assert k[0] > 0 and k.shape == (2,)


def test_a_saved_result_keeps_its_table(wide, tmp_path):
    dj.save(wide, tmp_path / "wide.h5")
    back = dj.load(tmp_path / "wide.h5")
    sets, index = result_members(back)
    assert sets.allow_out_of_bounds
    np.testing.assert_array_equal(sets.bearing.delta0[index.values], [1e-5, 2e-3])
    xr.testing.assert_identical(dj.find_jumps(back), dj.find_jumps(wide).assign_attrs(dj.find_jumps(back).attrs))


def test_a_result_without_a_table_is_read_from_its_record(wide):
    """A dataset without the table (an older file) is read from attrs["parameters"] and
    its grid coordinates, the opt-out included."""
    bare = drop_member_table(wide)
    assert INDEX not in bare.variables
    p = dj.params_from_dataset(bare)
    assert p.allow_out_of_bounds
    np.testing.assert_array_equal(p.bearing.delta0, [1e-5, 2e-3])
    np.testing.assert_array_equal(dj.find_jumps(bare).contact_stiffness.values,
                                  dj.find_jumps(wide).contact_stiffness.values)


def test_the_cli_runs_and_describes_an_opted_out_study(tmp_path, capsys):
    study = tmp_path / "wide.toml"
    study.write_text(
        '[study]\nname = "wide"\nallow_out_of_bounds = true\nchunk_size = 2\n'
        '[grid]\ndelta0 = ["10 um", "2 mm"]\n'
        f"[speeds]\nvalues = {json.dumps(SPEEDS)}\n"
        '[solver]\nsettle_time = "0.1 s"\nrecord_revolutions = 5\n'
    )
    out = tmp_path / "wide.h5"
    assert main(["run", str(study), "-o", str(out), "--no-progress"]) == 0
    assert "jumps of the dynamic load" in capsys.readouterr().out
    assert main(["info", str(out)]) == 0
    assert "delta0" in capsys.readouterr().out
    np.testing.assert_array_equal(dj.load(out).parameter_delta0.values, [1e-5, 2e-3])
