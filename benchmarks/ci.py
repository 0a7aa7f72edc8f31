"""CI benchmark on CPU (run by ``.ci/run`` after the tests; under 90 s on 2 cores).

In one run: the engine (``dj.sweep``, thermal off, float64), the plain-JAX floor
(``baselines/plain_jax.py``, vmapped) and the numba scalar baseline
(``baselines/numba_rk4.py``) at batches 1, 64 and 512 with short windows; the engine's
two-core throughput against one core; and the compile times, cold (an empty
persistent compilation cache) and warm (a fresh process loading them from it).
Prints the ratios, writes ``results/ci.json`` and exits 1 only when a ratio falls
below its floor in ``ci_thresholds.json`` (ratios measured side by side, never
absolute times, so that a slow or shared machine cannot fail it).

    .venv/bin/python benchmarks/ci.py [--out FILE] [--reps 2]

Phases (each a subprocess): 1. on two cores at once, one process pinned to each: the
cold compile of the main job's shape (one member) in an empty temporary cache, and
the benchmark's programs compiled into (or, on a later run, loaded from) the per-user
compilation cache, half of them on the other core meanwhile and the rest on the first
core once its cold compile is done; 2. measure on one core (``sched_setaffinity`` before JAX
starts, so XLA's pool has one thread): engine, floor and numba round-robin, ``--reps``
times, best of each (warm compile times: the engine's programs come from the cache);
3. on every core: the engine at batch 1024 (two 512-member shards), default threads
against ``threads=1``, in the same process.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import re
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "baselines"))

BATCHES = (1, 64, 512)
SPEEDS = (400.0, 700.0, 1000.0)
#: Short windows: the package's step rule with a 5 ms settle and one record
#: revolution (~700 steps per speed); the rate per member-step does not depend on it.
CONFIG = dict(settle_time=0.005, record_revolutions=1)
#: Batch 1 with ``bench_sweep.py``'s windows (20 ms settle, 4 revolutions; the same
#: compiled program), so that its call (~50 ms) measures the step, not the overhead.
CONFIG_BATCH_1 = dict(settle_time=0.02, record_revolutions=4)
NUMBA_MEMBERS = 32
TWO_CORE_BATCH = 1024


def _engine_compile_log():
    """A list that collects the engine's 'compiled the sweep program in X s' lines."""
    seconds = []

    class Grab(logging.Handler):
        def emit(self, record):
            m = re.match(r"compiled the sweep program in ([0-9.]+) s", record.getMessage())
            if m:
                seconds.append(float(m.group(1)))

    log = logging.getLogger("dualrotor_jax._engine.progress")
    log.addHandler(Grab())
    log.setLevel(logging.INFO)
    return seconds


def _setup(cache, cores):
    if cores is not None:
        os.sched_setaffinity(0, cores)  # before JAX starts: XLA's pool takes this size
    import numpy as np

    import _common
    import dualrotor_jax as dj

    dj.enable_compilation_cache(cache)
    configs = {b: dj.SweepConfig(**(CONFIG_BATCH_1 if b == 1 else CONFIG)) for b in BATCHES}
    return np, _common, dj, configs, np.asarray(SPEEDS)


def _engine_rate(dj, batch, speeds, config, **kw):
    t = time.perf_counter()
    ds = dj.sweep(batch, speeds, config=config, thermal=False, **kw)
    seconds = time.perf_counter() - t
    # steps_per_speed is per member: its sum over members and speeds, both directions
    return 2 * int(ds["steps_per_speed"].sum()) / seconds, seconds


# -- phases (subprocesses) ------------------------------------------------------------
def phase_compile(args):
    """Compile (and run once) the given kinds into the cache; cold compile seconds."""
    np, _common, dj, configs, speeds = _setup(args.cache, {args.core})
    out = {}
    kinds = args.kinds.split(",")
    grabbed = _engine_compile_log()
    for b in BATCHES:
        if f"engine_{b}" in kinds:
            dj.sweep(_common.make_batch(b), speeds, config=configs[b], thermal=False)
            out[f"engine_{b}"] = grabbed[-1]
    if "plain" in kinds:
        import plain_jax

        for b in BATCHES:
            out[f"plain_jax_{b}"] = plain_jax.compiled(_common.make_batch(b), speeds, configs[b])[2]
    if "numba" in kinds:
        import numba_rk4

        out["numba"] = numba_rk4.warmup()
    return out


