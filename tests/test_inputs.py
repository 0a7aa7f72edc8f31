"""One strict validation at the boundary, for study files and Python alike: no
silently wrong input, sizes known before anything is built, refusals in one line."""

import datetime
import glob
import importlib
import math
import pathlib
import re
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
import xarray as xr

import dualrotor_jax as dj
from dualrotor_jax._cli.main import main
from dualrotor_jax._engine.schedule import check_speeds, make_schedule
from dualrotor_jax._params.bounds import BOUNDS
from dualrotor_jax._study.definition import PLOTTABLE
from dualrotor_jax._study.plan import plan_study
from dualrotor_jax._study.size import runtime_estimate
from dualrotor_jax._study.study_file import StudyFileError, parse_study
from dualrotor_jax._thermal.response import THERMAL_METHODS

ROOT = pathlib.Path(__file__).resolve().parents[1]
cli_main = importlib.import_module("dualrotor_jax._cli.main")  # the module (the package face exports the function)
SPEEDS = [400.0, 450.0, 500.0]


# -- a boolean is never a number, a string never a boolean ---------------------------
@pytest.mark.parametrize("value", [True, False, np.True_, np.array([True, False])])
@pytest.mark.parametrize("name", ["delta0", "Nb", "lam", "e1", "T_inf"])
def test_a_boolean_is_never_a_parameter_value(name, value):
    with pytest.raises(dj.InputError, match=rf"{name}.*boolean"):
        dj.default_params(**{name: value})


def test_a_boolean_is_never_a_grid_value_a_speed_or_a_solver_setting():
    with pytest.raises(dj.InputError, match=r"grid\.delta0\[1\] = True: a boolean"):
        dj.define_study({"delta0": ["5 um", True]}, SPEEDS)
    with pytest.raises(dj.InputError, match=r"speeds\[1\] = True: a boolean"):
        check_speeds([400.0, True])
    with pytest.raises(dj.InputError, match="boolean"):
        check_speeds(np.array([True, True]))
    for field in ("settle_time", "max_dt", "amplitude_bound", "record_revolutions", "steps_per_period"):
        with pytest.raises(dj.InputError, match=f"SweepConfig.{field} = True"):
            dj.SweepConfig(**{field: True})
    with pytest.raises(dj.InputError, match="chunk_size"):
        dj.define_study({}, SPEEDS, chunk_size=True)
    with pytest.raises(dj.InputError, match="BearingParams.delta0 = True"):
        dj.BearingParams(delta0=True)


@pytest.mark.parametrize("option", ["allow_any_lam", "allow_out_of_bounds"])
@pytest.mark.parametrize("value", ["false", "true", 0, 1, None])
def test_a_string_or_a_number_is_never_a_boolean(option, value):
    with pytest.raises(dj.InputError, match=rf"{option} = .*true or false"):
        dj.default_params(**{option: value})


# -- angular speeds: rad/s, rpm and Hz as what they say; 1/s refused -------------------
@pytest.mark.parametrize(
    "text, rad_s",
    [("650 rad/s", 650.0), ("100 Hz", 2 * math.pi * 100), ("0.1 kHz", 2 * math.pi * 100),
     ("6000 rpm", 2 * math.pi * 100), ("100 rps", 2 * math.pi * 100), ("3 turn/s", 2 * math.pi * 3),
     ("180 deg/s", math.pi), ("0.65 krad/s", 650.0)],
)
def test_angular_speeds_in_radians_or_cycles(text, rad_s):
    """One cycle is 2 pi rad: 100 Hz is 628.3 rad/s, although pint (which counts the
    radian as 1) would say 100."""
    assert dj.angular_speed(text) == pytest.approx(rad_s, rel=1e-14)


def test_hz_and_rpm_give_the_cycles_times_two_pi_exactly():
    assert dj.angular_speed("100 Hz") == dj.angular_speed("6000 rpm") == 2 * math.pi * 100


@pytest.mark.parametrize("text, match", [("100 1/s", "ambiguous"), ("100 /min", "ambiguous"), ("100 s^-1", "ambiguous"),
                                         ("100 m/s", "not an angular speed"), ("100", "not an angular speed"),
                                         ("", "empty"), ("fast", "cannot read")])
