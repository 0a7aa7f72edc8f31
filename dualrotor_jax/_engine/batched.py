"""Integrating a batch: the compiled run-up / run-down of many members at once.

A batch is integrated by :func:`~dualrotor_jax._engine.continuation.member_sweep`
under one ``jit`` (as one members-last ODE, or vmapped below
:data:`MEMBERS_LAST_FROM` members), compiled once per shape (number of members,
number of speeds, roller padding) and split into shards over threads, by default
one per core the process may run on.

Two programs per shape, so that threads cannot hang. The run-up's start (the gravity
equilibrium, :func:`~dualrotor_jax._engine.continuation.start_state`) is a Newton
iteration whose batched linear solves are LAPACK custom calls; jaxlib runs a batch
of them over XLA's intra-op thread pool and *blocks a pool thread* waiting for the
pieces (``ParallelBatchMap``). Two such executions at once (two 512-member shards
on 2 cores) held both pool threads waiting on work queued behind each other: a
deadlock (gdb backtrace, jaxlib 0.10.2). So the start is its own compiled program,
run one at a time (:data:`_START_LOCK`) before the shards start, and the sweep
program, which receives the start as input, holds no custom call: its concurrent
executions never block a pool thread.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

import jax
import jax.numpy as jnp
import numpy as np

from .._params.batch import pad_batch
from .._params.groups import Params
from .config import SweepConfig
from . import progress
from .continuation import member_sweep, speed_outputs, start_state
from .orders import tracked_orders

__all__ = ["integrate_batch", "default_threads", "available_cores", "MEMBERS_LAST_FROM"]

#: Number of times the batched sweep has been traced (one per compiled study shape).
TRACE_COUNT = 0

#: Number of calls of :func:`integrate_batch` (tests check that thermal-only work
#: integrates nothing).
EXECUTION_COUNT = 0


def _integrate_program(params: Params, schedule, carry, n_max: int, amplitude_bound: float, layout: str,
                       reports: bool = False, orders: tuple = ()):
    # ``reports`` is static: a program with progress callbacks is traced and cached
    # apart from the one without (which stays exactly the program it always was).
    # ``carry``: the run-up's start, members last (from :func:`_start_program`).
    global TRACE_COUNT
    TRACE_COUNT += 1
    with progress.tracing_reports(reports):
        if layout == "vmap":  # members first: one member's ODE, vmapped
            y0, phase0, status0 = carry
            return jax.vmap(lambda p, c: member_sweep(p, schedule, n_max, amplitude_bound, orders, carry=c))(
                params, (y0.T, phase0.T, status0)
            )
        out = member_sweep(params, schedule, n_max, amplitude_bound, orders, carry=carry)  # (2, speeds[, orders], members)
        return tuple(jnp.moveaxis(v, -1, 0) for v in out)


def _start_program(params: Params, n_max: int):
    return start_state(params, n_max)


#: Start-state executions (LAPACK custom calls) run one at a time, in every thread
#: of the process: at most one of them then blocks an intra-op pool thread, and the
#: sweep programs running meanwhile never block one, so the pool always progresses.
_START_LOCK = threading.Lock()


#: Batches with fewer members than this are integrated as a ``vmap`` of one member's
#: ODE (members first), larger ones as one members-last ODE (split over threads).
#: With a few members, members first vectorises across the 16 state components
#: instead (batch 1: 3.7e5 against 2.7e5 member-steps/s); from batch 64 on, members
#: last wins (1.3x at 64 and 512). The layouts agree to rounding (``tests/test_sweep.py``).
MEMBERS_LAST_FROM = 8


#: XLA:CPU options of the compiled sweep. 512-bit vectors: measured 1.3x on the
#: members-last step where the CPU has AVX-512 (``benchmarks/README.md``); LLVM
#: caps the width at what the CPU supports, so elsewhere it changes nothing.
CPU_COMPILER_OPTIONS = {"xla_cpu_prefer_vector_width": 512}

_COMPILED: dict = {}

#: Members per thread below which a batch is not split (the step is then too small
#: for a second thread to pay off).
MIN_MEMBERS_PER_THREAD = 16

#: Larger batches are integrated in shards of at most this many members, one after
#: another on each thread: the step's working set then stays in cache (batch 4096
#: in one piece: 1.2e6 member-steps/s against 1.8e6 at 512, one core).
MAX_MEMBERS_PER_SHARD = 512

def available_cores() -> int:
    """CPU cores this process may run on (its affinity mask, e.g. under ``taskset``
    or a batch scheduler), else the machine's count."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - no affinity on macOS and Windows
        return max(1, os.cpu_count() or 1)


