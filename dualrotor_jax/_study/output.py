"""The output file of a study run: reserved, checkpointed beside it, replaced only whole.

For the whole run the output is reserved (``OUT.h5.lock``, see
:mod:`~dualrotor_jax._results.lock`): a second run on it is refused while the first
is alive. Finished chunks go to ``OUT.h5.partial`` (see
:mod:`~dualrotor_jax._results.checkpoint`); the output path itself is only ever
replaced by the complete, verified result (:func:`~dualrotor_jax._results.files.save`),
after which the checkpoint is removed. So the output path holds, at every moment, its
previous content or the complete new result.

What a run may do with what it finds (``resume``: reuse a checkpoint of this study;
``overwrite``: replace an existing output, discard a checkpoint it does not resume):

============================  ===================  ====================================
found                         plain / ``overwrite``  ``resume``
============================  ===================  ====================================
nothing                       start                start (and says so)
a checkpoint of this study    refused / discarded  resume from it (says which chunks)
another study's checkpoint    refused / discarded  refused / discarded with ``overwrite``
this study's complete result  refused / replaced   nothing to run: the result is read
another result or file        refused / replaced   refused / replaced with ``overwrite``
============================  ===================  ====================================
"""

from __future__ import annotations

import logging
import pathlib
from collections.abc import Callable

import numpy as np

from .._params.errors import InputError
from .._params.limits import check_count
from .._results.checkpoint import Checkpoint, CheckpointError, partial_path
from .._results.files import (
    SCHEMA, ResultFileError, WriteError, check_output_path, load, remove_leftovers, result_attrs, save,
)
from .._results.lock import OutputLock
from .._results.output_file import check_not_an_input
from .definition import StudyDefinition

__all__ = ["StudyOutput", "check_not_an_input", "check_flag", "check_run_options"]

LOG = logging.getLogger(__name__)


def _state(output: pathlib.Path, digest: str, verify: bool = True):
    """``(state, result)``: ``"absent"``, ``"same"`` (this study's complete, verified
    result, returned), ``"damaged"`` (this study's, failing its checksums) or ``"other"``.
    ``verify=False``: this study's result is ``"same"`` unread (None), for a run that
    does not reuse it (reading and checking the main job's file took 1.2 s)."""
    if not output.exists():
        return "absent", None
    try:
        attrs, _ = result_attrs(output)
    except Exception:  # not HDF5 at all: another file
        return "other", None
    if attrs.get("dualrotor_schema") != SCHEMA or attrs.get("study_digest") != digest:
        return "other", None
    if not verify:
        return "same", None
    try:
        return "same", load(output)
    except ResultFileError:
        return "damaged", None


