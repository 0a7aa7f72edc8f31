"""One operating point in depth (the paper's Figs. 5-8): ``analyze_point``, the
response classifier, the figures and the ``point`` subcommand.

References are independent of the code under test: the analytic unbalance response
of the linear (bearing-free) rotors from Eq. (1)'s coefficients, the arithmetic of
commensurate frequencies, and a sweep over the same speed grid.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest
import xarray as xr

import dualrotor_jax as dj
from dualrotor_jax._analysis.operating_point import analyze_point, classify_response, commensurate_ratio, line_label
from dualrotor_jax._cli.point import add_parser
from dualrotor_jax._plot.operating_point import (
    plot_bearing_forces, plot_branches, plot_orbits, plot_response, save_point_figures,
)
from dualrotor_jax._plot.text_check import text_problems

#: Few speeds: enough for the speed steps' transients to have decayed at the last.
LINEAR_SPEEDS = np.array([655.0, 665.0, 675.0])
#: Region A at the defaults: the run-up climbs the resonance to ~690 rad/s and jumps
#: down; the run-down from 715 rad/s stays low down to ~665 rad/s (docs/model.md 9).
BISTABLE_SPEEDS = np.arange(645.0, 716.0, 10.0)


def linear_params(**overrides):
    return dj.default_params(Kb=0, g=0, **overrides)


# -- independent reference: the linear unbalance response --------------------------
def _rotor_matrices(p, rotor):
    """``M, C, G, K`` of one rotor with the bearing open, read off Eq. (1):
    ``M q'' + (C + omega G) q' + K q = F`` with ``q = (x, y, tilt_x, tilt_y)``."""
    r = p.rotor
    f = lambda name: float(getattr(r, name))  # noqa: E731
    if rotor == "lp":
        m, Jd, Jp = f("m1"), f("Jd1"), f("Jp1")
        supports = [(f("k1"), f("c1"), -f("l1")), (f("k2"), f("c2"), f("l2"))]
    else:
        m, Jd, Jp = f("m2"), f("Jd2"), f("Jp2")
        supports = [(f("k3"), f("c3"), -f("l3"))]

    def support_matrix(coeffs):
        S = np.zeros((4, 4))
        for k, a in coeffs:
            # a support at axial position a deflects by x + a tilt_y and y - a tilt_x
            ux = np.array([1.0, 0.0, 0.0, a])
            uy = np.array([0.0, 1.0, -a, 0.0])
            S += k * (np.outer(ux, ux) + np.outer(uy, uy))
        return S

    K = support_matrix([(k, a) for k, _, a in supports])
    C = support_matrix([(c, a) for _, c, a in supports])
    M = np.diag([m, m, Jd, Jd])
    G = np.zeros((4, 4))
    G[2, 3], G[3, 2] = Jp, -Jp
    return M, C, G, K, m


def analytic_unbalance_response(p, omega1):
    """Complex amplitudes (m) of ``x1, y1`` at f_L and ``x2, y2`` at f_H:
    ``(-w^2 M + i w (C + w G) + K) Q = m w^2 e (1, -i, 0, 0)``."""
    out = {}
    for rotor, w, e, (nx, ny) in (
        ("lp", omega1, float(p.operating.e1), ("x1", "y1")),
        ("hp", float(p.operating.lam) * omega1, float(p.operating.e2), ("x2", "y2")),
    ):
        M, C, G, K, m = _rotor_matrices(p, rotor)
        Z = -w * w * M + 1j * w * (C + w * G) + K
        Q = np.linalg.solve(Z, m * w * w * e * np.array([1.0, -1j, 0.0, 0.0]))
        out[nx], out[ny] = abs(Q[0]), abs(Q[1])
    return out


def _line(ds, label):
    labels = [str(v) for v in ds["line_label"].values]
    assert label in labels, f"no line {label!r} among {labels}"
    return ds.isel(line=labels.index(label))


def _window(ds):
    return json.loads(ds.attrs["window"])


# -- the linear limit -------------------------------------------------------------------
@pytest.fixture(scope="module")
def linear_point():
    return analyze_point(linear_params(), 675.0, speeds=LINEAR_SPEEDS, revolutions=50)


