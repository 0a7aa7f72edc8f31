"""Ctrl-C ends the command within a second or two, with one line and no traceback.

Python turns SIGINT into a ``KeyboardInterrupt`` in the main thread, but only once
that thread runs Python code again: inside a long compiled JAX call, or while the
interpreter waits at exit for threads still integrating, it can take a minute, and
exiting with XLA's threads still running can crash. So while a command runs, the
signal is also written to a socket (``signal.set_wakeup_fd``), where a watcher
thread sees it at once: the main thread gets :data:`GRACE_S` seconds to unwind
(releasing the output's lock, removing its temporary files); then, or at once on a
second Ctrl-C, the process ends with exit status 130. Whatever is left (a
checkpoint ``OUT.h5.partial``, a lock file of a dead process, a temporary file) is
what a rerun resumes from, takes over or removes.
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import socket
import sys
import threading
import time
from collections.abc import Iterator

__all__ = ["GRACE_S", "watch_interrupts", "say_once", "interrupted", "begin"]

#: Seconds the main thread has after Ctrl-C to end on its own.
GRACE_S = 1.5

_STATE = {"said": False, "interrupted": False}


def begin() -> None:
    """A command starts: nothing interrupted or reported yet."""
    _STATE.update(said=False, interrupted=False)


def say_once(line: str) -> None:
    """Print ``dualrotor: <line>`` unless the interruption was already reported."""
    if not _STATE["said"]:
        _STATE["said"] = True
        print(f"dualrotor: {line}", file=sys.stderr, flush=True)


def interrupted() -> bool:
    """Whether a Ctrl-C arrived while :func:`watch_interrupts` was active."""
    return _STATE["interrupted"]


def _end(status: int) -> None:
    with contextlib.suppress(Exception):
        sys.stdout.flush()
    say_once("interrupted.")
    os._exit(status)


def _watch(sock: socket.socket, done: threading.Event) -> None:
    deadline = None
    while not done.is_set():
        timeout = None if deadline is None else max(0.0, deadline - time.monotonic())
        ready, _, _ = select.select([sock], [], [], timeout)
        if done.is_set():
            return
        if not ready:  # the grace is over and the command still runs
            _end(130)
        data = sock.recv(64)
        if not data:
            return
        hits = data.count(bytes([signal.SIGINT]))
        if hits:
            _STATE["interrupted"] = True
            if deadline is not None or hits > 1:  # a second Ctrl-C: at once
                _end(130)
            deadline = time.monotonic() + GRACE_S


@contextlib.contextmanager
def watch_interrupts() -> Iterator[None]:
    """Within the block, a Ctrl-C raises ``KeyboardInterrupt`` in the main thread
    as usual and ends the process :data:`GRACE_S` seconds later if it is still
    running. Only in the main thread (elsewhere a plain block)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    begin()
    reader, writer = socket.socketpair()
    writer.setblocking(False)
    done = threading.Event()
    previous_fd = signal.set_wakeup_fd(writer.fileno(), warn_on_full_buffer=False)
    previous_handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    watcher = threading.Thread(target=_watch, args=(reader, done), name="dualrotor-interrupts", daemon=True)
    watcher.start()
    try:
        yield
    finally:
        done.set()
        signal.set_wakeup_fd(previous_fd)
        signal.signal(signal.SIGINT, previous_handler)
        writer.close()
        watcher.join(timeout=1.0)
        reader.close()
