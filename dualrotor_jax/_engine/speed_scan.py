"""The speed scan of one member: run-up then run-down, a ``lax.scan`` over speeds.

At each LP speed the state and the continuous phases (docs/model.md section 1) carried
from the previous speed are integrated over a settle window, then over a record
window whose statistics (Eq. 3) and order-tracking Fourier integrals (:mod:`.orders`)
are summed alongside the state by the trapezoidal rule over its RK4 steps
(:func:`record_tally`; docs/model.md section 3: integrals, not trajectories). Run-up
starts from the gravity equilibrium at rest; run-down starts from the run-up's end
state.

Each window is one ``diffrax.diffeqsolve`` with the fixed-step :class:`RK4`. Time
inside a window is counted in steps (``tau = t / dt``), so that the step count is
exact (``t1 = n`` and ``dt0 = 1`` are exact in floating point, where summing a
decimal ``dt`` thousands of times would drift from ``t1`` and add a sliver step).

Batches. The functions here integrate one member (state ``(16,)``); the engine
vmaps them over a batch (``_engine/batched.py``). Every member of a batch shares the
speed grid, and each takes its own steps (its own step rule,
``_engine/schedule.py``): where members' step counts differ, the vmapped loop runs to
the largest and holds a member whose own steps are done, so its steps are those it
takes alone. Members stay independent: no operation mixes them (checked bitwise
across batch sizes, positions and thread splits in ``tests/test_sweep.py``).
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp

from .._params.groups import Params
from .._physics.rotor import N_STATE, gravity_equilibrium, rotor_rhs, rotor_vector_field, speed_case, unbalance_sincos
from .orders import N_PER_ORDER, ORDER_OUTPUTS, order_results, order_tally
from .rk4 import RK4, Forced, TallyRK4
from .status import Status
from .steps import UnitSteps

__all__ = [
    "member_sweep",
    "run_branch",
    "start_state",
    "settle_window",
    "solve_window",
    "state_field",
    "phase_rates",
    "SPEED_OUTPUTS",
    "END_STATE",
    "speed_outputs",
]

#: Per-speed outputs of :func:`member_sweep`, in order.
SPEED_OUTPUTS = (
    "amplitude_lp",
    "amplitude_hp",
    "dynamic_load",
    "mean_force_x",
    "mean_force_y",
    "stressed_rollers",
    "window_variation",
    "status",
    "num_steps",
    "end_state",
)

#: Components of the ``end_state`` output: the state of Eq. (1) (displacements, then
#: velocities) and the continuous phases theta_1, theta_2, theta_c (docs/model.md
#: section 1), with their units. What a branch needs to be continued from a speed.
END_STATE = (
    ("x1", "m"), ("y1", "m"), ("theta_x", "rad"), ("theta_y", "rad"),
    ("x2", "m"), ("y2", "m"), ("phi_x", "rad"), ("phi_y", "rad"),
    ("vx1", "m/s"), ("vy1", "m/s"), ("vtheta_x", "rad/s"), ("vtheta_y", "rad/s"),
    ("vx2", "m/s"), ("vy2", "m/s"), ("vphi_x", "rad/s"), ("vphi_y", "rad/s"),
    ("phase_lp", "rad"), ("phase_hp", "rad"), ("phase_cage", "rad"),
)

_TWO_PI = 2.0 * jnp.pi


def phase_rates(case):
    """``(omega1, omega2, omega_c)`` stacked, shape ``(3, *batch)`` (rad/s)."""
    return jnp.stack(jnp.broadcast_arrays(case.omega1, case.omega2, case.omega_c))


def _field_args(args):
    """``((case, dt), trig)`` of a field's args: ``(case, dt)`` alone (``trig`` None),
    or with the unbalance angles' sines and cosines at the stage's time, ``((case, dt),
    trig)`` (from the solver's :func:`unbalance_forcing`)."""
    if isinstance(args[0], tuple):
        return args
    return args, None


def unbalance_forcing(tau, args):
    """The forcing of every window (:class:`~.rk4.RK4`'s ``forcing``): the sines and
    cosines of the unbalance angles phi1, phi2
    (:func:`~dualrotor_jax._physics.rotor.unbalance_sincos`) at step times ``tau``
    (shape ``(k,)``), each of shape ``(k, 2, *batch)``.

    Computed once per step and carried to the next step's stages, so that XLA does not
    recompute them in every kernel that uses them
    (``benchmarks/experiments/step_kernels.py`` measures the difference). The cage
    angle's sine and cosine are not carried but computed where the bearing rotates into the cage frame: carried,
    they reached that rotation as loaded inputs whose multiply-adds LLVM contracted
    into FMAs differently for a lone member than in a batch (an ulp per step, found
    with ``--xla_cpu_max_isa=AVX``, which has no FMA), and a member would no longer
    be integrated alike alone and in any batch (``tests/test_sweep.py``).
    """
    case, dt = args
    sin, cos = zip(*(unbalance_sincos(case, tau[j] * dt) for j in range(tau.shape[0])))
    return jnp.stack(sin), jnp.stack(cos)


def state_field(tau, y, args):
    """Eq. (1) in step time: ``dy/dtau = dt f(tau dt, y)`` (args ``(case, dt)``, or
    ``((case, dt), trig)`` with the unbalance angles' sines and cosines at ``tau``)."""
    if isinstance(y, Forced):  # diffrax's structure checks see the carried state whole
        return Forced(state_field(tau, y.y, args), jax.tree.map(jnp.zeros_like, y.forcing))
    (case, dt), trig = _field_args(args)
    return dt * rotor_vector_field(tau * dt, y, case, trig)


def _record_integrands(tau, y, case, dt, trig=None):
    """:func:`state_field` at step time ``tau`` and state ``y`` (shape ``(16,)``),
    and the record window's integrands there, times ``dt``: Fx, Fy, Fx^2, Fy^2, x1, y1, x1^2, y1^2, x2, y2,
    x2^2, y2^2 and the loaded rollers (Eq. 3), and the six signals of order tracking
    ``(x1, y1, x2, y2, Fx, Fy)``. ``trig``: the unbalance angles' sines and cosines
    at ``tau``, where known."""
    dq, Fx, Fy, n_contact = rotor_rhs(tau * dt, y, case, trig)
    # as whole arrays, not row by row: XLA:CPU then fuses them into a few loops (41
    # rows stacked one by one were ~40 fusions per step, each a kernel launch)
    pairs = jnp.stack(jnp.broadcast_arrays(Fx, Fy, y[0], y[1], y[4], y[5])).reshape((3, 2) + Fx.shape)
    stats = jnp.concatenate([pairs, pairs * pairs], axis=1).reshape((12,) + Fx.shape)
    integrand = dt * jnp.concatenate([stats, jnp.broadcast_to(n_contact, Fx.shape)[None]])
    signals = dt * jnp.concatenate([pairs[1:], pairs[:1]]).reshape((6,) + Fx.shape)  # x1, y1, x2, y2, Fx, Fy
    return dt * dq, integrand, signals


def record_tally(orders=()):
    """The rate of the record window's integrals for :class:`TallyRK4`: the window
    statistics (:data:`_N_INTEGRALS` rows), then ``N_PER_ORDER`` rows per order
    (:func:`~.orders.order_tally`), at the start of each step.

    The window sums them by the rectangle rule; :func:`_record_window` adds the end
    correction that makes it the trapezoidal rule. Over whole periods of a periodic
    integrand that rule is exact to rounding for the trigonometric polynomials a
    steady response is made of; elsewhere its error is O(dt^2), far below the step's
    own (at 600 rad/s the rule moves F_b by 1e-8 at 64 steps per period, where going
    from 16 to 64 steps moves it by 4e-6). Integrating them as RK4 states instead, four
    stages each, would make a record step about 1.5x as dear as a settle step. The bearing force is the one the step's first
    stage needs: ``rate`` returns both, the field and the integrals' rate.
    """
    order_rate = order_tally(orders) if orders else None

    def rate(tau0, y, args):
        (case, dt), trig = _field_args(args)
        field, integrand, signals = _record_integrands(tau0, y, case, dt, trig)
        if order_rate is not None:
            integrand = jnp.concatenate([integrand, order_rate(tau0, signals, (case, dt))])
        return field, integrand

    return rate


def _record_field(tau, y, args):
    """:func:`state_field` on the state of the record window's ``(state, integrals)``
    (its integrals are :class:`TallyRK4`'s, whose stages see the state alone;
    diffrax's structure checks see the pair)."""
    if isinstance(y, Forced):
        return Forced(_record_field(tau, y.y, args), jax.tree.map(jnp.zeros_like, y.forcing))
    if isinstance(y, tuple):
        return state_field(tau, y[0], args), jnp.zeros_like(y[1])
    return state_field(tau, y, args)


#: Integrals of the record window (``_record_integrands``) that are those of x1, y1,
#: x2, y2, Fx, Fy (rate ``dt`` times the signal).
_SIGNALS = (4, 5, 8, 9, 0, 1)

_N_INTEGRALS = 13


def solve_window(field, y0, n_steps, dt, case, *, saveat=None, solver=None):
    """One window: ``n_steps`` fixed RK4 steps of ``dt`` seconds of ``field`` (time in
    steps, ``tau = t / dt``) from ``y0``; the diffrax solution (default: the end
    state only). Shared by the sweep and by the operating-point analysis.
    ``solver``: ``RK4(forcing=unbalance_forcing)`` by default (the unbalance angles'
    sines and cosines computed once per step and carried to the next one's stages; the
    record window passes a :class:`TallyRK4` with the same forcing; a solver without a
    forcing integrates with every stage computing them itself). The solution's ``ys``
    are the field's states (the forcing the solver carried is dropped)."""
    solver = RK4(forcing=unbalance_forcing) if solver is None else solver
    t0 = jnp.zeros_like(dt)
    args = (case, dt)
    if solver.forcing is not None:
        y0 = Forced(y0, solver.stage_forcing(t0, args))
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        solver,
        t0=t0,
        t1=n_steps,
        dt0=None,  # steps of 1 (UnitSteps): no traced dt0, whose check is a host callback
        y0=y0,
        args=args,
        saveat=diffrax.SaveAt(t1=True) if saveat is None else saveat,
        stepsize_controller=UnitSteps(),
        adjoint=diffrax.ForwardMode(),
        max_steps=None,
        throw=False,
    )
    if solver.forcing is not None:
        ys = jax.tree.map(lambda f: f.y, sol.ys, is_leaf=lambda x: isinstance(x, Forced))  # per SubSaveAt
        sol = eqx.tree_at(lambda s: s.ys, sol, ys)
    return sol