def test_linear_spectrum_one_line_per_rotor_with_analytic_amplitude(linear_point):
    ds = linear_point
    ref = analytic_unbalance_response(linear_params(), 675.0)
    own = {"x1": "f_L", "y1": "f_L", "x2": "f_H", "y2": "f_H"}
    for name, label in own.items():
        line = _line(ds, label)
        assert float(line["line_frequency"]) == pytest.approx(
            675.0 * (1.2 if label == "f_H" else 1.0), rel=1e-12  # rad/s: the rotors' own speeds
        )
        assert float(line[f"line_amplitude_{name}"]) == pytest.approx(ref[name], rel=1e-4)
        # no other line in this rotor's spectrum
        others = [
            float(ds[f"line_amplitude_{name}"][k])
            for k in range(ds.sizes["line"])
            if str(ds["line_label"][k].values) != label
        ]
        assert max(others, default=0.0) < 1e-3 * ref[name]
        # the spectrum's own peak sits on the line
        spec = ds[f"spectrum_{name}"]
        assert float(spec["frequency"][int(np.argmax(spec.values))]) == pytest.approx(float(line["line_frequency"]), abs=float(spec["frequency"][1]))
        assert float(spec.max()) == pytest.approx(ref[name], rel=2e-2)  # Blackman-Harris, on a bin
    rms_lp = math.sqrt((ref["x1"] ** 2 + ref["y1"] ** 2) / 2)
    rms_hp = math.sqrt((ref["x2"] ** 2 + ref["y2"] ** 2) / 2)
    assert float(ds["amplitude_lp"]) == pytest.approx(rms_lp, rel=1e-4)
    assert float(ds["amplitude_hp"]) == pytest.approx(rms_hp, rel=1e-4)
    assert float(ds["dynamic_load"]) == 0.0  # bearing open


def test_linear_poincare_collapses_and_is_periodic(linear_point):
    ds = linear_point
    # the LP rotor, once per LP revolution: one point
    lp = ds["poincare_lp_position"].sel(dof=["x1", "y1"]).values
    assert np.max(np.linalg.norm(lp - lp[0], axis=1)) < 1e-3 * float(ds["amplitude_lp"])
    # the HP rotor, once per HP revolution: one point
    hp = ds["poincare_hp_position"].sel(dof=["x2", "y2"]).values
    assert np.max(np.linalg.norm(hp - hp[0], axis=1)) < 1e-2 * float(ds["amplitude_hp"])
    # the whole system, once per common period (lambda = 6/5: 5 LP revolutions)
    assert ds.attrs["common_period"].startswith("lambda = 6/5")
    assert ds.sizes["common_period"] == 10
    cp = ds["poincare_common_position"].values
    scale = math.hypot(float(ds["amplitude_lp"]), float(ds["amplitude_hp"]))
    assert np.max(np.linalg.norm(cp - cp[0], axis=1)) < 1e-2 * scale
    assert str(ds["response_type"].values) == "periodic"
    assert int(ds["period_revolutions"]) == 5
    assert classify_response(ds) == "periodic"


# -- commensurate and incommensurate speed ratios -------------------------------------
def test_commensurate_ratio_closes_the_orbit():
    ds = analyze_point(linear_params(lam=1.5), 675.0, speeds=LINEAR_SPEEDS, revolutions=40)
    assert commensurate_ratio(1.5) == (3, 2)
    assert str(ds["response_type"].values) == "periodic"
    assert int(ds["period_revolutions"]) == 2  # one common period = 2 LP revolutions
    # finite Poincare set: two points per LP revolution, one per common period
    assert int(ds["poincare_points_lp"]) == 2
    cp = ds["poincare_common_position"].values
    scale = math.hypot(float(ds["amplitude_lp"]), float(ds["amplitude_hp"]))
    assert np.max(np.linalg.norm(cp - cp[0], axis=1)) < 1e-2 * scale
    # closed orbit of the journal relative to the HP seat: it retraces itself
    shift = 2 * _window(ds)["steps_per_revolution"]
    X = (ds["x1"] - ds["x2"]).values
    Y = (ds["y1"] - ds["y2"]).values
    gap = np.hypot(X[shift:] - X[:-shift], Y[shift:] - Y[:-shift])
    assert gap.max() < 1e-2 * np.hypot(X, Y).max()
    # the two lines carry the motion; f_H = 1.5 f_L exactly
    assert float(_line(ds, "f_H")["line_frequency"]) == pytest.approx(1.5 * float(_line(ds, "f_L")["line_frequency"]))


def test_incommensurate_ratio_is_quasi_periodic():
    lam = math.sqrt(2.0)
    ds = analyze_point(linear_params(lam=lam), 675.0, speeds=LINEAR_SPEEDS, revolutions=60)
    assert commensurate_ratio(lam) is None
    assert "common_period" not in ds.dims
    assert str(ds["response_type"].values) == "quasi-periodic"
    assert int(ds["period_revolutions"]) == 0
    # the section once per LP revolution never repeats: it fills the HP's circle
    assert int(ds["poincare_points_lp"]) >= 0.9 * ds.sizes["revolution"]
    assert float(ds["line_power_fraction"]) > 0.999
    ref = analytic_unbalance_response(linear_params(lam=lam), 675.0)
    assert float(_line(ds, "f_H")["line_amplitude_x2"]) == pytest.approx(ref["x2"], rel=1e-3)


