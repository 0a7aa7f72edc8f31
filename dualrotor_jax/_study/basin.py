"""``basin_stability``: how likely each branch of a bistable interval is.

At each speed, ``samples`` start states are integrated through the sweep's own
windows at that speed (settle window, then the record window of Eq. 3, each member
by its own step rule) and classified onto the branches the run-up / run-down sweep
over the same speeds finds there (:mod:`~dualrotor_jax._analysis.basin`). The
default start states are uniform in a box about the gravity equilibrium
(:data:`DEFAULT_BOX`); every sample, speed and grid point is one branch of one batch
through :func:`~dualrotor_jax._engine.branches.continue_branches`, so each sample's
result is bitwise that of the same start run alone.
"""

from __future__ import annotations

import json

import jax
import numpy as np
import pandas as pd
import xarray as xr

from .._analysis.basin import FEATURES, MATCH_RTOL, OUTCOMES, classify_samples, outcome_probabilities
from .._analysis.ensemble import check_count, check_memory, check_seed, run_branches
from .._engine.config import SweepConfig
from .._engine.schedule import WINDOWS, check_physics, check_speeds, make_schedule
from .._engine.x64 import float64
from .._params.batch import as_batch, stack_params, take_members
from .._params.errors import InputError
from .._params.groups import Params
from .._params.limits import DEFAULT_SAMPLES
from .._physics.rotor import N_STATE, gravity_equilibrium
from .definition import StudyDefinition
from .plan import plan_study
from .sweep import sweep

__all__ = ["basin_stability", "DEFAULT_BOX", "DEFAULT_SAMPLES"]

#: Half-widths of the default sampling box about the gravity equilibrium, per
#: component of the 16-state (x1, y1, theta_x, theta_y, x2, y2, phi_x, phi_y, then
#: their velocities): displacements in clearances ``delta0`` (m; rad per clearance
#: for the tilts), velocities in ``delta0 * omega1`` (m/s at the LP speed omega1).
#: Each rotor's centre within +-3 clearances, its velocity within +-3 delta0 omega1;
#: tilts at equilibrium.
DEFAULT_BOX = np.array([3.0, 3.0, 0.0, 0.0, 3.0, 3.0, 0.0, 0.0] * 2)
#: Samples per speed and grid point when no ``initial_states`` are given.
_WHERE = "basin_stability"


def _grid(params) -> tuple[list[Params], list[str], list[np.ndarray], list[dict]]:
    """The members (a flat list), the grid dims, their coordinates and their attrs."""
    if isinstance(params, StudyDefinition):
        if params.mode != "product" or any(a.thermal_only for a in params.axes):
            raise InputError(f"{_WHERE}: a study grid must be a product of dynamic parameters "
                             f"(mode {params.mode!r}, axes {', '.join(a.name for a in params.axes)}).")
        plan = plan_study(params)  # every grid point, validated once, in axis_points order
        members = [take_members(plan.members, i) for i in plan.views[0].members]
        attrs = [{"units": a.meta.unit, "long_name": a.meta.description} for a in params.axes]
        return members, [a.name for a in params.axes], [np.asarray(a.values) for a in params.axes], attrs
    batch, batched = as_batch(params)
    members = [take_members(batch, i) for i in range(batch.batch_shape[0])]
    if not batched:
        return members, [], [], []
    return members, ["member"], [np.arange(len(members))], [{"long_name": "batch member"}]


def _box(box) -> np.ndarray:
    b = DEFAULT_BOX if box is None else np.asarray(box, dtype=np.float64)
    if b.shape != (N_STATE,) or not np.all(np.isfinite(b)) or np.any(b < 0):
        raise InputError(f"{_WHERE}: box: expected {N_STATE} finite half-widths >= 0 (clearances, then clearances "
                         f"times omega1), got shape {b.shape}.")
    return b