def phase_measure(args):
    """One core: engine, floor and numba round-robin; best rate of each."""
    np, _common, dj, configs, speeds = _setup(args.cache, {args.core})
    import jax
    import numba_rk4
    import plain_jax

    grabbed = _engine_compile_log()
    batches = {b: _common.make_batch(b) for b in BATCHES}
    warm = {}
    for b, batch in batches.items():  # the first call loads the programs from the cache
        dj.sweep(batch, speeds, config=configs[b], thermal=False)
        warm[f"engine_{b}"] = grabbed[-1]
    plain = {}
    for b, batch in batches.items():
        exe, fargs, warm[f"plain_jax_{b}"] = plain_jax.compiled(batch, speeds, configs[b])
        plain[b] = (exe, fargs, _common.member_steps(b, _common.schedule(batch, speeds, configs[b])))
    warm["numba"] = numba_rk4.warmup()
    nb_batch = _common.make_batch(NUMBA_MEMBERS)
    nb_y0 = _common.start_states(nb_batch)
    nb_steps = _common.member_steps(NUMBA_MEMBERS, _common.schedule(nb_batch, speeds, configs[64]))
    rates = {f"{k}_{b}": [] for k in ("engine", "plain_jax") for b in BATCHES}
    rates["numba"] = []
    for _ in range(args.reps):
        for b, batch in batches.items():
            rates[f"engine_{b}"].append(_engine_rate(dj, batch, speeds, configs[b])[0])
            exe, fargs, steps = plain[b]
            with jax.enable_x64(True):
                t = time.perf_counter()
                jax.block_until_ready(exe(*fargs))
                rates[f"plain_jax_{b}"].append(steps / (time.perf_counter() - t))
        rates["numba"].append(nb_steps / numba_rk4.run(nb_batch, speeds, configs[64], nb_y0)[1])
    return {"warm_compile_s": warm, "rates": rates}


def phase_two_cores(args):
    """Every core of the process: batch 1024, default threads against one thread."""
    np, _common, dj, configs, speeds = _setup(args.cache, None)
    config = configs[512]
    from dualrotor_jax._engine.batched import default_threads

    batch = _common.make_batch(TWO_CORE_BATCH)
    dj.sweep(batch, speeds, config=config, thermal=False)  # programs from the cache
    rates = {"default": [], "one_thread": []}
    for _ in range(args.reps):
        rates["default"].append(_engine_rate(dj, batch, speeds, config)[0])
        rates["one_thread"].append(_engine_rate(dj, batch, speeds, config, threads=1)[0])
    return {"rates": rates, "default_threads": default_threads()}


PHASES = {"compile": phase_compile, "measure": phase_measure, "two_cores": phase_two_cores}


def _spawn(phase, cache, *extra):
    cmd = [sys.executable, os.path.abspath(__file__), "--phase", phase, "--cache", cache, *extra]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _result(proc, timeout=300):
    out, err = proc.communicate(timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"{proc.args[3]} phase failed:\n{err[-3000:]}")
    return json.loads(out.strip().splitlines()[-1])


