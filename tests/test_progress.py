"""Progress that tells the truth, and logging: the compile as its own phase, then the
speeds as the segments of the speed scan finish (no host callback, so with the
compilation cache on too); in a notebook a bar, off a terminal a start line with the
estimate and lines at least every ``LINE_INTERVAL_S``; off by default; the same
numbers with and without it, and the segments bitwise one scan; the log says what
ran and where the file went, and stays silent unless asked."""

import io
import logging
import re
import sys

import jax
import numpy as np
import pytest
import xarray as xr

import dualrotor_jax as dj
from dualrotor_jax._cli.main import main
from dualrotor_jax._engine.batched import integrate_batch
from dualrotor_jax._engine.programs import compiler_options
from dualrotor_jax._engine.schedule import WINDOWS, make_schedule
from dualrotor_jax._engine.speed_scan import member_sweep, speed_outputs
from dualrotor_jax._engine.orders import tracked_orders
from dualrotor_jax._params.batch import as_batch
from dualrotor_jax import _progress as study_progress

SPEEDS = [400.0, 450.0, 500.0]
CHEAP = dj.SweepConfig(settle_time=0.1, record_revolutions=5)
GRID = {"e1": ["3 um", "4 um"]}  # two members: one chunk


class NotebookStream(io.StringIO):
    """What a Jupyter kernel gives as stderr: a stream that is no terminal."""

    def isatty(self):
        return False


def _captured(run, monkeypatch, *, notebook: bool):
    monkeypatch.setattr(study_progress, "in_notebook", lambda: notebook)
    monkeypatch.setattr(study_progress, "BAR_INTERVAL_S", 0.0)  # every report drawn
    stream = NotebookStream()
    monkeypatch.setattr(sys, "stderr", stream)
    return run(), stream.getvalue()


@pytest.fixture
def notebook(monkeypatch):
    return lambda run: _captured(run, monkeypatch, notebook=True)


@pytest.fixture
def shown(notebook, compiled_programs):
    """The study's bar in a notebook, in a fresh registry: its programs are built (the
    compile phase shows) whatever the worker ran before."""
    return notebook(lambda: dj.run_study(GRID, SPEEDS, config=CHEAP, progress=True))


def _counts(text: str, desc: str, total: int) -> list[int]:
    frames = text.replace("\n", "\r").split("\r")
    return [int(f.split(f"/{total}")[0].split()[-1]) for f in frames if f.startswith(f"{desc}:") and f"/{total}" in f]


def test_a_notebook_shows_compile_then_the_speeds(shown):
    _, text = shown
    frames = text.replace("\n", "\r").split("\r")
    compile_done = [i for i, f in enumerate(frames) if f.startswith("compile: done in")]
    speeds = [i for i, f in enumerate(frames) if f.startswith("dynamics:")]
    assert len(compile_done) == 1 and speeds, text  # one line for the compiles, its own phase first
    assert min(speeds) > compile_done[0]
    assert "6/6" in frames[speeds[-1]] and "100%" in frames[speeds[-1]]  # 3 speeds x (up, down)
    counts = _counts(text, "dynamics", 6)
    assert len(set(counts)) > 2 and counts == sorted(counts), counts  # it moves: segment by segment
    assert "IProgress" not in text


def test_chunks_side_by_side_count_every_speed_of_each_chunk_once(shown, notebook):
    """Two one-member chunks run side by side (one round on two threads): the bar
    counts both chunks' speeds, 12 of 12, never beyond, and the result is that of
    the one-chunk study."""
    result, text = notebook(lambda: dj.run_study(GRID, SPEEDS, config=CHEAP, progress=True, chunk_size=1, threads=2))
    counts = _counts(text, "dynamics", 12)
    assert counts and counts[-1] == 12 and counts == sorted(counts) and max(counts) == 12
    xr.testing.assert_equal(result, shown[0])


