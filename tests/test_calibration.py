"""The scoring machinery of the calibration study (studies/calibration/score.py,
docs/calibration.md) against references worked out by hand: the trend rule on
synthetic series, the verdict parser, the physical bounds and the candidate files.
Nothing here reruns the calibration."""

from __future__ import annotations

import importlib.util
import json
import pathlib

import numpy as np
import pytest
import xarray as xr

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


score = _load("calibration_score", ROOT / "studies" / "calibration" / "score.py")
trend = score.paper_findings.trend


@pytest.mark.parametrize(
    "values, unc, sign, expected",
    [
        ([10, 12, 14, 16], [0.5] * 4, +1, "yes"),  # rises 6 against 1
        ([16, 14, 12, 10], [0.5] * 4, -1, "yes"),
        ([10, 10.5, 11, 11.5], [0.5] * 4, +1, "weakly"),  # 1.5: above 1, at most 2
        ([10, 10.6, 11.2, 11.2], [0.5] * 4, +1, "weakly"),  # 1.2 with a flat step: not against
        ([10, 10.2, 10.4, 10.6], [0.5] * 4, +1, "no"),  # 0.6 <= 1: inside the uncertainty
        ([23, 22, 21.5, 21], [1, 1, 1.5, 1], -1, "no"),  # the Nb widths of region A today: 2 <= 2
        ([61, 71, 56, 53], [1] * 4, -1, "no"),  # region B: 61 -> 71 goes against by 10 > 2
        ([61, 62.5, 56, 53], [1] * 4, -1, "yes"),  # 1.5 against is within 2
        ([np.nan, 10, 14], [np.nan, 0.5, 0.5], +1, "yes"),  # a missing region is skipped
        ([np.nan, 10], [0.5, 0.5], +1, "n/a"),
    ],
)
def test_trend_on_synthetic_series(values, unc, sign, expected):
    assert trend(values, unc, sign) == expected


@pytest.mark.parametrize(
    "holds, expected",
    [
        ("A frequency yes, interval weakly; B frequency yes, interval yes", True),
        ("A frequency yes, interval no; B frequency yes, interval no", False),
        ("A frequency yes, interval yes; B frequency n/a, interval n/a", False),
        ("frequency yes, amplitude yes, narrower yes; A still: yes (A moves 2.0, B 37.0 rad/s)", True),
        ("frequency yes, amplitude yes, narrower yes; A still: no (A moves 9.0, B 37.0 rad/s)", False),
        ("T yes; ω_A weakly", True),
        ("yes", True),
        ("", False),
    ],
)
def test_row_holds_reads_every_verdict(holds, expected):
    assert score.row_holds(holds) is expected


def _defaults():
    return score.rotor_values({})


def test_bounds_accept_the_defaults_and_refuse_each_violation():
    ok = {"A": 0.014, "B": 0.015}
    assert score.bound_violations(_defaults(), ok) == []
    v = _defaults() | {"Jp2": 2.6, "Jd2": 1.2}  # 2.6 > 2 x 1.2
    assert any("Jp2" in s and "2 Jd2" in s for s in score.bound_violations(v, ok))
    assert any("l3" in s for s in score.bound_violations(_defaults() | {"l3": -0.01}, ok))
    low = score.bound_violations(_defaults(), {"A": 0.008, "B": 0.015})
    high = score.bound_violations(_defaults(), {"A": 0.014, "B": 0.051})
    assert len(low) == 1 and "omega_A*" in low[0] and "0.80 %" in low[0]
    assert len(high) == 1 and "omega_B*" in high[0]
    assert score.bound_violations(_defaults(), {"A": 0.01, "B": 0.05}) == []  # inclusive


def test_contact_damping_from_the_linearised_model():
    """The defaults lie within 1-5 %; the contact mode's damping ratio rises with the
    HP support's damper c3, and half of c3 takes it below 1 %."""
    base = score.check_bounds({})
    assert base["ok"], base["violations"]
    z = base["damping"]["contact_zeta"]
    assert 0.01 <= z["A"] <= 0.05 and 0.01 <= z["B"] <= 0.05
    c3 = _defaults()["c3"]
    low = score.check_bounds({"c3": 0.5 * c3})
    assert not low["ok"] and all("damping ratio" in s for s in low["violations"])
    assert low["damping"]["contact_zeta"]["A"] < z["A"]
    jp = score.check_bounds({"Jp2": 2.1 * _defaults()["Jd2"]})
    assert not jp["ok"] and jp["damping"] is None  # refused before any linearisation


def test_candidate_files(tmp_path):
    good = tmp_path / "c.json"
    good.write_text(json.dumps({"c3": 450, "k3": 1.2e7}))
    assert score.read_candidate(good) == {"c3": 450.0, "k3": 1.2e7}
    toml = tmp_path / "c.toml"
    toml.write_text("[overrides]\nl4 = 0.3\n")
    assert score.read_candidate(toml) == {"l4": 0.3}
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"c3": 450, "Kb": 2e8, "mass2": 30}))
    with pytest.raises(score.CandidateError, match=r"unknown parameter\(s\) 'Kb', 'mass2'.*k1, k2, k3"):
        score.read_candidate(bad)
    with pytest.raises(score.CandidateError, match="finite SI number"):
        score.check_names({"c3": "450 N s/m"})
    with pytest.raises(score.CandidateError, match="finite SI number"):
        score.check_names({"c3": float("nan")})


def _base(a, b):
    return xr.Dataset({"omega_down": ("region", [a[0], b[0]]), "omega_up": ("region", [a[1], b[1]])},
                      coords={"region": ["A", "B"]})


@pytest.mark.parametrize(
    "a, b, a_ok, b_ok",
    [
        ((664.5, 688.5), (836.5, 890.5), True, True),  # today's defaults
        ((680.0, 700.0), (836.5, 890.5), False, True),  # 675 not inside A
        ((635.0, 690.0), (836.5, 890.5), False, True),  # A starts below 640
        ((664.5, 688.5), (815.0, 890.0), True, False),  # B starts below 820
        ((664.5, 688.5), (836.5, 925.0), True, False),  # B ends above 920
        ((664.5, 688.5), (np.nan, np.nan), True, False),  # no B loop
    ],
)
def test_loop_positions(a, b, a_ok, b_ok):
    got = score.loop_positions(_base(a, b))
    assert (got["A_ok"], got["B_ok"], got["ok"]) == (a_ok, b_ok, a_ok and b_ok)
