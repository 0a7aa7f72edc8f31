"""Integrating a batch: the compiled run-up / run-down of many members at once.

A batch is integrated by the speed scan (:func:`~dualrotor_jax._engine.speed_scan.run_branch`
over the speeds there and back, in segments: :mod:`.segments`) vmapped over its
members under one ``jit``, compiled once per shape (members per
shard, number of speeds, roller padding) and split into shards over threads, by
default one per core the process may run on. A member's arithmetic is the same in
a vmap of any size, a vmap of one included (the roller pitch is computed behind a
barrier, :func:`~dualrotor_jax._physics.bearing.roller_geometry`).

Two programs per shape, so that threads cannot hang. The run-up's start (the gravity
equilibrium, :func:`~dualrotor_jax._engine.speed_scan.start_state`) is a Newton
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
import numpy as np

from .._params.batch import pad_batch
from .._params.groups import Params
from .config import SweepConfig
from . import progress as progress_
from . import traces
from . import programs as _programs
from .programs import ProgramRegistry, compiler_options
from .segments import blocks, run_segments, segment_length
from .speed_scan import run_branch, speed_outputs, start_state
from .schedule import WINDOWS
from .orders import tracked_orders

__all__ = ["integrate_batch", "default_threads", "available_cores"]

def _segment_program(params: Params, block, carry, n_max: int, amplitude_bound: float, orders: tuple = ()):
    """One segment of the speed scan of every member: ``(carry, outputs)`` after the
    speed steps of ``block`` (:mod:`.segments`), from ``carry`` (members first)."""
    axes = (None,) + (1,) * (len(block) - 1)  # speeds shared; windows per member
    # one member's scan traced once by jit, then batched as a jaxpr: diffrax's and
    # equinox's Python runs once with plain tracers, not under vmap's
    return jax.vmap(jax.jit(lambda p, s, c: run_branch(p, s, n_max, amplitude_bound, c, orders)),
                    in_axes=(0, axes, 0))(params, block, carry)


def _start_program(params: Params, n_max: int):
    """The run-up's start of every member (members first)."""
    return jax.vmap(lambda p: start_state(p, n_max))(params)


#: Start-state executions (LAPACK custom calls) run one at a time, in every thread
#: of the process: at most one of them then blocks an intra-op pool thread, and the
#: sweep programs running meanwhile never block one, so the pool always progresses.
_START_LOCK = threading.Lock()


#: Members per thread below which a batch is not split: shards of any size round
#: alike, and two threads pay off from two members.
MIN_MEMBERS_PER_THREAD = 1

#: Larger batches are integrated in shards of at most this many members, one after
#: another on each thread, so that the step's working set stays in cache.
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


def _compiled_programs(shard: Params, block, n_max: int, amplitude_bound: float, orders: tuple = (),
                       batch_invariant: bool = True, programs: ProgramRegistry | None = None,
                       reporter: progress_.Reporter | None = None):
    """``(start, segment)``: the compiled start-state and speed-scan segment programs
    for a shard's shape and a segment's length (``block``: one block of the
    there-and-back schedule), from ``programs`` (default
    :data:`~dualrotor_jax._engine.programs.PROGRAMS`; compiled once per shape and
    backend, shared by the threads)."""
    programs = _programs.PROGRAMS if programs is None else programs
    options = compiler_options(batch_invariant)
    leaves, treedef = jax.tree.flatten(shard)
    leaves = traces.spec(leaves)
    # over the parameters' leaves (an exported program's inputs are plain lists),
    # called with the shard's; the carry's shapes from the start's outputs
    start = programs.compile("start", lambda xs: _start_program(jax.tree.unflatten(treedef, xs), n_max), (leaves,),
                             static=(str(treedef), n_max), options=options,
                             announce=progress_.compiling(reporter, "the start-state program"))

    def program(xs, block, carry):
        return _segment_program(jax.tree.unflatten(treedef, xs), block, carry, n_max, amplitude_bound, orders)

    segment = programs.compile("sweep", program, (leaves, traces.spec(tuple(block)), traces.spec(start.out_info)),
                               static=(str(treedef), n_max, amplitude_bound, orders), options=options,
                               announce=progress_.compiling(reporter))
    return _on_leaves(start), _on_leaves(segment)


class _on_leaves:  # noqa: N801 - used as a function
    """``compiled`` (a program over the parameters' leaves) called with a ``Params``;
    ``as_text()`` is the compiled program's."""

    def __init__(self, compiled):
        self.compiled = compiled

    def __call__(self, params, *args):
        return self.compiled(jax.tree.leaves(params), *args)

    def as_text(self) -> str:
        return self.compiled.as_text()


