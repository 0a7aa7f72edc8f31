"""Figures, tables and exports as a user meets them: default variables and paper
symbols on the command line, one naming rule, bit fields as categories, display units
with a real µ, jump tables with one precision per column, CSV export, and point
figures whose orbits and line labels are right."""

import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import dualrotor_jax as dj
from dualrotor_jax._analysis.jump_report import format_jump_frame, jump_frame
from dualrotor_jax._cli.main import main
from dualrotor_jax._plot.line_labels import label_boxes
from dualrotor_jax._plot.operating_point import plot_branches, plot_orbits
from dualrotor_jax._plot.sweep import sweep_figure

SPEEDS = [400.0, 450.0, 500.0]
CHEAP = dj.SweepConfig(settle_time=0.1, record_revolutions=5)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    d = tmp_path_factory.mktemp("plots")
    study = dj.run_study({"delta0": ["8 um", "10 um"]}, SPEEDS, config=CHEAP, name="small")
    return d, study, dj.save(study, d / "small_file.h5")


def _pngs(folder):
    return sorted(p.name for p in folder.iterdir())


def test_plot_without_var_draws_the_defaults_named_by_the_study(small, tmp_path):
    _, _, path = small
    assert main(["plot", str(path), "-o", str(tmp_path)]) == 0
    # the study's name, not the file's, is the stem: the same names as `run --plot`
    assert _pngs(tmp_path) == ["small_T_r.png", "small_amplitude_lp.png", "small_dynamic_load.png"]


def test_plot_uses_the_recorded_plot_vars(small, tmp_path):
    d, study, _ = small
    marked = study.copy()
    marked.attrs["study"] = json.dumps({**json.loads(study.attrs["study"]), "plot_vars": ["heat_load"]})
    path = dj.save(marked, d / "marked.h5")
    assert main(["plot", str(path), "-o", str(tmp_path)]) == 0
    assert _pngs(tmp_path) == ["small_heat_load.png"]


