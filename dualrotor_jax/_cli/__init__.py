"""The ``dualrotor`` command line (entry point :func:`main`)."""

from __future__ import annotations

import os
import sys

from .interrupt import interrupted, watch_interrupts
from .main import main as run_command

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """The ``dualrotor`` command: :func:`~dualrotor_jax._cli.main.main` with Ctrl-C
    ending it within seconds (:mod:`.interrupt`); returns the exit status."""
    with watch_interrupts():
        status = run_command(argv)
    if interrupted():  # threads may still integrate: end now, not when they finish
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    return status
