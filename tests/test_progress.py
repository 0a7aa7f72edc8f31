"""Progress that tells the truth, and logging: the compile as its own phase, then every
speed of a one-chunk study, in a non-terminal stream such as a notebook's; off by
default; the same numbers with and without it; the log says what ran and where the
file went, and stays silent unless asked."""

import io
import logging
import sys

import jax
import numpy as np
import pytest
import xarray as xr

import dualrotor_jax as dj
from dualrotor_jax._cli.main import main
from dualrotor_jax._engine import progress as engine_progress
from dualrotor_jax._engine.speed_scan import member_sweep
from dualrotor_jax._engine.schedule import make_schedule
from dualrotor_jax._params.batch import as_batch

SPEEDS = [400.0, 450.0, 500.0]
CHEAP = dj.SweepConfig(settle_time=0.1, record_revolutions=5)
GRID = {"e1": ["3 um", "4 um"]}  # two members: one chunk


class NotebookStream(io.StringIO):
    """What a Jupyter kernel gives as stderr: a stream that is no terminal."""

    def isatty(self):
        return False


@pytest.fixture(scope="module")
def shown():
    stream = NotebookStream()
    real, sys.stderr = sys.stderr, stream
    try:
        result = dj.run_study(GRID, SPEEDS, config=CHEAP, progress=True)
    finally:
        sys.stderr = real
    return result, stream.getvalue()


def test_a_one_chunk_study_shows_compile_then_every_speed(shown):
    _, text = shown
    frames = text.replace("\n", "\r").split("\r")
    compile_done = [i for i, f in enumerate(frames) if f.startswith("compile: done in")]
    speeds = [f for f in frames if f.startswith("dynamics:")]
    assert compile_done and speeds, text
    assert min(i for i, f in enumerate(frames) if f.startswith("dynamics:")) > compile_done[0]  # its own phase first
    assert "6/6" in speeds[-1] and "100%" in speeds[-1]  # 3 speeds x (up, down)
    assert "IProgress" not in text


def test_chunks_side_by_side_count_every_speed_of_each_chunk_once(shown):
    """Two one-member chunks run side by side (one round on two threads): the bar
    counts both chunks' speeds, 12 of 12, never beyond, and the result is that of
    the one-chunk study."""
    stream = NotebookStream()
    real, sys.stderr = sys.stderr, stream
    try:
        result = dj.run_study(GRID, SPEEDS, config=CHEAP, progress=True, chunk_size=1, threads=2)
    finally:
        sys.stderr = real
    frames = stream.getvalue().replace("\n", "\r").split("\r")
    counts = [int(f.split("/12")[0].split()[-1]) for f in frames if f.startswith("dynamics:") and "/12" in f]
    assert counts and counts[-1] == 12 and "100%" in [f for f in frames if f.startswith("dynamics:")][-1]
    assert counts == sorted(counts) and max(counts) == 12
    xr.testing.assert_equal(result, shown[0])


def test_progress_changes_no_number(shown):
    with_bars, _ = shown
    xr.testing.assert_equal(with_bars, dj.run_study(GRID, SPEEDS, config=CHEAP))


def test_off_by_default_and_absent_from_the_program_then():
    """Without a reporter the traced program holds no callback: the program that
    always ran, at no cost."""
    batch, _ = as_batch(dj.default_params())
    sched = make_schedule(batch, np.asarray(SPEEDS), CHEAP)
    args = (np.asarray(sched["speeds"]),) + tuple(  # the one member's own windows
        np.asarray(sched[k], np.float64)[:, 0] for k in ("n_settle", "dt_settle", "n_record", "dt_record"))
    params = jax.tree.map(lambda x: x[0], batch)

    def jaxpr(reports):
        with jax.enable_x64(True), engine_progress.tracing_reports(reports):
            return str(jax.make_jaxpr(lambda p, s: member_sweep(p, s, 24, 1e-3))(params, args))

    # the scan body over speeds gains the debug callback only when asked
    assert "debug_callback" not in jaxpr(False) and "debug_callback" in jaxpr(True)
    assert not engine_progress.reports_wanted()


def test_logging_says_what_ran_and_where_the_file_went(tmp_path, caplog, capsys):
    with caplog.at_level(logging.INFO, logger="dualrotor_jax"):
        dj.run_study(GRID, SPEEDS, config=CHEAP, output=tmp_path / "s.h5")
    messages = [r.getMessage() for r in caplog.records if r.name.startswith("dualrotor_jax")]
    assert any("1 chunk(s) of 2 members x 6 speed steps" in m for m in messages), messages
    assert any(m.startswith(f"wrote {tmp_path / 's.h5'}") for m in messages), messages
    assert capsys.readouterr().err == ""  # no bars unless asked, no log handler of ours


def test_cli_quiet_and_verbose(tmp_path, capsys):
    study = tmp_path / "tiny.toml"
    study.write_text('[grid]\ne1 = ["3 um", "4 um"]\n[speeds]\nvalues = [400, 450, 500]\n'
                     '[solver]\nsettle_time = "0.1 s"\nrecord_revolutions = 5\n')
    assert main(["run", str(study), "-o", str(tmp_path / "q.h5"), "--quiet"]) == 0
    out = capsys.readouterr()
    assert out.out.strip() == f"wrote {tmp_path / 'q.h5'}" and out.err == ""
    assert main(["run", str(study), "-o", str(tmp_path / "v.h5"), "-v"]) == 0
    err = capsys.readouterr().err
    assert "dualrotor: dynamics: 1 chunk(s) of 2 members" in err and f"dualrotor: wrote {tmp_path / 'v.h5'}" in err
    assert not logging.getLogger("dualrotor_jax").handlers[1:]  # the CLI's handler is gone again