def test_variables_by_paper_symbol(small, tmp_path, capsys):
    _, _, path = small
    assert main(["plot", str(path), "--var", "F_b", "--var", "Q_l", "--var", "n_b", "-o", str(tmp_path)]) == 0
    assert _pngs(tmp_path) == ["small_dynamic_load.png", "small_heat_load.png", "small_stressed_rollers.png"]
    assert main(["plot", str(path), "--var", "F_c", "-o", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err
    assert "no variable 'F_c'" in err and "F_b (dynamic_load)" in err
    assert not (tmp_path / "none").exists()  # refused before anything is written


def test_display_units_have_a_real_micro_and_degree_sign(small):
    _, study, _ = small
    assert "[µm]" in sweep_figure(study, "amplitude_lp").axes[0].get_ylabel()
    assert "[°C]" in sweep_figure(study, "T_r").axes[0].get_ylabel()
    legend = [t.get_text() for t in sweep_figure(study, "F_b").legends[0].get_texts()]
    assert "delta0 = 8 µm" in legend


def test_bit_fields_are_drawn_as_categories(small):
    _, study, _ = small
    ds = study.copy(deep=True)
    codes = np.zeros(ds.status.shape, np.int32)
    codes[0, 0, 1] = int(dj.Status.NONFINITE | dj.Status.SOLVER_FAILED)  # delta0 = 8 um, up, 450 rad/s
    ds["status"] = ds.status.copy(data=codes)
    ax = sweep_figure(ds, "status").axes[0]
    ticks = [t.get_text() for t in ax.get_yticklabels()]
    assert ticks == ["ok", "no_equilibrium", "nonfinite", "amplitude_bound", "solver_failed", "thermal_not_converged"]
    assert not ax.lines  # markers, no float line through the codes
    first = ax.collections[0].get_offsets()  # delta0 = 8 um, run-up
    rows = {(float(x), round(float(y))) for x, y in first}
    assert rows == {(400.0, 0), (450.0, 2), (450.0, 4), (500.0, 0)}


def _synthetic_jumps():
    s = np.arange(600.0, 801.0, 10.0)
    up = np.where(s <= 690, 100 + 300 * np.exp((s - 690) / 40), 100.0)
    down = np.where(s < 670, up, 100.0)
    da = xr.DataArray(np.stack([np.stack([up, down]), np.stack([2 * up, 2 * down])]),
                      dims=("delta0", "direction", "speed"),
                      coords={"delta0": [8e-6, 1e-5], "direction": ["up", "down"], "speed": s},
                      attrs={"units": "N"})
    da["speed"].attrs["units"] = "rad/s"
    da["delta0"].attrs["units"] = "m"
    return dj.find_jumps(xr.Dataset({"dynamic_load": da}))


def test_jump_table_in_display_units_with_one_precision_per_column():
    frame = jump_frame(_synthetic_jumps(), skip_empty=True)
    assert list(frame.index.get_level_values("delta0 [µm]")) == pytest.approx([8.0, 10.0])
    assert list(frame.index.get_level_values("region")) == ["A", "A"]  # one row per grid point and region
    # the loop's edges: the run-up drops after 690, the run-down rises below 670
    assert list(frame["omega_up [rad/s]"]) == [695.0, 695.0]
    assert list(frame["omega_down [rad/s]"]) == [665.0, 665.0]
    assert frame["jump_up [N]"].iloc[1] == pytest.approx(2 * frame["jump_up [N]"].iloc[0])
    lines = format_jump_frame(frame).splitlines()
    header = lines[0].split()
    for col in ("omega_up", "jump_up", "jump_down"):
        k = [h.split("[")[0] for h in header if not h.startswith("[")].index(col)
        decimals = {len(line.split()[k].partition(".")[2]) for line in lines[1:]}
        assert len(decimals) == 1, (col, lines)
    # the width is the interval [omega_down, omega_up]; differ_lo/hi lie inside it
    assert list(frame["bistable_width [rad/s]"]) == list(frame["omega_up [rad/s]"] - frame["omega_down [rad/s]"])
    assert all(frame["omega_down [rad/s]"] < frame["differ_lo [rad/s]"])
    assert all(frame["differ_hi [rad/s]"] < frame["omega_up [rad/s]"])


def test_rounding_a_jump_table_keeps_its_grid_points_apart():
    """Grid values are the index: rounding the numbers never makes two grid points
    (lambda 1.2 and 1.25) read as one region on two rows."""
    jumps = _synthetic_jumps().assign_coords(delta0=("delta0", [1.2e-6, 1.25e-6], {"units": "m"}))
    rounded = jump_frame(jumps, skip_empty=True).round(1)
    assert list(rounded.index.get_level_values(0)) == pytest.approx([1.2, 1.25])


def test_export_csv_is_the_data(small, tmp_path, capsys):
    _, study, path = small
    out = tmp_path / "small.csv"
    assert main(["export", str(path), "--csv", str(out)]) == 0
    table = pd.read_csv(out)
    assert len(table) == study.sizes["delta0"] * 2 * len(SPEEDS)
    row = table[(table["delta0 [m]"] == 8e-6) & (table["direction"] == "down") & (table["speed [rad/s]"] == 450.0)]
    assert float(row["dynamic_load [N]"].iloc[0]) == float(study.dynamic_load.sel(delta0=8e-6, direction="down", speed=450.0))
    assert int(row["status"].iloc[0]) == 0
    assert main(["export", str(path), "--csv", str(out)]) == 2  # no silent overwrite
    assert "--force" in capsys.readouterr().err


def test_export_parquet_needs_an_engine(small, tmp_path, capsys):
    import importlib.util

    _, _, path = small
    out = tmp_path / "small.parquet"
    rc = main(["export", str(path), "--parquet", str(out)])
    if importlib.util.find_spec("pyarrow") or importlib.util.find_spec("fastparquet"):
        assert rc == 0 and len(pd.read_parquet(out)) == 12
    else:
        assert rc == 2 and "pip install pyarrow" in capsys.readouterr().err and not out.exists()


@pytest.fixture(scope="module")
def point():
    # 675 rad/s on both branches of the default loop A: loaded rollers, many lines
    return dj.analyze_point(dj.default_params(), 675.0, speeds=np.arange(600.0, 700.0, 25.0),
                            branch="both", revolutions=20, config=CHEAP)


def test_relative_orbit_and_clearance_circle(point):
    fig = plot_orbits(point, branch="up")
    rel = fig.axes[2]
    circle = [ln for ln in rel.lines if ln.get_linestyle() == "--"][0]
    radius = np.hypot(circle.get_xdata(), circle.get_ydata())
    np.testing.assert_allclose(radius, 10.0)  # delta0 = 10 µm
    orbit = rel.lines[0]
    # the run-up at 675 rad/s loads rollers: the orbit leaves the clearance circle
    assert np.hypot(orbit.get_xdata(), orbit.get_ydata()).max() > 10.0
    assert "µm" in rel.get_xlabel() and [a.get_title() for a in fig.axes[:2]] == ["LP orbit", "HP orbit"]


def test_spectrum_is_logarithmic_and_its_labels_do_not_overlap(point):
    fig = plot_branches(point)
    fig.canvas.draw()
    for ax in fig.axes[3::5]:  # the spectrum of each branch
        assert ax.get_yscale() == "log"
        boxes = label_boxes(ax)
        assert len(boxes) >= 2
        for i, a in enumerate(boxes):
            for b in boxes[i + 1 :]:
                assert not a.overlaps(b)
