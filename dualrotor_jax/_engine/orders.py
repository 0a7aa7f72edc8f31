"""Order tracking in the record window: Fourier integrals at orders ``p omega1 + q omega2``.

An order ``k = (p, q)`` (integers) has the angle ``theta_k = p phi1 + q phi2`` of the
continuous LP and HP unbalance phases (docs/model.md sections 1 and 3), so that
``(1, 0)`` ("1xLP") is the LP unbalance's excitation angle and ``(0, 1)`` ("1xHP")
the HP one's. Over the record window of length ``T`` the sweep integrates, as
running sums alongside the window statistics (no trajectory is stored),
``int cos theta_k``, ``int sin theta_k`` and ``int s cos theta_k``, ``int s sin theta_k``
for ``s`` in ``x1, y1, x2, y2, Fx, Fy``, by the trapezoidal rule on the RK4 steps, as
the window statistics are (:func:`order_tally`). From them, with the window mean ``s_bar``
removed (so that a static sag or a mean force never leaks into an order whose
periods do not fill the window):

    S_k = (2/T) int (s - s_bar) exp(-i theta_k) dt

    amplitude = sqrt((|X_k|^2 + |Y_k|^2) / 2)      (m, or N for the force)
    phase     = -arg(X_k), in degrees in [0, 360)

The amplitude is the RMS of that order's part of the orbit: for an orbit that is a
pure response at the order it equals the RMS amplitude ``sqrt(var x + var y)`` of
the window statistics. The phase is the lag of ``x`` (``x1``, ``x2`` or ``Fx``) behind
the order's excitation angle: ``x ~ |X_k| cos(theta_k - phase)``.
"""

from __future__ import annotations

import numbers

import jax.numpy as jnp
import numpy as np

from .._params.errors import InputError
from .._physics.trig import sincos

__all__ = [
    "DEFAULT_ORDERS",
    "ORDER_OUTPUTS",
    "MAX_ORDER",
    "tracked_orders",
    "check_user_orders",
    "order_label",
    "order_tally",
    "order_results",
    "N_PER_ORDER",
]

#: Orders every sweep tracks: ``(p, q)`` of ``p omega1 + q omega2``.
DEFAULT_ORDERS = ((1, 0), (0, 1))

#: Largest ``|p|`` or ``|q|`` of a user order (beyond it the order angle's range
#: reduction and the record window's resolution are not what the sweep checks).
MAX_ORDER = 20

#: Per-speed outputs of order tracking, each of shape ``(orders, *batch)``.
ORDER_OUTPUTS = (
    "order_amplitude_lp",
    "order_phase_lp",
    "order_amplitude_hp",
    "order_phase_hp",
    "order_amplitude_force",
    "order_phase_force",
)

#: Integral states per order: cos, sin, then (cos, sin) times x1, y1, x2, y2, Fx, Fy.
N_PER_ORDER = 14


def order_label(order) -> str:
    """``(p, q)`` as a label: ``(1, 0)`` -> ``"1xLP"``, ``(-1, 2)`` -> ``"2xHP-1xLP"``
    (positive terms first)."""
    p, q = order
    terms = [(c, name) for c, name in ((p, "LP"), (q, "HP")) if c != 0]
    terms.sort(key=lambda t: t[0] < 0)
    text = ""
    for i, (c, name) in enumerate(terms):
        sign = "-" if c < 0 else ("+" if i else "")
        text += f"{sign}{abs(c)}x{name}"
    return text


def _integer(x) -> bool:
    return isinstance(x, numbers.Integral) and not isinstance(x, (bool, np.bool_))


def check_user_orders(orders) -> tuple[tuple[int, int], ...]:
    """User orders as a tuple of ``(p, q)`` integer pairs, refused with an
    :class:`InputError` where one is not a pair of integers, is ``(0, 0)``, is out of
    ``[-MAX_ORDER, MAX_ORDER]``, or repeats (or negates) a default or an earlier order."""
    try:
        pairs = [tuple(o) for o in orders]
    except TypeError:
        raise InputError(f"SweepConfig.orders = {orders!r}: must be a list of (p, q) integer pairs.") from None
    out: list[tuple[int, int]] = []
    for pair in pairs:
        if len(pair) != 2 or not all(_integer(c) for c in pair):
            raise InputError(f"SweepConfig.orders: {list(pair)!r} is not a pair of integers (p, q) of p omega1 + q omega2.")
        p, q = int(pair[0]), int(pair[1])
        if (p, q) == (0, 0) or max(abs(p), abs(q)) > MAX_ORDER:
            raise InputError(f"SweepConfig.orders: ({p}, {q}) must be non-zero with |p|, |q| <= {MAX_ORDER}.")
        if (p, q) in DEFAULT_ORDERS + tuple(out) or (-p, -q) in DEFAULT_ORDERS + tuple(out):
            raise InputError(f"SweepConfig.orders: ({p}, {q}) ({order_label((p, q))}) is tracked already (1xLP and 1xHP always are).")
        out.append((p, q))
    return tuple(out)


