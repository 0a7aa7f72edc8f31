"""Parametric studies: a study equals the sweeps of its grid points; thermal-only axes
never integrate again; chunking is invisible; files round-trip exactly."""

import json
import os

import numpy as np
import pytest
import xarray as xr

import dualrotor_jax as dj

SPEEDS = np.array([400.0, 450.0, 500.0])
CHEAP = dj.SweepConfig(settle_time=0.1, record_revolutions=5)


@pytest.fixture(scope="module")
def product_study():
    return dj.run_study({"e1": ["3 um", "4 um"], "delta0": ["8 um", "10 um"]}, SPEEDS, config=CHEAP, chunk_size=4)


def test_study_equals_individual_sweeps(product_study):
    st = product_study
    assert st.dynamic_load.dims == ("e1", "delta0", "direction", "speed")
    assert st.e1.attrs["units"] == "m" and st.delta0.attrs["units"] == "m"
    for e1 in (3e-6, 4e-6):
        for d0 in (8e-6, 10e-6):
            alone = dj.sweep(dj.default_params(e1=e1, delta0=d0), SPEEDS, config=CHEAP)
            point = st.sel(e1=e1, delta0=d0)
            for var in ("dynamic_load", "amplitude_lp", "end_state", "T_r", "heat_total"):
                np.testing.assert_array_equal(point[var].transpose(*alone[var].dims).values, alone[var].values, err_msg=var)
    assert st.attrs["integrated_members"] == 4


def test_a_grid_point_does_not_depend_on_its_companions():
    """#17 item 4: a point of a study mixing roller numbers and speed ratios (each
    member its own steps) is bitwise the sweep of that point alone, across the loop
    of region A where the bearing rattles and small differences would grow; and the
    base point of a one-at-a-time study (other companions, other chunks) is bitwise
    the same sweep."""
    speeds = np.array([640.0, 680.0, 700.0, 720.0])
    # chunks of 2: on two threads a round of two chunks is shards of 2, and the one-at-a-
    # time study's five members end in a lone chunk split into shards of 1 (the shapes the
    # sweeps alone compile anyway)
    st = dj.run_study({"Nb": [16, 24], "lam": [1.1, 1.2]}, speeds, config=CHEAP, chunk_size=2, thermal_method="direct")
    oat = dj.run_study({"Nb": [12, 24], "lam": [1.2, 1.25], "e1": ["3 um", "5 um"]}, speeds, config=CHEAP,
                       mode="one-at-a-time", chunk_size=2)
    base = dj.default_params()
    for Nb in (16, 24):
        for lam in (1.1, 1.2):
            alone = dj.sweep(base.replace(Nb=Nb, lam=lam), speeds, config=CHEAP)
            point = st.sel(Nb=Nb, lam=lam)
            for var in ("dynamic_load", "amplitude_lp", "window_variation", "end_state", "order_amplitude_force",
                        "steps_per_speed", "T_r"):
                np.testing.assert_array_equal(point[var].transpose(*alone[var].dims).values, alone[var].values,
                                              err_msg=f"{var}, Nb {Nb}, lam {lam}")
    alone = dj.sweep(base, speeds, config=CHEAP)
    for group, coord in (("Nb", {"Nb": int(base.bearing.Nb)}), ("lam", {"lam": float(base.operating.lam)})):
        at_base = oat[group].to_dataset().sel(coord)
        for var in ("dynamic_load", "end_state", "dt_record"):
            np.testing.assert_array_equal(at_base[var].transpose(*alone[var].dims).values, alone[var].values,
                                          err_msg=f"{var}, group {group}")


def test_chunking_is_invisible(product_study):
    """Chunks of one member against the fixture's one chunk of four. In this process the
    chunks run ``threads`` at a time, side by side in one batch (a round, one chunk per
    thread), a last shorter round on its own; every member is bitwise what it is in
    one chunk (each member's arithmetic is that of any batch)."""
    chunked = dj.run_study({"e1": ["3 um", "4 um"], "delta0": ["8 um", "10 um"]}, SPEEDS, config=CHEAP, chunk_size=1,
                           threads=3)
    for var in ("dynamic_load", "amplitude_hp", "amplitude_lp", "stressed_rollers", "end_state", "status", "T_o"):
        np.testing.assert_array_equal(chunked[var].values, product_study[var].values, err_msg=var)


def test_thermal_axes_do_not_integrate_again():
    st = dj.run_study({"e1": ["3 um", "4 um"], "nu": ["2 cSt", "5 cSt", "8 cSt"], "T_inf": [20.0, 40.0]}, SPEEDS, config=CHEAP)
    assert st.attrs["integrated_members"] == 2  # only the dynamic axis integrates
    assert st.T_r.dims == ("e1", "nu", "T_inf", "direction", "speed")
    full = dj.sweep(dj.default_params(e1=4e-6, nu=8e-6, T_inf=40.0), SPEEDS, config=CHEAP)
    np.testing.assert_allclose(st.T_r.sel(e1=4e-6, nu=8e-6, T_inf=40.0).values, full.T_r.values, rtol=1e-8)
    np.testing.assert_allclose(st.dynamic_load.sel(e1=4e-6).values, full.dynamic_load.values, rtol=1e-8)
    # the paper's finding: thermal parameters shift temperatures, never the dynamics
    assert "nu" not in st.dynamic_load.dims