# -- the bi-stable interval of region A at the defaults ----------------------------------
@pytest.fixture(scope="module")
def bistable():
    params = dj.default_params()
    sw = dj.sweep(params, BISTABLE_SPEEDS, thermal=False).sel(speed=675.0)
    pt = analyze_point(params, 675.0, speeds=BISTABLE_SPEEDS, branch="both")
    return sw, pt


def test_bistable_branches_differ(bistable):
    _, pt = bistable
    up, down = pt.sel(branch="up"), pt.sel(branch="down")
    assert int(up["status"]) == 0 and int(down["status"]) == 0
    # run-up: high on the resonance; run-down: low (docs/model.md 9: dF_b ~ 350 N)
    assert float(up["dynamic_load"]) > 3 * float(down["dynamic_load"])
    assert float(up["dynamic_load"]) - float(down["dynamic_load"]) > 250.0
    assert float(up["amplitude_hp"]) > 2 * float(down["amplitude_hp"])
    # f_H (the HP unbalance) dominates the run-up's bearing force and HP orbit ...
    for name in ("x2", "Fx"):
        assert float(_line(up, "f_H")[f"line_amplitude_{name}"]) > 4 * float(_line(up, "f_L")[f"line_amplitude_{name}"])
    # ... and is far weaker on the run-down, where f_L leads the LP and ties in the HP
    assert float(_line(up, "f_H")["line_amplitude_x1"]) > 5 * float(_line(down, "f_H")["line_amplitude_x1"])
    assert float(_line(up, "f_H")["line_amplitude_Fx"]) > 5 * float(_line(down, "f_H")["line_amplitude_Fx"])
    assert float(_line(down, "f_L")["line_amplitude_x1"]) > 5 * float(_line(down, "f_H")["line_amplitude_x1"])
    # the run-up repeats after one common period; the run-down, with the bearing
    # barely loaded, rattles: part of its motion lies off the combination lines
    assert str(up["response_type"].values) == "periodic"
    assert int(up["period_revolutions"]) == 5
    assert float(up["line_power_fraction"]) > 0.999
    assert float(down["line_power_fraction"]) < 0.99
    assert str(down["response_type"].values) != "periodic"


def test_branches_match_the_sweep(bistable):
    """Same grid, same schedule: the point analysis stands on the sweep's branches.

    The window begins where the sweep's record window begins (the sweep's settle at
    this speed), so its first record-length block is the sweep's record window. On
    the periodic run-up everything agrees to well within 1 %. The run-down response
    at 675 rad/s is irregular (broadband, sensitive to rounding: the sweep's vmapped
    program and this one drift apart), so its dynamic load varies from one
    20-revolution window to the next by several per cent: there the sweep's values
    and the window's agree to that scatter (measured up to ~20 %; the LP amplitude,
    carried by its forced line, within 5 %).
    """
    sw, pt = bistable
    up = pt.sel(branch="up")
    s = sw.sel(direction="up")
    for name in ("amplitude_lp", "amplitude_hp", "dynamic_load"):
        assert float(up[f"record_{name}"]) == pytest.approx(float(s[name]), rel=1e-4)
        assert float(up[name]) == pytest.approx(float(s[name]), rel=1e-2)
    down = pt.sel(branch="down")
    s = sw.sel(direction="down")
    # both stand on the low branch, far below the run-up's load ...
    assert float(s["dynamic_load"]) < 0.4 * float(sw.sel(direction="up")["dynamic_load"])
    assert down["block_dynamic_load"].values.max() < 0.4 * float(up["dynamic_load"])
    # ... and agree to the scatter of the rattling response's window statistics
    for name in ("amplitude_lp", "amplitude_hp", "dynamic_load"):
        assert float(down[name]) == pytest.approx(float(s[name]), rel=0.25), name
    assert float(down["amplitude_lp"]) == pytest.approx(float(s["amplitude_lp"]), rel=5e-2)


def test_branch_figures(bistable, tmp_path):
    _, pt = bistable
    paths = save_point_figures(pt, tmp_path)
    assert len(paths) == 7 and all((tmp_path / p).stat().st_size > 10_000 for p in paths)
    fig = plot_branches(pt)
    assert len(fig.axes) == 10


