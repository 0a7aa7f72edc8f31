"""Maps over two parameters (issue 14, item 4): rendered with the Agg backend, axes in
display units, NaN cells drawn as NaN, and the ``dualrotor plot --map`` command."""

from __future__ import annotations

import json

import matplotlib
import numpy as np
import pytest
import xarray as xr
from matplotlib.patches import Rectangle

import dualrotor_jax as dj
from dualrotor_jax._cli.main import main

SPEEDS = np.arange(600.0, 981.0, 10.0)
DELTA0 = np.array([3e-6, 5e-6, 1e-5])
E1 = np.array([1.5e-6, 3e-6])


def loop(hi, width=30.0):
    """Run-up and run-down of one hysteresis loop ending at ``hi`` (rad/s)."""
    flank = 60.0 + 440.0 * np.exp((SPEEDS - hi) / 60.0) * (SPEEDS <= hi) * (SPEEDS > hi - 250)
    up = np.maximum(60.0, flank)
    down = np.where(SPEEDS < hi - width, up, 60.0)
    return up, down


def study_like():
    """A product study over delta0 x e1 with region B's loop moving with e1 and none
    at (3 um, 3 um), recording the default parameters as a study does."""
    data = np.full((DELTA0.size, E1.size, 2, SPEEDS.size), 60.0)
    for i, d0 in enumerate(DELTA0):
        for k, e1 in enumerate(E1):
            if (i, k) == (0, 1):
                continue  # no loop here
            data[i, k] = loop(880.0 + 20 * k - 2e6 * (d0 - 1e-5))
    ds = xr.Dataset(
        {"dynamic_load": (("delta0", "e1", "direction", "speed"), data, {"units": "N"})},
        coords={"delta0": ("delta0", DELTA0, {"units": "m"}), "e1": ("e1", E1, {"units": "m"}),
                "direction": ["up", "down"], "speed": ("speed", SPEEDS, {"units": "rad/s"})},
    )
    pdict = dj.default_params().to_dict()
    for name in ("delta0", "e1"):
        pdict[name]["varied"] = True
    ds.attrs["parameters"] = json.dumps(pdict)
    return ds


@pytest.fixture(scope="module")
def jumps():
    return dj.find_jumps(study_like())


def test_map_renders_with_agg_in_display_units(jumps, tmp_path):
    path = tmp_path / "map.png"
    fig = dj.plot_map(jumps, "omega_up", x="delta0", y="e1", region="B", path=path)
    assert path.stat().st_size > 5000 and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert isinstance(fig.canvas, matplotlib.backends.backend_agg.FigureCanvasAgg)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "delta0 [µm]" and ax.get_ylabel() == "e1 [µm]"
    assert [t.get_text() for t in ax.get_xticklabels()] == ["3", "5", "10"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["1.5", "3"]
    texts = [t.get_text() for t in ax.texts]
    nan_cells = [p for p in ax.patches if isinstance(p, Rectangle) and p.get_hatch()]
    expected = int(np.isnan(jumps.omega_up.sel(region="B").values).sum())
    assert expected == 1 and len(nan_cells) == expected and texts.count("NaN") == expected
    shown = sorted(float(t) for t in texts if t != "NaN")
    ref = np.sort(jumps.omega_up.sel(region="B").values.ravel())
    np.testing.assert_allclose(shown, ref[np.isfinite(ref)], rtol=1e-3)
    assert "rad/s" in fig.axes[1].get_ylabel()  # the colour bar


def test_map_of_a_per_point_scalar_and_of_a_batch(tmp_path):
    ds = study_like()
    peak = ds.dynamic_load.max(["direction", "speed"], keep_attrs=True)
    fig = dj.plot_map(peak, x="e1", y="delta0")
    assert fig.axes[0].get_xlabel() == "e1 [µm]"
    # a batch (sweep of a list): delta0 and e1 are coordinates along member
    flat = peak.stack(member=("delta0", "e1")).reset_index("member")
    fig = dj.plot_map(flat, x="delta0", y="e1")
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["3", "5", "10"]


def test_map_errors_name_the_problem(jumps):
    with pytest.raises(ValueError, match="region"):
        dj.plot_map(jumps, "omega_up", x="delta0", y="e1")
    with pytest.raises(ValueError, match="no coordinate 'nu'"):
        dj.plot_map(jumps, "omega_up", x="nu", y="e1", region="A")
    with pytest.raises(ValueError, match="no variable"):
        dj.plot_map(jumps, "T_r", x="delta0", y="e1", region="A")


def test_cli_plot_map(tmp_path, capsys):
    f = dj.save(study_like(), tmp_path / "grid.h5")
    out = tmp_path / "figs"
    rc = main(["plot", str(f), "--map", "omega_up", "--map", "dynamic_load", "--x", "delta0", "--y", "e1",
               "--region", "B", "-o", str(out)])
    assert rc == 0
    assert sorted(p.name for p in out.iterdir()) == ["grid_map_dynamic_load.png", "grid_map_omega_up_B.png"]
    assert main(["plot", str(f), "--map", "omega_up", "--x", "delta0", "-o", str(out)]) == 2
    assert "--x and --y" in capsys.readouterr().err