def test_off_a_terminal_a_start_line_then_lines(monkeypatch, tmp_path, compiled_programs):
    """A log file or batch job: the start line states the estimate, then lines come
    (here every report: the interval is 0) with the speed steps done and the ETA, and
    one at the end; with the compilation cache on."""
    monkeypatch.delenv("DUALROTOR_NO_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr(study_progress, "LINE_INTERVAL_S", 0.0)
    result, text = _captured(lambda: dj.sweep(dj.default_params(), SPEEDS, config=CHEAP, thermal=False, progress=True),
                             monkeypatch, notebook=False)
    lines = text.splitlines()
    assert "\r" not in text and re.match(r"sweep: 1 chunk\(s\) of 1 members x 6 speed steps, estimated \d+", lines[0])
    assert any(line.startswith("compile: done in") for line in lines)
    done = [int(m.group(1)) for m in map(re.compile(r"sweep: (\d+)/6 speed steps \(.*ETA").match, lines) if m]
    assert len(set(done)) > 2 and done == sorted(done) and done[-1] == 6, text  # the segments' steps
    assert re.match(r"sweep: 6/6 speed steps, done in \d+ s", lines[-1])
    xr.testing.assert_equal(result, dj.sweep(dj.default_params(), SPEEDS, config=CHEAP, thermal=False))


def test_progress_changes_no_number(shown):
    with_bars, _ = shown
    xr.testing.assert_equal(with_bars, dj.run_study(GRID, SPEEDS, config=CHEAP))


def test_segments_are_bitwise_one_scan():
    """The speed scan in segments (the last one padded) gives bitwise the outputs of
    one ``lax.scan`` over all speeds there and back
    (:func:`member_sweep`, vmapped, with the engine's compiler options)."""
    batch, _ = as_batch([dj.default_params(), dj.default_params(e1="4 um", Nb=20)])
    speeds = np.asarray(SPEEDS)
    sched = make_schedule(batch, speeds, CHEAP)
    args = (sched["speeds"],) + tuple(np.asarray(sched[k], np.float64) for k in WINDOWS)
    orders = tracked_orders(CHEAP.orders)
    with jax.enable_x64(True):
        one = jax.jit(jax.vmap(lambda p, s: member_sweep(p, s, 24, CHEAP.amplitude_bound, orders),
                               in_axes=(0, (None, 1, 1, 1, 1))), compiler_options=compiler_options())
        ref = dict(zip(speed_outputs(orders), jax.device_get(one(batch, args))))
        # 6 speed steps in blocks of 4: two blocks, the last padded with steps that
        # take no RK4 step
        out = integrate_batch(batch, sched, CHEAP, n_max=24, speeds_per_segment=4)
        for k, v in ref.items():
            assert np.array_equal(out[k], v, equal_nan=v.dtype.kind == "f"), k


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


def _run_lines(text: str, desc: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith(f"{desc}:")]


def _steps_shown(lines: list[str], desc: str, total: int) -> list[int]:
    pattern = re.compile(rf"{desc}: (\d+)/{total} speed steps \(")
    return [int(m.group(1)) for m in map(pattern.match, lines) if m]


def test_basin_stability_shows_the_sweep_then_the_samples(monkeypatch):
    """Off a terminal: the reference sweep's lines, then the samples' (their blocks on
    two threads): a start line with the estimate, the count, a done line; the numbers
    are those of the run without progress."""
    monkeypatch.setattr(study_progress, "LINE_INTERVAL_S", 0.0)
    run = lambda progress: dj.basin_stability(dj.default_params(), SPEEDS, samples=4, config=CHEAP,  # noqa: E731
                                              threads=2, progress=progress)
    result, text = _captured(lambda: run(True), monkeypatch, notebook=False)
    assert re.search(r"^sweep: 6/6 speed steps, done in \d+ s", text, re.M), text
    lines = _run_lines(text, "basin samples")
    assert re.match(r"basin samples: 2 chunk\(s\) of 12 members x 1 speed steps, estimated \d+", lines[0]), text
    assert re.match(r"basin samples: 2/2 speed steps, done in \d+ s", lines[-1]), text
    assert text.index("sweep: 6/6") < text.index("basin samples: 2 chunk")
    xr.testing.assert_equal(result, run(False))


def test_operating_point_counts_its_path_and_windows(monkeypatch):
    """``analyze_point`` on both branches at the middle of three speeds: the path
    visits 4 speeds (up to the top and back, its last visit replaced by the window),
    then 2 recorded windows: 6 steps, counted up segment by segment."""
    monkeypatch.setattr(study_progress, "LINE_INTERVAL_S", 0.0)
    run = lambda progress: dj.analyze_point(dj.default_params(), 450.0, speeds=SPEEDS, branch="both",  # noqa: E731
                                            revolutions=15, config=CHEAP, progress=progress)
    result, text = _captured(lambda: run(True), monkeypatch, notebook=False)
    lines = _run_lines(text, "operating point")
    assert re.match(r"operating point: 1 chunk\(s\) of 1 members x 6 speed steps, estimated \d+", lines[0]), text
    done = _steps_shown(lines, "operating point", 6)
    assert len(set(done)) > 2 and done == sorted(done) and done[-1] == 6, text
    assert re.match(r"operating point: 6/6 speed steps, done in \d+ s", lines[-1]), text
    xr.testing.assert_equal(result, run(False))