def _initial_states(initial_states, samples):
    """``(samples, states or None)``: the count, and the user's states ``(samples, 19)``."""
    if initial_states is None:
        return check_count("samples", DEFAULT_SAMPLES if samples is None else samples, where=_WHERE), None
    try:
        s = np.asarray(initial_states, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{_WHERE}: initial_states: expected an array of numbers (samples, 16 or 19).") from None
    if s.ndim != 2 or s.shape[1] not in (N_STATE, N_STATE + 3) or s.shape[0] < 1:
        raise InputError(f"{_WHERE}: initial_states: expected shape (samples, 16) or (samples, 19) (the state of "
                         f"Eq. 1, optionally with the three phases), got {s.shape}.")
    if not np.all(np.isfinite(s)):
        raise InputError(f"{_WHERE}: initial_states: every component must be finite (NaN or inf found).")
    if samples is not None and check_count("samples", samples, where=_WHERE) != s.shape[0]:
        raise InputError(f"{_WHERE}: samples = {samples} but initial_states holds {s.shape[0]} states.")
    return s.shape[0], np.pad(s, ((0, 0), (0, N_STATE + 3 - s.shape[1])))


@float64
def _equilibria(batch: Params) -> np.ndarray:
    """The gravity equilibrium (16-state) of every member, ``(members, 16)``."""
    n_max = int(np.max(batch.bearing.Nb))
    y0, _ = jax.jit(jax.vmap(lambda p: gravity_equilibrium(p, n_max)))(batch)
    return np.asarray(y0)


def _starts(batch: Params, speeds: np.ndarray, samples: int, seed: int, box: np.ndarray, given) -> np.ndarray:
    """Start states ``(members, speeds, samples, 19)``: the user's, or the equilibrium
    plus the box's uniform draws (the same draws at every speed and member)."""
    m = batch.batch_shape[0]
    if given is not None:
        return np.broadcast_to(given, (m, speeds.size) + given.shape).copy()
    draws = np.random.default_rng(seed).uniform(-1.0, 1.0, (samples, N_STATE)) * box
    delta0 = np.asarray(batch.bearing.delta0, np.float64)[:, None, None, None]
    scale = np.concatenate([np.ones(N_STATE // 2), np.zeros(N_STATE // 2)])  # displacements, then velocities
    per = delta0 * (scale + (1 - scale) * speeds[None, :, None, None])  # (members, speeds, 1, 16)
    y = _equilibria(batch)[:, None, None, :] + draws[None, None] * per
    return np.concatenate([y, np.zeros(y.shape[:-1] + (3,))], axis=-1)


def basin_stability(params, speeds, samples: int | None = None, seed: int = 0, initial_states=None,
                    config: SweepConfig | None = None, *, box=None, rtol: float = MATCH_RTOL,
                    threads: int | None = None, progress: bool = False) -> xr.Dataset:
    """The probability of each branch at each speed, from many start states.

    Parameters
    ----------
    params : Params, list of Params or StudyDefinition
        One set, a batch (a ``member`` dim) or a product study grid (its axes as dims).
    speeds : array-like (rad/s)
        LP speeds, strictly increasing; the reference run-up / run-down sweep visits them,
        so they must be close enough (a sweep's 10 rad/s) for it to follow each branch
        into a bistable interval: a sweep that steps over a resonance finds one branch.
    samples : int, optional
        Start states per speed and grid point (default :data:`DEFAULT_SAMPLES`, or the
        number of ``initial_states``).
    seed : int
        Seed of ``numpy.random.default_rng`` for the box's draws.
    initial_states : array ``(samples, 16)`` or ``(samples, 19)``, optional
        The start states (Eq. 1 state in SI units, optionally the phases theta_1,
        theta_2, theta_c in rad, else 0), used at every speed and grid point.
    config : SweepConfig, optional
        Step rule and windows (those of the reference sweep).
    box : array ``(16,)``, optional
        Half-widths of the sampling box (:data:`DEFAULT_BOX`'s units).
    rtol : float
        Match tolerance of the classification (:mod:`~dualrotor_jax._analysis.basin`).
    threads : int, optional
        Threads the samples are split over (default: every core). Results do not depend on it.
    progress : bool
        Progress on stderr (:mod:`dualrotor_jax._progress`) of the reference sweep,
        then of the samples (default off).

    Returns
    -------
    xarray.Dataset
        Dims (grid dims,) ``speed``, ``sample``: each sample's ``dynamic_load`` (N),
        ``amplitude_lp``, ``amplitude_hp`` (m), ``window_variation`` and ``branch``
        (outcome code, ``flag_meanings``), ``initial_state`` (``state``: its start,
        :data:`~dualrotor_jax._engine.continuation.END_STATE`); per speed ``dt_settle``, ``dt_record`` (s),
        ``steps_per_speed``, ``bistable`` and the reference branches
        ``sweep_<statistic>`` (``direction``); per outcome (dim ``basin``: upper,
        lower, single, neither) ``probability`` with its 95 % Wilson interval
        ``probability_lo``, ``probability_hi``. attrs: the seed, box, samples, rtol and
        the provenance of a sweep.
    """
    config = SweepConfig() if config is None else config
    if not isinstance(config, SweepConfig):
        raise TypeError(f"config: expected SweepConfig, got {type(config).__name__}.")
    speeds = check_speeds(speeds)
    seed = check_seed(seed, where=_WHERE)
    samples, given = _initial_states(initial_states, samples)
    box = _box(box)
    if isinstance(rtol, bool) or not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise InputError(f"{_WHERE}: rtol = {rtol!r}: expected a number in (0, 1).")
    members, dims, coords, attrs = _grid(params)
    check_memory(len(members) * speeds.size * samples, 1, where=_WHERE)
    batch = stack_params(members)
    check_physics(batch)
    schedule = make_schedule(batch, speeds, config)  # (speeds, members): also checks the windows
    reference = sweep(batch, speeds, config=config, thermal=False, threads=threads, progress=progress)
    starts = _starts(batch, speeds, samples, seed, box, given)
    m, k = np.meshgrid(np.arange(len(members)), np.arange(speeds.size), indexing="ij")
    rows_m, rows_k = np.repeat(m.ravel(), samples), np.repeat(k.ravel(), samples)
    sched = {"speeds": speeds[rows_k][:, None], **{w: np.asarray(schedule[w])[rows_k, rows_m][:, None] for w in WINDOWS}}
    out = run_branches(take_members(batch, rows_m), sched, starts.reshape(-1, N_STATE + 3), config, threads=threads,
                       progress=progress, desc="basin samples")
    shape = (len(members), speeds.size, samples)
    result = {name: out[name][:, 0].reshape(shape) for name in FEATURES + ("window_variation", "status")}
    ds = _dataset(result, reference, rtol)
    ds["initial_state"] = xr.Variable(("member", "speed", "sample", "state"), starts, {
        "long_name": "the state each sample starts from (Eq. 1 state, then the phases)"})
    ds = ds.assign_coords(state=reference["state"], state_units=reference["state_units"])
    ds.attrs.update({**{k: v for k, v in reference.attrs.items() if k != "batch_invariant"}, "basin_stability": json.dumps(
        {"seed": seed, "samples": samples, "rtol": rtol, "box": box.tolist() if given is None else None,
         "box_units": "clearances delta0 (displacements), delta0 * omega1 (velocities)",
         "initial_states": "given" if given is not None else "uniform in the box about the gravity equilibrium"})})
    return _shape_grid(ds, dims, coords, attrs)


def _dataset(result: dict, reference: xr.Dataset, rtol: float) -> xr.Dataset:
    """The per-sample and per-speed variables over ``member``, ``speed``, ``sample``."""
    ref = {d: np.stack([reference[f].sel(direction=d).values for f in FEATURES], axis=-1) for d in ("up", "down")}
    x = np.stack([result[f] for f in FEATURES], axis=-1)
    outcome, bistable = classify_samples(x, ref["up"], ref["down"], status=result["status"], rtol=rtol)
    p, lo, hi = outcome_probabilities(outcome)
    three = ("member", "speed", "sample")
    data = {name: (three, result[name], reference[name].attrs) for name in FEATURES + ("window_variation",)}
    data["status"] = (three, result["status"].astype(np.int32), reference["status"].attrs)
    data["branch"] = (three, outcome, {"long_name": "branch the sample reaches", "flag_values": list(range(len(OUTCOMES))),
                                        "flag_meanings": " ".join(OUTCOMES)})
    data["bistable"] = (("member", "speed"), bistable, {"long_name": "the run-up and run-down branches differ"})
    for name, values, what in (("probability", p, "fraction of the samples reaching each outcome"),
                               ("probability_lo", lo, "lower end of its 95 % Wilson interval"),
                               ("probability_hi", hi, "upper end of its 95 % Wilson interval")):
        data[name] = (("member", "speed", "basin"), values, {"long_name": what, "units": "1"})
    ds = xr.Dataset({k: xr.Variable(d, v, a) for k, (d, v, a) in data.items()},
                    coords={"speed": reference["speed"], "basin": ("basin", list(OUTCOMES)),
                            "sample": ("sample", np.arange(outcome.shape[-1]))})
    for name in ("dt_settle", "dt_record", "steps_per_speed"):
        ds[name] = reference[name]
    for f in FEATURES:
        ds[f"sweep_{f}"] = reference[f].transpose("member", "direction", "speed")
        ds[f"sweep_{f}"].attrs = {**reference[f].attrs, "long_name": f"{f} of the reference sweep"}
    return ds.drop_vars([c for c in ds.coords if c not in ("speed", "basin", "sample", "direction")])


def _shape_grid(ds: xr.Dataset, dims: list[str], coords: list[np.ndarray], attrs: list[dict]) -> xr.Dataset:
    """``member`` as the grid: dropped for one set, kept for a batch, unstacked into the
    axes of a study."""
    if not dims:
        return ds.isel(member=0, drop=True)
    if dims == ["member"]:
        grid = ds.assign_coords(member=coords[0])
    else:
        index = pd.MultiIndex.from_product(coords, names=dims)
        grid = ds.assign_coords(xr.Coordinates.from_pandas_multiindex(index, "member")).unstack("member")
        grid = grid.transpose(*dims, ...)
    for d, a in zip(dims, attrs):
        grid[d].attrs.update(a)
    return grid
