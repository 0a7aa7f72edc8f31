"""Saved traces (``_engine/traces.py``): with the compilation cache on, the sweep's
programs are exported once per shape and a later compile loads them instead of
tracing. The program run is then the exported one: its results must be bitwise those
of the direct path, whether the trace was written or read; a trace that cannot be
read is traced again; another shape, or another code, is another trace."""

import numpy as np
import pytest

import dualrotor_jax as dj
from dualrotor_jax._engine import branches, programs, traces
from dualrotor_jax._engine.cache import compilation_cache

SPEEDS = np.array([600.0, 640.0])
CONFIG = dj.SweepConfig(settle_time=0.002, record_revolutions=2)


@pytest.fixture(autouse=True)
def _cache_allowed(monkeypatch, tmp_path):
    monkeypatch.delenv("DUALROTOR_NO_CACHE", raising=False)  # the suite's opt-out (conftest.py)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "home"))


def _fresh_process(monkeypatch) -> programs.ProgramRegistry:
    """As a new process would start: no compiled program held in memory (a fresh
    registry, returned: its ``stats`` say what it compiled and how)."""
    registry = programs.ProgramRegistry()
    monkeypatch.setattr(programs, "PROGRAMS", registry)
    return registry


def _sweep(speeds=SPEEDS):
    ds = dj.sweep(dj.default_params(), speeds, config=CONFIG, thermal=False)
    return {k: ds[k].values for k in ds.data_vars}


def _assert_bitwise(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f"), k


def test_a_saved_trace_runs_the_same_program(tmp_path, monkeypatch):
    monkeypatch.setenv("DUALROTOR_NO_CACHE", "1")
    direct_programs = _fresh_process(monkeypatch)
    direct = _sweep()  # no cache: compiled directly, nothing saved
    assert direct_programs.stats["traced"] == direct_programs.stats["compiled"] == 2
    monkeypatch.delenv("DUALROTOR_NO_CACHE")
    with compilation_cache(tmp_path) as folder:
        cold_programs = _fresh_process(monkeypatch)
        cold = _sweep()
        assert (cold_programs.stats["exported"], cold_programs.stats["loaded"]) == (2, 0)
        saved = sorted(p.name for p in (folder / traces.TRACES_FOLDER).iterdir())
        assert [n.split("-")[0] for n in saved] == ["start", "sweep"]

        warm_programs = _fresh_process(monkeypatch)
        warm = _sweep()
        assert (warm_programs.stats["exported"], warm_programs.stats["loaded"]) == (0, 2)  # not traced
        assert sorted(p.name for p in (folder / traces.TRACES_FOLDER).iterdir()) == saved
    _assert_bitwise(cold, direct)
    _assert_bitwise(warm, direct)


@pytest.mark.slow  # a failure mode, three more compiles (20 s on 2 cores)
def test_an_unreadable_trace_is_traced_again(tmp_path, monkeypatch):
    with compilation_cache(tmp_path) as folder:
        _fresh_process(monkeypatch)
        first = _sweep()
        for path in (folder / traces.TRACES_FOLDER).iterdir():
            path.write_bytes(path.read_bytes()[:100])  # truncated, as by a full disk
        registry = _fresh_process(monkeypatch)
        again = _sweep()
        assert registry.stats["exported"] == 2
        registry = _fresh_process(monkeypatch)
        _assert_bitwise(_sweep(), first)
        assert registry.stats["loaded"] == 2  # the rewritten traces read back
    _assert_bitwise(again, first)


@pytest.mark.slow  # two more compiled shapes (the keys alone: the test below)
def test_another_shape_or_code_is_another_trace(tmp_path, monkeypatch):
    with compilation_cache(tmp_path) as folder:
        _fresh_process(monkeypatch)
        _sweep()
        _fresh_process(monkeypatch)
        _sweep(np.array([600.0, 640.0, 680.0]))  # three speeds: the sweep's shape changes
        names = [p.name.split("-")[0] for p in (folder / traces.TRACES_FOLDER).iterdir()]
        assert sorted(names) == ["start", "sweep", "sweep"]
        # the package's code is part of the key: a changed source is traced afresh
        key = traces._key("sweep", (), ([np.zeros(2)],), None)
        monkeypatch.setattr(traces, "_code_fingerprint", lambda: "another version of the code")
        assert traces._key("sweep", (), ([np.zeros(2)],), None) != key


@pytest.mark.parametrize("options", [None, {"xla_cpu_prefer_vector_width": 512}])
def test_the_key_tells_options_and_static_arguments_apart(options):
    args = ([np.zeros(3)],)
    key = traces._key("sweep", (24,), args, options)
    assert traces._key("sweep", (25,), args, options) != key
    assert traces._key("sweep", (24,), ([np.zeros(4)],), options) != key
    assert traces._key("sweep", (24,), ([np.zeros(3, np.int32)],), options) != key
    assert traces._key("sweep", (24,), args, {"xla_cpu_prefer_vector_width": 256}) != key
    assert traces._key("sweep", (24,), args, options) == key


def test_continued_branches_through_a_saved_trace(tmp_path, monkeypatch):
    """The refinement's program (``_engine/branches.py``) goes through the same door."""
    from dualrotor_jax._engine.schedule import make_schedule

    batch = dj.stack_params([dj.default_params()] * 2)
    schedule = make_schedule(batch, SPEEDS, CONFIG)
    schedules = {k: np.broadcast_to(np.asarray(v).reshape(len(SPEEDS), -1).T, (2, len(SPEEDS))).copy()
                 for k, v in schedule.items()}
    state = np.stack([_sweep()["end_state"][0, 0]] * 2)  # (branches, 19): run-up's end at 600 rad/s

    def run():
        registry = _fresh_process(monkeypatch)
        return branches.continue_branches(batch, schedules, state, CONFIG), registry.stats

    monkeypatch.setenv("DUALROTOR_NO_CACHE", "1")
    direct, _ = run()
    monkeypatch.delenv("DUALROTOR_NO_CACHE")
    with compilation_cache(tmp_path):
        (cold, cold_stats), (warm, warm_stats) = run(), run()
        assert (cold_stats["exported"], warm_stats["loaded"]) == (1, 1)
    for out in (cold, warm):
        _assert_bitwise(out, direct)