def _window(field, y0, n_steps, dt, case, solver=None):
    """``(end state, steps, failed)``; steps: the window's count, or fewer where it
    failed."""
    sol = solve_window(field, y0, n_steps, dt, case, solver=solver)
    failed = sol.result != diffrax.RESULTS.successful
    steps = sol.stats["num_steps"]
    return jax.tree.map(lambda ys: ys[-1], sol.ys), steps, failed


def _record_window(y, zeros, n_half, dt_record, case, orders):
    """One half of the record window: ``(state and integrals, steps, failed)``, the
    integrals (window statistics, then the order states of :mod:`.orders`) by the
    trapezoidal rule over the RK4 steps: :func:`record_tally`'s rectangle sums, plus
    half a step of the integrand at the end, minus half a step of it at the start
    """
    rate = record_tally(orders)
    solver = TallyRK4(tally_rate=rate, forcing=unbalance_forcing)
    (y_end, tally), steps, fail = _window(_record_field, (y, zeros), n_half, dt_record, case, solver)
    args = (case, dt_record)
    tally = tally + 0.5 * (rate(n_half, y_end, args)[1] - rate(jnp.zeros_like(n_half), y, args)[1])
    return jnp.concatenate([y_end, tally]), steps, fail


def settle_window(case, y, phase, n_settle, dt_settle):
    """The settle window at one speed: ``n_settle`` RK4 steps of ``dt_settle`` (s) of
    Eq. (1) from state ``y`` (zero steps when ``settle_time = 0``), with the
    continuous phases ``phase`` (rad, docs/model.md section 1) carried across it at the
    rates of ``case``. Returns ``(y, phase, num_steps, failed)``.

    The one settle step of the package: the sweep's speed step and the
    operating-point analysis (which settles at its speed the way the sweep does
    before recording) both take it.
    """
    y, steps, failed = _window(state_field, y, n_settle, dt_settle, case)
    phase = jnp.mod(phase + phase_rates(case) * (n_settle * dt_settle), _TWO_PI)
    return y, phase, steps, failed


