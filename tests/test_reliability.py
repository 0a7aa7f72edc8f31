"""Long studies survive failures, interruptions and bad input, and lose nothing."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dualrotor_jax as dj
from dualrotor_jax._results.checkpoint import partial_path, read_partial
from dualrotor_jax._params.spec import RULES

SPEEDS = np.array([400.0, 450.0, 500.0])
CHEAP = dj.SweepConfig(settle_time=0.1, record_revolutions=5)
VARS = ("dynamic_load", "amplitude_lp", "amplitude_hp", "mean_force_x", "stressed_rollers")


def test_a_diverging_member_is_flagged_and_the_others_untouched():
    good = dj.default_params()
    others = [good.replace(e1=4e-6), good.replace(delta0=8e-6)]
    absurd = good.replace(e1=0.05, allow_out_of_bounds=True)  # a 5 cm unbalance: the rotor leaves every bound
    spare = good.replace(e2=3e-6, allow_out_of_bounds=True)  # the same static opt-out: one compiled program
    bad_run = dj.sweep([others[0], absurd, others[1]], SPEEDS, config=CHEAP, thermal=False)
    ref_run = dj.sweep([others[0], spare, others[1]], SPEEDS, config=CHEAP, thermal=False)
    status = bad_run.status.isel(member=1)
    up = status.sel(direction="up").values
    first = int(np.argmax(up != 0))
    assert up[first] & (dj.Status.AMPLITUDE_BOUND | dj.Status.NONFINITE)
    assert np.all(up[first:] != 0) and np.all(status.sel(direction="down").values != 0)  # later speeds too
    for i in (0, 2):
        assert np.all(bad_run.status.isel(member=i).values == 0)
        for var in VARS:
            assert bad_run[var].isel(member=i).values.tobytes() == ref_run[var].isel(member=i).values.tobytes(), var


def test_determinism_bitwise():
    a = dj.run_study({"e1": [3e-6, 4e-6]}, SPEEDS, config=CHEAP)
    b = dj.run_study({"e1": [3e-6, 4e-6]}, SPEEDS, config=CHEAP)
    for name in a.data_vars:
        assert a[name].values.tobytes() == b[name].values.tobytes(), name
    stamps = {"created_utc"}
    assert {k: v for k, v in a.attrs.items() if k not in stamps} == {k: v for k, v in b.attrs.items() if k not in stamps}


def test_grid_too_large_for_memory_is_refused_with_estimate(compiled_programs):
    grid = {"e1": list(np.linspace(1e-6, 9e-6, 400)), "e2": list(np.linspace(1e-6, 9e-6, 400)),
            "nu": list(np.linspace(2e-6, 9e-6, 300))}
    with pytest.raises(ValueError, match=r"about [0-9.]+ GB"):
        dj.run_study(grid, np.arange(400.0, 1401.0, 10.0))
    assert not len(compiled_programs)


STUDY = """
[study]
name = "resumable"
chunk_size = 1
[grid]
e1 = ["3 um", "4 um", "5 um"]
[speeds]
values = [400, 450, 500]
[solver]
settle_time = "0.1 s"
record_revolutions = 5
"""


def _cli(*args):
    return [sys.executable, "-m", "dualrotor_jax", *args]


def _kill_when(proc, path, completed, timeout=300):
    """SIGKILL ``proc`` once the checkpoint at ``path`` holds ``completed`` chunks
    (0: as soon as the process runs, before any chunk)."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        if proc.poll() is not None:
            return False
        if completed == 0 and time.time() - t0 > 2:
            break
        if path.exists() and len(read_partial(path)["chunks"]) >= completed:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    return True


@pytest.mark.slow
def test_kill_and_resume_gives_the_uninterrupted_result(tmp_path):
    study = tmp_path / "resumable.toml"
    study.write_text(STUDY)
    out = tmp_path / "out.h5"
    side = partial_path(out)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    seen = []
    for kill_after in (0, 1, 2):
        args = ["run", str(study), "-o", str(out), "--no-progress", "--resume"]  # resume or start
        proc = subprocess.Popen(_cli(*args), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        assert _kill_when(proc, side, kill_after), proc.stderr.read().decode()
        assert not out.exists()  # the output path only ever holds a complete result
        if side.exists():  # readable at every kill point
            seen.append(len(read_partial(side)["chunks"]))
    assert seen and seen == sorted(seen)
    done = subprocess.run(_cli("run", str(study), "-o", str(out), "--no-progress", "--resume"), env=env,
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    resumed = dj.load(out)
    fresh = dj.read_study(study).run(progress=False)
    for name in fresh.data_vars:
        assert resumed[name].values.tobytes() == fresh[name].values.tobytes(), name

    # a changed study is refused, and so is an overwrite without --force
    study.write_text(STUDY.replace('"5 um"', '"6 um"'))
    again = subprocess.run(_cli("run", str(study), "-o", str(out), "--resume"), env=env, capture_output=True, text=True)
    assert again.returncode == 2 and "another study's result" in again.stderr
    again = subprocess.run(_cli("run", str(study), "-o", str(out)), env=env, capture_output=True, text=True)
    assert again.returncode == 2 and "--force" in again.stderr


def test_resume_of_a_different_study_is_refused(tmp_path):
    from dualrotor_jax._results.checkpoint import Checkpoint, CheckpointError

    path = tmp_path / "p.h5.partial"
    Checkpoint(path, "aaaa", 3, definition={}).start().write(0, {"x": np.zeros(2)})
    with pytest.raises(CheckpointError, match="different study"):
        Checkpoint(path, "bbbb", 3, definition={}).resume()
    with pytest.raises(ValueError, match="interrupted run"):
        dj.load(path)


# -- property-based tests of the validators -------------------------------------
TABLE = {m.name: m for m in dj.parameter_metadata()}
RULED = sorted(n for n, m in TABLE.items() if m.rule != "finite")


def _violates(rule, value):
    pred, _ = RULES[rule]
    return not (np.isfinite(value) and bool(pred(np.asarray(value))))


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(RULED), value=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10)))
def test_validators_accept_valid_and_refuse_invalid(name, value):
    meta = TABLE[name]
    invalid = _violates(meta.rule, value) or (name == "Nb" and float(value) != round(float(value)) if np.isfinite(value) else True)
    try:
        p = dj.default_params(**{name: value})
    except ValueError as exc:
        assert invalid or name in str(exc) or "r_o" in str(exc) or "d_L" in str(exc) or "d_H" in str(exc)
        return
    assert not _violates(meta.rule, value)
    assert np.isfinite(float(p.get(name)))
