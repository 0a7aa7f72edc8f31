"""How an ensemble's branches are cut into shards and spread over the threads.

The branches of a jump ensemble or a basin-stability run differ in how many RK4 steps
they take: a jump's fine speeds are more or fewer, and the step rule's step count
grows with the speed. A shard (one compiled call on one thread) steps all its branches
together, so each of its windows lasts as long as its longest branch's. The branches
are therefore ordered by their steps, costliest first, and cut into equal shards of
similar branches; the number of shards (a multiple of the threads, each shard at most
:data:`BLOCK_BRANCHES`) is the one whose shards, handed to the threads costliest first,
finish soonest at the engine's rates (:mod:`~dualrotor_jax._engine.rates`). A
branch's result does not depend on its shard (the engine's batch invariance).
"""

from __future__ import annotations

import heapq

import numpy as np

from .._engine.rates import member_step_rate

__all__ = ["BLOCK_BRANCHES", "MIN_SHARD", "plan_shards", "shard_steps", "shards_seconds"]

#: Most branches one thread integrates in one compiled call. Larger runs go in equal
#: shards, so that progress moves between them and a shard's memory stays small; the
#: engine's rate at this batch is within a few per cent of its largest batches'.
BLOCK_BRANCHES = 256
#: Fewest branches a shard is cut down to when finer shards would balance the threads.
MIN_SHARD = 8


def shard_steps(n_settle: np.ndarray, n_record: np.ndarray) -> float:
    """Branch-steps one shard takes: its branches ``(per, speeds)`` step together, each
    window as long as its longest branch's."""
    per = np.shape(n_settle)[0]
    return float(per * (np.max(n_settle, axis=0).sum() + np.max(n_record, axis=0).sum()))


def _cut(order: np.ndarray, shards: int) -> np.ndarray:
    """``order`` cut into ``shards`` equal rows, the last padded with its last branch."""
    per = -(-order.size // shards)
    return order[np.minimum(np.arange(per * shards), order.size - 1)].reshape(shards, per)


def _finish(costs: list[float], threads: int) -> float:
    """When the last thread finishes ``costs``, each handed in turn to the thread that
    is free first."""
    loads = [0.0] * threads
    for c in costs:
        heapq.heapreplace(loads, loads[0] + c)
    return max(loads)


def _costliest_first(rows: np.ndarray, n_settle: np.ndarray, n_record: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``rows`` (``(shards, per)`` branch indices) ordered by :func:`shard_steps`,
    costliest first, and those steps."""
    cost = np.array([shard_steps(n_settle[r], n_record[r]) for r in rows])
    order = np.argsort(-cost, kind="stable")
    return rows[order], cost[order]


def shards_seconds(rows: np.ndarray, n_settle: np.ndarray, n_record: np.ndarray, threads: int) -> float:
    """When the shards ``rows`` (``(shards, per)`` branch indices) finish on ``threads``
    threads, handed out costliest first, each to the thread free first, at the engine's
    rate for a batch of ``per`` (s; :func:`~dualrotor_jax._engine.rates.member_step_rate`)."""
    _, cost = _costliest_first(rows, n_settle, n_record)
    return _finish(list(cost), threads) / member_step_rate(rows.shape[1])


def plan_shards(n_settle: np.ndarray, n_record: np.ndarray, threads: int) -> np.ndarray:
    """The branch indices of each shard, ``(shards, per)``, costliest shard first (the
    order to hand them to the threads); the last shard padded with copies of its last
    branch. ``n_settle``, ``n_record``: each branch's step counts, ``(branches, speeds)``."""
    n = np.shape(n_settle)[0]
    threads = max(1, min(int(threads), n))
    order = np.argsort(-(np.sum(n_settle, axis=1) + np.sum(n_record, axis=1)), kind="stable")
    shards = threads * -(-n // (threads * BLOCK_BRANCHES))
    best = None
    while True:
        rows, cost = _costliest_first(_cut(order, shards), n_settle, n_record)
        wall = _finish(list(cost), threads) / member_step_rate(rows.shape[1])
        if best is None or wall < best[0]:
            best = (wall, rows)
        if rows.shape[1] <= MIN_SHARD or 2 * shards > n:
            return best[1]
        shards *= 2
