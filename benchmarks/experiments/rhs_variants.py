"""Where the engine's time goes, and what cheaper right-hand sides buy.

A micro-benchmark of one window: ``--steps`` fixed RK4 steps at one speed for a
batch of ``--batch`` members, started from a settled state (so that the number of
loaded rollers is the one of a real run). Each variant is AOT-compiled, then the
variants are timed round-robin ``--reps`` times (best and median reported), all in
one process, so the ratios hold even on a shared machine.

Variants (see ``_variants.py``):
  numba            the scalar baseline's RK4 window (``baselines/numba_rk4.py``), members in turn
  engine_diffrax   the engine's own window (diffrax RK4 in ``speed_scan._window``)
  floor            bare fori_loop RK4 on the package's ``rotor_rhs`` (plain-JAX floor)
  <power>-<rollers> e.g. ``rsqrt9-win7``: Hertz power variant, roller-sum variant
  T-<power>-<rollers> members-last layout: state (16, B), rollers (n_max, B), no vmap;
                   rollers ``winK`` (argmax), ``maxK`` (one-hot by equality with the
                   max), ``atnK`` (nearest roller from atan2 of the displacement, no
                   per-roller work outside the K-window, no cage sin/cos; 'missed'
                   then counts evaluations where a roller beyond the window could touch);
                   a trailing ``r`` / ``c`` (``atn7r``) sums the window by unrolled adds /
                   one complex reduction instead of two reductions; ``L`` (``allL``,
                   ``atn7L``) writes every roller as its own (B,) row, so the whole
                   right-hand side can be one loop fusion over the batch
  Tr-<power>-<rollers> as T-, with the phases' (cos, sin) carried and rotated by
                   exp(i omega dt/2) twice per step instead of 12 sin/cos per step
  nopower-all      profile only: the power replaced by the identity (cost share of pow)
  notrig-all       profile only: sin/cos of the three phases replaced by 1 and the phase
  f32-floor        profile only: the floor in float32

Also prints the transcendental-op count per RHS evaluation from the compiled HLO.

    .venv/bin/python benchmarks/experiments/rhs_variants.py --batch 512 --steps 1000 --reps 3
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "baselines"))
jax.config.update("jax_enable_x64", True)

import _common  # noqa: E402
import _variants as V  # noqa: E402

from dualrotor_jax._physics.rotor import rotor_rhs, speed_case  # noqa: E402


def _pkg_rhs(t, y, case):
    dy, Fx, Fy, nc = rotor_rhs(t, y, case)
    return dy, Fx, Fy, nc, jnp.zeros_like(Fx)


def _notrig_rhs():
    base = V.variant_rhs("pow")

    class _C:  # a SpeedCase stand-in whose phases make cos/sin trivial is not possible;
        pass   # instead replace jnp.cos/jnp.sin of scalars by a polynomial below

    def rhs(t, y, case):
        cos, sin = jnp.cos, jnp.sin
        try:
            jnp.cos = lambda a: 1.0 - 0.5 * a * a  # noqa: E731  (profile only, wrong physics)
            jnp.sin = lambda a: a  # noqa: E731
            return base(t, y, case)
        finally:
            jnp.cos, jnp.sin = cos, sin

    return rhs


def member_window(rhs, n_max, omega1, dt, n_steps):
    """One member: ``n_steps`` RK4 steps; returns (y_end, max missed rollers)."""

    def run(p, y0):
        case = speed_case(p, omega1, jnp.zeros(3, y0.dtype), n_max)
        h = 0.5 * dt

        def body(i, carry):
            y, missed = carry
            t = i * dt
            k1, *_, m1 = rhs(t, y, case)
            k2, *_, m2 = rhs(t + h, y + h * k1, case)
            k3, *_, m3 = rhs(t + h, y + h * k2, case)
            k4, *_, m4 = rhs(t + dt, y + dt * k3, case)
            y = y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            return y, jnp.maximum(missed, jnp.maximum(jnp.maximum(m1, m2), jnp.maximum(m3, m4)))

        return jax.lax.fori_loop(0, n_steps, body, (y0, jnp.zeros((), y0.dtype)))

    return run


def engine_window(n_max, omega1, dt, n_steps):
    """The engine's diffrax window (private API; None if it changed)."""
    try:
        from dualrotor_jax._engine.speed_scan import _settle_field, _window
    except ImportError:
        return None

    def run(p, y0):
        case = speed_case(p, omega1, jnp.zeros(3, y0.dtype), n_max)
        y, _, _ = _window(_settle_field, y0, jnp.asarray(float(n_steps)), jnp.asarray(dt), case)
        return y, jnp.zeros((), y0.dtype)

    return run


