"""How the command line ends on an error: a refusal in one line, a bug with its traceback.

A *refusal* is bad input or a bad file: an :class:`~dualrotor_jax.InputError`, any
``ValueError`` the package raises itself (its convention for invalid input), or an
``OSError`` (a file that cannot be read or written, a full disk). It is printed as
one ``dualrotor: error: ...`` line, exit status 2; ``--debug`` adds its traceback.
Anything else (a ``TypeError``, a ``KeyError``, a ``ValueError`` from inside NumPy
or JAX) is an internal error: its traceback is printed with a line saying how to
report it, exit status 70 (``EX_SOFTWARE``).
"""

from __future__ import annotations

import pathlib
import sys
import traceback

from .._params.errors import InputError
from .._version import __version__

__all__ = ["is_refusal", "report_error", "EXIT_REFUSED", "EXIT_INTERNAL"]

EXIT_REFUSED = 2
EXIT_INTERNAL = 70

_PACKAGE = pathlib.Path(__file__).resolve().parents[1]


def _raised_by_package(exc: BaseException) -> bool:
    """Whether the innermost frame of ``exc``'s traceback is the package's own code."""
    tb = exc.__traceback__
    if tb is None:
        return False
    while tb.tb_next is not None:
        tb = tb.tb_next
    try:
        return pathlib.Path(tb.tb_frame.f_code.co_filename).resolve().is_relative_to(_PACKAGE)
    except (OSError, ValueError):  # pragma: no cover - odd frame file names
        return False


def is_refusal(exc: BaseException) -> bool:
    """Bad input or a bad file (see the module docstring), not a bug."""
    if isinstance(exc, (InputError, OSError)):
        return True
    return type(exc) is ValueError and _raised_by_package(exc)


def report_error(exc: BaseException, *, debug: bool = False) -> int:
    """Print ``exc`` the way the command line ends on it; return the exit status."""
    if is_refusal(exc):
        if debug:
            traceback.print_exception(exc, file=sys.stderr)
        text = " ".join(str(exc).split()) or type(exc).__name__
        print(f"dualrotor: error: {text}", file=sys.stderr)
        return EXIT_REFUSED
    traceback.print_exception(exc, file=sys.stderr)
    print(
        f"dualrotor: internal error ({type(exc).__name__}) in dualrotor-jax {__version__}: this is a bug, not your "
        "input. Please report it to the dualrotor-jax developers with the command line, the study file and the "
        "traceback above.",
        file=sys.stderr,
    )
    return EXIT_INTERNAL
