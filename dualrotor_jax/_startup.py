"""Ctrl-C while the ``dualrotor`` command is still starting ends it at once, with one line.

Importing the package (JAX, XLA) takes seconds. A ``KeyboardInterrupt`` raised in
that time either prints an import traceback or, raised inside a garbage-collector
callback, is ignored and the command goes on. When this process is the command
(``dualrotor ...`` or ``python -m dualrotor_jax``), SIGINT ends it at once until the
command starts and takes over (:mod:`dualrotor_jax._cli.interrupt`): nothing has
been written yet. Standard library only: it runs before anything else is imported.
"""

from __future__ import annotations

import os
import signal
import sys

__all__ = ["stop_at_once_while_starting"]


def _stop(signum, frame) -> None:  # pragma: no cover - runs in the command's process
    os.write(2, b"dualrotor: interrupted.\n")
    os._exit(130)


def stop_at_once_while_starting() -> None:
    """Where this process is the ``dualrotor`` command, make SIGINT end it at once
    (exit status 130) until the command installs its own handling."""
    command = os.path.basename(sys.argv[0]) == "dualrotor" or sys.argv[:1] == ["-m"]
    if command and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        try:
            signal.signal(signal.SIGINT, _stop)
        except ValueError:  # pragma: no cover - imported outside the main thread
            pass