def _variance(mean_sq, mean):
    return jnp.maximum(mean_sq - mean * mean, 0.0)


def _window_statistics(integrals, duration):
    """Eq. (3) and the RMS amplitudes from the integral states of a window."""
    m = integrals / duration
    mFx, mFy, mFx2, mFy2, mx1, my1, mx12, my12, mx2, my2, mx22, my22, n_b = m
    dynamic_load = jnp.sqrt(_variance(mFx2, mFx) + _variance(mFy2, mFy))
    amp_lp = jnp.sqrt(_variance(mx12, mx1) + _variance(my12, my1))
    amp_hp = jnp.sqrt(_variance(mx22, mx2) + _variance(my22, my2))
    return amp_lp, amp_hp, dynamic_load, mFx, mFy, n_b


def _speed_step(params: Params, n_max: int, amplitude_bound: float, orders=()):
    n_integrals = _N_INTEGRALS + N_PER_ORDER * len(orders)

    def step(carry, sched):
        y, phase, status = carry
        omega1, n_settle, dt_settle, n_record, dt_record = sched
        case = speed_case(params, omega1, phase, n_max)
        omegas = phase_rates(case)

        y, phase, steps_s, fail_s = settle_window(case, y, phase, n_settle, dt_settle)

        # Record window in two halves (n_record is even), statistics integrated on
        # the fly. Comparing the halves tells a periodic response (identical halves
        # when half the window is a whole number of common periods) from a
        # quasi-periodic or rattling one, whose window statistics scatter.
        n_half = 0.5 * n_record
        T_half = n_half * dt_record
        zeros = jnp.zeros((n_integrals,) + y.shape[1:], y.dtype)

        def record_half(carry, _):  # a scan of two, so that one solve is compiled
            y, phase, integrals = carry
            case = speed_case(params, omega1, phase, n_max)
            y_aug, steps, fail = _record_window(y, zeros, n_half, dt_record, case, orders)
            y, part = y_aug[:N_STATE], y_aug[N_STATE:]
            phase = jnp.mod(phase + omegas * T_half, _TWO_PI)
            return (y, phase, integrals + part), (steps, fail, _window_statistics(part[:_N_INTEGRALS], T_half)[2])

        (y, phase, integrals), (steps, fails, halves) = jax.lax.scan(record_half, (y, phase, zeros), None, length=2)
        steps_r, fail_r = jnp.sum(steps, axis=0), jnp.any(fails)
        amp_lp, amp_hp, dynamic_load, mFx, mFy, n_b = _window_statistics(integrals[:_N_INTEGRALS], 2 * T_half)
        variation = jnp.where(dynamic_load > 0, jnp.abs(halves[0] - halves[1]) / jnp.where(dynamic_load > 0, dynamic_load, 1.0), 0.0)

        finite = jnp.all(jnp.isfinite(y), axis=0) & jnp.isfinite(dynamic_load)
        new = (
            jnp.where(finite, 0, int(Status.NONFINITE))
            | jnp.where(jnp.maximum(amp_lp, amp_hp) > amplitude_bound, int(Status.AMPLITUDE_BOUND), 0)
            | jnp.where(fail_s | fail_r, int(Status.SOLVER_FAILED), 0)
        )
        status = status | new
        steps = jnp.broadcast_to(steps_s + steps_r, status.shape)
        end = jnp.concatenate([y, phase])  # what continuing the branch from here needs
        out = (amp_lp, amp_hp, dynamic_load, mFx, mFy, n_b, variation, status, steps, end)
        if orders:
            means = tuple(integrals[i] / (2 * T_half) for i in _SIGNALS)
            out = out + order_results(integrals[_N_INTEGRALS:], means, 2 * T_half)
        return (y, phase, status), out

    return step