def test_ambiguous_or_wrong_speeds_are_refused_saying_why(text, match):
    with pytest.raises(dj.InputError, match=match):
        dj.angular_speed(text)


def test_speeds_with_units_everywhere_speeds_are_read():
    """Study files ([speeds] start/stop/step and values), Python speed lists and the
    point command read the same units the same way."""
    ref = 2 * math.pi * np.array([100.0, 105.0, 110.0])
    from_range = parse_study({"speeds": {"start": "100 Hz", "stop": "110 Hz", "step": "5 Hz"}}, "s.toml").speeds
    from_values = parse_study({"speeds": {"values": ["100 Hz", "6300 rpm", "110 Hz"]}}, "s.toml").speeds
    np.testing.assert_allclose(from_range, ref, rtol=1e-14)
    np.testing.assert_array_equal(from_values, ref)
    np.testing.assert_array_equal(check_speeds(["100 Hz", "105 Hz", "110 Hz"]), ref)
    np.testing.assert_array_equal(dj.define_study({}, ["100 Hz", "110 Hz"]).speeds, ref[[0, 2]])
    from dualrotor_jax._cli.point import _speed
    from dualrotor_jax._cli.point import parse_speeds as _parse_speeds

    assert _speed("107.5 Hz", "--speed") == 2 * math.pi * 107.5 and _speed("675", "--speed") == 675.0
    np.testing.assert_allclose(_parse_speeds("100 Hz:110 Hz:5 Hz"), ref, rtol=1e-14)
    with pytest.raises(dj.InputError, match="ambiguous"):
        parse_study({"speeds": {"values": [400, "500 1/s"]}}, "s.toml")