def default_threads() -> int:
    """Threads :func:`integrate_batch` splits a batch over when the caller does not say:
    ``$DUALROTOR_THREADS``, else :func:`available_cores` (every core the process is
    given; see the module docstring for why concurrent shards cannot hang)."""
    env = os.environ.get("DUALROTOR_THREADS")
    if not env:
        return available_cores()
    try:
        n = int(env)
    except ValueError:
        raise ValueError(f"DUALROTOR_THREADS={env!r}: expected a whole number >= 1.") from None
    if n < 1:
        raise ValueError(f"DUALROTOR_THREADS={env!r}: expected a whole number >= 1.")
    return n


def _compiled_programs(shard: Params, sched, n_max: int, amplitude_bound: float, layout: str, orders: tuple = ()):
    """``(start, sweep)``: the compiled start-state and batched-sweep programs for a
    shard's shape, compiled once per shape (and backend) and shared by the threads;
    the sweep with per-speed progress callbacks where a reporter is installed
    (:mod:`.progress`), a program of its own."""
    backend = jax.default_backend()
    reports = progress.reports_wanted()
    shape = (
        jax.tree.structure(shard),
        tuple((np.shape(x), np.asarray(x).dtype.str) for x in jax.tree.leaves(shard)),
        n_max,
        backend,
    )
    key = shape + (tuple(np.shape(x) for x in sched), amplitude_bound, layout, reports, orders)
    start, sweep = _COMPILED.get(shape), _COMPILED.get(key)
    if start is None or sweep is None:
        options = CPU_COMPILER_OPTIONS if backend == "cpu" else None
        start_fn = jax.jit(_start_program, static_argnames=("n_max",), compiler_options=options)
        sweep_fn = jax.jit(_integrate_program, static_argnames=("n_max", "amplitude_bound", "layout", "reports", "orders"),
                           compiler_options=options)
        with progress.compiling():
            if start is None:
                start = _COMPILED[shape] = start_fn.lower(shard, n_max=n_max).compile()
            carry = jax.eval_shape(lambda p: _start_program(p, n_max), shard)
            sweep = _COMPILED[key] = sweep_fn.lower(
                shard, sched, carry, n_max=n_max, amplitude_bound=amplitude_bound, layout=layout, reports=reports,
                orders=orders,
            ).compile()
    return start, sweep