def start_state(params: Params, n_max: int):
    """The run-up's initial carry of one member: gravity equilibrium at rest (state
    ``(16,)``), phases 0 (``(3,)``), status (the ``NO_EQUILIBRIUM`` bit where the
    Newton iteration failed)."""
    y0, ok = gravity_equilibrium(params, n_max)
    status0 = jnp.where(ok, 0, int(Status.NO_EQUILIBRIUM)).astype(jnp.int32)
    return y0, jnp.zeros((3,), y0.dtype), status0


def run_branch(params: Params, schedule, n_max: int, amplitude_bound: float, carry, orders=()):
    """Continue ``carry = (state, phases, status)`` over the speeds of ``schedule``,
    in the schedule's order.

    Returns ``(final_carry, outputs)``; outputs are :func:`speed_outputs` of
    ``orders`` over the speeds, in the schedule's order.
    """
    return jax.lax.scan(_speed_step(params, n_max, amplitude_bound, orders), carry, schedule)


def speed_outputs(orders=()) -> tuple[str, ...]:
    """Names of the per-speed outputs: :data:`SPEED_OUTPUTS`, then, where orders are
    tracked, the order outputs (:data:`~.orders.ORDER_OUTPUTS`, each over the orders)."""
    return SPEED_OUTPUTS + (ORDER_OUTPUTS if orders else ())


