"""A study's chunks on a Dask cluster (two local worker processes, loopback only):
bitwise the local result, surviving a killed worker, refusing mismatched versions."""

import os
import signal

import numpy as np
import pytest

import dualrotor_jax as dj
from dualrotor_jax._study.executor import DaskExecutor

distributed = pytest.importorskip("distributed")

SPEEDS = np.array([400.0, 450.0, 500.0])
CHEAP = dj.SweepConfig(settle_time=0.1, record_revolutions=5)
GRID = {"e1": ["2 um", "3 um", "4 um", "5 um"], "T_inf": [20.0, 30.0]}


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, host="127.0.0.1")
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


@pytest.fixture(scope="module")
def local():
    return dj.run_study(GRID, SPEEDS, config=CHEAP, chunk_size=1)


def _same(a, b):
    for name in a.data_vars:
        assert a[name].values.tobytes() == b[name].values.tobytes(), name


@pytest.mark.slow  # two worker processes compiling: 35 s on 2 cores (the suite's budget)
def test_cluster_equals_local_bitwise(client, local, tmp_path):
    remote = dj.run_study(GRID, SPEEDS, config=CHEAP, chunk_size=1, executor=client, output=tmp_path / "c.h5")
    _same(remote, local)
    _same(dj.load(tmp_path / "c.h5"), local)


@pytest.mark.slow
def test_a_killed_worker_costs_only_its_chunk(client, tmp_path):
    """A worker busy with a chunk is SIGKILLed once the first chunk has landed in the
    checkpoint; Dask reschedules its chunk and the study completes, identical."""
    import threading
    import time

    from dualrotor_jax._results.checkpoint import partial_path, read_partial

    config = dj.SweepConfig(settle_time=0.4, record_revolutions=10)  # chunks of ~1 s
    grid = {"e1": ["2 um", "3 um", "4 um", "5 um", "6 um", "7 um"]}
    out = tmp_path / "k.h5"
    box = {}
    run = threading.Thread(target=lambda: box.update(
        result=dj.run_study(grid, SPEEDS, config=config, chunk_size=1, executor=client, output=out)))
    run.start()
    killed = False
    t0 = time.time()
    while run.is_alive() and time.time() - t0 < 300 and not killed:
        side = partial_path(out)  # the checkpoint beside the output, read while it grows
        done = read_partial(side)["chunks"] if side.exists() else {}
        busy = [w for w, tasks in client.processing().items() if tasks]
        if done and busy:
            pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
            os.kill(pid, signal.SIGKILL)
            killed = True
        time.sleep(0.05)
    run.join()
    assert killed, "the study finished before a worker could be killed"
    local = dj.run_study(grid, SPEEDS, config=config, chunk_size=1)
    _same(box["result"], local)
    client.wait_for_workers(2, timeout=120)  # the nanny restarts the killed worker


def _restore_version():
    import dualrotor_jax._version

    dualrotor_jax._version.__version__ = dj.__version__


def test_mismatched_worker_version_is_refused(client):
    def fake_version():  # the worker pretends to be another installation
        import dualrotor_jax._version
        dualrotor_jax._version.__version__ = "0.0.0-other"

    worker = sorted(client.scheduler_info()["workers"])[0]
    client.run(fake_version, workers=[worker])
    try:
        with pytest.raises(ValueError, match="different environment: dualrotor_jax 0.0.0-other"):
            DaskExecutor(client)
    finally:
        client.run(_restore_version, workers=[worker])
