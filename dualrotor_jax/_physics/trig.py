"""``sincos``: sine and cosine of the continuous phases, cheap on vector hardware.

Every evaluation of Eq. (1) needs the sine and cosine of three phases (the two
unbalance angles and the cage angle, Eq. 1-2). XLA:CPU's float64 ``sin``/``cos``
are general-purpose and dear in the step. This version shares one range reduction between sine and cosine and uses only
multiply-adds and selects, which vectorise.

Range reduction (Cody-Waite, fdlibm's three-part ``pi/2``): ``x = k pi/2 + r`` with
``|r| <= pi/4``; exact to a few ulp of ``r`` for ``|x| < 2^20 pi/2`` (about
1.6e6 rad). The sweep re-wraps every phase to ``[0, 2 pi)`` at each window start,
so its arguments stay below ``2 pi + omega T_window``; :data:`MAX_ARGUMENT` is
checked on the schedule before compiling. Then fdlibm's minimax polynomials of
degree 13 (sine) and 14 (cosine) on ``|r| <= pi/4`` (without fdlibm's extra
correction of the cosine near ``pi/4``): within 2 ulp of NumPy over the whole
range (``tests/test_trig.py``).
"""

from __future__ import annotations

import math

import jax.numpy as jnp

__all__ = ["sincos", "MAX_ARGUMENT"]

#: Largest |argument| (rad) for which the range reduction is accurate to a few ulp.
MAX_ARGUMENT = 2.0**20 * (math.pi / 2)

# pi/2 in three parts of 33 bits (fdlibm's pio2_1, pio2_2, pio2_3) and the tail
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_PIO2_3T = 8.47842766036889956997e-32
_TWO_OVER_PI = 6.36619772367581382433e-01


# fdlibm's minimax coefficients on |r| <= pi/4 (k_sin.c, k_cos.c)
_S = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
      2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_C = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
      -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)


def _poly(z, coefficients):
    out = coefficients[-1]
    for c in coefficients[-2::-1]:
        out = c + z * out
    return out


def _kernels(r):
    """``(sin r, cos r)`` for ``|r| <= pi/4``."""
    z = r * r
    sin = r + (r * z) * _poly(z, _S)
    cos = 1.0 - 0.5 * z + (z * z) * _poly(z, _C)
    return sin, cos


def sincos(x):
    """``(sin x, cos x)`` of a float64 array (rad), to a few ulp for ``|x| <`` :data:`MAX_ARGUMENT`."""
    x = jnp.asarray(x)
    k = jnp.round(x * _TWO_OVER_PI)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    r = r - k * _PIO2_3T
    s, c = _kernels(r)
    q = jnp.mod(k, 4.0)  # quadrant 0..3
    sin = jnp.where(q == 0, s, jnp.where(q == 1, c, jnp.where(q == 2, -s, -c)))
    cos = jnp.where(q == 0, c, jnp.where(q == 1, -s, jnp.where(q == 2, -c, s)))
    return sin, cos
