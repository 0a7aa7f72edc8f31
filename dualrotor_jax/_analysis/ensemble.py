"""Ensembles of independent branches: their counts, perturbed starts and statistics.

A jump ensemble (:func:`~dualrotor_jax.refine_jumps` with ``replicas``) and a
basin-stability estimate (:func:`~dualrotor_jax.basin_stability`) run many branches
that differ only in where they start. This module holds what both share: the checks
of the counts before anything compiles, the perturbation of a stored state, the
threaded run of the branches through
:func:`~dualrotor_jax._engine.branches.continue_branches` (each branch's result is
bitwise that of the branch run alone: the engine's batch invariance), the 5-95 %
interval of a replicated number and the Wilson interval of a probability.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor

import jax
import numpy as np

from .._engine.batched import default_threads
from .._engine.branches import continue_branches
from .._params import limits
from .._params.batch import take_members
from .._params.errors import InputError
from .._progress import StudyProgress
from .shards import plan_shards, shards_seconds

__all__ = [
    "PERTURBATION", "QUANTILES", "check_count", "check_seed", "check_memory", "perturbed_starts",
    "replica_interval", "wilson_interval", "run_branches",
]

#: Size of a replica's perturbation, relative to the bearing clearance ``delta0``:
#: each translational displacement (x1, y1, x2, y2) moves by a uniform draw within
#: ``+-PERTURBATION * delta0`` (1e-9 m at the default 10 um), each of their velocities
#: within ``+-PERTURBATION * delta0 * omega1`` (omega1: the LP speed of the state).
#: Tilts and phases are kept. Where ``delta0 = 0`` the scale is 1 um.
PERTURBATION = 1e-4
#: Indices of the translational displacements and their velocities in the 19-state
#: (:data:`~dualrotor_jax._engine.continuation.END_STATE`).
TRANSLATIONS = (0, 1, 4, 5)
TRANSLATION_RATES = (8, 9, 12, 13)
#: The interval of a replicated number: its 5 %, 50 % (median) and 95 % quantiles.
QUANTILES = (0.05, 0.5, 0.95)
#: Normal quantile of a two-sided 95 % interval.
Z95 = 1.959963984540054
#: Memory one branch holds while it runs (its ODE state, roller arrays, RK4 stages and
#: parameters, bytes), and per visited speed (its outputs and end state).
_BRANCH_BYTES = 8192
_SPEED_BYTES = 256
#: Most branches one call may hold, whatever the memory (a sanity bound).
MAX_BRANCHES = 4_000_000


def check_count(name: str, value, *, where: str) -> int:
    """``value`` as an int >= 1 (``replicas``, ``samples``;
    :func:`~dualrotor_jax._params.limits.check_count`) and at most :data:`MAX_BRANCHES`,
    else one-line ``InputError``."""
    value = limits.check_count(f"{where}: {name}", value)
    if value > MAX_BRANCHES:
        raise InputError(f"{where}: {name} = {value}: more than the {MAX_BRANCHES} branches one call may run.")
    return value


def check_seed(seed, *, where: str) -> int:
    """``seed`` as a non-negative int (the seed of :func:`numpy.random.default_rng`)."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"{where}: seed = {seed!r}: expected a whole number >= 0.")
    return int(seed)


def _memory_bytes() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8e9


def check_memory(branches: int, speeds: int, *, where: str) -> None:
    """Refuse ``branches`` branches of ``speeds`` speeds each where they would need more
    than half the machine's memory, or more than :data:`MAX_BRANCHES` branches."""
    need = branches * (_BRANCH_BYTES + speeds * _SPEED_BYTES)
    have = 0.5 * _memory_bytes()
    if branches > MAX_BRANCHES or need > have:
        raise InputError(f"{where}: {branches} branches of {speeds} speed(s) need about {need / 1e9:.3g} GB, "
                         f"more than the {have / 1e9:.3g} GB (half this machine's memory) a call may use; "
                         "ask for fewer replicas or samples, or split the run.")


def perturbed_starts(state: np.ndarray, delta0: float, omega1: float, replicas: int, key: tuple) -> np.ndarray:
    """``replicas`` starting states ``(replicas, 19)`` about one stored ``state`` (19,):
    replica 0 is ``state`` itself, each further replica ``state`` with its translations
    and their velocities moved by uniform draws (:data:`PERTURBATION`). The draws come
    from ``numpy.random.default_rng(key)`` (``key``: the seed and the branch's identity),
    so a branch's replicas do not depend on what else runs beside it."""
    scale = PERTURBATION * (float(delta0) if delta0 > 0 else 1e-6)
    out = np.repeat(np.asarray(state, np.float64)[None], replicas, axis=0)
    if replicas > 1:
        draws = np.random.default_rng(list(key)).uniform(-1.0, 1.0, (replicas - 1, 2, len(TRANSLATIONS)))
        out[1:, list(TRANSLATIONS)] += scale * draws[:, 0]
        out[1:, list(TRANSLATION_RATES)] += scale * abs(float(omega1)) * draws[:, 1]
    return out