def shard_size(size: int, n: int) -> int:
    """Members per shard for ``size`` members split ``n`` ways: an equal share."""
    return -(-size // n)


def _shards(batch: Params, sched: tuple, per: int) -> list[tuple[Params, tuple]]:
    """``batch`` and its members' windows split into shards of ``per`` members (the
    last padded with copies of the last member, which are dropped afterwards)."""
    (size,) = batch.batch_shape
    n = -(-size // per)  # no shard of padding only
    padded = pad_batch(batch, per * n)
    speeds, windows = sched[0], [np.pad(w, ((0, 0), (0, per * n - size)), mode="edge") for w in sched[1:]]
    return [
        (jax.tree.map(lambda x, i=i: np.asarray(x)[i * per : (i + 1) * per], padded),
         (speeds,) + tuple(np.ascontiguousarray(w[:, i * per : (i + 1) * per]) for w in windows))
        for i in range(n)
    ]


def integrate_batch(
    batch: Params,
    schedule: dict,
    config: SweepConfig,
    *,
    n_max: int | None = None,
    threads: int | None = None,
    min_members_per_thread: int = MIN_MEMBERS_PER_THREAD,
    orders: tuple | None = None,
    batch_invariant: bool = True,
    chunks: int = 1,
    progress: progress_.Reporter | None = None,
    programs: ProgramRegistry | None = None,
    speeds_per_segment: int | None = None,
) -> dict:
    """The compiled batched sweep: NumPy outputs of shape ``(members, 2, speeds)``.

    Inputs must already be validated. ``schedule`` comes from
    :func:`~dualrotor_jax._engine.schedule.make_schedule`: each member's own windows,
    ``(speeds, members)``; ``n_max`` (default: the batch's largest Nb) is the roller padding.

    ``threads`` (default :func:`default_threads`: every core of the process): the
    batch is split into equal shards (at least ``min_members_per_thread`` members
    each, at most :data:`MAX_MEMBERS_PER_SHARD`),
    integrated concurrently by that many threads with one compiled program. A
    member's result is bitwise the same in every batch, whatever its size, split and
    the member's position, companions and their steps (tested).

    ``batch_invariant`` (default True): XLA's YNNPACK fusions are off (they round the
    roller sums of shards above ~200 members differently). ``False`` turns them on,
    faster there, with results that agree with the invariant ones to rounding only.
    ``min_members_per_thread`` is a private seam for the tests and benchmarks.

    ``orders`` (default: :func:`~dualrotor_jax._engine.orders.tracked_orders` of
    ``config.orders``, i.e. 1xLP, 1xHP and the user's) are the orders tracked in the
    record window, a static argument of the compiled program; ``()`` (a private seam
    for the benchmark) compiles the program without order tracking, whose outputs
    then lack the order variables.

    ``progress``: a :class:`~dualrotor_jax._engine.progress.Reporter` told of the
    compiles and, after each segment of the speed scan (:mod:`.segments`), of the
    speed steps done; ``chunks`` (default 1): how many of a study's chunks the batch
    holds side by side (:class:`~dualrotor_jax._study.executor.LocalExecutor`), each
    speed step then counting that many times. ``programs``: the
    :class:`~dualrotor_jax._engine.programs.ProgramRegistry` to compile through
    (default :data:`~dualrotor_jax._engine.programs.PROGRAMS`).
    ``speeds_per_segment`` (a private seam for the tests): speed steps per segment
    (default :func:`~.segments.segment_length`); results do not depend on it.
    """
    n_max = int(np.max(batch.bearing.Nb)) if n_max is None else int(n_max)
    threads = default_threads() if threads is None else int(threads)
    if threads < 1:
        raise ValueError(f"threads: expected an integer >= 1, got {threads!r}.")
    (size,) = batch.batch_shape
    sched = (np.asarray(schedule["speeds"], np.float64),) + tuple(
        np.asarray(schedule[k], np.float64) for k in WINDOWS  # (speeds, members)
    )
    n_speeds = sched[0].size
    n = max(1, min(threads, size // max(1, int(min_members_per_thread))), -(-size // MAX_MEMBERS_PER_SHARD))
    shards = _shards(batch, sched, shard_size(size, n))
    orders = tracked_orders(config.orders) if orders is None else tuple(orders)
    # run-up then run-down as one scan over the speeds there and back, carrying the
    # state through the top speed, in segments of one length
    length = segment_length(2 * n_speeds) if speeds_per_segment is None else int(speeds_per_segment)
    shards = [(shard, blocks(tuple(np.concatenate([a, a[::-1]]) for a in windows), length)) for shard, windows in shards]
    start, segment = _compiled_programs(shards[0][0], shards[0][1][0], n_max, float(config.amplitude_bound), orders,
                                        batch_invariant, programs, progress)
    weight = max(1, int(chunks)) / len(shards)  # a chunk's speed step, per shard
    report = None if progress is None else (lambda steps: progress.speeds_done(steps * weight))
    outs = _execute(start, segment, shards, threads, 2 * n_speeds, report)
    out = {name: np.concatenate([o[k] for o in outs])[:size] for k, name in enumerate(speed_outputs(orders))}
    # (members, speeds there and back, ...) -> (members, direction, speed, ...), both
    # directions in increasing speed order
    return {k: np.stack([v[:, :n_speeds], v[:, n_speeds:][:, ::-1]], axis=1) for k, v in out.items()}


def _execute(start, segment, shards, threads: int, total: int, report) -> list:
    """Run the compiled speed scan on every ``(shard, blocks)``: the start states first,
    one at a time (:data:`_START_LOCK`), then each shard's segments in turn
    (:func:`~.segments.run_segments`), the shards one after another or concurrently
    from ``threads`` threads; ``report(steps)`` after each segment."""
    carries = []
    with _START_LOCK:
        for shard, _ in shards:
            carries.append(jax.block_until_ready(start(shard)))

    def run(shard_blocks, carry):
        shard, schedule_blocks = shard_blocks
        return run_segments(lambda block, c: segment(shard, block, c), carry, schedule_blocks, axis=1, total=total,
                            on_segment=report)

    if len(shards) == 1 or threads == 1:
        return [run(sb, carry) for sb, carry in zip(shards, carries)]
    x64 = jax.config.read("jax_enable_x64")  # thread-local: carry the caller's into the threads

    def run_x64(shard_blocks, carry):  # the executions run concurrently: XLA releases the GIL
        with jax.enable_x64(x64):
            return run(shard_blocks, carry)

    with ThreadPoolExecutor(min(threads, len(shards)), thread_name_prefix="dualrotor") as pool:
        return list(pool.map(run_x64, shards, carries))