def _shards(batch: Params, n: int) -> list[Params]:
    """``batch`` split into at most ``n`` equal shards (the last padded with copies
    of the last member, which are dropped afterwards)."""
    (size,) = batch.batch_shape
    per = -(-size // n)
    n = -(-size // per)  # no shard of padding only
    padded = pad_batch(batch, per * n)
    return [jax.tree.map(lambda x, i=i: np.asarray(x)[i * per : (i + 1) * per], padded) for i in range(n)]


def integrate_batch(
    batch: Params,
    schedule: dict,
    config: SweepConfig,
    *,
    n_max: int | None = None,
    threads: int | None = None,
    layout: str | None = None,
    min_members_per_thread: int = MIN_MEMBERS_PER_THREAD,
    orders: tuple | None = None,
) -> dict:
    """The compiled batched sweep: NumPy outputs of shape ``(members, 2, speeds)``.

    Inputs must already be validated. ``schedule`` comes from
    :func:`~dualrotor_jax._engine.schedule.make_schedule` (a study computes it once for
    all its chunks, so that every chunk integrates with the same steps); ``n_max``
    (default: the batch's largest Nb) is the roller padding.

    ``threads`` (default :func:`default_threads`: every core of the process): a
    members-last batch is split into equal shards (at least ``min_members_per_thread``
    members each, at most :data:`MAX_MEMBERS_PER_SHARD`), integrated concurrently by
    that many threads with one compiled program.
    Members are independent, so the split changes no result (bitwise; tested).

    ``layout`` (``"vmap"`` or ``"members-last"``; default: ``"vmap"`` below
    :data:`MEMBERS_LAST_FROM` members) and ``min_members_per_thread`` are private
    seams for the tests, which check that neither changes a result.

    ``orders`` (default: :func:`~dualrotor_jax._engine.orders.tracked_orders` of
    ``config.orders``, i.e. 1xLP, 1xHP and the user's) are the orders tracked in the
    record window, a static argument of the compiled program; ``()`` (a private seam
    for the benchmark) compiles the program without order tracking, whose outputs
    then lack the order variables.
    """
    global EXECUTION_COUNT
    EXECUTION_COUNT += 1
    n_max = int(np.max(batch.bearing.Nb)) if n_max is None else int(n_max)
    threads = default_threads() if threads is None else int(threads)
    if threads < 1:
        raise ValueError(f"threads: expected an integer >= 1, got {threads!r}.")
    sched = (
        np.asarray(schedule["speeds"], np.float64),
        schedule["n_settle"].astype(np.float64),
        np.asarray(schedule["dt_settle"], np.float64),
        schedule["n_record"].astype(np.float64),
        np.asarray(schedule["dt_record"], np.float64),
    )
    (size,) = batch.batch_shape
    # The layout follows the batch, never the thread count, so that results do
    # not depend on the threads (the two layouts agree to rounding, not bitwise).
    if layout is None:
        layout = "vmap" if size < MEMBERS_LAST_FROM else "members-last"
    if layout not in ("vmap", "members-last"):
        raise ValueError(f"layout: {layout!r} is not 'vmap' or 'members-last'.")
    n = 1 if layout == "vmap" else max(
        1, min(threads, size // max(1, int(min_members_per_thread))), -(-size // MAX_MEMBERS_PER_SHARD)
    )
    shards = _shards(batch, n)
    orders = tracked_orders(config.orders) if orders is None else tuple(orders)
    start, sweep = _compiled_programs(shards[0], sched, n_max, float(config.amplitude_bound), layout, orders)
    with progress.chunk_weight(size if layout == "vmap" else len(shards)):
        outs = _execute(start, sweep, shards, sched, threads)
    return {
        name: np.concatenate([np.asarray(o[k]) for o in outs])[:size]
        for k, name in enumerate(speed_outputs(orders))
    }


def _execute(start, sweep, shards, sched, threads: int) -> list:
    """Run the compiled sweep on every shard: the start states first, one at a time
    (:data:`_START_LOCK`), then the sweeps one after another, or concurrently from
    ``threads`` threads."""
    carries = []
    with _START_LOCK:
        for shard in shards:
            carries.append(jax.block_until_ready(start(shard)))
    if len(shards) == 1 or threads == 1:
        return [jax.block_until_ready(sweep(shard, sched, carry)) for shard, carry in zip(shards, carries)]
    else:  # the executions run concurrently: XLA releases the GIL
        x64 = jax.config.read("jax_enable_x64")  # thread-local: carry the caller's into the threads

        def run(shard, carry):
            with jax.enable_x64(x64):
                return jax.block_until_ready(sweep(shard, sched, carry))

        with ThreadPoolExecutor(min(threads, len(shards)), thread_name_prefix="dualrotor") as pool:
            return list(pool.map(run, shards, carries))