def member_sweep(params: Params, schedule, n_max: int, amplitude_bound: float, orders=(), carry=None):
    """Run-up then run-down of one member (pure; the engine vmaps it over a batch).

    Parameters
    ----------
    params : Params
        One member (scalar leaves).
    schedule : tuple of arrays over speeds
        ``(omega1 [rad/s], n_settle, dt_settle [s], n_record, dt_record [s])`` in
        increasing speed order (shape ``(speeds,)``), step counts as floats.
    n_max : int (static)
        Roller padding, at least the member's ``Nb``.
    amplitude_bound : float (static)
        RMS amplitude (m) above which a member is marked failed.
    orders : tuple of (p, q) (static)
        Orders ``p omega1 + q omega2`` tracked in the record window (:mod:`.orders`);
        none by default.
    carry : tuple, optional
        The run-up's start, :func:`start_state` (default: computed here). The batched
        sweep computes it in a program of its own (``_engine/batched.py``).

    Returns
    -------
    tuple of arrays of shape ``(2, n_speeds)``
        :func:`speed_outputs`, direction ``0 = up``, ``1 = down``, both in
        increasing speed order. ``end_state`` has shape ``(2, n_speeds, 19)``
        (:data:`END_STATE`), the order outputs ``(2, n_speeds, orders)``.
    """
    carry = start_state(params, n_max) if carry is None else carry
    # run-up then run-down as one scan over the speeds there and back (one compiled
    # speed step instead of two), carrying the state through the top speed
    n = len(schedule[0])
    there_and_back = tuple(jnp.concatenate([jnp.asarray(a), jnp.asarray(a)[::-1]]) for a in schedule)
    _, out = run_branch(params, there_and_back, n_max, amplitude_bound, carry, orders)
    return tuple(jnp.stack([v[:n], v[n:][::-1]]) for v in out)
