"""Every figure the package draws is legible: rendered, no text over another text and
none cut off at the figure's edge (matplotlib's text extents, :mod:`dualrotor_jax._plot.text_check`);
sweep figures show their jumps and bi-stable intervals. Synthetic results with the
package's names and attrs (``figure_data``) keep this fast; the operating-point figures
are checked in ``test_point.py`` on its integrated points."""

import numpy as np
import pytest
import xarray as xr
from matplotlib.colors import to_hex

import dualrotor_jax as dj
from dualrotor_jax._plot.campbell import plot_campbell
from dualrotor_jax._plot.maps import plot_map
from dualrotor_jax._plot.orders import plot_bode, plot_order_map, plot_polar
from dualrotor_jax._plot.style import PALETTE
from dualrotor_jax._plot.sweep import sweep_figure
from dualrotor_jax._plot.text_check import text_problems
from figure_data import order_dataset, single_sweep, sweep_dataset


@pytest.mark.parametrize("var", ["dynamic_load", "amplitude_lp", "T_r", "status"])
@pytest.mark.parametrize("n_grid", [1, 2, 8])
def test_sweep_figures_are_legible(n_grid, var):
    ds = single_sweep() if n_grid == 1 else sweep_dataset(n_grid)
    assert text_problems(sweep_figure(ds, var)) == []


def _spans(ax):
    """``[(lo, hi)]`` of the shaded speed intervals (axvspan rectangles)."""
    from matplotlib.patches import Rectangle

    out = []
    for p in ax.patches:
        if isinstance(p, Rectangle):
            out.append((p.get_x(), p.get_x() + p.get_width()))
    return out


def test_a_sweep_figure_shades_and_names_each_bistable_interval_and_marks_each_jump():
    ds = single_sweep()
    jumps = dj.find_jumps(ds)
    fig = sweep_figure(ds, "F_b")
    ax = fig.axes[0]
    for region in ("A", "B"):
        lo, hi = (float(jumps[k].sel(region=region)) for k in ("omega_down", "omega_up"))
        assert any(np.isclose(a, lo) and np.isclose(b, hi) for a, b in _spans(ax)), region
        assert any(t.get_text().startswith(f"{region}: {lo:.0f}-{hi:.0f} rad/s") for t in ax.texts)
    marks = [line for line in ax.lines if line.get_marker() in ("v", "^")]
    assert sorted(float(m.get_xdata()[0]) for m in marks) == sorted(
        float(jumps[k].sel(region=r)) for k in ("omega_up", "omega_down") for r in ("A", "B"))
    up, down = ax.lines[:2]  # run-up and run-down: colour and line style both differ
    assert up.get_color() != down.get_color() and up.get_linestyle() != down.get_linestyle()


def test_a_study_figure_is_in_words_with_a_legend_outside_the_axes():
    fig = sweep_figure(sweep_dataset(8, name="clearance"), "dynamic_load")
    ax = fig.axes[0]
    assert ax.get_title() == "Bearing dynamic load F_b (Eq. 3) (study clearance)"
    assert ax.get_xlabel() == "LP rotor speed omega_1 [rad/s]"
    (legend,) = fig.legends
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    assert legend.get_window_extent(renderer).x0 >= ax.get_window_extent(renderer).x1  # beside the data
    colours = {to_hex(line.get_color()) for line in ax.lines if line.get_marker() not in ("v", "^")}
    assert colours <= {c.lower() for c in PALETTE}  # the colour-blind-safe palette, no light yellow
    texts = [t.get_text() for t in legend.get_texts()]
    assert "delta0 = 6 µm" in texts and "run-up" in texts and "run-down" in texts


@pytest.mark.parametrize("with_nan", [False, True])
def test_maps_are_legible(with_nan):
    values = np.array([[650.0, 660.0, np.nan if with_nan else 670.0], [700.0, 710.0, 720.0]])
    da = xr.DataArray(values, dims=("e1", "delta0"), name="omega_up",
                      coords={"delta0": ("delta0", [6e-6, 8e-6, 1e-5], {"units": "m"}),
                              "e1": ("e1", [3e-6, 4e-6], {"units": "m"})},
                      attrs={"units": "rad/s", "long_name": "run-up jump speed"})
    fig = plot_map(da, x="delta0", y="e1")
    assert text_problems(fig) == []
    assert bool(fig.legends) == with_nan  # what NaN means, below the axes


@pytest.mark.parametrize("figure", ["bode", "polar", "polar_force", "order_map", "order_map_both"])
def test_order_figures_are_legible(figure):
    ds = order_dataset()
    fig = {"bode": lambda: plot_bode(ds), "polar": lambda: plot_polar(ds),
           "polar_force": lambda: plot_polar(ds, rotor="force"), "order_map": lambda: plot_order_map(ds),
           "order_map_both": lambda: plot_order_map(ds, direction=None)}[figure]()
    assert text_problems(fig) == []


def test_the_polar_plot_names_speeds_along_the_curve_but_not_at_its_centre():
    ds = order_dataset()
    ax = plot_polar(ds).axes[0]
    named = [float(t.get_text()) for t in ax.texts]
    assert len(named) >= 6  # more than the ends and the peak
    amp = ds.order_amplitude_lp.sel(order="1xLP", direction="up")
    peak = float(amp.max())
    assert all(float(amp.sel(speed=w)) >= 0.1 * peak for w in named)


@pytest.fixture(scope="module")
def campbell_ds():
    return dj.campbell(dj.default_params(), np.arange(0.0, 1401.0, 100.0))


@pytest.mark.parametrize("roller_passing", [False, True])
def test_the_campbell_diagram_is_legible(campbell_ds, roller_passing):
    assert text_problems(plot_campbell(campbell_ds, roller_passing=roller_passing)) == []


def test_the_check_sees_overlapping_and_clipped_text():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4, 3))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.text(0.5, 0.5, "one label", transform=ax.transAxes)
    ax.text(0.52, 0.5, "another label", transform=ax.transAxes)
    fig.text(0.9, 0.5, "runs off the edge")
    problems = text_problems(fig)
    assert any(p.startswith("overlap: 'one label' and 'another label'") for p in problems)
    assert any(p.startswith("clipped: 'runs off the edge'") for p in problems)