def test_point_figures_are_legible(bistable, linear_point):
    """No text over another and none cut off, in every figure of an operating point
    (dualrotor_jax._plot.text_check); unidentified spectral peaks are marked and
    explained in a legend, not labelled "?"."""
    _, pt = bistable
    figures = [plot_branches(pt), plot_response(linear_point), plot_response(linear_point, rotor="hp")]
    for b in ("up", "down"):
        figures += [plot_response(pt, branch=b), plot_orbits(pt, branch=b), plot_bearing_forces(pt, branch=b)]
    for fig in figures:
        assert text_problems(fig) == [], fig.axes[0].get_title()
        assert not any(t.get_text() == "?" for ax in fig.axes for t in ax.texts)


# -- dataset, figures, command line, validation -------------------------------------
def test_dataset_labels_and_roundtrip(linear_point, tmp_path):
    ds = linear_point
    for name in list(ds.data_vars) + [c for c in ds.coords if c not in ("dof", "line", "branch", "line_label")]:
        assert "long_name" in ds[name].attrs, name
        assert "units" in ds[name].attrs, name
    assert ds["time"].attrs["units"] == "s" and ds["frequency"].attrs["units"] == "rad/s"
    assert ds["x1"].attrs["units"] == "m" and ds["Fx"].attrs["units"] == "N"
    for key in ("parameters", "solver", "calibration_note", "dualrotor_jax_version"):
        assert key in ds.attrs
    path = tmp_path / "point.h5"
    ds.to_netcdf(path, engine="h5netcdf")
    with xr.open_dataset(path, engine="h5netcdf") as back:
        xr.testing.assert_allclose(back.load(), ds)
        assert str(back["response_type"].values) == "periodic"


def test_response_figure(linear_point):
    fig = plot_response(linear_point)
    assert len(fig.axes) == 5
    fig = plot_response(linear_point, rotor="hp", revolutions=None)
    assert "x2" in fig.axes[0].get_ylabel()


def test_cli_point(tmp_path, capsys):
    parser = argparse.ArgumentParser(prog="dualrotor")
    add_parser(parser.add_subparsers(dest="command"))
    out = tmp_path / "pt.h5"
    args = parser.parse_args([
        "point", "--speed", "675", "--branch", "up", "--speeds", "655:675:10", "--revolutions", "20",
        "--param", "Kb=0", "--param", "g=0", "-o", str(out), "--plot", str(tmp_path / "figs"),
    ])
    assert args.func(args) == 0
    text = capsys.readouterr().out
    assert "periodic" in text and "f_L" in text and "dynamic load" in text
    back = dj.load(out)
    assert float(back["speed"]) == 675.0 and str(back["response_type"].values) == "periodic"
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == [
        "point_675_up_forces.png", "point_675_up_orbits.png", "point_675_up_response.png",
    ]
    bad = parser.parse_args(["point", "--speed", "677", "--speeds", "655:675:10"])
    assert bad.func(bad) == 2
    assert "not on the speed grid" in capsys.readouterr().err
    bad = parser.parse_args(["point", "--speed", "675", "--param", "lam=0.5"])
    assert bad.func(bad) == 2
    assert "lam" in capsys.readouterr().err
    bad = parser.parse_args(["point", "--speed", "675", "-o", str(tmp_path / "missing" / "x.h5")])
    assert bad.func(bad) == 2  # refused before any integration


def test_validation():
    p = dj.default_params()
    with pytest.raises(ValueError, match="not on the speed grid"):
        analyze_point(p, 677.0, speeds=BISTABLE_SPEEDS)
    with pytest.raises(ValueError, match="branch"):
        analyze_point(p, 675.0, speeds=BISTABLE_SPEEDS, branch="sideways")
    with pytest.raises(ValueError, match="Kb = 0 with gravity"):
        analyze_point(dj.default_params(Kb=0), 675.0, speeds=BISTABLE_SPEEDS)
    with pytest.raises(ValueError, match="not both"):
        analyze_point(p, 675.0, speeds=BISTABLE_SPEEDS, duration=0.1, revolutions=10)
    with pytest.raises(ValueError, match="one parameter set"):
        analyze_point(dj.stack_params([p, p]), 675.0, speeds=BISTABLE_SPEEDS)


@pytest.mark.parametrize(
    "p, q, label",
    [(1, 0, "f_L"), (0, 1, "f_H"), (-1, 2, "2f_H - f_L"), (-2, 3, "3f_H - 2f_L"),
     (1, 1, "f_H + f_L"), (0, 2, "2f_H"), (2, -1, "2f_L - f_H")],
)
def test_line_labels(p, q, label):
    assert line_label(p, q) == label


def test_commensurate_ratio():
    assert commensurate_ratio(1.2) == (6, 5)
    assert commensurate_ratio(-1.25) == (5, 4)
    assert commensurate_ratio(math.sqrt(2)) is None
    assert commensurate_ratio(1.2 + 1e-6) is None