# -- members-last layout: no vmap, every scalar of Eq. (1) is a (B,) vector ----------
def layout_T_window(P, Nb, n_max, omega1, dt, n_steps, power="pow", window=None, window_mode="argmax", sum_mode="reduce", rotate=False):
    names = _common.PARAM_NAMES
    col = {n: jnp.asarray(P[:, i]) for i, n in enumerate(names)}
    k = np.arange(n_max)[:, None]
    ang = 2 * np.pi * k / Nb[None, :]
    rc, rs, active = jnp.asarray(np.cos(ang)), jnp.asarray(np.sin(ang)), jnp.asarray(k < Nb[None, :])
    pw = V.POWERS[power]
    m1, m2, Jd1, Jp1, Jd2, Jp2 = (col[n] for n in ("m1", "m2", "Jd1", "Jp1", "Jd2", "Jp2"))
    k1, k2, k3, c1, c2, c3 = (col[n] for n in ("k1", "k2", "k3", "c1", "c2", "c3"))
    l1, l2, l3, l4, l5, g = (col[n] for n in ("l1", "l2", "l3", "l4", "l5", "g"))
    Kb, d0, r_i, r_o, lam, e1, e2 = (col[n] for n in ("Kb", "delta0", "r_i", "r_o", "lam", "e1", "e2"))
    w1 = omega1
    w2 = lam * omega1
    wc = (w1 * r_i + w2 * r_o) / (r_i + r_o)
    s = l2 - l5
    f1, f2 = m1 * w1**2 * e1, m2 * w2**2 * e2
    J = (window or 1) // 2
    offs = np.arange(-J, J + 1)
    nbv = jnp.asarray(Nb)

    half = jnp.asarray((J + 0.5) * 2 * np.pi / Nb)
    reach = jnp.where(half < np.pi / 2, jnp.cos(half), 0.0)  # contact beyond the window iff r * reach > delta0
    pitch = jnp.asarray(2 * np.pi / Nb)

    def _sincos_small(b):
        # Taylor to degree 18/17: |b| <= pi/Nb <= pi/3 gives < 4e-16
        b2 = b * b
        c = 1.0
        for n in range(18, 0, -2):
            c = 1.0 - b2 / (n * (n - 1)) * c
        sn = 1.0
        for n in range(17, 1, -2):
            sn = 1.0 - b2 / (n * (n - 1)) * sn
        return c, b * sn

    def force(X, Y, phic, cs=None):
        if window is not None and window_mode == "atan":
            # nearest roller from the displacement direction: no per-roller work outside
            # the window, no cage sin/cos (the window is built around psi directly)
            r = jnp.sqrt(X * X + Y * Y)
            psi = jnp.arctan2(Y, X)
            k0 = jnp.round((psi - phic) / pitch)
            cb, sb = _sincos_small(k0 * pitch + phic - psi)
            if sum_mode == "list":  # every roller its own (B,) row: one loop fusion over B
                fpar = fperp = 0.0
                for j in offs:
                    cj, sj = rc[abs(j)], np.sign(j) * rs[abs(j)]
                    keep = (j >= -((nbv - 1) // 2)) & (j <= nbv // 2)
                    cg, sg = cb * cj - sb * sj, sb * cj + cb * sj
                    d = r * cg - d0
                    p = V._hertz(d, (d > 0) & keep, pw)
                    fpar, fperp = fpar + p * cg, fperp + p * sg
                inv_r = jnp.where(r > 0, 1.0 / jnp.where(r > 0, r, 1.0), 0.0)
                missed = jnp.where(r * reach > d0, 1.0, 0.0)
                return Kb * (fpar * X - fperp * Y) * inv_r, Kb * (fpar * Y + fperp * X) * inv_r, missed
            cj = jnp.stack([rc[abs(j)] for j in offs])
            sj = jnp.stack([np.sign(j) * rs[abs(j)] for j in offs])
            keep = (offs[:, None] >= -((nbv - 1) // 2)) & (offs[:, None] <= nbv // 2)
            cg, sg = cb * cj - sb * sj, sb * cj + cb * sj
            d = r * cg - d0
            con = (d > 0) & keep
            p = V._hertz(d, con, pw)
            if sum_mode == "rows":  # unrolled adds: no reduce fusion to pull the chain into
                fpar = sum(p[i] * cg[i] for i in range(len(offs))) * Kb
                fperp = sum(p[i] * sg[i] for i in range(len(offs))) * Kb
            elif sum_mode == "complex":  # one consumer of p: the chain is computed once
                f = jnp.sum(p * jax.lax.complex(cg, sg), 0)
                fpar, fperp = Kb * jnp.real(f), Kb * jnp.imag(f)
            else:
                fpar, fperp = Kb * jnp.sum(p * cg, 0), Kb * jnp.sum(p * sg, 0)
            inv_r = jnp.where(r > 0, 1.0 / jnp.where(r > 0, r, 1.0), 0.0)
            missed = jnp.where(r * reach > d0, 1.0, 0.0)
            return (fpar * X - fperp * Y) * inv_r, (fpar * Y + fperp * X) * inv_r, missed
        c, sn = (jnp.cos(phic), jnp.sin(phic)) if cs is None else (cs[4], cs[5])
        u, v = X * c + Y * sn, Y * c - X * sn
        delta = u * rc + v * rs - d0
        call = (delta > 0) & active
        if window is None and sum_mode == "list":
            fu = fv = 0.0
            for k in range(n_max):
                dk = u * rc[k] + v * rs[k] - d0
                p = V._hertz(dk, (dk > 0) & active[k], pw)
                fu, fv = fu + p * rc[k], fv + p * rs[k]
            fu, fv = Kb * fu, Kb * fv
            return fu * c - fv * sn, fu * sn + fv * c, jnp.zeros_like(X)
        if window is None:
            p = V._hertz(delta, call, pw)
            fu, fv = Kb * jnp.sum(p * rc, 0), Kb * jnp.sum(p * rs, 0)
            return fu * c - fv * sn, fu * sn + fv * c, jnp.zeros_like(X)
        dm = jnp.where(active, delta, -jnp.inf)
        if window_mode == "max":  # one-hot by equality with the max: a plain reduce, no argmax
            onehot = dm == jnp.max(dm, axis=0, keepdims=True)
        else:
            k0 = jnp.argmax(dm, axis=0)
            onehot = jnp.arange(n_max)[:, None] == k0[None, :]
        c0 = jnp.sum(jnp.where(onehot, rc, 0.0), 0)
        s0 = jnp.sum(jnp.where(onehot, rs, 0.0), 0)
        cj = jnp.stack([rc[abs(j)] for j in offs])
        sj = jnp.stack([np.sign(j) * rs[abs(j)] for j in offs])
        keep = (offs[:, None] >= -((nbv - 1) // 2)) & (offs[:, None] <= nbv // 2)
        ck, sk = c0 * cj - s0 * sj, s0 * cj + c0 * sj
        d = u * ck + v * sk - d0
        con = (d > 0) & keep
        p = V._hertz(d, con, pw)
        fu, fv = Kb * jnp.sum(p * ck, 0), Kb * jnp.sum(p * sk, 0)
        missed = jnp.sum(call, 0, dtype=X.dtype) - jnp.sum(con, 0, dtype=X.dtype)
        return fu * c - fv * sn, fu * sn + fv * c, missed

    def rhs(t, y, cs=None):
        x1, y1, tx, ty, x2, y2, px, py, vx1, vy1, vtx, vty, vx2, vy2, vpx, vpy = (y[i] for i in range(16))
        X = x1 + ty * s - x2 - py * l4
        Y = y1 - tx * s - y2 + px * l4
        Fx, Fy, missed = force(X, Y, wc * t, cs)
        if cs is None:
            cos1, sin1, cos2, sin2 = jnp.cos(w1 * t), jnp.sin(w1 * t), jnp.cos(w2 * t), jnp.sin(w2 * t)
        else:
            cos1, sin1, cos2, sin2 = cs[0], cs[1], cs[2], cs[3]
        ax1_1, ax1_2 = x1 - ty * l1, x1 + ty * l2
        vx1_1, vx1_2 = vx1 - vty * l1, vx1 + vty * l2
        ay1_1, ay1_2 = y1 + tx * l1, y1 - tx * l2
        vy1_1, vy1_2 = vy1 + vtx * l1, vy1 - vtx * l2
        ax2_3, vx2_3 = x2 - py * l3, vx2 - vpy * l3
        ay2_3, vy2_3 = y2 + px * l3, vy2 + vpx * l3
        acc = [
            (f1 * cos1 - Fx - m1 * g - c1 * vx1_1 - c2 * vx1_2 - k1 * ax1_1 - k2 * ax1_2) / m1,
            (f1 * sin1 - Fy - c1 * vy1_1 - c2 * vy1_2 - k1 * ay1_1 - k2 * ay1_2) / m1,
            (Fy * s - w1 * Jp1 * vty - c1 * l1 * vy1_1 + c2 * l2 * vy1_2 - k1 * l1 * ay1_1 + k2 * l2 * ay1_2) / Jd1,
            (-Fx * s + w1 * Jp1 * vtx + c1 * l1 * vx1_1 - c2 * l2 * vx1_2 + k1 * l1 * ax1_1 - k2 * l2 * ax1_2) / Jd1,
            (f2 * cos2 + Fx - m2 * g - c3 * vx2_3 - k3 * ax2_3) / m2,
            (f2 * sin2 + Fy - c3 * vy2_3 - k3 * ay2_3) / m2,
            (-Fy * l4 - w2 * Jp2 * vpy - c3 * l3 * vy2_3 - k3 * l3 * ay2_3) / Jd2,
            (Fx * l4 + w2 * Jp2 * vpx + c3 * l3 * vx2_3 + k3 * l3 * ax2_3) / Jd2,
        ]
        return jnp.concatenate([y[8:], jnp.stack(acc)]), missed

    # phases by rotation: (cos, sin) of phi1, phi2, phi_c carried in the loop and turned by
    # exp(i omega dt/2) twice per step, instead of 12 sin/cos per member-step
    h = 0.5 * dt
    omegas = jnp.stack([w1 * jnp.ones_like(w2), w2, wc])
    ch, sh = jnp.cos(omegas * h), jnp.sin(omegas * h)

    def turn(cs):
        c, s_ = cs[0::2], cs[1::2]
        c2, s2 = c * ch - s_ * sh, s_ * ch + c * sh
        return jnp.stack([c2[0], s2[0], c2[1], s2[1], c2[2], s2[2]])

    def run(Y0T):
        def body(i, carry):
            y, missed, cs = carry
            t = i * dt
            if rotate:
                csh = turn(cs)
                cs1 = turn(csh)
            else:
                csh = cs1 = None
            k1_, a = rhs(t, y, cs)
            k2_, b = rhs(t + h, y + h * k1_, csh)
            k3_, c = rhs(t + h, y + h * k2_, csh)
            k4_, d = rhs(t + dt, y + dt * k3_, cs1)
            y = y + dt / 6.0 * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_)
            return y, jnp.maximum(missed, jnp.max(jnp.stack([a, b, c, d]))), cs1

        cs0 = jnp.stack([jnp.ones_like(w2), jnp.zeros_like(w2)] * 3) if rotate else None
        y, missed, _ = jax.lax.fori_loop(0, n_steps, body, (Y0T, jnp.zeros((), Y0T.dtype), cs0))
        return y, missed

    return run


def count_ops(hlo_text: str) -> dict:
    """Transcendental ops in optimized HLO, with their shapes."""
    out = {}
    for op in ("power", "exponential", "log", "sine", "cosine", "cbrt", "atan2", "divide", "sqrt"):
        shapes = re.findall(r"= (f\d+\[[^\]]*\])\{?[^ ]* " + op + r"\(", hlo_text)
        if shapes:
            out[op] = shapes
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--batch", type=int, default=512)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--speed", type=float, default=850.0)
    ap.add_argument("--variants", default="engine_diffrax,floor,pow-all,explog-all,cbrt-all,rsqrt9-all,pow-win7,rsqrt9-win7,rsqrt9-win5,T-pow-all,T-rsqrt9-all,T-rsqrt9-win7,nopower-all,f32-floor")
    ap.add_argument("--json", default=None)
    ap.add_argument("--no-barrier", action="store_true", help="let XLA fuse (and duplicate) the Hertz power into both force sums")
    args = ap.parse_args(argv)
    B, n = args.batch, args.steps
    V.BARRIER = not args.no_barrier
    batch = _common.make_batch(B)
    P, Nb = _common.flat_params(batch)
    n_max = int(Nb.max())
    import dualrotor_jax as dj

    cfg = dj.SweepConfig()
    _, dt_s, _, _ = _common.schedule(batch, [args.speed], cfg)
    dt = float(dt_s[0])
    # settle into the operating response with the floor, so contact counts are real
    y0 = _common.start_states(batch)
    settle = jax.jit(jax.vmap(member_window(_pkg_rhs, n_max, args.speed, dt, 4000)))
    y0 = np.asarray(settle(batch, y0)[0])
    V.POWERS["nopower"] = lambda x: x  # profile only
    fns, hlo_counts, compile_s = {}, {}, {}
    for name in args.variants.split(","):
        t = time.perf_counter()
        if name == "numba":
            import numba_rk4

            Yn = np.ascontiguousarray(y0.copy())
            numba_rk4.batch_window(P, Nb, Yn.copy(), 2, dt, args.speed)  # compile / cache load

            def call(Yn=Yn):
                Y = Yn.copy()
                numba_rk4.batch_window(P, Nb, Y, n, dt, args.speed)
                return Y, np.zeros(())

            compile_s[name] = time.perf_counter() - t
            hlo_counts[name] = {}
            call()
            fns[name] = call
            continue
        if name == "engine_diffrax":
            w = engine_window(n_max, args.speed, dt, n)
            if w is None:
                continue
            exe = jax.jit(jax.vmap(w)).lower(batch, y0).compile()
            call = lambda exe=exe: exe(batch, y0)  # noqa: E731
        elif name in ("floor", "f32-floor"):
            if name == "f32-floor":
                if jax.eval_shape(lambda: jnp.zeros((), jnp.float32)).dtype != jnp.float32:
                    continue
                b32 = jax.tree.map(lambda x: np.asarray(x, np.float32) if np.asarray(x).dtype == np.float64 else x, batch)
                y32 = y0.astype(np.float32)
                try:
                    exe = jax.jit(jax.vmap(member_window(_pkg_rhs, n_max, np.float32(args.speed), np.float32(dt), n))).lower(b32, y32).compile()
                except (ValueError, TypeError) as e:  # the package's power may be float64-only
                    print(f"skipping f32-floor: {str(e).splitlines()[0]}")
                    continue
                call = lambda exe=exe, b32=b32, y32=y32: exe(b32, y32)  # noqa: E731
            else:
                exe = jax.jit(jax.vmap(member_window(_pkg_rhs, n_max, args.speed, dt, n))).lower(batch, y0).compile()
                call = lambda exe=exe: exe(batch, y0)  # noqa: E731
        elif name.startswith("T-") or name.startswith("Tr-"):
            lay, power, rollers = name.split("-")
            mode = {"win": "argmax", "max": "max", "atn": "atan"}.get(rollers[:3])
            smode = {"r": "rows", "c": "complex", "L": "list"}.get(rollers[-1], "reduce")
            window = None if rollers.startswith("all") else int(rollers[3:].rstrip("rcL"))
            w = layout_T_window(P, Nb, n_max, args.speed, dt, n, power, window, mode, smode, rotate=lay == "Tr")
            yT = np.ascontiguousarray(y0.T)
            exe = jax.jit(w).lower(yT).compile()
            call = lambda exe=exe, yT=yT: (lambda r: (r[0].T, r[1]))(exe(yT))  # noqa: E731
        else:
            power, rollers = name.split("-")
            window = None if rollers == "all" else int(rollers[3:])
            rhs = V.variant_rhs(power, window)
            exe = jax.jit(jax.vmap(member_window(rhs, n_max, args.speed, dt, n))).lower(batch, y0).compile()
            call = lambda exe=exe: exe(batch, y0)  # noqa: E731
        compile_s[name] = time.perf_counter() - t
        hlo_counts[name] = count_ops(exe.as_text())
        jax.block_until_ready(call())  # warm
        fns[name] = call
    times = {k: [] for k in fns}
    results = {}
    for _ in range(args.reps):
        for name, call in fns.items():
            t = time.perf_counter()
            r = jax.block_until_ready(call())
            times[name].append(time.perf_counter() - t)
            results[name] = r
    ref = np.asarray(results["floor"][0]) if "floor" in results else None
    base = min(times["floor"]) if "floor" in times else None
    rows = []
    print(f"batch {B}, {n} RK4 steps at {args.speed} rad/s (dt {dt:.3e} s), best of {args.reps}; load avg {os.getloadavg()[0]:.1f}")
    print(f"{'variant':16s} {'best s':>8s} {'median s':>8s} {'Msteps/s':>9s} {'vs floor':>8s} {'max|dy|/|y|':>11s} {'missed':>6s} {'compile':>7s}")
    for name in fns:
        best, med = min(times[name]), statistics.median(times[name])
        y, missed = results[name]
        err = float(np.max(np.abs(np.asarray(y, np.float64) - ref)) / np.max(np.abs(ref))) if ref is not None else float("nan")
        row = {"variant": name, "best_s": best, "median_s": med, "member_steps_per_s": B * n / best,
               "speedup_vs_floor": (base / best) if base else None, "max_state_diff_rel": err,
               "max_missed_rollers": float(np.max(np.asarray(missed))), "compile_s": compile_s[name],
               "hlo_ops": {k: len(v) for k, v in hlo_counts[name].items()},
               "hlo_op_shapes": hlo_counts[name]}
        rows.append(row)
        print(f"{name:16s} {best:8.3f} {med:8.3f} {B * n / best / 1e6:9.3f} {row['speedup_vs_floor'] or 0:8.2f} {err:11.1e} {row['max_missed_rollers']:6.0f} {compile_s[name]:7.1f}")
    print("transcendental ops in the compiled loop (floor):")
    for op, shapes in hlo_counts.get("floor", {}).items():
        print(f"   {op:12s} {len(shapes):3d} x  {sorted(set(shapes))}")
    res = {"machine": _common.machine_info(), "batch": B, "steps": n, "speed": args.speed, "dt": dt, "reps": args.reps, "rows": rows}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1)
    return res


if __name__ == "__main__":
    main()