def test_zip_mode_pairs_values():
    st = dj.run_study({"e1": [3e-6, 4e-6], "T_inf": [20.0, 30.0]}, SPEEDS, mode="zip", config=CHEAP)
    assert st.T_r.dims == ("point", "direction", "speed")
    assert list(st.e1.values) == [3e-6, 4e-6] and list(st.T_inf.values) == [20.0, 30.0]
    alone = dj.sweep(dj.default_params(e1=4e-6, T_inf=30.0), SPEEDS, config=CHEAP)
    np.testing.assert_allclose(st.T_r.isel(point=1).values, alone.T_r.values, rtol=1e-8)


def test_one_at_a_time_gives_a_tree_and_saves_as_groups(tmp_path):
    tree = dj.run_study({"e1": [3e-6, 4e-6], "nu": ["2 cSt", "5 cSt"]}, SPEEDS, mode="one-at-a-time", config=CHEAP)
    assert isinstance(tree, xr.DataTree)
    assert set(tree.children) == {"e1", "nu"}
    assert tree.attrs["integrated_members"] == 2  # the base (e1 = 3 um) is shared
    assert tree["e1"].to_dataset().dynamic_load.dims == ("e1", "direction", "speed")
    path = dj.save(tree, tmp_path / "oat.h5")
    back = dj.load(path)
    assert isinstance(back, xr.DataTree)
    xr.testing.assert_identical(back["nu"].to_dataset(), tree["nu"].to_dataset())


def test_each_one_at_a_time_axis_gets_its_own_members_thermal():
    """Every axis of a one-at-a-time study evaluates the thermal network with the
    parameters of its own members (lambda enters the friction heat), not those of
    the first members of the shared batch."""
    tree = dj.run_study({"lam": [1.2, 1.25], "e1": [3e-6, 4e-6]}, SPEEDS, mode="one-at-a-time", config=CHEAP)
    batch = dj.sweep([dj.default_params(), dj.default_params(lam=1.25), dj.default_params(e1=4e-6)], SPEEDS, config=CHEAP)
    e1 = tree["e1"].to_dataset()
    # same dynamics bitwise; the 6x6 solves of different batch sizes differ by roundoff
    np.testing.assert_array_equal(e1.dynamic_load.sel(e1=4e-6).values, batch.dynamic_load.isel(member=2).values)
    np.testing.assert_allclose(e1.T_r.sel(e1=4e-6).values, batch.T_r.isel(member=2).values, rtol=1e-12)
    np.testing.assert_allclose(e1.T_r.sel(e1=3e-6).values, batch.T_r.isel(member=0).values, rtol=1e-12)
    lam = tree["lam"].to_dataset()
    np.testing.assert_allclose(lam.heat_total.sel(lam=1.25).values, batch.heat_total.isel(member=1).values, rtol=1e-12)


def test_save_load_round_trip_is_identical(product_study, tmp_path):
    path = dj.save(product_study, tmp_path / "study.h5")
    back = dj.load(path)
    expected = product_study.copy()
    expected.attrs["dualrotor_schema"] = back.attrs["dualrotor_schema"]
    expected.attrs["dualrotor_sha256"] = back.attrs["dualrotor_sha256"]  # the stored digest, verified by load
    xr.testing.assert_identical(back, expected)
    definition = json.loads(back.attrs["study"])
    assert definition["grid"]["e1"] == [3e-6, 4e-6]
    assert back.attrs["dualrotor_jax_version"] == dj.__version__


def test_failed_write_leaves_no_partial_file(product_study, tmp_path, monkeypatch):
    target = tmp_path / "out.h5"

    real_write = os.write

    def broken(fd, data):  # half the file written, then the disk is full
        real_write(fd, bytes(data)[: len(data) // 2])
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "write", broken)
    with pytest.raises(OSError, match="No space left on device"):
        dj.save(product_study, target)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "content,match",
    [(b"", "empty"), (b"this is not hdf5 at all" * 10, "cannot be read"), (None, "no such file")],
)
def test_load_refuses_bad_files(tmp_path, content, match):
    path = tmp_path / "bad.h5"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ValueError, match=match):
        dj.load(path)


def test_load_refuses_foreign_and_truncated_hdf5(product_study, tmp_path):
    foreign = tmp_path / "foreign.h5"
    xr.Dataset({"x": ("t", np.arange(3.0))}).to_netcdf(foreign, engine="h5netcdf")
    with pytest.raises(ValueError, match="not a dualrotor-jax result"):
        dj.load(foreign)
    good = dj.save(product_study, tmp_path / "good.h5")
    data = good.read_bytes()
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="cannot be read"):
        dj.load(truncated)


@pytest.mark.parametrize(
    "grid,match",
    [({"delta": [1e-6]}, "Did you mean 'delta0'"), ({"e1": []}, "empty"), ({"e1": [3e-6, 3e-6]}, "duplicate"),
     ({"e1": ["3 kg"]}, "cannot be converted"), ({"Nb": [12.5]}, "integer"), ({"lam": [0.5]}, "lam"),
     ({"e1": 3e-6}, "list")],
)
def test_bad_grids_are_refused_before_compiling(grid, match, compiled_programs):
    with pytest.raises(ValueError, match=match):
        dj.run_study(grid, SPEEDS, config=CHEAP)
    assert not len(compiled_programs)
