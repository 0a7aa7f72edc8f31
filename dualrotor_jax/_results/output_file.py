"""The rules every command that writes a file follows, as ``dualrotor run`` does.

Before any work: the output path is checked with its side files
(:func:`~dualrotor_jax._results.files.check_output_path`), refused if it is one of
the command's inputs, and refused if it exists unless ``force``. While writing: the
path is reserved (``OUT.lock``, :mod:`~dualrotor_jax._results.lock`), temporary files
a killed writer left beside it are removed, and the new content goes through a
temporary file renamed over it (:func:`~dualrotor_jax._results.files.write_atomically`),
so that an existing file stays whole until the new one is complete, whatever fails.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
from collections.abc import Iterator, Sequence

from .._params.errors import InputError
from .files import check_output_path, remove_leftovers
from .lock import OutputLock

__all__ = ["check_not_an_input", "check_new_output", "claimed_output"]


def check_not_an_input(output: pathlib.Path, inputs: Sequence) -> None:
    """Refuse an output path that is one of the command's inputs (a study file, a
    result file)."""
    for given in inputs:
        if not given:
            continue
        p = pathlib.Path(given).expanduser()
        same = p.resolve() == output or (p.exists() and output.exists() and os.path.samefile(p, output))
        if same:
            raise InputError(f"output {str(output)!r} is the input {str(given)!r} itself; choose another output.")


def check_new_output(path, *, force: bool, inputs: Sequence = (), flag: str = "--force") -> pathlib.Path:
    """The resolved output path, checked before any work: writable with its side
    files, not an input, and absent unless ``force``."""
    out = check_output_path(path, side_files=True)
    check_not_an_input(out, inputs)
    if out.exists() and not force:
        raise InputError(f"{out} exists; pass {flag} to replace it (the old file stays until the new one is complete).")
    return out


@contextlib.contextmanager
def claimed_output(out: pathlib.Path) -> Iterator[pathlib.Path]:
    """Hold ``out``'s lock while the body writes it (through
    :func:`~dualrotor_jax._results.files.write_atomically`); leftovers of a killed
    writer are removed first."""
    with OutputLock(out):
        remove_leftovers(out)
        yield out
