"""Run ``dualrotor`` and SIGKILL it at a chosen point of its file handling (test helper).

    python tests/kill_run.py POINT [--fake-engine] -- run STUDY.toml -o OUT.h5 ...

POINT is ``none`` or ``<where>:<n>``: ``chunk-before:n`` / ``chunk-during:n`` /
``chunk-after:n`` kill at the n-th checkpoint append (before it, after half of its
bytes, after it); ``save-written:1`` once the new result's temporary file is written
(not yet verified or renamed); ``rename-before:1`` / ``rename-after:1`` just before and
just after the final rename. The kill is ``os.kill(os.getpid(), SIGKILL)``: no
``finally``, no ``atexit``, like a power cut of the process.

``--fake-engine`` replaces the chunk integration by a cheap deterministic function of
the members' parameters, so that the file handling can be killed many times without
compiling the engine; the thermal network still runs on its outputs.
``--stuck-engine`` replaces it by one that hands its work to a worker thread that
never finishes (as a long compiled call keeps a thread busy) and prints
``integrating`` on stderr: what Ctrl-C must stop.
"""

from __future__ import annotations

import os
import signal
import sys

import numpy as np


def _die():
    os.kill(os.getpid(), signal.SIGKILL)


def fake_chunk(batch, schedule, config, n_max, threads=None, chunks=1, progress=None):
    """Outputs of the shape and kind the engine returns, from the members' e1, e2, delta0."""
    speeds = np.asarray(schedule["speeds"])
    n = np.shape(batch.operating.e1)[0]
    base = (np.asarray(batch.operating.e1) * 1e9 + np.asarray(batch.operating.e2) * 1e8
            + np.asarray(batch.bearing.delta0) * 1e7)[:, None, None]
    ramp = speeds[None, None, :] + np.array([0.0, 0.5])[None, :, None]
    value = base + ramp
    steps = (schedule["n_settle"] + schedule["n_record"]).astype(np.int64)
    out = {name: value * (k + 1) for k, name in enumerate(
        ("amplitude_lp", "amplitude_hp", "dynamic_load", "mean_force_x", "mean_force_y", "window_variation"))}
    out["amplitude_lp"] = out["amplitude_lp"] * 1e-9
    out["amplitude_hp"] = out["amplitude_hp"] * 1e-9
    out["stressed_rollers"] = np.full_like(value, 3.0)
    out["status"] = np.zeros(value.shape, dtype=np.int32)
    out["num_steps"] = np.broadcast_to(steps.T[:, None, :], value.shape).astype(np.int64).copy()  # (speeds, members)
    assert out["num_steps"].shape[0] == n
    return out


def stuck_chunk(*args, **kw):
    """A chunk whose worker thread works for ten minutes (the caller waits on it)."""
    import concurrent.futures
    import time

    pool = concurrent.futures.ThreadPoolExecutor(1)
    future = pool.submit(time.sleep, 600)
    print("integrating", file=sys.stderr, flush=True)
    return future.result()


def _install(point: str) -> None:
    from dualrotor_jax._results import checkpoint, files

    where, _, count = point.partition(":")
    n = int(count or 1)
    calls = {"n": 0}

    def hit() -> bool:
        calls["n"] += 1
        return calls["n"] == n

    if where.startswith("chunk-"):
        write = checkpoint.Checkpoint.write

        def killing_write(self, index, arrays):
            if not hit():
                return write(self, index, arrays)
            if where == "chunk-before":
                _die()
            if where == "chunk-during":
                record = checkpoint._record(index, arrays)
                fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)  # half a record, as a kill leaves it
                os.write(fd, record[: len(record) // 2])
                os.fsync(fd)
                _die()
            write(self, index, arrays)
            _die()

        checkpoint.Checkpoint.write = killing_write
    elif where == "save-written":
        real = files.write_atomically

        def killing_write(dest, data, check=None):
            return real(dest, data, check=lambda tmp: _die())  # written and fsynced, not verified or renamed

        files.write_atomically = killing_write
    elif where.startswith("rename-"):
        real_replace = os.replace

        def killing_replace(src, dst):
            if where == "rename-before":
                _die()
            real_replace(src, dst)
            _die()

        files.os = type(os)("os_killing")
        files.os.__dict__.update(os.__dict__)
        files.os.replace = killing_replace
    elif where != "none":
        raise SystemExit(f"unknown kill point {point!r}")


def main(argv: list[str]) -> int:
    split = argv.index("--")
    options, args = argv[:split], argv[split + 1 :]
    point = options[0]
    engine = {"--fake-engine": fake_chunk, "--stuck-engine": stuck_chunk}
    for option in options:
        if option in engine:
            from dualrotor_jax._study import executor

            executor.integrate_chunk = engine[option]
    _install(point)
    from dualrotor_jax._cli import main as dualrotor  # the command, as the entry point runs it

    return dualrotor(args)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
