"""``sweep``: the run-up / run-down of one parameter set or a batch, in one call.

Validation happens here, before anything is compiled; the batch is integrated by
:func:`~dualrotor_jax._engine.batched.integrate_batch`, the dataset assembled by
:func:`~dualrotor_jax._results.dataset.sweep_dataset` and the thermal network
evaluated on it by :mod:`dualrotor_jax._thermal`.
"""

from __future__ import annotations

import xarray as xr

from .._engine.batched import default_threads, integrate_batch
from .._engine.config import SweepConfig
from .._engine.schedule import check_physics, check_speeds, make_schedule
from .._engine.x64 import float64
from .._params.batch import as_batch, take_members
from .._results.dataset import sweep_dataset
from .._thermal.response import thermal_dataset
from .._progress import StudyProgress, integration_estimate

__all__ = ["sweep"]


@float64
def sweep(
    params, speeds, *, config: SweepConfig | None = None, thermal: bool = True, threads: int | None = None,
    progress: bool = False, batch_invariant: bool = True,
) -> xr.Dataset:
    """Run-up over ``speeds``, then run-down from the run-up's end state.

    Parameters
    ----------
    params : Params or list of Params
        One parameter set, a batch (leaves with a leading member axis, see
        :func:`stack_params`) or a list of sets; a batch adds a ``member`` dim.
    speeds : array-like (rad/s)
        LP speeds omega_1, strictly increasing. The run-down visits them in reverse.
    config : SweepConfig, optional
        Step rule and windows; defaults justified in ``docs/convergence.md``.
    thermal : bool
        Also evaluate the friction heat and the bearing temperatures (Eqs. 4-15).
    threads : int, optional
        CPU threads a batch of 2 or more members is split over (default:
        ``$DUALROTOR_THREADS``, else every core the process may use). Results do not
        depend on it.
    progress : bool
        Progress on stderr (:mod:`dualrotor_jax._progress`): the compile, then
        the speeds of the run-up and run-down with an ETA from the integration alone;
        a bar on a terminal and in Jupyter, else lines at least every 30 s
        (default off).
    batch_invariant : bool
        Every member steps by its own rule and its arithmetic does not depend on the
        batch it is in, so a point's result is bitwise that of the same point in any
        other sweep or study. Batches are therefore integrated without XLA's YNNPACK
        fusions (which round the roller sums of large shards differently).
        ``False`` turns them on, faster for large batches, with results that agree
        with the invariant ones to rounding (~1e-14 to 1e-12 relative at regular
        points, more where the bearing rattles) but depend on the batch.

    Returns
    -------
    xarray.Dataset
        Dims ``direction`` (``"up"``, ``"down"``) and ``speed`` (plus ``member`` for
        a batch); variables ``amplitude_lp``, ``amplitude_hp`` (m), ``dynamic_load``
        (N, Eq. 3), ``mean_force_x``, ``mean_force_y`` (N), ``stressed_rollers``
        (-), ``status`` (bit field, 0 = ok) and ``steps_per_speed``; with
        ``thermal``, the heats, temperatures and resistances of Eqs. 4-15. The
        attrs record every parameter with its source, the solver settings and the
        package version.
    """
    config = SweepConfig() if config is None else config
    if not isinstance(config, SweepConfig):
        raise TypeError(f"config: expected SweepConfig, got {type(config).__name__}.")
    batch, batched = as_batch(params)
    speeds = check_speeds(speeds, allow_out_of_bounds=batch.allow_out_of_bounds)
    check_physics(batch)
    schedule = make_schedule(batch, speeds, config)
    threads = default_threads() if threads is None else threads
    estimate = integration_estimate(schedule, threads) if progress else None
    with StudyProgress(1, 2 * speeds.size, enabled=progress, desc="sweep", members=batch.batch_shape[0],
                       estimate_s=estimate) as bar:
        out = integrate_batch(batch, schedule, config, threads=threads, batch_invariant=bool(batch_invariant),
                              progress=bar)
        bar.update(1)
    ds = sweep_dataset(out, schedule, batch, config, batched=batched)
    ds.attrs["batch_invariant"] = "true" if batch_invariant else "false"
    if thermal:
        params = batch if batched else take_members(batch, 0)
        ds = thermal_dataset(ds, params, params.thermal)
    return ds
