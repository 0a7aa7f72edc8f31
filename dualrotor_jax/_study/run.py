"""Whole parametric studies in one call: ``run_study``.

A study varies any parameters over value lists (a grid) and runs the run-up /
run-down of every grid point. Parameters that enter only the thermal model (nu,
T_inf, f_l, ...) never cause an integration: the dynamics are integrated once per
*dynamic* grid point and the thermal network is evaluated on them for every thermal
value (broadcasting). The dynamic members are integrated as a batch in chunks of
``chunk_size`` (bounded memory), every chunk through the same compiled program (the
last chunk is padded), with a step schedule common to the whole study.

The flow: :func:`~dualrotor_jax._study.definition.define_study` validates once and
plans the members (:func:`~dualrotor_jax._study.plan.build_plan`), :func:`run_study`
checks their physics and makes the step schedule once,
:class:`~dualrotor_jax._study.output.StudyOutput` reserves the output and decides
between start and resume, :func:`integrate_members` integrates the chunks by that
schedule (checkpointed, on an executor), :mod:`~dualrotor_jax._study.assemble` labels
the result with its member table, and the result replaces the output whole.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import xarray as xr

from .._engine.batched import default_threads
from .._engine.config import SweepConfig
from .._engine.schedule import check_physics, make_schedule, take_schedule
from .._engine.x64 import float64
from .._params.batch import pad_batch, take_members
from .._params.groups import Params
from .._results.cf import with_conventions
from .._results.dataset import sweep_dataset
from .assemble import study_attrs, view_dataset
from .definition import StudyDefinition, define_study
from .executor import resolve_executor
from .output import StudyOutput, check_run_options
from .._progress import StudyProgress, integration_estimate
from .plan import StudyPlan, chunk_lengths, plan_study

__all__ = ["run_study", "integrate_members", "n_chunks"]


def _progress(total: int, enabled: bool | None, desc: str, *, speed_steps: int, members: int, estimate_s=None):
    """Progress (compile, then speeds of every chunk) where ``enabled``; log lines always."""
    return StudyProgress(total, speed_steps, enabled=bool(enabled), desc=desc, members=members, estimate_s=estimate_s)


def n_chunks(n_members: int, chunk_size: int) -> int:
    return len(chunk_lengths(n_members, chunk_size))


def _chunk_tasks(members: Params, schedule: dict, config: SweepConfig, size: int, checkpoint) -> tuple[dict, dict]:
    """``(stored, tasks)``: the outputs of chunks a checkpoint already holds, and the
    arguments of every other chunk (padded to ``size`` members)."""
    n = members.batch_shape[0]
    n_max = int(np.max(members.bearing.Nb))
    stored, tasks = {}, {}
    for index, start in enumerate(range(0, n, size)):
        done = checkpoint.done(index) if checkpoint is not None else None
        if done is not None:
            stored[index] = done
        else:
            indices = list(range(start, min(start + size, n)))
            chunk = take_members(members, indices)
            tasks[index] = (pad_batch(chunk, size), take_schedule(schedule, indices, size), config, n_max)
    return stored, tasks


def integrate_members(
    members: Params,
    speeds: np.ndarray,
    config: SweepConfig,
    *,
    chunk_size: int,
    progress: bool | None = None,
    checkpoint=None,
    executor=None,
    schedule: dict | None = None,
    record: str | None = None,
) -> xr.Dataset:
    """Dynamics of a batch of members, chunked: a sweep dataset with a ``member`` dim.

    Each member steps by its own rule (its chunk's companions change none of its
    steps); all chunks share one roller padding and size, hence one compiled program per
    shard shape (two where a last round of fewer chunks than threads is split,
    :class:`~dualrotor_jax._study.executor.LocalExecutor`); the last chunk is padded with copies of its
    last member, which are dropped. With a
    :class:`~dualrotor_jax._results.checkpoint.Checkpoint`, chunks it already holds
    are taken from it and every new chunk is written to it as soon as it is done
    (in this process, when its round of chunks side by side is done).
    The chunks run on ``executor`` (see :mod:`~dualrotor_jax._study.executor`).
    ``schedule``: the members' step schedule where the caller checked the physics and
    made it (:func:`~dualrotor_jax._engine.schedule.make_schedule`), else both are done
    here; ``record``: the dataset's ``parameters`` attr, if not that of ``members``.
    """
    if schedule is None:
        check_physics(members)
        schedule = make_schedule(members, speeds, config)
    n = members.batch_shape[0]
    size = min(chunk_size, n)
    outs, tasks = _chunk_tasks(members, schedule, config, size, checkpoint)
    lengths = chunk_lengths(n, chunk_size)
    executor = resolve_executor(executor)

    estimate = integration_estimate(schedule, default_threads()) if progress else None
    with _progress(len(lengths), progress, "dynamics", speed_steps=2 * len(speeds), members=n,
                   estimate_s=estimate) as bar:
        bar.update(len(outs))

        def done(index, out):
            kept = {k: v[: lengths[index]] for k, v in out.items()}
            outs[index] = kept
            if checkpoint is not None:
                checkpoint.write(index, kept)
            bar.update(1)

        executor.run(tasks, done, progress=bar)
    out = {k: np.concatenate([outs[i][k] for i in sorted(outs)]) for k in outs[0]}
    return sweep_dataset(out, schedule, members, config, batched=True, record=record)


def _assemble(study: StudyDefinition, plan: StudyPlan, members_ds: xr.Dataset):
    """The result: one dataset, or a DataTree of one dataset per one-at-a-time axis."""
    views = [(v.name, study_attrs(view_dataset(members_ds, plan.members, study, v), study, v)) for v in plan.views]
    if study.mode != "one-at-a-time":
        result = views[0][1]
    else:
        result = xr.DataTree.from_dict({f"/{name}": ds for name, ds in views})
        result.attrs.update(
            {
                "title": f"dualrotor-jax one-at-a-time study {study.name}".strip(),
                "study": json.dumps(study.to_record()),
                "integrated_members": plan.n_members,
                "parameters": json.dumps(study.base_record),
                "dualrotor_jax_version": members_ds.attrs["dualrotor_jax_version"],
            }
        )
    result.attrs["integrated_members"] = plan.n_members
    result.attrs["study_digest"] = study.digest()
    return with_conventions(result)


@float64
def run_study(
    grid: Mapping[str, Sequence] | StudyDefinition,
    speeds=None,
    *,
    params: Params | None = None,
    mode: str = "product",
    config: SweepConfig | None = None,
    chunk_size: int = 64,
    progress: bool | None = None,
    thermal_method: str = "direct",
    name: str = "",
    description: str = "",
    output=None,
    resume: bool = False,
    overwrite: bool = False,
    executor=None,
    threads: int | None = None,
    report: Callable[[str], None] | None = None,
) -> xr.Dataset | xr.DataTree:
    """Run a whole parametric study in one call.

    ``run_study(grid, speeds, ...)`` defines the study from Python arguments;
    ``run_study(study, ...)`` runs a :class:`StudyDefinition` as it is (from
    :func:`~dualrotor_jax.read_study` or :func:`~dualrotor_jax.define_study`; then
    only ``progress``, ``output``, ``resume``, ``overwrite``, ``executor``,
    ``threads`` and ``report`` apply).

    Parameters
    ----------
    grid : mapping or StudyDefinition
        ``{parameter: values}``; names are field names or the paper's symbols
        (``lam``, ``e1``, ``e2``, ``delta0``, ``Kb``, ``Nb``, ``nu``, ``T_inf``, ...),
        values SI numbers or strings with units (``["3 um", "5 um"]``).
    speeds : array-like (rad/s)
        LP speeds of the run-up, strictly increasing; the run-down visits them back.
    params : Params, optional
        The base set the grid varies (default: :func:`default_params`).
    mode : {"product", "zip", "one-at-a-time"}
        ``product``: outer product of the grid, one dim per parameter; ``zip``: the
        lists are paired (equal lengths), dim ``point``; ``one-at-a-time``: each
        parameter varied alone about the base (the paper's Figs. 12-19), returned
        as an ``xarray.DataTree`` with one dataset per parameter.
    config : SweepConfig, optional
        Step rule and windows.
    chunk_size : int
        Members integrated per compiled call (bounds memory).
    progress : bool, optional
        Progress bars on stderr: the compile, then every speed of every chunk with
        an ETA from the integration alone (:mod:`dualrotor_jax._progress`); default off.
    thermal_method : {"direct", "gauss-seidel"}
        Solver of the thermal network.
    name, description : str
        The study's name and description, recorded in the result.
    output : path-like, optional
        Write the result there (HDF5, verified, atomically) and, while running,
        append every finished chunk to the checkpoint ``OUT.h5.partial`` beside it,
        so that an interrupted run can be resumed. The output is reserved for the
        run (``OUT.h5.lock``) and only ever replaced by the complete result.
    resume : bool
        With ``output``: resume or start. Reuse the verified chunks of an
        interrupted run of the same study (refused if the study definition or the
        package version differ), start where there is none, return the file where
        it already holds this study's complete result.
    overwrite : bool
        With ``output``: replace an existing file, once the new result is complete
        (never done silently), and discard a checkpoint not resumed.
    executor : optional
        Where the chunks run: ``None`` (this process), a ``distributed.Client``, a
        Dask scheduler address, or a number of local worker processes. Results are
        bitwise those of a single-process run with the same ``chunk_size``.
    threads : int, optional
        In this process: threads integrating at once (default
        ``$DUALROTOR_THREADS``, else every core the process may use): that many
        chunks side by side, one per thread, or a last chunk's members split over
        them; results do not depend on it. Dask workers run one.
    report : callable, optional
        Receives one line for each decision about the output (started, resumed with
        k of n chunks, already complete, damaged chunks recomputed, a stale lock
        taken over); default: the ``dualrotor_jax`` logger at INFO.

    Returns
    -------
    xarray.Dataset or xarray.DataTree
        Grid dims (with units) beside ``direction`` and ``speed``; attrs
        ``study`` (the record that re-creates the study, JSON:
        :meth:`StudyDefinition.from_record`), ``study_digest``,
        ``integrated_members`` and the provenance of :func:`sweep`.
    """
    check_run_options(resume=resume, overwrite=overwrite, threads=threads)
    if isinstance(grid, StudyDefinition):
        if speeds is not None or params is not None:
            raise TypeError("run_study(study, ...): speeds and params come from the study definition.")
        study = grid
    else:
        study = define_study(
            grid, speeds, params=params, mode=mode, config=config, chunk_size=chunk_size,
            thermal_method=thermal_method, name=name, description=description,
        )
    plan = plan_study(study)
    check_physics(plan.members)
    schedule = make_schedule(plan.members, study.speeds, study.config)  # steps and phases checked before any file
    if output is None:
        return _run(study, plan, schedule, None, progress=progress, executor=executor, threads=threads)
    lengths = chunk_lengths(plan.n_members, study.chunk_size)
    with StudyOutput(output, study, lengths, resume=resume, overwrite=overwrite, report=report) as out:
        if out.action == "complete":
            return out.existing
        result = _run(study, plan, schedule, out.checkpoint, progress=progress, executor=executor, threads=threads)
        out.publish(result)
    return result


def _run(study: StudyDefinition, plan: StudyPlan, schedule: dict, checkpoint, *, progress, executor, threads):
    """Integrate the plan's members by ``schedule`` (on ``executor``, into ``checkpoint``)
    and assemble the result."""
    runner = resolve_executor(executor, threads=threads)
    try:
        members_ds = integrate_members(
            plan.members, study.speeds, study.config, chunk_size=study.chunk_size, progress=progress,
            checkpoint=checkpoint, executor=runner, schedule=schedule, record=json.dumps(study.base_record),
        )
    finally:
        if runner is not executor:
            runner.close()
    return _assemble(study, plan, members_ds)
