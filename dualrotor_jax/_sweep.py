"""``sweep``: the run-up / run-down of one parameter set or a batch, in one call.

Validation happens here, before anything is compiled; the batch is integrated by
:func:`~dualrotor_jax._continuation.member_sweep` under one ``jit`` (as one
members-last ODE, or vmapped below :data:`MEMBERS_LAST_FROM` members), compiled
once per study shape (number of members, number of speeds, roller padding).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor

import jax
import jax.numpy as jnp
import numpy as np

from ._config import SweepConfig, step_schedule
from ._continuation import SPEED_OUTPUTS, member_sweep
from ._parameters import Params, stack_params
from ._results import sweep_dataset
from ._trig import MAX_ARGUMENT
from ._x64 import float64

__all__ = ["sweep", "check_speeds", "as_batch", "check_physics", "make_schedule", "run_dynamics", "default_threads"]

#: Number of times the batched sweep has been traced (one per compiled study shape).
TRACE_COUNT = 0


def check_speeds(speeds) -> np.ndarray:
    """Validate an LP speed grid (rad/s): 1-D, finite, positive, strictly increasing."""
    a = np.asarray(speeds, dtype=np.float64) if not isinstance(speeds, np.ndarray) else speeds
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"speeds: expected a non-empty 1-D array of LP speeds (rad/s), got shape {a.shape}.")
    a = a.astype(np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError("speeds: every LP speed must be finite (rad/s).")
    if np.any(a <= 0):
        raise ValueError(f"speeds: LP speeds must be > 0 rad/s; got {a[a <= 0][0]!r}.")
    if np.any(np.diff(a) <= 0):
        i = int(np.argmax(np.diff(a) <= 0))
        raise ValueError(
            f"speeds: must be strictly increasing (the run-up order); speeds[{i}] = "
            f"{a[i]!r} is followed by {a[i + 1]!r}."
        )
    return a


def as_batch(params) -> tuple[Params, bool]:
    """``(batch, batched)``: a batch with leading member axis, and whether the
    caller passed one (a batched :class:`Params` or a list) or a single set."""
    if isinstance(params, Params):
        shape = params.batch_shape
        if shape == ():
            return jax.tree.map(lambda x: np.asarray(x)[None], params), False
        if len(shape) != 1:
            raise ValueError(f"params: a batch must have one member axis, got leaf shape {shape}.")
        return params, True
    if isinstance(params, Sequence) and not isinstance(params, str):
        return stack_params(params), True
    raise TypeError(f"params: expected Params or a list of Params, got {type(params).__name__}.")


def check_physics(batch: Params) -> None:
    """Refuse parameter points the model cannot integrate, before compiling."""
    Kb = np.asarray(batch.bearing.Kb)
    g = np.asarray(batch.rotor.g)
    bad = (Kb == 0) & (g > 0)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise ValueError(
            f"member {i}: Kb = 0 with gravity on (g = {g[i]} m/s^2): the HP rotor, held "
            "by k3 at one point, has no tilt stiffness without the bearing and so no "
            "equilibrium under gravity. Set g = 0 for the linear (decoupled) check."
        )


def _batched_sweep(params: Params, schedule, n_max: int, amplitude_bound: float, layout: str):
    global TRACE_COUNT
    TRACE_COUNT += 1
    if layout == "vmap":  # members first: one member's ODE, vmapped
        return jax.vmap(lambda p: member_sweep(p, schedule, n_max, amplitude_bound))(params)
    out = member_sweep(params, schedule, n_max, amplitude_bound)  # (2, speeds, members)
    return tuple(jnp.moveaxis(v, -1, 0) for v in out)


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

#: Largest shard when shards run concurrently (see :func:`default_threads`).
THREADED_SHARD = 256


def default_threads() -> int:
    """Threads :func:`run_dynamics` splits a batch over when the caller does not say:
    ``$DUALROTOR_THREADS``, else 1.

    One by default: threads are opt-in because of an XLA:CPU hang measured on this
    XLA version (jaxlib 0.10.2): two concurrent executions of 512-member shards on 2
    cores deadlocked (likely: fusions that large are split over XLA's intra-op
    thread pool, which the waiting executions hold); shards of at most
    :data:`THREADED_SHARD` members ran without it in every measurement
    (``benchmarks/README.md``).
    """
    env = os.environ.get("DUALROTOR_THREADS")
    if not env:
        return 1
    try:
        n = int(env)
    except ValueError:
        raise ValueError(f"DUALROTOR_THREADS={env!r}: expected a whole number >= 1.") from None
    if n < 1:
        raise ValueError(f"DUALROTOR_THREADS={env!r}: expected a whole number >= 1.")
    return n


def _compiled_sweep(shard: Params, sched, n_max: int, amplitude_bound: float, layout: str):
    """The compiled batched sweep for a shard's shape, compiled once per shape
    (and backend) and shared by the threads."""
    backend = jax.default_backend()
    key = (
        jax.tree.structure(shard),
        tuple((np.shape(x), np.asarray(x).dtype.str) for x in jax.tree.leaves(shard)),
        tuple(np.shape(x) for x in sched),
        n_max,
        amplitude_bound,
        backend,
        layout,
    )
    compiled = _COMPILED.get(key)
    if compiled is None:
        options = CPU_COMPILER_OPTIONS if backend == "cpu" else None
        fn = jax.jit(_batched_sweep, static_argnames=("n_max", "amplitude_bound", "layout"), compiler_options=options)
        compiled = fn.lower(shard, sched, n_max=n_max, amplitude_bound=amplitude_bound, layout=layout).compile()
        _COMPILED[key] = compiled
    return compiled


def _shards(batch: Params, n: int) -> list[Params]:
    """``batch`` split into at most ``n`` equal shards (the last padded with copies
    of the last member, which are dropped afterwards)."""
    (size,) = batch.batch_shape
    per = -(-size // n)
    n = -(-size // per)  # no shard of padding only
    padded = jax.tree.map(lambda x: np.concatenate([np.asarray(x), np.repeat(np.asarray(x)[-1:], per * n - size, axis=0)]), batch)
    return [jax.tree.map(lambda x, i=i: x[i * per : (i + 1) * per], padded) for i in range(n)]


def make_schedule(batch: Params, speeds: np.ndarray, config: SweepConfig) -> dict:
    """The per-speed windows and step common to every member of ``batch``."""
    n_settle, dt_settle, n_record, dt_record = step_schedule(
        config, speeds, batch.operating.lam, batch.bearing.Nb, batch.bearing.r_i, batch.bearing.r_o
    )
    _check_phase_range(batch, speeds, n_settle * dt_settle, 0.5 * n_record * dt_record)
    return {
        "speeds": speeds,
        "n_settle": n_settle,
        "dt_settle": dt_settle,
        "n_record": n_record,
        "dt_record": dt_record,
    }


def _check_phase_range(batch: Params, speeds, settle_s, half_record_s) -> None:
    """The phases within a window reach ``2 pi + omega T``; refuse a schedule beyond
    the range where :func:`~dualrotor_jax._trig.sincos` is accurate."""
    lam = np.abs(np.atleast_1d(batch.operating.lam))
    fastest = np.asarray(speeds) * max(1.0, float(lam.max()))  # |omega_c| lies between omega1 and omega2
    reach = float(np.max(2 * np.pi + fastest * np.maximum(settle_s, half_record_s)))
    if reach > MAX_ARGUMENT:
        raise ValueError(
            f"windows too long for the speeds: phases reach {reach:.3g} rad within one window, "
            f"beyond {MAX_ARGUMENT:.3g} rad where the phase sine/cosine stays accurate; "
            "shorten settle_time or record_revolutions."
        )


def run_dynamics(
    batch: Params, schedule: dict, config: SweepConfig, *, n_max: int | None = None, threads: int | None = None
) -> dict:
    """The compiled batched sweep: NumPy outputs of shape ``(members, 2, speeds)``.

    Inputs must already be validated. ``schedule`` comes from :func:`make_schedule`
    (a study computes it once for all its chunks, so that every chunk integrates with
    the same steps); ``n_max`` (default: the batch's largest Nb) is the roller padding.

    ``threads`` (default :func:`default_threads`, i.e. 1): a members-last batch (at
    least :data:`MEMBERS_LAST_FROM` members) is split into equal shards (at least
    :data:`MIN_MEMBERS_PER_THREAD` members each, at most :data:`MAX_MEMBERS_PER_SHARD`,
    or :data:`THREADED_SHARD` with more than one thread), integrated concurrently by
    that many threads with one compiled program. Members are independent, so the
    split changes no result (bitwise; tested).
    """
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
    layout = "vmap" if size < MEMBERS_LAST_FROM else "members-last"
    largest = MAX_MEMBERS_PER_SHARD if threads == 1 else min(MAX_MEMBERS_PER_SHARD, THREADED_SHARD)
    n = 1 if layout == "vmap" else max(1, min(threads, size // MIN_MEMBERS_PER_THREAD), -(-size // largest))
    shards = _shards(batch, n)
    compiled = _compiled_sweep(shards[0], sched, n_max, float(config.amplitude_bound), layout)
    if len(shards) == 1 or threads == 1:
        outs = [compiled(shard, sched) for shard in shards]
    else:  # the executions run concurrently: XLA releases the GIL
        x64 = jax.config.read("jax_enable_x64")  # thread-local: carry the caller's into the threads

        def run(shard):
            with jax.enable_x64(x64):
                return jax.block_until_ready(compiled(shard, sched))

        with ThreadPoolExecutor(min(threads, len(shards)), thread_name_prefix="dualrotor") as pool:
            outs = list(pool.map(run, shards))
    return {
        name: np.concatenate([np.asarray(o[k]) for o in outs])[:size]
        for k, name in enumerate(SPEED_OUTPUTS)
    }


@float64
def sweep(params, speeds, *, config: SweepConfig | None = None, thermal: bool = True, threads: int | None = None):
    """Run-up over ``speeds``, then run-down from the run-up's end state.

    Parameters
    ----------
    params : Params or list of Params
        One parameter set, a batch (leaves with a leading member axis, see
        :func:`stack_params`) or a list of sets; a batch adds a ``member`` dim.
    speeds : array-like (rad/s)
        LP speeds omega_1, strictly increasing. The run-down visits them in reverse.
    config : SweepConfig, optional
        Step rule and windows; defaults justified in ``docs/convergence.md``.
    thermal : bool
        Also evaluate the friction heat and the bearing temperatures (Eqs. 4-15).
    threads : int, optional
        CPU threads a batch of 32 or more members is split over (default:
        ``$DUALROTOR_THREADS``, else 1; 2 on a 2-core CPU measured 1.75x). Results do
        not depend on it.

    Returns
    -------
    xarray.Dataset
        Dims ``direction`` (``"up"``, ``"down"``) and ``speed`` (plus ``member`` for
        a batch); variables ``amplitude_lp``, ``amplitude_hp`` (m), ``dynamic_load``
        (N, Eq. 3), ``mean_force_x``, ``mean_force_y`` (N), ``stressed_rollers``
        (-), ``status`` (bit field, 0 = ok) and ``steps_per_speed``; with
        ``thermal``, the heats, temperatures and resistances of Eqs. 4-15. The
        attrs record every parameter with its source, the solver settings and the
        package version.
    """
    config = SweepConfig() if config is None else config
    if not isinstance(config, SweepConfig):
        raise TypeError(f"config: expected SweepConfig, got {type(config).__name__}.")
    speeds = check_speeds(speeds)
    batch, batched = as_batch(params)
    check_physics(batch)
    schedule = make_schedule(batch, speeds, config)
    out = run_dynamics(batch, schedule, config, threads=threads)
    ds = sweep_dataset(out, schedule, batch, config, batched=batched)
    if thermal:
        from ._thermal_response import thermal_response

        ds = thermal_response(ds, batch.thermal if batched else _first(batch).thermal)
    return ds


def _first(batch: Params) -> Params:
    return jax.tree.map(lambda x: np.asarray(x)[0], batch)
