"""Where a study's chunks run: in this process, or on a Dask cluster.

Each chunk of the flattened grid is one task. In this process
(:class:`LocalExecutor`) the chunks run as many at a time as there are threads,
side by side in one batch, one chunk's members per thread: a thread then integrates
a whole chunk rather than a piece of one, and the engine integrates a larger batch
faster per member. On a Dask cluster
(:mod:`distributed`), a worker compiles the engine once (the first chunk of a
shape) and reuses it for every later chunk; results come back in any order and are
placed in grid order, and each one is written to the study's checkpoint as it
arrives, so ``--resume`` works whichever executor ran the interrupted part. Dask
retries the chunks of a worker that dies. Since every chunk has the same shape and
every member its own steps, results are bitwise identical to a single-process run.
"""

from __future__ import annotations

from collections.abc import Callable

import diffrax
import jax
import numpy as np

from .. import _version
from .._engine.batched import default_threads, integrate_batch
from .._engine.schedule import WINDOWS

__all__ = ["resolve_executor", "LocalExecutor", "DaskExecutor", "integrate_chunk", "merge_chunks"]


def integrate_chunk(batch, schedule: dict, config, n_max: int, threads: int | None = None, chunks: int = 1,
                    progress=None) -> dict:
    """One chunk's dynamics (runs in a worker process too): float64 NumPy outputs.
    ``threads``: see :func:`~dualrotor_jax._engine.batched.integrate_batch` (a Dask worker runs
    one thread per task: Dask's worker threads already run chunks side by side);
    ``chunks``: how many chunks ``batch`` holds side by side (:func:`merge_chunks`);
    ``progress``: the :class:`~dualrotor_jax._engine.progress.Reporter` of the run."""
    with jax.enable_x64(True):
        return integrate_batch(batch, schedule, config, n_max=n_max, threads=threads, chunks=chunks,
                               progress=progress)


def merge_chunks(tasks: list[tuple]) -> tuple:
    """The arguments of :func:`integrate_chunk` for several chunks' tasks at once:
    their members side by side in one batch, each with its own windows (the tasks of
    one study share the speeds, the solver settings and the roller padding)."""
    batches, schedules, configs, n_maxes = zip(*tasks)
    if len(set(n_maxes)) != 1 or any(c != configs[0] for c in configs):
        raise ValueError("merge_chunks: the chunks of one study share their solver settings and roller padding.")
    batch = jax.tree.map(lambda *xs: np.concatenate([np.asarray(x) for x in xs]), *batches)
    schedule = {"speeds": schedules[0]["speeds"],
                **{k: np.concatenate([np.asarray(s[k]) for s in schedules], axis=1) for k in WINDOWS}}
    return batch, schedule, configs[0], n_maxes[0]


class LocalExecutor:
    """Run the chunks in this process, ``threads`` (default: every core the process
    may use) at a time: each round of chunks is one batch, split so that each thread
    integrates one chunk (:func:`~dualrotor_jax._engine.batched.integrate_batch`);
    a last round of fewer chunks than threads is split over all of them. A member's
    result does not depend on the round, the split or its companions (bitwise, as
    in any batch); each chunk is handed to ``on_done`` when its round ends."""

    def __init__(self, threads: int | None = None):
        self.threads = threads

    def run(self, tasks: dict[int, tuple], on_done: Callable[[int, dict], None], progress=None) -> None:
        threads = default_threads() if self.threads is None else int(self.threads)
        if threads < 1:
            raise ValueError(f"threads: expected an integer >= 1, got {self.threads!r}.")
        items = list(tasks.items())
        for first in range(0, len(items), threads):
            round_ = items[first : first + threads]
            merged = round_[0][1] if len(round_) == 1 else merge_chunks([task for _, task in round_])
            out = integrate_chunk(*merged, threads=threads, chunks=len(round_), progress=progress)
            offset = 0
            for index, (batch, *_) in round_:
                size = batch.batch_shape[0]
                on_done(index, {k: v[offset : offset + size] for k, v in out.items()})
                offset += size

    def close(self) -> None:
        pass


def _worker_versions():
    return {"dualrotor_jax": _version.__version__, "jax": jax.__version__, "diffrax": diffrax.__version__}


class DaskExecutor:
    """Run the chunks as tasks on a Dask distributed cluster.

    Parameters
    ----------
    client : distributed.Client
        A client of the cluster. Use :func:`resolve_executor` to make one from a
        worker count (a ``LocalCluster`` on this machine) or a scheduler address.
    retries : int
        Extra attempts of a chunk whose task raised (a dying worker's chunks are
        rescheduled by Dask itself).
    """

    def __init__(self, client, *, retries: int = 2, owns_cluster: bool = False):
        self.client = client
        self.retries = retries
        self._owns = owns_cluster
        self.check_versions()

    def check_versions(self) -> None:
        """Refuse a cluster whose workers run another package version than this
        process (results would not be reproducible)."""
        mine = _worker_versions()
        theirs = self.client.run(_worker_versions)
        if not theirs:
            raise ValueError("the Dask cluster has no workers.")
        for worker, versions in theirs.items():
            if versions != mine:
                diff = ", ".join(f"{k} {versions.get(k)} (here {v})" for k, v in mine.items() if versions.get(k) != v)
                raise ValueError(f"Dask worker {worker} runs a different environment: {diff}; install the same versions on every worker.")

    def run(self, tasks: dict[int, tuple], on_done: Callable[[int, dict], None], progress=None) -> None:
        """``progress`` is not told of speeds: the chunks' ends advance it (``on_done``)."""
        from distributed import as_completed

        if not tasks:
            return
        futures = {}
        for index, args in tasks.items():
            fut = self.client.submit(
                integrate_chunk, *args, threads=1, key=f"dualrotor-chunk-{index}-{id(tasks)}", retries=self.retries, pure=False
            )
            futures[fut] = index
        for fut in as_completed(futures):
            on_done(futures[fut], fut.result())

    def close(self) -> None:
        if self._owns:
            cluster = self.client.cluster
            self.client.close()
            if cluster is not None:
                cluster.close()


def resolve_executor(executor=None, *, workers: int | None = None, scheduler: str | None = None, threads: int | None = None):
    """An executor from what a user passed: ``None``/``"local"`` (this process), a
    ``distributed.Client``, a scheduler address (``"tcp://host:8786"``), or a
    number of local worker processes (a ``LocalCluster`` on this machine).
    ``threads`` applies to the local executor (Dask workers run one thread a task)."""
    if isinstance(executor, (LocalExecutor, DaskExecutor)):
        return executor
    if executor == "local" or (executor is None and workers is None and scheduler is None):
        return LocalExecutor(threads=threads)
    from distributed import Client, LocalCluster

    if isinstance(executor, Client):
        return DaskExecutor(executor)
    if isinstance(executor, str):
        scheduler = executor
    elif isinstance(executor, int) and not isinstance(executor, bool):
        workers = executor
    elif executor is not None:
        raise TypeError(f"executor: expected None, 'local', a distributed.Client, an address or a worker count, got {executor!r}.")
    if scheduler is not None:
        return DaskExecutor(Client(scheduler), owns_cluster=True)
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}.")
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
    return DaskExecutor(Client(cluster), owns_cluster=True)