def check_flag(name: str, value) -> bool:
    """A yes/no option of a run (``resume``, ``overwrite``): a bool, never a string
    (``"false"`` is not False) or a number."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(f"{name} = {value!r}: expected True or False (a boolean).")
    return bool(value)


def check_run_options(*, resume, overwrite, threads) -> None:
    """The options of :func:`~dualrotor_jax.run_study` that no definition checks:
    ``resume``/``overwrite`` booleans, ``threads`` None or a whole number >= 1 (not a
    bool, a float or a string)."""
    check_flag("resume", resume)
    check_flag("overwrite", overwrite)
    if threads is not None:
        check_count("threads", threads, 1)


class StudyOutput:
    """The output of one run of ``study`` (a context manager holding its lock).

    After entering, :attr:`action` is ``"start"``, ``"resume"`` or ``"complete"``
    (then :attr:`existing` is the result already there), and :attr:`checkpoint`
    the side file to append chunks to. :meth:`publish` puts the result in place.
    """

    def __init__(self, output, study: StudyDefinition, lengths: dict, *, resume: bool, overwrite: bool,
                 report: Callable[[str], None] | None = None):
        self.resume, self.overwrite = check_flag("resume", resume), check_flag("overwrite", overwrite)
        self.output = check_output_path(output, side_files=True)
        check_not_an_input(self.output, [study.source])
        self.partial = partial_path(self.output)
        self.study, self.lengths = study, lengths
        self.report = report or LOG.info
        self.action, self.existing, self.checkpoint = "", None, None
        self._lock = OutputLock(self.output)

    def __enter__(self) -> StudyOutput:
        self._lock.acquire()
        try:
            if self._lock.stale:
                s = self._lock.stale
                self.report(f"took over {self._lock.path.name}, left by process {s.get('pid')} on {s.get('host')} "
                            f"(started {s.get('started')}), which is no longer running.")
            for tmp in remove_leftovers(self.output):
                self.report(f"removed {tmp.name}, a temporary file a killed run left.")
            self._decide()
        except BaseException:
            self._lock.release()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self._lock.release()

    def _new_checkpoint(self) -> Checkpoint:
        return Checkpoint(self.partial, self.study.digest(), len(self.lengths), definition=self.study.to_record(),
                          lengths=self.lengths)

    def _refuse_existing(self, state: str) -> None:
        if state == "other" and self.resume:
            raise InputError(f"{self.output} holds another study's result (or another file); --resume never replaces "
                             "it: add --force (overwrite=True) to replace it once the new result is complete.")
        if not self.resume:
            raise InputError(f"{self.output} exists; pass --force (overwrite=True) to replace it (the old file stays "
                             "until the new result is complete), or --resume to complete this study's interrupted run.")

    def _decide(self) -> None:
        # only --resume reuses a complete result; otherwise it is replaced or refused unread
        state, result = _state(self.output, self.study.digest(), verify=self.resume)
        if state != "absent" and not self.overwrite:
            if self.resume and state == "same":
                self.action, self.existing = "complete", result
                self.report(f"{self.output.name} already holds the complete result of this study; nothing to run.")
                self._drop_leftover()
                return
            if not (self.resume and state == "damaged"):
                self._refuse_existing(state)
        if state == "damaged":
            self.report(f"{self.output.name} is this study's result but fails its checksums: recomputing it.")
        if self.partial.exists() and self.resume:
            self._resume()
            return
        if self.partial.exists() and not self.overwrite:
            raise InputError(f"{self.partial} holds the checkpoint of an interrupted run; pass --resume to complete "
                             "it or --force to discard it and start over.")
        if self.resume:
            self.report(f"no checkpoint at {self.partial.name}: starting the study from the beginning.")
        if state in ("same", "other") and self.overwrite:
            self.report(f"{self.output.name} exists: it stays as it is until the new result is complete, then is replaced.")
        self.action, self.checkpoint = "start", self._new_checkpoint().start()

    def _drop_leftover(self) -> None:
        """Remove this study's checkpoint left by a run killed after its final rename."""
        try:
            self._new_checkpoint().resume()
        except (CheckpointError, OSError):
            return  # none, or another study's: not ours to remove
        self._new_checkpoint().remove()

    def _resume(self) -> None:
        try:
            checkpoint = self._new_checkpoint().resume()
        except CheckpointError as exc:
            if not self.overwrite:
                raise CheckpointError(f"{exc} Pass --force (overwrite=True) to discard it and start over.") from None
            self.report(f"{exc} Discarding it (--force): starting the study from the beginning.")
            self.action, self.checkpoint = "start", self._new_checkpoint().start()
            return
        n, done = len(self.lengths), len(checkpoint.chunks)
        damaged = f"; chunk(s) {', '.join(map(str, checkpoint.damaged))} failed their checksums and are recomputed" if checkpoint.damaged else ""
        self.report(f"resuming from {self.partial.name}: {done} of {n} chunk(s) done, {n - done} to run{damaged}.")
        self.action, self.checkpoint = "resume", checkpoint

    def publish(self, result) -> None:
        """Replace the output by the complete result (verified), then drop the checkpoint.
        Where the result cannot be written (a full disk), the checkpoint stays and the
        refusal says how to complete the run."""
        try:
            save(result, self.output)
        except WriteError as exc:
            if self.checkpoint is None or not self.partial.exists():
                raise
            raise WriteError(exc.errno, f"{exc} The finished chunks are kept in {self.partial.name}: make room, then "
                             f"run again with {self.rerun_flags()} to complete it without recomputing them.") from None
        if self.checkpoint is not None:
            self.checkpoint.remove()

    def rerun_flags(self) -> str:
        """The options with which a rerun completes this run from its checkpoint:
        ``--resume``, and ``--force`` where the output holds another file."""
        other = self.output.exists() and _state(self.output, self.study.digest(), verify=False)[0] == "other"
        return "--resume --force (resume=True, overwrite=True)" if other else "--resume (resume=True)"
