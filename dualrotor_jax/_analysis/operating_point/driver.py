"""The JAX driver of an operating-point analysis: the continuation to the operating
point, then the recorded window there.

The branch is reached the way :func:`~dualrotor_jax.sweep` reaches it: the same
continuation (:func:`~dualrotor_jax._engine.speed_scan.run_branch`, from
:func:`~dualrotor_jax._engine.speed_scan.start_state`), the same speed grid and the
same per-speed windows and steps (:func:`~dualrotor_jax._engine.schedule.make_schedule`).
At the operating point's speed the sweep's settle window is integrated as the sweep
does it (:func:`~dualrotor_jax._engine.speed_scan.settle_window`), and then, in
place of the sweep's record window, a longer recorded window from the same state with
the trajectory saved (the only place in the package that saves one: the sweep
integrates its statistics on the fly, docs/model.md section 3). The window's first
``record_revolutions`` LP revolutions are thus the sweep's record window.

**Window.** ``revolutions`` LP revolutions, rounded up to a whole number of common
periods when lambda is a small-integer ratio (lambda = 6/5: the common period is 5
LP revolutions = 6 HP revolutions). The step is the sweep's record step where one LP
revolution holds a whole number of them, else that step shortened until it does:
every LP revolution (a Poincare sample) ends on a step. HP-revolution samples are
diffrax's interpolation where they fall between steps.
"""

from __future__ import annotations

import dataclasses
import json
import math

import diffrax
import jax
import numpy as np

from ..._engine import programs as _programs
from ..._engine import traces
from ..._engine.config import SweepConfig
from ..._engine.programs import ProgramRegistry, compiler_options
from ..._engine.progress import Reporter, compiling
from ..._engine.segments import blocks, run_segments, segment_length
from ..._engine.speed_scan import run_branch, settle_window, solve_window, start_state, state_field
from ..._engine.status import Status
from ..._params.groups import Params
from ..._params.limits import check_memory
from ..._physics.rotor import rotor_rhs, speed_case
from .signals import STATE_SIGNALS
from .spectrum import commensurate_ratio

#: Memory one saved state of the window takes through the analysis (the states,
#: forces, signals and their spectra, with the copies the FFT makes), bytes.
BYTES_PER_SAMPLE = 1024

__all__ = ["RecordedWindow", "Recording", "plan_recorded_window", "branch_carries", "record_window"]


@dataclasses.dataclass(frozen=True, eq=False)
class RecordedWindow:
    """The recorded window at an operating point (speed ``speed``, rad/s).

    ``revolutions`` LP revolutions of ``steps_per_revolution`` RK4 steps of ``dt``
    (s), one state saved every ``save_every`` steps at the step times ``save_tau``
    (``tau = t / dt``) and one at each HP revolution, ``hp_tau``; preceded by the
    sweep's settle window, ``n_settle`` steps of ``dt_settle`` (s). ``lam``: the
    speed ratio; ``ratio``: its small-integer form ``(p, q)`` or ``None``;
    ``record_revolutions``: the sweep's record window (LP revolutions).
    """

    speed: float
    lam: float
    ratio: tuple | None
    revolutions: int
    steps_per_revolution: int
    dt: float
    save_every: int
    record_revolutions: int
    n_settle: float
    dt_settle: float
    save_tau: np.ndarray
    hp_tau: np.ndarray

    @property
    def f_L(self) -> float:
        """LP rotation frequency (Hz)."""
        return self.speed / (2 * np.pi)

    @property
    def f_H(self) -> float:
        """HP rotation frequency |lambda| f_L (Hz)."""
        return abs(self.lam) * self.f_L

    @property
    def n_steps(self) -> int:
        return self.revolutions * self.steps_per_revolution

    @property
    def revolution_stride(self) -> int:
        """Saved samples per LP revolution (every revolution ends on a saved step)."""
        return self.steps_per_revolution // self.save_every

    @property
    def block_samples(self) -> int:
        """Saved samples per block as long as the sweep's record window."""
        return self.record_revolutions * self.steps_per_revolution // self.save_every

    def record(self) -> str:
        """The window, as JSON (the dataset's attrs)."""
        return json.dumps({
            "start": "the sweep's settle window at this speed, then its record window made longer",
            "revolutions": self.revolutions, "steps_per_revolution": self.steps_per_revolution,
            "dt_s": self.dt, "save_every": self.save_every,
            "duration_s": self.revolutions * 2 * np.pi / self.speed,
            "record_revolutions": self.record_revolutions,
        })