def test_point_refuses_bad_speeds_and_boolean_params_before_compiling(capsys, compiled_programs):
    for args, match in ((["--speed", "100 1/s"], "ambiguous"), (["--speed", "675", "--param", "lam=true"], "boolean"),
                        (["--speed", "675", "--param", "delta0=10"], "physical bounds")):
        assert main(["point", *args]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("dualrotor: error:") and match in err and len(err.splitlines()) == 1
    assert not len(compiled_programs)


# -- physical bounds ---------------------------------------------------------------------
def test_every_parameter_has_documented_bounds_that_hold_its_default():
    table = {m.name: m for m in dj.parameter_metadata()}
    assert set(BOUNDS) == set(table)
    p = dj.default_params()
    for name, meta in table.items():
        assert meta.bounds.low <= float(p.get(name)) <= meta.bounds.high, name
        assert meta.bounds.low < meta.bounds.high and meta.bounds.why
    assert "physical bounds 0 to 0.001 m" in dj.BearingParams.__doc__


@pytest.mark.parametrize(
    "slip",
    [{"delta0": 10.0},  # 10 meant as um
     {"m1": 128500.0},  # grams
     {"e1": 3.0},  # um
     {"Nb": 240},
     {"nu": 5.0},  # cSt as m^2/s
     {"T_inf": 293.15 + 400}],
)
def test_unit_slips_are_refused_naming_the_bound_and_the_opt_out(slip):
    (name,) = slip
    with pytest.raises(dj.InputError, match=rf"{name} .*outside the physical bounds .*allow_out_of_bounds"):
        dj.default_params(**slip)


def test_the_opt_out_admits_and_is_recorded():
    study = dj.define_study({"e1": [3e-6, 0.05]}, SPEEDS, allow_out_of_bounds=True)
    assert study.overrides == {"allow_out_of_bounds": True}
    assert study.base.to_dict()["allow_out_of_bounds"]["value"] is True
    assert dj.StudyDefinition.from_record(study.to_record()).digest() == study.digest()
    with pytest.raises(dj.InputError, match="outside the physical bounds"):
        dj.define_study({"e1": [3e-6, 0.05]}, SPEEDS)
    from_file = parse_study({"study": {"allow_out_of_bounds": True}, "grid": {"e1": [3e-6, 0.05]},
                             "speeds": {"values": SPEEDS}}, "x.toml")
    assert from_file.digest() == study.digest()


@pytest.mark.parametrize("path", sorted(glob.glob(str(ROOT / "studies" / "*.toml")) + glob.glob(str(ROOT / "examples" / "*.toml"))),
                         ids=lambda p: pathlib.Path(p).name)
def test_every_shipped_study_passes(path):
    study = dj.read_study(path)
    plan_study(study)  # every grid point too
    assert runtime_estimate(study).seconds > 0


# -- sized before anything is allocated -----------------------------------------------------
def test_a_billion_speeds_and_a_huge_grid_are_refused_in_milliseconds():
    t0 = time.perf_counter()
    with pytest.raises(StudyFileError, match=r"\[speeds\]: .*gives 1e\+09 speeds"):
        parse_study({"speeds": {"start": 1, "stop": 1e9, "step": 1}}, "x.toml")
    grid = {name: list(np.linspace(1e-6, 9e-6, 100)) for name in ("e1", "e2", "delta0")}
    grid["Kb"] = list(np.linspace(1e8, 2e8, 100))  # 10^8 members
    with pytest.raises(dj.InputError, match=r"about [0-9.]+ GB of memory"):
        dj.define_study(grid, np.arange(400.0, 1401.0, 10.0))
    with pytest.raises(dj.InputError, match="more than the 100000"):
        check_speeds(np.arange(1.0, 200002.0))
    assert time.perf_counter() - t0 < 2.0


def test_windows_of_too_many_steps_are_refused_before_compiling(compiled_programs):
    study = dj.define_study({}, SPEEDS, config=dj.SweepConfig(max_dt=1e-12))
    with pytest.raises(dj.InputError, match="steps in one window"):
        runtime_estimate(study)
    with pytest.raises(dj.InputError, match="steps in one window"):
        dj.run_study(study)
    assert not len(compiled_programs)


def test_the_runtime_estimate_counts_the_steps_the_run_takes():
    """The estimate's steps come from a few extreme members; the run's schedule from
    all of them: the two agree (a chunk runs to its members' largest step count,
    which the largest Nb and |lam| set)."""
    study = dj.define_study({"Nb": [12, 24], "lam": [1.1, 1.25], "nu": [5e-6, 8e-6]}, SPEEDS, chunk_size=3)
    est = runtime_estimate(study)
    plan = plan_study(study)
    sched = make_schedule(plan.members, study.speeds, study.config)
    steps = (sched["n_settle"] + sched["n_record"]).max(axis=1).sum()
    assert est.members == plan.n_members == 4 and est.padded_members == 6  # 2 chunks of 3
    assert est.member_steps == 6 * 2 * steps
    assert est.seconds > est.member_steps / 1e6


def test_the_runtime_estimate_runs_the_chunks_as_the_threads_do():
    """Rounds of one chunk per thread: two chunks take one round on two threads (half
    the time of two rounds on one) and a lone chunk is split over the threads; a
    one-at-a-time study counts its distinct members (the paper's 19, its base shared)."""
    from dualrotor_jax._study.size import _COMPILE_S

    study = dj.define_study({"Nb": [12, 24], "lam": [1.1, 1.25], "nu": [5e-6, 8e-6]}, SPEEDS, chunk_size=2)
    one, two = (runtime_estimate(study, threads=t).seconds - _COMPILE_S for t in (1, 2))
    assert two == pytest.approx(one / 2) and runtime_estimate(study, threads=2).threads == 2
    lone = study.replace(chunk_size=4)
    split = runtime_estimate(lone, threads=2).seconds - _COMPILE_S
    assert split < runtime_estimate(lone, threads=1).seconds - _COMPILE_S
    paper = dj.read_study("paper")
    assert runtime_estimate(paper).members == plan_study(paper).n_members == 19


def test_a_long_study_says_so_before_it_starts(tmp_path, capsys, compiled_programs):
    """The paper's study (19 members, 101 speeds) prints its estimate, then is refused
    (its output exists) before anything is compiled."""
    out = tmp_path / "x.h5"
    out.write_text("an earlier file")
    assert main(["run", str(ROOT / "studies" / "paper.toml"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "dynamic member(s) x 101 speeds" in err and "estimated" in err and "an estimate" in err
    assert "exists; pass --force" in err.splitlines()[-1]
    assert not len(compiled_programs) and out.read_text() == "an earlier file"


def test_unknown_plot_variables_are_refused_before_running():
    with pytest.raises(dj.InputError, match="Did you mean 'T_r'"):
        dj.define_study({}, SPEEDS, plot_vars=["T_rr"])
    with pytest.raises(StudyFileError, match=r"\[plot\] vars"):
        parse_study({"plot": {"vars": ["nonsense"]}}, "x.toml")


# -- no traceback for bad input or bad files; bugs keep theirs -------------------------------
def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("dualrotor: error:") and len(err.splitlines()) == 1, err
    return err


def test_bad_files_give_one_line(tmp_path, capsys):
    text = tmp_path / "notes.txt"
    text.write_text("not a result")
    for path in (text, tmp_path / "missing.h5"):
        assert main(["info", str(path)]) == 2
        _one_line(capsys)
    study = tmp_path / "s.toml"
    study.write_bytes(b"\xff\xfe\x00binary")
    assert main(["run", str(study), "-o", str(tmp_path / "x.h5")]) == 2
    assert "not a text file" in _one_line(capsys)


def test_debug_shows_the_traceback_of_a_refusal(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[grid]\ndelta0 = ["5 um", true]\n')
    assert main(["run", str(bad), "-o", str(tmp_path / "x.h5")]) == 2
    assert "[grid] delta0" in _one_line(capsys)
    assert main(["run", str(bad), "-o", str(tmp_path / "x.h5"), "--debug"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and err.strip().splitlines()[-1].startswith("dualrotor: error:")
    assert main(["--debug", "info", str(bad)]) == 2 and "Traceback" in capsys.readouterr().err


@pytest.mark.parametrize("bug", [TypeError("unsupported operand"), KeyError("speed"),
                                 "numpy"], ids=["TypeError", "KeyError", "ValueError-from-numpy"])
def test_an_internal_error_keeps_its_traceback_and_says_how_to_report_it(bug, monkeypatch, tmp_path, capsys):
    def broken(path):
        if bug == "numpy":
            np.zeros(2).reshape(3)  # a ValueError raised inside NumPy: a bug, not a refusal
        raise bug

    monkeypatch.setattr(cli_main, "load", broken)
    assert main(["info", str(tmp_path / "x.h5")]) == 70
    err = capsys.readouterr().err
    assert "Traceback" in err and "internal error" in err and "report it" in err


# -- the study-file parser: every type in every key ------------------------------------------
BASE = {
    "study": {"name": "h", "mode": "product", "chunk_size": 2, "thermal_method": "direct", "description": "d"},
    "grid": {"e1": ["3 um", "4 um"]},
    "speeds": {"start": "400 rad/s", "stop": "500 rad/s", "step": "50 rad/s"},
    "params": {"lam": 1.2},
    "solver": {"settle_time": "0.1 s", "record_revolutions": 5},
    "plot": {"vars": ["T_r"]},
}
KEYS = (
    [("study", k) for k in ("name", "mode", "description", "chunk_size", "thermal_method", "allow_out_of_bounds")]
    + [("grid", k) for k in ("e1", "delta0", "Nb", "lam", "nu", "T_inf", "Kb")]
    + [("speeds", k) for k in ("start", "stop", "step", "values")]
    + [("params", k) for k in ("lam", "delta0", "Nb", "Kb", "nu", "T_inf", "e2", "g", "allow_any_lam", "allow_out_of_bounds")]
    + [("solver", k) for k in ("steps_per_period", "max_dt", "settle_time", "record_revolutions", "amplitude_bound")]
    + [("plot", "vars"), ("study", "nmae"), ("solver", "dt"), ("grid", "delta"), ("bogus", "x")]
)
BOOLEAN_KEYS = {("study", "allow_out_of_bounds"), ("params", "allow_any_lam"), ("params", "allow_out_of_bounds")}
INTEGER_KEYS = {("study", "chunk_size"), ("solver", "steps_per_period"), ("solver", "record_revolutions")}
STRING_KEYS = {("study", "name"), ("study", "description"), ("study", "mode"), ("study", "thermal_method")}
LIST_SECTIONS = {"grid"}
LIST_KEYS = {("speeds", "values"), ("plot", "vars")}

UNIT_TEXTS = ["5 um", "3 um", "100 Hz", "6000 rpm", "650 rad/s", "1/s", "3 kg", "0.2 s", "1 mm", "5 cSt", "30 degC",
              "true", "false", "", " ", "1e400 m", "nan m", "-3 um", "1e8 N/m^(10/9)", "24", "T_r", "product", "zip",
              "one-at-a-time", "gauss_seidel", "../x", "a\nb", "µm"]
SCALARS = st.one_of(
    st.booleans(), st.integers(-(10**20), 10**20), st.integers(0, 100), st.floats(allow_nan=True, allow_infinity=True),
    st.floats(1e-7, 2e3), st.sampled_from(UNIT_TEXTS), st.text(max_size=12), st.dates(), st.datetimes(), st.times(),
)
PLAUSIBLE = st.lists(st.sampled_from(["3 um", "5 um", 2e-6, 4e-6, 16, 24, 1.1, 1.25, "8 cSt", "T_r", 500.0]),
                     min_size=1, max_size=3, unique=True)  # lists a grid, [speeds] or [plot] may take
VALUES = st.one_of(SCALARS, PLAUSIBLE, st.lists(SCALARS, max_size=4), st.dictionaries(st.text(max_size=3), SCALARS, max_size=2))


def _check_not_coerced(study, section, key, value) -> None:
    """An accepted value was of a type the key takes, and is what the study holds."""
    is_bool = isinstance(value, bool)
    if isinstance(value, (datetime.date, datetime.time, dict)):
        pytest.fail(f"[{section}] {key} = {value!r} accepted")
    if (section, key) in BOOLEAN_KEYS:
        assert is_bool, f"[{section}] {key}: {value!r} taken as a boolean"
        return
    assert not is_bool, f"[{section}] {key}: a boolean taken as a value"
    if isinstance(value, list):
        assert section in LIST_SECTIONS or (section, key) in LIST_KEYS, f"[{section}] {key}: a list accepted"
        assert not any(isinstance(v, (bool, datetime.date, datetime.time, dict, list)) for v in value)
    elif section in LIST_SECTIONS or (section, key) in LIST_KEYS:
        pytest.fail(f"[{section}] {key} = {value!r}: a scalar accepted for a list")
    if (section, key) in INTEGER_KEYS:
        assert type(value) is int
        held = study.chunk_size if key == "chunk_size" else getattr(study.config, key)
        assert held == value
    if (section, key) in STRING_KEYS:
        assert isinstance(value, str)
        held = getattr(study, key)
        assert held == (THERMAL_METHODS[value] if key == "thermal_method" else value)
    if section == "params" and isinstance(value, (int, float)):
        assert float(study.base.get(key)) == float(value)
    if section == "grid" and isinstance(value, list):
        given = [v for v in value if isinstance(v, (int, float))]
        held = [v for v in study.grid[dj.resolve_name(key).name]]
        assert all(float(g) in held for g in given)
    if section == "solver" and isinstance(value, (int, float)) and (section, key) not in INTEGER_KEYS:
        assert getattr(study.config, key) == float(value)
    if (section, key) == ("plot", "vars"):
        assert all(v in PLOTTABLE for v in value)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutations=st.lists(st.tuples(st.sampled_from(KEYS), VALUES), min_size=1, max_size=3))
def test_the_study_file_parser_gives_a_study_or_one_clear_error(mutations):
    """Random TOML values of every type in every key: a valid study that holds what
    was written, or one StudyFileError line naming the file and the section; never a
    traceback, never a value silently coerced into another type."""
    raw = {sec: dict(v) for sec, v in BASE.items()}
    for (section, key), value in mutations:
        raw.setdefault(section, {})[key] = value
    try:
        study = parse_study(raw, "h.toml")
    except StudyFileError as exc:
        msg = str(exc)
        assert "\n" not in msg and msg.startswith("h.toml: [")
        assert any(f"[{section}]" in msg for (section, _), _ in mutations)
        return
    for (section, key), value in {k: v for k, v in mutations}.items():
        _check_not_coerced(study, section, key, value)


# -- hostile but realistic input: one line each, before anything runs ------------------------
def _refused(capsys, *args) -> str:
    """Run the command line in this process; it must refuse in one line (exit 2)."""
    assert main(list(args)) == 2
    return _one_line(capsys)


def _study_file(tmp_path, text: str, name: str = "s.toml") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("twice", [{"delta0": 5e-6, "delta_0": 6e-6}, {"delta0": 5e-6, "δ0": 6e-6},
                                   {"lam": 1.2, "lambda": 1.25}], ids=["symbol", "greek", "alias"])
def test_a_parameter_given_twice_is_refused_in_python_and_in_study_files(twice, tmp_path, capsys):
    with pytest.raises(dj.InputError, match="both name the parameter"):
        dj.default_params(**twice)
    lines = "".join(f'"{k}" = {v}\n' for k, v in twice.items())
    assert "both name the parameter" in _refused(capsys, "run", _study_file(tmp_path, f"[params]\n{lines}"), "-o",
                                                  str(tmp_path / "x.h5"))
    first = next(iter(twice))  # fixed in [params] and varied in [grid]: which one is meant?
    both = f"[params]\n{first} = {twice[first]}\n[grid]\n{first} = [{twice[first]}, {2 * twice[first]}]\n"
    assert "also varied in [grid]" in _refused(capsys, "run", _study_file(tmp_path, both), "-o", str(tmp_path / "x.h5"))
    assert not (tmp_path / "x.h5").exists()


def test_an_empty_study_file_is_refused_not_run_as_the_default_study(tmp_path, capsys):
    for text in ("", "# only a comment\n"):
        assert "empty study file" in _refused(capsys, "run", _study_file(tmp_path, text), "-o", str(tmp_path / "x.h5"))


@pytest.mark.parametrize("text", ["[params]\nNb = 24.0\n", "[grid]\nNb = [16.0, 24.0]\n"], ids=["params", "grid"])
def test_a_count_in_a_study_file_is_an_integer(text, tmp_path, capsys):
    assert "whole number" in _refused(capsys, "run", _study_file(tmp_path, text), "-o", str(tmp_path / "x.h5"))


def test_a_zip_axis_may_repeat_a_value_but_a_point_is_listed_once():
    """Zip points pair the lists: delta0 = [5, 5] with e1 = [3, 4] are two points;
    only a repeated pair is ambiguous (two equal points). A product axis lists
    distinct values (two would label the same grid line)."""
    study = dj.define_study({"delta0": ["5 um", "5 um"], "e1": ["3 um", "4 um"]}, SPEEDS, mode="zip")
    assert plan_study(study).n_members == 2
    with pytest.raises(dj.InputError, match="zip points 0 and 1 are the same point"):
        dj.define_study({"delta0": ["5 um", "5 um"], "e1": ["3 um", "3 um"]}, SPEEDS, mode="zip")
    with pytest.raises(StudyFileError, match="duplicate value 5e-06 m"):
        parse_study({"grid": {"delta0": ["5 um", "5 um"]}}, "x.toml")


def test_speeds_have_physical_bounds_and_the_opt_out():
    for speeds in ([600.0, 2e4], [0.5, 600.0]):
        with pytest.raises(dj.InputError, match=r"outside the physical bounds 1 to 10000 rad/s .*allow_out_of_bounds"):
            check_speeds(speeds)
        with pytest.raises(dj.InputError, match="physical bounds"):
            dj.define_study({}, speeds)
    np.testing.assert_array_equal(check_speeds([600.0, 2e4], allow_out_of_bounds=True), [600.0, 2e4])
    assert dj.define_study({}, [600.0, 2e4], allow_out_of_bounds=True).speeds[-1] == 2e4
    opted = parse_study({"study": {"allow_out_of_bounds": True}, "speeds": {"values": [600, 20000]}}, "x.toml")
    assert opted.speeds[-1] == 2e4


@pytest.mark.parametrize("speeds, match", [
    ("700:600:10", "below START"), ("nan:700:10", "finite"), ("600:1e308:1", "1e\\+308 speeds"),
    ("600:610:100", "larger than the range"), ("600:700:0", "must be > 0"), ("20000:20100:10", "physical bounds")])
def test_bad_speed_ranges_get_one_clear_line(speeds, match, tmp_path, capsys):
    err = _refused(capsys, "run", "--speeds", speeds, "-o", str(tmp_path / "x.h5"))
    assert re.search(match, err) and "got shape" not in err, err
    assert not list(tmp_path.iterdir())


def _sweep_file(path) -> str:
    """A result file shaped as a sweep over 600-700 rad/s by 10 (no engine run)."""
    speeds = np.arange(600.0, 701.0, 10.0)
    ds = xr.Dataset({"dynamic_load": (("direction", "speed"), np.full((2, speeds.size), 50.0), {"units": "N"})},
                    coords={"direction": ["up", "down"], "speed": ("speed", speeds, {"units": "rad/s"})})
    return str(dj.save(ds, path))


@pytest.mark.parametrize("resolution, match", [("1e-9", "fine speeds"), ("1e-6", "fine speeds"),
                                               ("100", "not finer than the grid"), ("1e308", "not finer than the grid")])
def test_a_refinement_resolution_is_checked_against_the_grid_before_anything_runs(resolution, match, tmp_path, capsys,
                                                                                    compiled_programs):
    study = _study_file(tmp_path, '[speeds]\nstart = 600\nstop = 700\nstep = 10\n')
    assert match in _refused(capsys, "run", study, "--refine-jumps", resolution, "-o", str(tmp_path / "x.h5"))
    assert not (tmp_path / "x.h5").exists() and not (tmp_path / "x.h5.partial").exists()  # the study did not run
    assert match in _refused(capsys, "info", _sweep_file(tmp_path / "r.h5"), "--refine-jumps", resolution)
    in_file = _study_file(tmp_path, f'[speeds]\nstart = 600\nstop = 700\nstep = 10\n[jumps]\nresolution = {resolution}\n')
    assert match in _refused(capsys, "run", in_file, "-o", str(tmp_path / "x.h5"))
    assert not len(compiled_programs)  # refused before anything compiled


def test_the_recorded_window_of_a_point_is_checked_against_memory(capsys, compiled_programs):
    err = _refused(capsys, "point", "--speed", "675", "--revolutions", "100000000")
    assert "GB of memory" in err and "fewer revolutions" in err
    assert not len(compiled_programs)  # refused before anything compiled


@pytest.mark.parametrize("option", [{"overwrite": "false"}, {"overwrite": "no"}, {"resume": "no"}, {"resume": 1},
                                    {"threads": True}, {"threads": 1.5}, {"threads": "2"}, {"threads": 0}])
def test_run_study_options_are_booleans_and_whole_numbers(option, tmp_path):
    old = tmp_path / "old.h5"
    old.write_bytes(b"another result")
    with pytest.raises(dj.InputError, match=rf"{next(iter(option))} = "):
        dj.run_study({}, SPEEDS, output=old, **option)
    assert old.read_bytes() == b"another result"


@pytest.mark.parametrize("address", ["not a url", "localhost", "tcp://", "tcp://host:notaport"])
def test_a_bad_scheduler_address_is_one_line(address, tmp_path, capsys):
    assert "--scheduler" in _refused(capsys, "run", "--scheduler", address, "-o", str(tmp_path / "x.h5"))


def test_messages_print_plain_numbers_and_units():
    messages = []
    for call in (lambda: dj.default_params(f_v=100.0), lambda: dj.default_params(Pr_air=np.float64(50.0)),
                 lambda: check_speeds([np.float64(700.0), np.float64(600.0)]), lambda: check_speeds([700.0, -1.0])):
        with pytest.raises(dj.InputError) as info:
            call()
        messages.append(str(info.value))
    assert not any("np." in m or "float64" in m for m in messages), messages
    assert "= 100:" in messages[0] and " 1 (" not in messages[0]  # a dimensionless value carries no unit "1"


def test_an_empty_home_never_puts_the_cache_at_the_root(monkeypatch):
    from dualrotor_jax._engine.cache import default_cache_dir

    for home in ("", "/", "relative/dir"):
        monkeypatch.setenv("HOME", home)
        monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
        path = default_cache_dir()
        assert path.is_absolute() and path.parts[1] != ".cache" and "relative" not in str(path), path
    monkeypatch.setenv("XDG_CACHE_HOME", "")
    assert default_cache_dir().is_absolute()
