"""Continuing many branches at once, each from a stored state over speeds of its own.

A sweep stores, at every speed and direction, the state it continues from
(``end_state``: the Eq. (1) state and the continuous phases,
:data:`~dualrotor_jax._engine.speed_scan.END_STATE`). :func:`continue_branches`
takes a batch of such starting points, each with its own parameters and its own
speed schedule (the fine speeds across one jump), and runs every branch through the
same speed step as the sweep (:func:`~dualrotor_jax._engine.speed_scan.run_branch`:
settle window, then the record window's statistics). The branches are ``vmap``-ed
(members first), each with its own speeds and windows; a lone branch rounds as it
would in a batch, as a lone member of a sweep does (``_engine/batched.py``). One
compiled program per shape (branches, speeds per segment, roller padding): the
scan runs in segments (:mod:`.segments`), bitwise as one scan.
"""

from __future__ import annotations

import jax
import numpy as np

from .._params.groups import Params
from .._physics.rotor import N_STATE
from .config import SweepConfig
from . import programs as _programs
from . import traces
from .progress import Reporter, compiling
from .programs import ProgramRegistry, compiler_options
from .segments import blocks, run_segments, segment_length
from .speed_scan import SPEED_OUTPUTS, run_branch
from .x64 import float64

__all__ = ["continue_branches"]

def _segment_program(params: Params, block, carry, n_max: int, amplitude_bound: float):
    """One segment of every branch's speed scan: ``(carry, outputs)`` (branches first)."""
    return jax.vmap(lambda p, sched, c: run_branch(p, sched, n_max, amplitude_bound, c))(params, block, carry)


def _compiled(params, block, carry, n_max: int, amplitude_bound: float, programs=None, reporter=None):
    """The compiled segment program for the branches' shape and a segment's length,
    called as ``segment(params, block, carry)``."""
    programs = _programs.PROGRAMS if programs is None else programs
    leaves, treedef = jax.tree.flatten(params)
    specs = traces.spec([*leaves, *block, *carry])
    n_leaves, n_sched = len(leaves), len(block)

    def program(xs):  # over plain lists, as a saved trace's inputs must be (:mod:`.traces`)
        p = jax.tree.unflatten(treedef, xs[:n_leaves])
        sched, c = tuple(xs[n_leaves:n_leaves + n_sched]), tuple(xs[n_leaves + n_sched:])
        return _segment_program(p, sched, c, n_max, amplitude_bound)

    # the sweep's options: the same arithmetic as the sweep, in a batch of any size
    run = programs.compile("branches", program, (specs,), static=(str(treedef), n_sched, n_max, amplitude_bound),
                           options=compiler_options(), announce=compiling(reporter, "the branches program"))
    return lambda p, sched, c: run([*jax.tree.leaves(p), *sched, *c])


@float64
def continue_branches(params: Params, schedules: dict, state: np.ndarray, config: SweepConfig, *,
                      n_max: int | None = None, progress: Reporter | None = None,
                      programs: ProgramRegistry | None = None) -> dict:
    """Continue ``branches`` branches, each from its own stored state (pure, compiled).

    Parameters
    ----------
    params : Params
        One parameter set per branch (leaves of shape ``(branches,)``).
    schedules : dict
        ``speeds`` (rad/s), ``n_settle``, ``dt_settle`` (s), ``n_record``, ``dt_record``
        (s), each of shape ``(branches, speeds)``: the speeds each branch visits, in
        its order of travel, with their windows
        (:func:`~dualrotor_jax._engine.config.member_schedule`).
    state : array, shape ``(branches, 19)``
        The state each branch starts from (``end_state`` of a sweep: Eq. (1) state,
        then the phases theta_1, theta_2, theta_c in rad).
    config : SweepConfig
        Its ``amplitude_bound`` marks failed branches, as in the sweep.
    n_max : int, optional
        Roller padding (default: the largest ``Nb``).
    progress : Reporter, optional
        Told of the compile and, after each segment of the speed scan
        (:mod:`.segments`), of the speed steps done (a step of all branches
        counts one).
    programs : ProgramRegistry, optional
        The registry to compile through (default
        :data:`~dualrotor_jax._engine.programs.PROGRAMS`).

    Returns
    -------
    dict of NumPy arrays of shape ``(branches, speeds)``
        :data:`~dualrotor_jax._engine.speed_scan.SPEED_OUTPUTS` at each visited
        speed (``end_state``: ``(branches, speeds, 19)``).
    """
    n_max = int(np.max(params.bearing.Nb)) if n_max is None else int(n_max)
    sched = tuple(
        np.asarray(schedules[k], np.float64) for k in ("speeds", "n_settle", "dt_settle", "n_record", "dt_record")
    )
    state = np.asarray(state, np.float64)
    (n,) = params.batch_shape
    carry = (state[:, :N_STATE], state[:, N_STATE:], np.zeros(n, np.int32))
    total = sched[0].shape[1]
    schedule_blocks = blocks(sched, segment_length(total), axis=1)
    segment = _compiled(params, schedule_blocks[0], carry, n_max, float(config.amplitude_bound), programs, progress)
    out = run_segments(lambda block, c: segment(params, block, c), carry, schedule_blocks, axis=1, total=total,
                       on_segment=None if progress is None else progress.speeds_done)
    return {name: v[:n] for name, v in zip(SPEED_OUTPUTS, out)}