def _window_revolutions(T_L: float, per_common: int, duration, revolutions) -> int:
    """LP revolutions of the window: ``duration`` (s) or ``revolutions`` (default
    100), rounded up to whole LP revolutions and whole common periods."""
    if duration is not None:
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration = {duration!r}: must be a finite number > 0 (s).")
        revs = math.ceil(duration / T_L - 1e-9)
    else:
        revs = 100 if revolutions is None else int(revolutions)
    revs = per_common * math.ceil(revs / per_common)
    if revs < 3 * per_common or revs < 6:
        raise ValueError(f"the window must hold at least 6 LP revolutions and 3 common periods; got {revs}.")
    return revs


def plan_recorded_window(speed: float, lam: float, speed_schedule, config: SweepConfig, *, duration,
                         revolutions, save_every: int) -> RecordedWindow:
    """The recorded window at ``speed`` (rad/s), from the sweep's schedule at that
    speed, ``speed_schedule = (omega1, n_settle, dt_settle, n_record, dt_record)``."""
    _, n_settle, dt_settle, n_record, dt_record = speed_schedule
    ratio = commensurate_ratio(lam)
    T_L = 2 * np.pi / speed
    revs = _window_revolutions(T_L, ratio[1] if ratio else 1, duration, revolutions)
    R = config.record_revolutions
    if int(n_record) % R == 0 and (int(n_record) // R) % save_every == 0:
        n_rev = int(n_record) // R  # the sweep's own record step
    else:
        n_rev = save_every * math.ceil(T_L / (float(dt_record) * save_every) - 1e-9)
    dt = T_L / n_rev
    T_H = 2 * np.pi / abs(lam * speed)
    n_hp = int(math.floor(revs * T_L / T_H + 1e-9))
    check_memory((revs * n_rev / save_every + n_hp) * BYTES_PER_SAMPLE,
                 f"a recorded window of {revs} LP revolutions ({revs * n_rev // save_every} saved states)",
                 "record fewer revolutions (--revolutions, --duration) or save fewer states (save_every)")
    return RecordedWindow(
        speed=speed, lam=lam, ratio=ratio, revolutions=revs, steps_per_revolution=n_rev, dt=dt,
        save_every=save_every, record_revolutions=R, n_settle=float(n_settle), dt_settle=float(dt_settle),
        save_tau=np.arange(0, revs * n_rev, save_every, dtype=np.float64),
        hp_tau=np.arange(n_hp, dtype=np.float64) * (T_H / dt),
    )


def _path_segment(params: Params, block, carry, n_max: int, amplitude_bound: float):
    """The continuation over the speeds of ``block`` (one speed per element, in the
    visiting order): ``(carry, carries)``, the carry after each speed, so that the
    continuation can be resumed at any operating point."""

    def body(carry, sched):
        one = tuple(s[None] for s in sched)
        carry, _ = run_branch(params, one, n_max, amplitude_bound, carry)
        return carry, carry

    return jax.lax.scan(body, carry, block)


def _program(name: str, fn, params: Params, args: tuple, static, programs, reporter=None, options=True):
    """``fn(params, *args)`` compiled through the package's registry (its cache and
    saved traces; its compiler options unless ``options`` is None: XLA's defaults),
    called as ``run(params, *args)``."""
    leaves, treedef = jax.tree.flatten(params)
    compiled = (_programs.PROGRAMS if programs is None else programs).compile(
        name, lambda xs, *rest: fn(jax.tree.unflatten(treedef, xs), *rest), (traces.spec(leaves), *traces.spec(args)),
        static=(str(treedef), *static), options=None if options is None else compiler_options(), announce=compiling(reporter, f"the {name} program"))
    return lambda p, *rest: compiled(jax.tree.leaves(p), *rest)


def path_order(n: int, i: int, branch: str) -> tuple[np.ndarray, dict]:
    """``(order, visits)``: the indices of the ``n`` sweep speeds the continuation to
    speed ``i`` visits on ``branch`` (``"up"``, ``"down"``, ``"both"``), in order,
    and where in ``order`` each branch reaches the operating point."""
    if branch == "up":
        return np.arange(i + 1), {"up": i}
    order = np.concatenate([np.arange(n), np.arange(n - 1, i - 1, -1)])
    return order, {"up": i, "down": order.size - 1} if branch == "both" else {"down": order.size - 1}


def branch_carries(params: Params, schedule, i: int, branch: str, amplitude_bound: float, *,
                   progress: Reporter | None = None, programs: ProgramRegistry | None = None) -> dict:
    """The continuation carries ``(state, phases, status)`` with which each branch
    arrives at the operating point, speed ``i`` of ``schedule``: ``{"up": ...}``,
    ``{"down": ...}`` or both. The run-up visits the speeds up to ``i``; the run-down
    the whole run-up, then the speeds from the top down to ``i``. The operating
    point's last visit is left out: the recorded window takes its place. The path
    runs in segments (:mod:`~dualrotor_jax._engine.segments`); ``progress`` hears of
    each segment's speed steps."""
    order, visits = path_order(schedule[0].size, i, branch)
    path = tuple(np.asarray(s, np.float64)[order[:-1]] for s in schedule)
    n_max = int(params.bearing.Nb)
    start = _program("point_start", lambda p: start_state(p, n_max), params, (), (n_max,), programs, progress)
    carry0 = jax.block_until_ready(start(params))
    total = order.size - 1
    carries = ()
    if total:
        schedule_blocks = blocks(path, segment_length(total))
        segment = _program("point_path", lambda p, block, c: _path_segment(p, block, c, n_max, float(amplitude_bound)),
                           params, (schedule_blocks[0], carry0), (n_max, float(amplitude_bound)), programs, progress)
        carries = run_segments(lambda block, c: segment(params, block, c), carry0, schedule_blocks, total=total,
                               on_segment=None if progress is None else progress.speeds_done)
    return {name: carry0 if j == 0 else tuple(np.asarray(c[j - 1]) for c in carries) for name, j in visits.items()}


def _settle_and_record(params: Params, carry, omega1, n_settle, dt_settle, n_steps, dt, save_tau,
                       hp_tau, n_max: int):
    """The sweep's settle window at ``omega1``, then ``n_steps`` RK4 steps of ``dt``
    with the state saved at ``save_tau`` (on steps) and at ``hp_tau``; time in steps
    (``tau = t / dt``) as in the continuation. The bearing force of Eq. (2) is
    evaluated on the saved states."""
    y, phase, _ = carry
    case = speed_case(params, omega1, phase, n_max)
    y, phase, _, fail_s = settle_window(case, y, phase, n_settle, dt_settle)
    case = speed_case(params, omega1, phase, n_max)
    saveat = diffrax.SaveAt(subs=[diffrax.SubSaveAt(ts=save_tau), diffrax.SubSaveAt(ts=hp_tau)])
    sol = solve_window(state_field, y, n_steps, dt, case, saveat=saveat)
    ys, ys_hp = sol.ys
    _, Fx, Fy, n_contact = jax.vmap(lambda tau, y: rotor_rhs(tau * dt, y, case))(save_tau, ys)
    failed = fail_s | (sol.result != diffrax.RESULTS.successful)
    return ys, ys_hp, Fx, Fy, n_contact, failed




@dataclasses.dataclass(frozen=True, eq=False)
class Recording:
    """The recorded window of one branch: ``time`` (s, from the window's start);
    ``states`` (``(time, 16)``, Eq. 1's state) and the bearing force ``Fx``, ``Fy``
    (N, Eq. 2) and ``n_contact`` (stressed rollers) at those times; ``hp_states``,
    once per HP revolution; ``status``: the :class:`Status` bits of the
    continuation and the window."""

    time: np.ndarray
    states: np.ndarray
    hp_states: np.ndarray
    Fx: np.ndarray
    Fy: np.ndarray
    n_contact: np.ndarray
    status: int

    def signals(self) -> dict:
        """The time histories: the state's displacements and tilts, then ``Fx``, ``Fy``."""
        signals = {name: self.states[:, idx] for name, (idx, _, _) in STATE_SIGNALS.items()}
        signals["Fx"], signals["Fy"] = self.Fx, self.Fy
        return signals


def record_window(params: Params, carry, window: RecordedWindow, *, progress: Reporter | None = None,
                  programs: ProgramRegistry | None = None) -> Recording:
    """Settle and record ``window`` from the continuation's ``carry``; ``progress``
    hears of the compile and, at the end, of one speed step."""
    n_max = int(params.bearing.Nb)
    args = (tuple(carry), *(np.float64(x) for x in (window.speed, window.n_settle, window.dt_settle, window.n_steps,
                                                   window.dt)), window.save_tau, window.hp_tau)
    # XLA's default options: its bearing force over the saved states (one reduction
    # over thousands of samples) is summed by YNNPACK, as the analysis defines it
    run = _program("point_window", lambda p, *a: _settle_and_record(p, *a, n_max=n_max), params, args, (n_max,),
                   programs, progress, options=None)
    ys, ys_hp, Fx, Fy, n_c, failed = run(params, *args)
    ys = np.asarray(ys)
    if progress is not None:
        progress.speeds_done(1)
    status = int(carry[2]) | (int(Status.SOLVER_FAILED) if bool(failed) else 0)
    if not np.all(np.isfinite(ys)):
        status |= int(Status.NONFINITE)
    return Recording(window.save_tau * window.dt, ys, np.asarray(ys_hp), np.asarray(Fx), np.asarray(Fy),
                     np.asarray(n_c), status)
