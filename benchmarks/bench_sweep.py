"""Throughput of the engine's ``sweep`` (thermal=False, float64) against three
baselines measured in the same run: the scalar numba RK4, plain-JAX RK4 (the floor)
and scipy's solve_ivp.

Figure of merit: member-steps per second, member-steps = members x 2 directions x
sum over speeds of ``steps_per_speed`` (settle + record RK4 steps). Compile time is
reported apart from run time; peak RSS is taken per configuration in a fresh
subprocess (``resource.getrusage(RUSAGE_SELF).ru_maxrss``). Every worker is pinned
to ``--cores`` (default ``0``: one core); ``--two-core`` adds the engine and the floor
at the largest batch on cores 0,1. The engine runs ``DUALROTOR_THREADS`` = the number
of pinned cores.

    .venv/bin/python benchmarks/bench_sweep.py --smoke          # < 1 min, same ratios
    .venv/bin/python benchmarks/bench_sweep.py                  # batches 1, 64, 512
    .venv/bin/python benchmarks/bench_sweep.py --full           # + 4096, growth, two cores

Windows: the engine's step rule (``SweepConfig`` defaults: 16 steps per roller-passing
period, max_dt 5e-5 s) with settle 0.02 s and 4 record revolutions per speed
(``baselines/_common.BENCH_CONFIG``), so that batch 512 runs in about a minute; the
cost per member-step does not depend on the window length.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "baselines"))


def _rss_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# -- workers (run in a subprocess each) -------------------------------------------------
def _setup(args):
    if args.cores:
        os.sched_setaffinity(0, {int(c) for c in args.cores.split(",")})
    import numpy as np

    import _common
    import dualrotor_jax as dj

    speeds = np.linspace(400.0, 1000.0, args.speeds)
    config = dj.SweepConfig(**json.loads(args.config))
    batch = _common.make_batch(args.batch, Nb=args.nb)
    return np, _common, dj, speeds, config, batch


def worker_engine(args):
    rss0 = _rss_mb()
    np, _common, dj, speeds, config, batch = _setup(args)
    from dualrotor_jax._engine import programs

    rss_import = _rss_mb()
    tiny = dj.SweepConfig(settle_time=0.0, record_revolutions=1)
    t = time.perf_counter()
    dj.sweep(batch, speeds, config=tiny, thermal=False)
    first = time.perf_counter() - t
    compiled = programs.PROGRAMS.stats["compiled"]
    t = time.perf_counter()
    dj.sweep(batch, speeds, config=tiny, thermal=False)
    second = time.perf_counter() - t
    runs = []
    for _ in range(args.reps):
        t = time.perf_counter()
        ds = dj.sweep(batch, speeds, config=config, thermal=False)
        runs.append(time.perf_counter() - t)
    retraced = programs.PROGRAMS.stats["compiled"] != compiled
    steps = 2 * int(ds["steps_per_speed"].sum())  # per member: summed over members and speeds
    assert steps == _common.member_steps(args.batch, _common.schedule(batch, speeds, config))
    ok = int(np.count_nonzero(ds["status"].values == 0))
    return {"compile_s": first - second, "first_call_s": first, "tiny_call_s": second,
            "run_s": min(runs), "runs_s": runs, "member_steps": steps,
            "member_steps_per_s": steps / min(runs), "retraced_between_calls": retraced,
            "status_ok_fraction": ok / ds["status"].size,
            "rss_mb_peak": _rss_mb(), "rss_mb_after_import": rss_import, "rss_mb_start": rss0}


def worker_plain(args):
    np, _common, dj, speeds, config, batch = _setup(args)
    import jax
    import plain_jax

    rss_import = _rss_mb()
    exe, fargs, tc = plain_jax.compiled(batch, speeds, config)
    runs = []
    with jax.enable_x64(True):
        for _ in range(args.reps):
            t = time.perf_counter()
            jax.block_until_ready(exe(*fargs))
            runs.append(time.perf_counter() - t)
    steps = _common.member_steps(args.batch, _common.schedule(batch, speeds, config))
    return {"compile_s": tc, "run_s": min(runs), "runs_s": runs, "member_steps": steps,
            "member_steps_per_s": steps / min(runs), "rss_mb_peak": _rss_mb(), "rss_mb_after_import": rss_import}


def worker_numba(args):
    np, _common, dj, speeds, config, batch = _setup(args)
    import numba_rk4

    tc = numba_rk4.warmup()
    y0 = _common.start_states(batch)
    runs = []
    for _ in range(args.reps):
        _, sec = numba_rk4.run(batch, speeds, config, y0)
        runs.append(sec)
    steps = _common.member_steps(args.batch, _common.schedule(batch, speeds, config))
    return {"compile_or_cache_load_s": tc, "members": args.batch, "run_s": min(runs), "runs_s": runs,
            "member_steps": steps, "member_steps_per_s": steps / min(runs), "rss_mb_peak": _rss_mb()}


def worker_scipy(args):
    np, _common, dj, speeds, config, batch = _setup(args)
    import scipy_reference

    rows = []
    for w in speeds:
        sec, steps = scipy_reference.time_one(float(w), args.rtol, config, batch)
        rows.append({"speed": float(w), "seconds": sec, "engine_steps": steps})
    tot_s = sum(r["seconds"] for r in rows)
    tot_steps = sum(r["engine_steps"] for r in rows)
    return {"rtol": args.rtol, "speeds": rows, "seconds": tot_s, "engine_steps": tot_steps,
            "member_steps_equiv_per_s": tot_steps / tot_s}




WORKERS = {"engine": worker_engine, "plain": worker_plain, "numba": worker_numba, "scipy": worker_scipy}


# -- driver ------------------------------------------------------------------------------
def spawn(kind, *, batch, speeds, config, cores, reps=1, nb=None, rtol=1e-5, timeout=3600):
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", kind, "--batch", str(batch),
           "--speeds", str(speeds), "--config", json.dumps(config), "--reps", str(reps), "--rtol", str(rtol)]
    if cores:
        cmd += ["--cores", cores]
    if nb is not None:
        cmd += ["--nb", str(nb)]
    # the engine's threads: one per pinned core (also its default, from the affinity)
    env = dict(os.environ, DUALROTOR_THREADS=str(len(cores.split(",")) if cores else os.cpu_count()))
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    if p.returncode != 0:
        raise RuntimeError(f"worker {kind} batch {batch} failed:\n{p.stderr[-3000:]}")
    res = json.loads(p.stdout.strip().splitlines()[-1])
    res.update(kind=kind, batch=batch, speeds=speeds, cores=cores, nb=nb or 24, wall_s=time.perf_counter() - t)
    print(f"  {kind:6s} batch {batch:5d} speeds {speeds:2d} Nb {nb or 24:2d} cores {cores or 'all':4s}: "
          + ", ".join(f"{k} {v:.4g}" for k, v in res.items() if k in ("compile_s", "run_s", "member_steps_per_s", "member_steps_equiv_per_s", "rss_mb_peak")),
          flush=True)
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--smoke", action="store_true", help="CI: under a minute, same ratios, tiny sizes")
    ap.add_argument("--full", action="store_true", help="also batch 4096, growth with speeds and Nb, two cores")
    ap.add_argument("--batches", default=None, help="comma list (default 1,64,512; full adds 4096)")
    ap.add_argument("--speeds", type=int, default=None, help="speeds between 400 and 1000 rad/s (default 6)")
    ap.add_argument("--cores", default="0", help="CPU list to pin every worker to ('' = no pinning)")
    ap.add_argument("--two-core", action="store_true", help="engine and floor at the largest batch on cores 0,1")
    ap.add_argument("--numba-members", type=int, default=None)
    ap.add_argument("--rtol", type=float, default=1e-5, help="solve_ivp rtol (scipy_reference.py: loosest within 0.5 %%)")
    ap.add_argument("--out", default=None)
    # worker-only
    ap.add_argument("--worker", choices=sorted(WORKERS), help=argparse.SUPPRESS)
    ap.add_argument("--batch", type=int, default=1, help=argparse.SUPPRESS)
    ap.add_argument("--config", default="{}", help=argparse.SUPPRESS)
    ap.add_argument("--reps", type=int, default=1, help=argparse.SUPPRESS)
    ap.add_argument("--nb", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args.worker:
        res = WORKERS[args.worker](args)
        print(json.dumps(res))
        return 0

    import _common

    if args.smoke:
        batches = [8]
        n_speeds = args.speeds or 3
        config = dict(settle_time=0.005, record_revolutions=1)
        numba_members, scipy_config, scipy_n = args.numba_members or 2, dict(settle_time=0.005, record_revolutions=1), 1
    else:
        batches = [1, 64, 512] + ([4096] if args.full else [])
        n_speeds = args.speeds or 6
        config = dict(_common.BENCH_CONFIG)
        numba_members, scipy_config, scipy_n = args.numba_members or 16, {}, 2  # scipy: default windows
    if args.batches:
        batches = [int(b) for b in args.batches.split(",")]
    cores = args.cores
    info = _common.machine_info()
    print(f"machine: {info['nproc']} CPUs ({info['cpu_model']}, {info['cpu_simd']}), jax {info['jax_version']}, "
          f"load avg {info['loadavg_1min']:.1f}; workers pinned to cores '{cores}'", flush=True)
    t0 = time.perf_counter()
    res = {"machine": info, "argv": sys.argv[1:], "config": config, "n_speeds": n_speeds, "cores": cores,
           "engine": [], "plain_jax": [], "growth": [], "two_core": []}
    small = lambda b: 3 if b <= 64 else 1  # noqa: E731
    for b in batches:
        res["engine"].append(spawn("engine", batch=b, speeds=n_speeds, config=config, cores=cores, reps=small(b)))
        res["plain_jax"].append(spawn("plain", batch=b, speeds=n_speeds, config=config, cores=cores, reps=small(b)))
    res["numba"] = spawn("numba", batch=numba_members, speeds=n_speeds, config=config, cores=cores, reps=2)
    # solve_ivp: one speed from rest (smoke, short windows) or 400 and 1000 rad/s at the
    # package's default windows; reported as the engine's steps for the same simulated
    # time / solve_ivp wall time
    res["scipy"] = spawn("scipy", batch=1, speeds=scipy_n, config=scipy_config, cores=cores, rtol=args.rtol)
    if args.full:
        res["scipy_matched"] = spawn("scipy", batch=1, speeds=scipy_n, config=scipy_config, cores=cores, rtol=1e-7)
        gb = 64
        for s in (3, 12):
            res["growth"].append(spawn("engine", batch=gb, speeds=s, config=config, cores=cores, reps=1))
        for nb in (12, 18):
            res["growth"].append(spawn("engine", batch=gb, speeds=n_speeds, config=config, cores=cores, reps=1, nb=nb))
    if args.full or args.two_core:
        bmax = max(batches) if not args.full else 512
        res["two_core"].append(spawn("engine", batch=bmax, speeds=n_speeds, config=config, cores="0,1", reps=1))
        res["two_core"].append(spawn("plain", batch=bmax, speeds=n_speeds, config=config, cores="0,1", reps=1))

    # ratios, all from this run
    nb_rate = res["numba"]["member_steps_per_s"]
    sp_rate = res["scipy"]["member_steps_equiv_per_s"]
    print(f"\nnumba scalar: {nb_rate:.3e} member-steps/s ({numba_members} members, one at a time); "
          f"solve_ivp DOP853 rtol {args.rtol:g}: {sp_rate:.3e} member-steps-equivalent/s")
    print(f"{'batch':>6s} {'engine/s':>10s} {'plain/s':>10s} {'eng/numba':>9s} {'eng/plain':>9s} {'eng/scipy':>9s} {'compile':>8s} {'RSS MB':>7s}")
    res["ratios"] = []
    for e, p in zip(res["engine"], res["plain_jax"]):
        r = {"batch": e["batch"], "engine_per_s": e["member_steps_per_s"], "plain_per_s": p["member_steps_per_s"],
             "engine_over_numba": e["member_steps_per_s"] / nb_rate,
             "engine_over_plain_jax": e["member_steps_per_s"] / p["member_steps_per_s"],
             "engine_over_solve_ivp": e["member_steps_per_s"] / sp_rate,
             "engine_compile_s": e["compile_s"], "engine_rss_mb": e["rss_mb_peak"]}
        res["ratios"].append(r)
        print(f"{r['batch']:6d} {r['engine_per_s']:10.3e} {r['plain_per_s']:10.3e} {r['engine_over_numba']:9.2f} "
              f"{r['engine_over_plain_jax']:9.2f} {r['engine_over_solve_ivp']:9.1f} {r['engine_compile_s']:8.1f} {r['engine_rss_mb']:7.0f}")
    if res["two_core"]:
        one = {(x["kind"]): x for x in res["engine"] + res["plain_jax"] if x["batch"] == res["two_core"][0]["batch"]}
        for x in res["two_core"]:
            base = one.get(x["kind"])
            if base:
                x["speedup_over_one_core"] = x["member_steps_per_s"] / base["member_steps_per_s"]
                print(f"two cores, {x['kind']} batch {x['batch']}: {x['speedup_over_one_core']:.2f}x one core")
    res["total_s"] = time.perf_counter() - t0
    res["machine"]["loadavg_1min_end"] = os.getloadavg()[0]
    print(f"total {res['total_s']:.0f} s; load avg at end {os.getloadavg()[0]:.1f} (shared machine: see README)")
    out = args.out or os.path.join(HERE, "results", "bench_sweep_smoke.json" if args.smoke else ("bench_sweep_full.json" if args.full else "bench_sweep.json"))
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out, "w") as f:
        json.dump(res, f, indent=1)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
