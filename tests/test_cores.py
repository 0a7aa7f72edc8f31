"""Every core by default, with no way to hang: concurrent executions at the shapes that
deadlocked XLA:CPU (two 512-member shards at once) finish, and give the results of
one thread; the program that runs concurrently holds no custom call (the start
state, whose batched LAPACK solves blocked the intra-op pool, is a program of its own)."""

import os
import pathlib
import subprocess
import sys
import textwrap

import jax
import numpy as np
import pytest

import dualrotor_jax as dj
from dualrotor_jax._engine import batched
from dualrotor_jax._engine.schedule import make_schedule

#: Two concurrent 512-member executions, short windows: the shapes that hung
#: (jaxlib 0.10.2, 2 cores). First a 1024-member batch split over two threads (the
#: default path on a 2-core machine), then two callers sweeping 512 members each at
#: the same time (their start states then compete too).
_CONCURRENT = textwrap.dedent(
    """
    import threading
    import numpy as np
    import dualrotor_jax as dj

    base = dj.default_params()
    rng = np.random.default_rng(0)
    members = [base.replace(e1=3e-6 * rng.uniform(0.8, 1.2), delta0=rng.uniform(8e-6, 12e-6)) for _ in range(1024)]
    config = dj.SweepConfig(settle_time=0.0, record_revolutions=1)
    speeds = [400.0, 450.0]
    whole = dj.sweep(members, speeds, config=config, thermal=False)  # 2 shards of 512, 2 threads
    halves = [None, None]

    def caller(i):
        halves[i] = dj.sweep(members[512 * i : 512 * (i + 1)], speeds, config=config, thermal=False, threads=1)

    callers = [threading.Thread(target=caller, args=(i,)) for i in range(2)]
    for t in callers:
        t.start()
    for t in callers:
        t.join()
    for name in ("dynamic_load", "amplitude_lp", "stressed_rollers", "status", "steps_per_speed"):
        joined = np.concatenate([h[name].values for h in halves])
        assert np.array_equal(whole[name].values, joined), name
    assert np.all(whole.status.values == 0)
    print("finished")
    """
)


def test_concurrent_512_member_executions_finish():
    """The default path (threads = cores; DUALROTOR_THREADS=2 makes the split of a
    2-core machine on any machine) at the shapes that deadlocked, in a subprocess
    under a timeout: it finishes, and a batch split over threads equals its halves
    run by two concurrent callers, bitwise."""
    env = dict(os.environ, DUALROTOR_THREADS="2", PYTHONPATH=str(pathlib.Path(__file__).resolve().parents[1]))
    try:
        run = subprocess.run([sys.executable, "-c", _CONCURRENT], capture_output=True, text=True, timeout=400, env=env)
    except subprocess.TimeoutExpired:  # pragma: no cover - the regression this guards
        pytest.fail("concurrent 512-member executions did not finish within 400 s (XLA:CPU deadlock?)")
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.strip().endswith("finished")


def test_the_concurrent_program_holds_no_custom_call():
    """The speed scan's segment program, which shards run concurrently, has no custom
    call (no LAPACK, no host callback); the start-state program, run one at a time,
    holds the batched linear solves."""
    with jax.enable_x64(True):
        batch = dj.stack_params([dj.default_params()] * 8)
        config = dj.SweepConfig(settle_time=0.0, record_revolutions=1)
        schedule = make_schedule(batch, np.array([400.0, 410.0, 420.0, 430.0, 440.0]), config)
        sched = tuple(np.asarray(schedule[k], np.float64) for k in ("speeds", "n_settle", "dt_settle", "n_record", "dt_record"))
        start, sweep = batched._compiled_programs(batch, sched, 24, float(config.amplitude_bound))
    assert "custom-call" not in sweep.as_text()
    assert "custom-call" in start.as_text()  # the check can see one


def test_threads_default_to_the_cores_of_the_process(monkeypatch):
    monkeypatch.delenv("DUALROTOR_THREADS", raising=False)
    assert batched.default_threads() == len(os.sched_getaffinity(0))
    monkeypatch.setenv("DUALROTOR_THREADS", "3")
    assert batched.default_threads() == 3
    for bad in ("0", "two"):
        monkeypatch.setenv("DUALROTOR_THREADS", bad)
        with pytest.raises(ValueError, match="DUALROTOR_THREADS"):
            batched.default_threads()