def _ratios(measure, two):
    best = {k: max(v) for k, v in measure["rates"].items()}
    r = {}
    for b in BATCHES:
        r[f"engine_over_numba_{b}"] = best[f"engine_{b}"] / best["numba"]
        r[f"engine_over_plain_jax_{b}"] = best[f"engine_{b}"] / best[f"plain_jax_{b}"]
    if two is not None:
        r["two_cores_over_one_thread"] = max(two["rates"]["default"]) / max(two["rates"]["one_thread"])
        r["two_cores_over_one_core"] = max(two["rates"]["default"]) / best["engine_512"]
    return best, r


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join(HERE, "results", "ci.json"))
    ap.add_argument("--thresholds", default=os.path.join(HERE, "ci_thresholds.json"))
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--phase", choices=sorted(PHASES), help=argparse.SUPPRESS)
    ap.add_argument("--cache", help="compilation cache of the benchmark's programs (default: the per-user one, "
                    "~/.cache/dualrotor-jax/jax, so that a later run loads them)")
    ap.add_argument("--core", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--kinds", default="", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.phase:
        print(json.dumps(PHASES[args.phase](args)))
        return 0

    import _common
    from dualrotor_jax._engine.cache import default_cache_dir

    t0 = time.perf_counter()
    cores = sorted(os.sched_getaffinity(0))
    info = _common.machine_info()
    print(f"machine: {len(cores)} cores ({info['cpu_model']}), jax {info['jax_version']}, load {os.getloadavg()[0]:.1f}", flush=True)
    cache = args.cache or str(default_cache_dir())
    with tempfile.TemporaryDirectory(prefix="dualrotor-ci-cold-") as empty:
        other = cores[1] if len(cores) > 1 else cores[0]
        # the cold compile of the main job's shape (one member) in an empty cache, while
        # the other core fills the benchmark's cache (programs a previous run left load);
        # the first core then fills the rest, so that on a clean machine (every program
        # cold) the two cores share the work
        a = _spawn("compile", empty, "--core", str(cores[0]), "--kinds", "engine_1")
        b = _spawn("compile", cache, "--core", str(other), "--kinds", "engine_1,engine_64,engine_512")
        cold = _result(a)
        c = _spawn("compile", cache, "--core", str(cores[0]), "--kinds", "plain,numba")
        filled = {**_result(b), **_result(c)}
    print(f"phase 1 (compiles) {time.perf_counter() - t0:.0f} s", flush=True)
    measure = _result(_spawn("measure", cache, "--core", str(cores[0]), "--reps", str(args.reps)))
    print(f"phase 2 (one core) {time.perf_counter() - t0:.0f} s", flush=True)
    two = _result(_spawn("two_cores", cache, "--reps", str(args.reps))) if len(cores) > 1 else None
    best, ratios = _ratios(measure, two)

    print(f"\nmember-steps/s, one core (best of {args.reps}); numba scalar {best['numba']:.3e}")
    print(f"{'batch':>6s} {'engine':>10s} {'floor':>10s} {'eng/numba':>9s} {'eng/floor':>9s} {'compile warm':>12s}")
    for b in BATCHES:
        print(f"{b:6d} {best[f'engine_{b}']:10.3e} {best[f'plain_jax_{b}']:10.3e} {ratios[f'engine_over_numba_{b}']:9.2f} "
              f"{ratios[f'engine_over_plain_jax_{b}']:9.2f} {measure['warm_compile_s'][f'engine_{b}']:11.2f}s")
    print(f"engine compile, batch 1 (the main job's shape): cold {cold['engine_1']:.1f} s (empty cache), "
          f"warm {measure['warm_compile_s']['engine_1']:.2f} s (a fresh process, programs from the cache: "
          f"saved traces read, their calls loaded)")
    if two is not None:
        print(f"two cores, batch {TWO_CORE_BATCH}, default threads ({two['default_threads']}): "
              f"{max(two['rates']['default']):.3e} = {ratios['two_cores_over_one_thread']:.2f}x one thread, "
              f"{ratios['two_cores_over_one_core']:.2f}x one pinned core")

    with open(args.thresholds) as f:
        floors = {k: v for k, v in json.load(f).items() if not k.startswith("_")}
    failed = [f"{k} = {ratios[k]:.2f} < {v}" for k, v in floors.items() if k in ratios and ratios[k] < v]
    total = time.perf_counter() - t0
    res = {"machine": info, "loadavg_1min_end": os.getloadavg()[0], "speeds": SPEEDS, "config": CONFIG, "config_batch_1": CONFIG_BATCH_1,
           "batches": BATCHES, "numba_members": NUMBA_MEMBERS, "reps": args.reps, "ratios": ratios, "best_rates": best,
           "rates": measure["rates"], "two_cores": two, "compile_cold_s": cold, "compile_filling_cache_s": filled,
           "compile_warm_s": measure["warm_compile_s"], "cache": cache,
           "floors": floors, "failed": failed, "total_s": total}
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(res, f, indent=1)
    print(f"total {total:.0f} s, load {os.getloadavg()[0]:.1f}; wrote {args.out}")
    for line in failed:
        print(f"FAIL: {line}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