def tracked_orders(user_orders=()) -> tuple[tuple[int, int], ...]:
    """The orders a sweep tracks: :data:`DEFAULT_ORDERS`, then the user's."""
    return DEFAULT_ORDERS + tuple(user_orders)


def _angle(order, phi1, phi2):
    # written so that 1xLP and 1xHP are phi1 and phi2 themselves: the compiler then
    # shares their sine and cosine with the unbalance forces of Eq. (1)
    terms = [c * phi if c not in (1, -1) else (phi if c == 1 else -phi) for c, phi in zip(order, (phi1, phi2)) if c != 0]
    angle = terms[0]
    for term in terms[1:]:
        angle = angle + term
    return angle


def order_tally(orders):
    """The rate of the order states, ``N_PER_ORDER`` rows per order, at the start
    ``tau0`` of each step (in steps): ``rate(tau0, signals, (case, dt))``, where
    ``signals`` (shape ``(6, *batch)``) are ``x1, y1, x2, y2, Fx, Fy`` times ``dt`` at that time (the record
    window's integrands, ``_engine/speed_scan.py``), summed over the steps by the
    trapezoidal rule with the window statistics. The order angle is formed from the
    phases exactly as Eq. (1) forms the unbalance angles, so that the compiler shares
    the sine and cosine of 1xLP and 1xHP with the step's first stage.
    """

    def rate(tau0, signals, args):
        case, dt = args
        t = tau0 * dt
        phi1, phi2 = case.phase0[0] + case.omega1 * t, case.phase0[1] + case.omega2 * t
        trig = []
        for order in orders:
            sin, cos = sincos(_angle(order, phi1, phi2))
            trig += [cos, sin]
        trig = jnp.stack(jnp.broadcast_arrays(*trig)).reshape((len(orders), 1, 2) + signals.shape[1:])
        weights = jnp.concatenate([jnp.broadcast_to(dt, signals.shape[1:])[None], signals])  # dt, then dt x the signals
        # per order: (dt cos, dt sin), then (s cos, s sin) for each signal; one array
        # product, so that XLA:CPU fuses it into a few loops
        return (weights[None, :, None] * trig).reshape((N_PER_ORDER * len(orders),) + signals.shape[1:])

    return rate


def _amplitude_phase(Ic, Is, Ixc, Ixs, Iyc, Iys, mx, my, duration):
    """Amplitude and phase (degrees) of one order of one orbit from its integrals."""
    scale = 2.0 / duration
    xc, xs = scale * (Ixc - mx * Ic), scale * (Ixs - mx * Is)
    yc, ys = scale * (Iyc - my * Ic), scale * (Iys - my * Is)
    amplitude = jnp.sqrt(0.5 * (xc * xc + xs * xs + yc * yc + ys * ys))
    phase = jnp.mod(jnp.degrees(jnp.arctan2(xs, xc)), 360.0)
    return amplitude, phase


def order_results(integrals, means, duration):
    """:data:`ORDER_OUTPUTS` from the order states of a window (shape
    ``(N_PER_ORDER * orders, *batch)``) and the window means ``(x1, y1, x2, y2, Fx, Fy)``
    of the signals; each output of shape ``(orders, *batch)``."""
    per = integrals.reshape((-1, N_PER_ORDER) + integrals.shape[1:])
    Ic, Is = per[:, 0], per[:, 1]
    out = []
    for j in range(3):  # LP (x1, y1), HP (x2, y2), force (Fx, Fy)
        i = 2 + 4 * j
        out += _amplitude_phase(Ic, Is, per[:, i], per[:, i + 1], per[:, i + 2], per[:, i + 3],
                                means[2 * j], means[2 * j + 1], duration)
    return tuple(out)