def replica_interval(values: np.ndarray, axis: int = -1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(q05, median, q95)`` of ``values`` along ``axis`` (the :data:`QUANTILES`,
    linear interpolation between order statistics), NaN replicas left out; NaN where
    every replica is NaN."""
    values = np.asarray(values, np.float64)
    moved = np.moveaxis(values, axis, -1)
    out = np.full((len(QUANTILES),) + moved.shape[:-1], np.nan)
    some = np.any(np.isfinite(moved), axis=-1)
    if np.any(some):
        out[:, some] = np.nanquantile(moved[some], QUANTILES, axis=-1)
    return out[0], out[1], out[2]


def wilson_interval(successes, trials, z: float = Z95) -> tuple[np.ndarray, np.ndarray]:
    """The Wilson score interval of a binomial probability (95 % for the default ``z``):
    ``(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`` with ``p = k/n``;
    NaN where ``trials`` is 0."""
    k = np.asarray(successes, np.float64)
    n = np.asarray(trials, np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        denom = 1.0 + z * z / n
        centre = (p + z * z / (2 * n)) / denom
        half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo, hi = np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)
    lo, hi = np.where(k == 0, 0.0, lo), np.where(k == n, 1.0, hi)  # exact at the ends, not by rounding
    return np.where(n > 0, lo, np.nan), np.where(n > 0, hi, np.nan)


def run_branches(params, schedules: dict, states: np.ndarray, config, *, threads: int | None = None,
                 progress: bool = False, desc: str = "branches") -> dict:
    """:func:`~dualrotor_jax._engine.branches.continue_branches` over the branches,
    in equal shards of similar branches (:func:`~.shards.plan_shards`) run on
    ``threads`` threads (default: every core the process may use); outputs
    ``(branches, speeds, ...)`` as one call would give them, bitwise (a branch's
    result does not depend on its shard). ``progress``: a
    :class:`~dualrotor_jax._progress.StudyProgress` named ``desc`` (the compile, then
    each shard's speeds, with an ETA)."""
    (n,) = params.batch_shape
    n_max = int(np.max(params.bearing.Nb))  # the whole batch's roller padding in every shard
    threads = max(1, min(default_threads() if threads is None else int(threads), n))
    n_settle, n_record = (np.asarray(schedules[k]) for k in ("n_settle", "n_record"))
    rows = plan_shards(n_settle, n_record, threads)
    x64 = jax.config.read("jax_enable_x64")
    bar = StudyProgress(rows.shape[0], n_settle.shape[1], enabled=progress, desc=desc, members=n,
                        estimate_s=shards_seconds(rows, n_settle, n_record, threads) if progress else None)

    def shard(idx):
        with jax.enable_x64(x64):
            out = continue_branches(take_members(params, idx), {k: np.asarray(v)[idx] for k, v in schedules.items()},
                                    np.asarray(states)[idx], config, n_max=n_max, progress=bar)
        bar.update()
        return out

    with bar:
        if rows.shape[0] == 1:
            outs = [shard(rows[0])]
        else:
            with ThreadPoolExecutor(threads, thread_name_prefix="dualrotor-ensemble") as pool:
                outs = list(pool.map(shard, rows))  # handed out in order: costliest first
    result = {}
    for k in outs[0]:
        stacked = np.concatenate([o[k] for o in outs])
        out = np.empty((n,) + stacked.shape[1:], stacked.dtype)
        out[rows.ravel()] = stacked  # a padded copy writes its branch's own result again
        result[k] = out
    return result


def interval_text(q05: float, median: float, q95: float) -> str:
    """``median [q05, q95]`` with one decimal, ``-`` for NaN."""
    if math.isnan(median):
        return "-"
    return f"{median:.1f} [{q05:.1f}, {q95:.1f}]"


def replicated_jump_lines(jumps) -> list[str]:
    """Text rows of a replicated :func:`~dualrotor_jax.refine_jumps` result (one
    dataset): per grid point and region, each jump speed and the width as
    ``median [q05, q95]`` (rad/s), and whether each jump is deterministic."""
    grid = [d for d in jumps["omega_up_median"].dims if d != "region"]
    flat = jumps.stack(_point=grid) if grid else jumps.expand_dims(_point=[0])
    rows = [f"{'point':<24} {'region':<6} {'omega_down [rad/s]':<26} {'omega_up [rad/s]':<26} "
            f"{'bistable_width [rad/s]':<26} deterministic (down, up)"]
    for i in range(flat.sizes["_point"]):
        one = flat.isel(_point=i)
        label = ", ".join(f"{d}={one[d].item():g}" for d in grid) if grid else "-"
        for r in one["region"].values:
            at = one.sel(region=r)
            cells = [interval_text(*(float(at[f"{n}_{q}"]) for q in ("q05", "median", "q95")))
                     for n in ("omega_down", "omega_up", "bistable_width")]
            if all(c == "-" for c in cells):
                continue
            flags = tuple("yes" if bool(at[f"omega_{d}_deterministic"]) else "no" for d in ("down", "up"))
            rows.append(f"{label:<24} {str(r):<6} {cells[0]:<26} {cells[1]:<26} {cells[2]:<26} {flags[0]}, {flags[1]}")
    return rows
