"""Shared set-up of the benchmark baselines: batches, step schedule, start states,
and the flat parameter vector the hand-written baselines read.

Every baseline integrates exactly what the engine integrates: the same speeds,
the same per-speed windows and steps (``dualrotor_jax._engine.config.member_schedule``),
the same start state (the engine's ``gravity_equilibrium``), continuous phases,
run-up then run-down, and the same record-window statistics (Eq. 3, RMS
amplitudes, stressed rollers), integrated with the RK4 weights as the engine's
augmented integral states are.
"""

from __future__ import annotations

import numpy as np

import dualrotor_jax as dj
from dualrotor_jax._engine.config import SweepConfig, member_schedule

#: Order of the scalar parameters in :func:`flat_params`.
PARAM_NAMES = (
    "m1", "m2", "Jd1", "Jp1", "Jd2", "Jp2", "k1", "k2", "k3", "c1", "c2", "c3",
    "l1", "l2", "l3", "l4", "l5", "g", "Kb", "delta0", "r_i", "r_o", "lam", "e1", "e2",
)

#: Outputs per (direction, speed), in the engine's order.
OUTPUTS = ("amplitude_lp", "amplitude_hp", "dynamic_load", "mean_force_x", "mean_force_y", "stressed_rollers")

#: A benchmark window setting: the engine's step rule (16 steps per roller-passing
#: period, max_dt 5e-5 s) with windows shortened so a batch of 512 runs in tens of
#: seconds. Throughput per member-step does not depend on the window length.
BENCH_CONFIG = dict(settle_time=0.02, record_revolutions=4)


def make_batch(n: int, seed: int = 0, Nb=None, vary: bool = True):
    """``n`` members about the defaults: e1, e2 in +-20 %, delta0 in 8-12 um (Nb fixed
    to ``Nb`` or 24). Member 0 is the default set. Returns a batched ``Params``."""
    rng = np.random.default_rng(seed)
    base = dj.default_params() if Nb is None else dj.default_params(Nb=int(Nb))
    members = [base]
    for _ in range(n - 1):
        if vary:
            members.append(
                base.replace(
                    e1=3e-6 * rng.uniform(0.8, 1.2),
                    e2=2e-6 * rng.uniform(0.8, 1.2),
                    delta0=rng.uniform(8e-6, 12e-6),
                )
            )
        else:
            members.append(base)
    return dj.stack_params(members)


def flat_params(batch) -> tuple[np.ndarray, np.ndarray]:
    """``(P, Nb)``: float64 array ``(members, len(PARAM_NAMES))`` and int64 ``(members,)``."""
    n = batch.batch_shape[0]
    cols = []
    for name in PARAM_NAMES:
        cols.append(np.broadcast_to(np.asarray(batch.get(name), dtype=np.float64), (n,)))
    return np.ascontiguousarray(np.stack(cols, axis=1)), np.asarray(batch.bearing.Nb, dtype=np.int64).reshape(n)


def schedule(batch, speeds, config: SweepConfig):
    """The engine's per-speed windows, which the baselines' batches (members that
    share ``lam``, ``Nb``, ``r_i``, ``r_o``) have in common:
    ``(n_settle, dt_settle, n_record, dt_record)`` over speeds."""
    b = batch.bearing
    windows = member_schedule(config, np.asarray(speeds, np.float64), batch.operating.lam, b.Nb, b.r_i, b.r_o)
    if any(np.any(w != w[:, :1]) for w in windows):
        raise ValueError("the baselines integrate members that share their steps (lam, Nb, r_i, r_o)")
    return tuple(w[:, 0] for w in windows)


def member_steps(n_members: int, sched) -> int:
    """Member-steps of a run-up plus run-down: members x 2 x sum over speeds of the
    settle and record steps (the dataset's ``steps_per_speed``)."""
    n_settle, _, n_record, _ = sched
    return int(n_members) * 2 * int(np.sum(n_settle) + np.sum(n_record))


def start_states(batch, n_max: int | None = None) -> np.ndarray:
    """The engine's run-up start (gravity equilibrium at rest), ``(members, 16)``."""
    import jax

    from dualrotor_jax._physics.rotor import gravity_equilibrium

    Nb = np.asarray(batch.bearing.Nb)
    n_max = int(Nb.max()) if n_max is None else n_max
    with jax.enable_x64(True):
        y0, ok = jax.jit(jax.vmap(lambda p: gravity_equilibrium(p, n_max)))(batch)
        y0, ok = np.asarray(y0), np.asarray(ok)
    if not np.all(ok):
        raise RuntimeError(f"gravity equilibrium not found for members {np.flatnonzero(~ok)}")
    return y0


def engine_outputs(ds) -> np.ndarray:
    """The engine's dataset as an array ``(members, 2, speeds, len(OUTPUTS))``."""
    arr = np.stack([ds[name].values for name in OUTPUTS], axis=-1)
    return arr if "member" in ds.dims else arr[None]


def machine_info() -> dict:
    import os
    import platform

    import jax

    model = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    flags = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    fl = line.split()
                    flags = " ".join(x for x in ("avx2", "fma", "avx512f") if x in fl)
                    break
    except OSError:
        pass
    import subprocess

    try:
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        commit = subprocess.run(["git", "-C", root, "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
        dirty = bool(subprocess.run(["git", "-C", root, "status", "--porcelain", "dualrotor_jax"], capture_output=True, text=True).stdout.strip())
    except OSError:
        commit, dirty = "unknown", None
    return {
        "package_commit": commit,
        "package_uncommitted_changes": dirty,
        "nproc": os.cpu_count(),
        "affinity": sorted(os.sched_getaffinity(0)),
        "cpu_model": model,
        "cpu_simd": flags,
        "python": platform.python_version(),
        "jax_version": jax.__version__,
        "loadavg_1min": os.getloadavg()[0],
    }
