"""The hand-written scalar baseline: one member at a time, a plain ``@numba.njit``
fixed-step RK4 loop in float64 (fastmath off).

Same model as the engine (Eq. 1a-1h, Eq. 2 with Nb rollers, Hertz exponent 10/9 and
clearance delta0, rotated into the cage frame so each evaluation needs one sin/cos
pair of the cage angle), same windows and steps (``member_schedule``), same
continuation (gravity-equilibrium start, continuous phases, run-up then run-down)
and the same statistics (Eq. 3 dynamic load, RMS amplitudes, stressed rollers),
integrated with the RK4 weights. What a scalar code does naturally and a vmapped
one cannot: the Hertz power is evaluated only for rollers in contact (a branch).

Run standalone to check it against the engine (5 speeds, 400-1000 rad/s, default
windows): each speed alone from the gravity equilibrium must agree within 0.5 %;
the continued sweep is shown beside the baseline's own scatter under a 1e-15
change of the start state (the continued sweep is sensitive to rounding):

    .venv/bin/python benchmarks/baselines/numba_rk4.py --json benchmarks/results/numba_check.json
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numba
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _common  # noqa: E402

HERTZ = 10.0 / 9.0
TWO_PI = 2.0 * math.pi
N_INT = 13


@numba.njit(cache=True, fastmath=False)
def rhs(t, y, P, rc, rs, nb, ph1, ph2, phc, w1, w2, wc, dy):
    """Eq. (1) with Eq. (2): writes dy/dt into ``dy``; returns (Fx, Fy, n_contact)."""
    m1, m2, Jd1, Jp1, Jd2, Jp2 = P[0], P[1], P[2], P[3], P[4], P[5]
    k1, k2, k3, c1, c2, c3 = P[6], P[7], P[8], P[9], P[10], P[11]
    l1, l2, l3, l4, l5, g = P[12], P[13], P[14], P[15], P[16], P[17]
    Kb, d0, e1, e2 = P[18], P[19], P[23], P[24]
    x1, y1, tx, ty, x2, y2, px, py = y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7]
    vx1, vy1, vtx, vty, vx2, vy2, vpx, vpy = y[8], y[9], y[10], y[11], y[12], y[13], y[14], y[15]
    phi1 = ph1 + w1 * t
    phi2 = ph2 + w2 * t
    phic = phc + wc * t
    s = l2 - l5
    X = x1 + ty * s - x2 - py * l4
    Y = y1 - tx * s - y2 + px * l4
    c = math.cos(phic)
    sn = math.sin(phic)
    u = X * c + Y * sn
    v = Y * c - X * sn
    fu = 0.0
    fv = 0.0
    nc = 0.0
    for k in range(nb):
        d = u * rc[k] + v * rs[k] - d0
        if d > 0.0:
            p = d**HERTZ
            fu += p * rc[k]
            fv += p * rs[k]
            nc += 1.0
    fu *= Kb
    fv *= Kb
    Fx = fu * c - fv * sn
    Fy = fu * sn + fv * c
    f1 = m1 * w1 * w1 * e1
    f2 = m2 * w2 * w2 * e2
    ax1_1 = x1 - ty * l1
    ax1_2 = x1 + ty * l2
    vx1_1 = vx1 - vty * l1
    vx1_2 = vx1 + vty * l2
    ay1_1 = y1 + tx * l1
    ay1_2 = y1 - tx * l2
    vy1_1 = vy1 + vtx * l1
    vy1_2 = vy1 - vtx * l2
    ax2_3 = x2 - py * l3
    vx2_3 = vx2 - vpy * l3
    ay2_3 = y2 + px * l3
    vy2_3 = vy2 + vpx * l3
    for i in range(8):
        dy[i] = y[8 + i]
    dy[8] = (f1 * math.cos(phi1) - Fx - m1 * g - c1 * vx1_1 - c2 * vx1_2 - k1 * ax1_1 - k2 * ax1_2) / m1
    dy[9] = (f1 * math.sin(phi1) - Fy - c1 * vy1_1 - c2 * vy1_2 - k1 * ay1_1 - k2 * ay1_2) / m1
    dy[10] = (Fy * s - w1 * Jp1 * vty - c1 * l1 * vy1_1 + c2 * l2 * vy1_2 - k1 * l1 * ay1_1 + k2 * l2 * ay1_2) / Jd1
    dy[11] = (-Fx * s + w1 * Jp1 * vtx + c1 * l1 * vx1_1 - c2 * l2 * vx1_2 + k1 * l1 * ax1_1 - k2 * l2 * ax1_2) / Jd1
    dy[12] = (f2 * math.cos(phi2) + Fx - m2 * g - c3 * vx2_3 - k3 * ax2_3) / m2
    dy[13] = (f2 * math.sin(phi2) + Fy - c3 * vy2_3 - k3 * ay2_3) / m2
    dy[14] = (-Fy * l4 - w2 * Jp2 * vpy - c3 * l3 * vy2_3 - k3 * l3 * ay2_3) / Jd2
    dy[15] = (Fx * l4 + w2 * Jp2 * vpx + c3 * l3 * vx2_3 + k3 * l3 * ax2_3) / Jd2
    return Fx, Fy, nc


@numba.njit(cache=True, fastmath=False)
def _integrand(y, Fx, Fy, nc, out):
    x1, y1, x2, y2 = y[0], y[1], y[4], y[5]
    out[0] = Fx
    out[1] = Fy
    out[2] = Fx * Fx
    out[3] = Fy * Fy
    out[4] = x1
    out[5] = y1
    out[6] = x1 * x1
    out[7] = y1 * y1
    out[8] = x2
    out[9] = y2
    out[10] = x2 * x2
    out[11] = y2 * y2
    out[12] = nc


@numba.njit(cache=True, fastmath=False)
def window(y, n, dt, P, rc, rs, nb, ph, w1, w2, wc, record, acc, work):
    """``n`` RK4 steps of size ``dt`` from local time 0, in place on ``y``; with
    ``record``, adds the RK4 quadrature of the statistics' integrands to ``acc``."""
    k1, k2, k3, k4, yt = work[0], work[1], work[2], work[3], work[4]
    g1, g2, g3, g4 = work[5, :N_INT], work[6, :N_INT], work[7, :N_INT], work[8, :N_INT]
    h = 0.5 * dt
    for i in range(n):
        t = i * dt
        Fx, Fy, nc = rhs(t, y, P, rc, rs, nb, ph[0], ph[1], ph[2], w1, w2, wc, k1)
        if record:
            _integrand(y, Fx, Fy, nc, g1)
        for j in range(16):
            yt[j] = y[j] + h * k1[j]
        Fx, Fy, nc = rhs(t + h, yt, P, rc, rs, nb, ph[0], ph[1], ph[2], w1, w2, wc, k2)
        if record:
            _integrand(yt, Fx, Fy, nc, g2)
        for j in range(16):
            yt[j] = y[j] + h * k2[j]
        Fx, Fy, nc = rhs(t + h, yt, P, rc, rs, nb, ph[0], ph[1], ph[2], w1, w2, wc, k3)
        if record:
            _integrand(yt, Fx, Fy, nc, g3)
        for j in range(16):
            yt[j] = y[j] + dt * k3[j]
        Fx, Fy, nc = rhs(t + dt, yt, P, rc, rs, nb, ph[0], ph[1], ph[2], w1, w2, wc, k4)
        if record:
            _integrand(yt, Fx, Fy, nc, g4)
            for j in range(N_INT):
                acc[j] += dt / 6.0 * (g1[j] + 2.0 * g2[j] + 2.0 * g3[j] + g4[j])
        for j in range(16):
            y[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@numba.njit(cache=True, fastmath=False)
def _var(msq, m):
    return max(msq - m * m, 0.0)


@numba.njit(cache=True, fastmath=False)
def _speed(y, ph, om, P, rc, rs, nb, n_s, dt_s, n_r, dt_r, out, work, acc):
    w1 = om
    w2 = P[22] * om
    wc = (w1 * P[20] + w2 * P[21]) / (P[20] + P[21])
    window(y, n_s, dt_s, P, rc, rs, nb, ph, w1, w2, wc, False, acc, work)
    T_s = n_s * dt_s
    ph[0] = (ph[0] + w1 * T_s) % TWO_PI
    ph[1] = (ph[1] + w2 * T_s) % TWO_PI
    ph[2] = (ph[2] + wc * T_s) % TWO_PI
    acc[:] = 0.0
    window(y, n_r, dt_r, P, rc, rs, nb, ph, w1, w2, wc, True, acc, work)
    T = n_r * dt_r
    m = acc / T
    out[0] = math.sqrt(_var(m[6], m[4]) + _var(m[7], m[5]))
    out[1] = math.sqrt(_var(m[10], m[8]) + _var(m[11], m[9]))
    out[2] = math.sqrt(_var(m[2], m[0]) + _var(m[3], m[1]))
    out[3] = m[0]
    out[4] = m[1]
    out[5] = m[12]
    ph[0] = (ph[0] + w1 * T) % TWO_PI
    ph[1] = (ph[1] + w2 * T) % TWO_PI
    ph[2] = (ph[2] + wc * T) % TWO_PI


@numba.njit(cache=True, fastmath=False)
def member_sweep(P, nb, y0, speeds, n_settle, dt_settle, n_record, dt_record, out):
    """Run-up then run-down of one member; ``out`` is ``(2, speeds, 6)``."""
    rc = np.empty(nb)
    rs = np.empty(nb)
    for k in range(nb):
        a = TWO_PI * k / nb
        rc[k] = math.cos(a)
        rs[k] = math.sin(a)
    y = y0.copy()
    ph = np.zeros(3)
    work = np.zeros((9, 16))
    acc = np.zeros(N_INT)
    ns = speeds.shape[0]
    for i in range(ns):
        _speed(y, ph, speeds[i], P, rc, rs, nb, n_settle[i], dt_settle[i], n_record[i], dt_record[i], out[0, i], work, acc)
    for i in range(ns - 1, -1, -1):
        _speed(y, ph, speeds[i], P, rc, rs, nb, n_settle[i], dt_settle[i], n_record[i], dt_record[i], out[1, i], work, acc)


@numba.njit(cache=True, fastmath=False)
def batch_sweep(P, Nb, Y0, speeds, n_settle, dt_settle, n_record, dt_record, out):
    """Members one after another (scalar code, one core)."""
    for m in range(P.shape[0]):
        member_sweep(P[m], Nb[m], Y0[m], speeds, n_settle, dt_settle, n_record, dt_record, out[m])


@numba.njit(cache=True, fastmath=False)
def batch_window(P, Nb, Y, n, dt, omega1):
    """One settle-type window (``n`` steps of ``dt`` at ``omega1``, phases 0) for every
    member in turn, in place on ``Y`` (members, 16)."""
    work = np.zeros((9, 16))
    acc = np.zeros(N_INT)
    ph = np.zeros(3)
    for m in range(P.shape[0]):
        nb = Nb[m]
        rc = np.empty(nb)
        rs = np.empty(nb)
        for k in range(nb):
            rc[k] = math.cos(TWO_PI * k / nb)
            rs[k] = math.sin(TWO_PI * k / nb)
        w2 = P[m, 22] * omega1
        wc = (omega1 * P[m, 20] + w2 * P[m, 21]) / (P[m, 20] + P[m, 21])
        window(Y[m], n, dt, P[m], rc, rs, nb, ph, omega1, w2, wc, False, acc, work)


def run(batch, speeds, config, y0=None):
    """``(outputs (members, 2, speeds, 6), seconds)`` of the numba baseline; the
    first call of a session also compiles (or loads the cache)."""
    P, Nb = _common.flat_params(batch)
    n_s, dt_s, n_r, dt_r = _common.schedule(batch, speeds, config)
    Y0 = _common.start_states(batch) if y0 is None else y0
    out = np.zeros((P.shape[0], 2, len(speeds), 6))
    t = time.perf_counter()
    batch_sweep(P, Nb, Y0, np.asarray(speeds, np.float64), n_s, dt_s, n_r, dt_r, out)
    return out, time.perf_counter() - t


def warmup():
    """Compile (or load from cache) on a tiny problem; returns seconds."""
    import dualrotor_jax as dj

    b = _common.make_batch(1)
    cfg = dj.SweepConfig(settle_time=1e-3, record_revolutions=1)
    t = time.perf_counter()
    run(b, np.array([500.0]), cfg)
    return time.perf_counter() - t


def single_speeds(batch, speeds, config, y0=None, eps=0.0):
    """Each speed alone from the gravity equilibrium (the run-up of a one-speed
    sweep): ``(members, speeds, 6)``. ``eps`` perturbs x1 of the start relatively."""
    P, Nb = _common.flat_params(batch)
    Y0 = _common.start_states(batch) if y0 is None else y0
    n_s, dt_s, n_r, dt_r = _common.schedule(batch, speeds, config)
    res = np.zeros((P.shape[0], len(speeds), 6))
    for m in range(P.shape[0]):
        for i, w in enumerate(speeds):
            y = Y0[m].copy()
            y[0] *= 1.0 + eps
            out = np.zeros((2, 1, 6))
            member_sweep(P[m], Nb[m], y, np.array([w]), n_s[i:i + 1], dt_s[i:i + 1], n_r[i:i + 1], dt_r[i:i + 1], out)
            res[m, i] = out[0, 0]
    return res


def check(speeds, config, members=1):
    """Numba against the engine: (a) each speed alone from the same start state
    (pass/fail, 0.5 %), (b) the continued run-up/run-down, shown beside the numba
    baseline's own scatter under a 1e-15 relative change of its start state."""
    import dualrotor_jax as dj

    i = _common.OUTPUTS.index("dynamic_load")
    batch = _common.make_batch(members)
    y0 = _common.start_states(batch)
    # (a) one-speed sweeps: one compile (same shapes), one call per speed
    eng1 = np.stack([_common.engine_outputs(dj.sweep(batch, [w], config=config, thermal=False))[:, 0, 0] for w in speeds], axis=1)
    nb1 = single_speeds(batch, speeds, config, y0)
    rel1 = np.abs(nb1[..., i] - eng1[..., i]) / eng1[..., i]
    # (b) continuation
    out, _ = run(batch, speeds, config, y0)
    pert, _ = run(batch, speeds, config, y0 * np.where(np.arange(16) == 0, 1 + 1e-15, 1.0))
    eng = _common.engine_outputs(dj.sweep(batch, speeds, config=config, thermal=False))
    rel = np.abs(out[..., i] - eng[..., i]) / eng[..., i]
    scatter = np.abs(pert[..., i] - out[..., i]) / out[..., i]
    np.set_printoptions(precision=2, linewidth=140)
    print("speeds (rad/s):", speeds)
    print("(a) each speed from the gravity equilibrium: F_b engine", eng1[0, :, i])
    print("    |numba - engine| / engine:", rel1[0])
    for d, name in enumerate(("up", "down")):
        print(f"(b) continued {name:4s}: F_b engine {eng[0, d, :, i]}, numba {out[0, d, :, i]}")
        print(f"    |numba - engine| / engine {rel[0, d]}; numba's own scatter (start x 1+1e-15) {scatter[0, d]}")
    ok = bool(np.all(rel1 < 5e-3))
    return {
        "speeds": [float(w) for w in speeds],
        "single_speed_rel_diff_dynamic_load": rel1.tolist(),
        "single_speed_max_rel_diff_all_outputs": {
            n: float((np.abs(nb1[..., j] - eng1[..., j]) / np.maximum(np.abs(eng1[..., j]), 1e-300)).max())
            for j, n in enumerate(_common.OUTPUTS)
        },
        "continued_rel_diff_dynamic_load": rel.tolist(),
        "continued_numba_self_scatter_1e-15": scatter.tolist(),
        "pass_within_0.5pct_single_speed": ok,
    }


def main(argv=None):
    import json

    import dualrotor_jax as dj

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--speeds", type=int, default=5)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    speeds = np.linspace(400.0, 1000.0, args.speeds)
    config = dj.SweepConfig()  # the package defaults: the accuracy check uses the real windows
    print(f"numba compile/load: {warmup():.2f} s")
    res = check(speeds, config)
    print("dynamic load within 0.5 % at every speed (single-speed windows):", res["pass_within_0.5pct_single_speed"])
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0 if res["pass_within_0.5pct_single_speed"] else 1


if __name__ == "__main__":
    sys.exit(main())
