"""Jump speeds to a fine resolution: ``refine_jumps``.

A sweep resolves a jump to its speed grid (``find_jumps``: the jump lies between two
neighbouring speeds, known to half a step). Every speed of a sweep stores the state
the branch continues from (``end_state``), so a jump can be resolved further without
running the sweep again: each branch is continued from the state stored at the last
speed before its jump, in steps of ``resolution``, across the bracket and beyond it,
with the same windows per speed as the sweep (its recorded solver settings, the step
rule over the same batch). All jumps of all grid points run as one batch in one
compiled program (:func:`~dualrotor_jax._engine.branches.continue_branches`). The
jump is then found in the fine sequence by the same rule as ``find_jumps`` (step 4:
the first abrupt fall met in the direction of travel, grown while neighbouring steps
are abrupt too), with the same thresholds.

Where the branch entering a bracket rattles (the lower branches), the state it
enters with is effectively random, and one refinement is one draw of the jump speed.
With ``replicas=N`` every bracket is continued ``N`` times: replica 0 from the stored
state itself, the others from it perturbed by a small random displacement and
velocity (:data:`~dualrotor_jax._analysis.ensemble.PERTURBATION`, seeded). All
replicas of all brackets run in the same batch; the result gives each jump speed per
replica, its median and its 5-95 % interval.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import xarray as xr

from .._engine.config import SweepConfig
from .._engine.speed_scan import SPEED_OUTPUTS
from .._engine.schedule import WINDOWS, make_schedule
from .._params.batch import stack_params, unstack_params
from .._params.errors import InputError
from .._params.limits import check_refinement
from .._params.units import angular_speed
from .._results.members import grid_params
from .ensemble import PERTURBATION, check_count, check_memory, check_seed, perturbed_starts, replica_interval, run_branches
from .jumps import _composite, _curves, _steps, find_jumps

__all__ = ["refine_jumps"]

_DYNAMIC = tuple(k for k in SPEED_OUTPUTS if k not in ("status", "num_steps", "end_state"))

#: Refined variables added to the ``find_jumps`` result: ``{name: long_name}``.
_UNCERTAINTY = {
    "omega_up_uncertainty": "half-width of the interval the run-up jump lies in (refined)",
    "omega_down_uncertainty": "half-width of the interval the run-down jump lies in (refined)",
    "bistable_width_uncertainty": "uncertainty of bistable_width: the sum of the jump speeds' uncertainties",
}
#: The refined variables that gain a ``replica`` dim with ``replicas > 1``.
REPLICATED = ("omega_up", "omega_down", "bistable_width", "jump_up", "jump_down") + tuple(_UNCERTAINTY)
#: ... and those summarised by their median and 5-95 % interval.
SUMMARISED = ("omega_up", "omega_down", "bistable_width", "jump_up", "jump_down")


def _check_input(ds, var: str) -> None:
    if not isinstance(ds, xr.Dataset):
        raise TypeError(f"refine_jumps: expected the xarray Dataset of a sweep or a study, got {type(ds).__name__}.")
    missing = [k for k in ("parameters", "solver") if k not in ds.attrs]
    if "end_state" not in ds.data_vars or missing:
        raise InputError(
            "refine_jumps: the result has no stored end states (variable 'end_state') or lacks its "
            "'parameters'/'solver' record; run the sweep or study again with this version of dualrotor-jax."
        )
    if var not in _DYNAMIC:
        raise InputError(f"refine_jumps: var={var!r} is not a dynamic variable the branches recompute; "
                         f"choose one of {', '.join(_DYNAMIC)}.")


def _resolution(resolution) -> float:
    value = angular_speed(resolution, name="resolution")
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"refine_jumps: resolution = {resolution!r}: must be a speed > 0 (rad/s).")
    return value


def _fine_speeds(start: float, end: float, resolution: float, lo: float, hi: float) -> np.ndarray:
    """From ``start`` (excluded) towards ``end`` and as far again beyond it, in equal
    steps of at most ``resolution`` that land on ``end``; kept within ``[lo, hi]``."""
    n = max(1, int(math.ceil(abs(end - start) / resolution - 1e-9)))
    h = (end - start) / n
    s = start + h * np.arange(1, 2 * n + 1)
    return s[(s >= lo - 1e-9) & (s <= hi + 1e-9)]


def _jobs(coarse: xr.Dataset, last: xr.Dataset, curves, grid_shape: tuple, resolution: float) -> list[dict]:
    """One job per jump: the grid point, region and direction, the index of the
    speed to continue from and the fine speeds in the order of travel."""
    s = curves.speeds
    lo, hi = float(s[0]), float(s[-1])
    jobs = []
    for idx in np.ndindex(*grid_shape):
        for r in range(coarse.sizes["region"]):
            for direction, name in ((0, "omega_up"), (1, "omega_down")):
                mid = float(coarse[name].values[idx + (r,)])
                start = float(last[name].values[idx + (r,)])
                if math.isnan(mid) or math.isnan(start):
                    continue
                end = 2.0 * mid - start  # the other end of the interval the jump spans
                i = int(np.argmin(np.abs(s - start)))
                jobs.append({"point": idx, "region": r, "direction": direction, "start": i,
                             "bracket": abs(end - start), "speeds": _fine_speeds(s[i], end, resolution, lo, hi)})
    return [j for j in jobs if j["speeds"].size]


def _schedules(jobs: list[dict], members: list, config: SweepConfig) -> dict:
    """Fine speeds of every job, padded to one length by repeating the last speed
    with no steps (its outputs are not read), with the windows of the sweep's step
    rule for the job's own member (``members``: one parameter set per job)."""
    n = max(j["speeds"].size for j in jobs)
    speeds = np.stack([np.concatenate([j["speeds"], np.full(n - j["speeds"].size, j["speeds"][-1])]) for j in jobs])
    # the sweep's own rule and checks, member by member (each job its own speeds)
    each = [make_schedule(m, s, config) for m, s in zip(members, speeds)]
    out = {"speeds": speeds, **{k: np.stack([e[k][:, 0] for e in each]) for k in WINDOWS}}
    padded = np.arange(n)[None, :] >= np.array([j["speeds"].size for j in jobs])[:, None]
    for k in ("n_settle", "n_record"):
        out[k] = np.where(padded, 0, out[k])
    return out


def _check_windows(ds: xr.Dataset, batch, var: str, grid_dims: tuple, config: SweepConfig,
                   speeds: np.ndarray) -> None:
    """The step rule reproduces the result's own steps, point by point (else the fine
    windows would not be the sweep's)."""
    rule = make_schedule(batch, speeds, config)  # (speeds, points)
    order = np.argsort(np.asarray(ds["speed"]))
    template = ds[var].isel(direction=0, drop=True)

    def recorded(name):  # (points, speeds), the grid's points in the order of ``batch``
        da = xr.broadcast(ds[name], template)[0].transpose(*grid_dims, "speed")
        return np.asarray(da).reshape(-1, da.sizes["speed"])[:, order]

    if not all(np.allclose(rule[k].T, recorded(k), rtol=1e-12) for k in ("dt_settle", "dt_record")):
        warnings.warn("refine_jumps: the recorded steps differ from the step rule at this result's points; "
                      "the fine windows follow the rule.", UserWarning, stacklevel=3)


def _locate(job: dict, values: np.ndarray, start_value: float, jump_rtol: float, thr_abs: float, jump_speed: str):
    """``(omega, jump, uncertainty)`` of one job's fine sequence, or None where it has
    no abrupt step. Speeds and values are put in ascending order first."""
    speeds = np.concatenate([[job["s0"]], job["speeds"]])
    values = np.concatenate([[start_value], values[: job["speeds"].size]])
    if job["direction"] == 1:  # the run-down travels towards lower speeds
        speeds, values = speeds[::-1], values[::-1]
    falls = _steps(values, jump_rtol, thr_abs)
    n = values.size - 1
    order = range(0, n) if job["direction"] == 0 else range(n - 1, -1, -1)
    found = _composite(falls, order, 0, n - 1)
    if found is None:
        return None
    k_lo, k_hi = found
    a, b = float(speeds[k_lo]), float(speeds[k_hi + 1])
    if jump_speed == "midpoint":
        omega = 0.5 * (a + b)
    else:  # the last speed before the jump in the direction of travel
        omega = a if job["direction"] == 0 else b
    return omega, float(values[k_lo] - values[k_hi + 1]), 0.5 * (b - a)


def refine_jumps(ds: xr.Dataset | xr.DataTree, resolution="1 rad/s", *, replicas: int = 1, seed: int = 0,
                 var: str = "dynamic_load", config: SweepConfig | None = None, progress: bool = False,
                 **jump_options) -> xr.Dataset | xr.DataTree:
    """The jumps of :func:`find_jumps`, with their speeds resolved to ``resolution``.

    For every jump ``find_jumps`` finds (each grid point, region and direction), the
    branch is continued from the state the sweep stored at the last speed before the
    jump (``end_state``), in equal steps of at most ``resolution`` across the
    interval the jump spans and as far again beyond it, with the sweep's windows per
    speed (settle window, then the record window of Eq. 3). The jump is located in
    the fine sequence by ``find_jumps``'s rule (step 4) with its thresholds, and its
    speed read off as ``find_jumps`` would (``jump_speed``). All jumps run as one
    batch in one compiled program.

    Parameters
    ----------
    ds : xarray.Dataset or xarray.DataTree
        A result of :func:`sweep` or :func:`run_study` (a DataTree: every group, all
        groups' jumps in one batch, each member's windows by its own step rule).
    resolution : float or str
        The fine speed step (rad/s, or a string with units: ``"1 rad/s"``, ``"10 rpm"``).
    replicas : int
        Continuations per jump (default 1: from the stored state alone). Replica 0
        starts from the stored state, replica ``k > 0`` from it with x1, y1, x2, y2
        moved by uniform draws within ``+-1e-4 delta0`` and their velocities within
        ``+-1e-4 delta0 omega1`` (:data:`~dualrotor_jax._analysis.ensemble.PERTURBATION`).
    seed : int
        Seed of the draws (``numpy.random.default_rng((seed, member, region,
        direction))``: a jump's replicas do not depend on the other jumps refined).
    var : str
        The dynamic variable whose jumps are refined (default ``"dynamic_load"``, N).
    config : SweepConfig, optional
        Windows of the fine speeds; default: the solver settings the result records.
    progress : bool
        Progress on stderr (:mod:`dualrotor_jax._progress`): the compile, then the
        fine speeds of the continuations with an ETA; a bar on a terminal and in
        Jupyter, else lines at least every 30 s (default off).
    **jump_options
        Passed to :func:`find_jumps` (``rtol``, ``atol``, ``jump_speed``, ``regions``, ...).

    Returns
    -------
    xarray.Dataset or xarray.DataTree
        ``find_jumps``'s result with ``omega_up``, ``omega_down``, ``bistable_width``,
        ``jump_up`` and ``jump_down`` refined, and ``omega_up_uncertainty``,
        ``omega_down_uncertainty``, ``bistable_width_uncertainty`` (rad/s): half the
        fine interval a jump lies in (half the coarse one where the fine sequence
        showed no abrupt step, which keeps the coarse values; a ``UserWarning`` says
        how many). ``differ_lo`` / ``differ_hi`` stay on the coarse grid. The
        attr ``jump_refinement`` (JSON) records the resolution and the counts (and
        the replicas, seed and perturbation). With ``replicas > 1`` these variables
        have a ``replica`` dim, and ``<name>_q05``, ``<name>_median``, ``<name>_q95``
        (the 5-95 % interval over the replicas) come with each of the five refined
        ones; ``omega_up_deterministic`` / ``omega_down_deterministic`` say where
        every replica's jump lies within one fine step of every other's.
    """
    resolution = _resolution(resolution)
    replicas = check_count("replicas", replicas, where="refine_jumps")
    seed = check_seed(seed, where="refine_jumps")
    if isinstance(ds, xr.DataTree):
        nodes = {n.name: n.to_dataset() for n in ds.children.values()}
    else:
        nodes = {"": ds}
    for node in nodes.values():
        _check_input(node, var)
    plans = {name: _plan(node, resolution, var, config, jump_options) for name, node in nodes.items()}
    jobs = [(name, job) for name, plan in plans.items() for job in plan["jobs"]]
    if jobs:
        check_memory(len(jobs) * replicas, max(j["speeds"].size for _, j in jobs), where="refine_jumps")
    outs = _run_jobs(jobs, plans, var, replicas, seed, progress) if jobs else []
    ensemble = {"replicas": replicas, "seed": seed, "perturbation_of_delta0": PERTURBATION}
    results, unresolved = {}, 0
    for name in nodes:
        done = [(j, o) for (n, j), o in zip(jobs, outs) if n == name]
        applied = [_apply(plans[name], [(j, o[r]) for j, o in done], resolution, var, ensemble) for r in range(replicas)]
        unresolved += sum(u for _, u in applied)
        results[name] = applied[0][0] if replicas == 1 else _replicated([a for a, _ in applied], resolution)
        record = json.loads(results[name].attrs["jump_refinement"])
        record["unresolved"] = sum(u for _, u in applied)  # over every replica
        results[name].attrs["jump_refinement"] = json.dumps(record)
    if unresolved:
        warnings.warn(f"refine_jumps: {unresolved} of {len(jobs) * replicas} jump continuation(s) showed no abrupt "
                      "step at the fine resolution (or failed); their coarse values are kept.", UserWarning, stacklevel=2)
    for name, node in nodes.items():
        plan = plans[name]
        _check_windows(node, stack_params(plan["members"]), var, plan["curves"].grid_dims, plan["config"],
                       plan["curves"].speeds)
    if not isinstance(ds, xr.DataTree):
        return results[""]
    tree = xr.DataTree.from_dict({f"/{name}": r for name, r in results.items()})
    tree.attrs.update(ds.attrs)
    return tree


def _replicated(per: list[xr.Dataset], resolution: float) -> xr.Dataset:
    """One dataset of the replicas' results: the refined variables along ``replica``,
    their 5-95 % interval and median, and where each jump is deterministic."""
    res = per[0].copy()
    replica = xr.DataArray(np.arange(len(per)), dims="replica", attrs={"long_name": "replica of the jump continuation"})
    for name in REPLICATED:
        res[name] = xr.concat([p[name] for p in per], dim=replica).transpose(..., "replica")
    for name in SUMMARISED:
        da = res[name]
        for label, values in zip(("q05", "median", "q95"), replica_interval(da.values, axis=-1)):
            what = {"median": "median"}.get(label, f"{label[1:]} % quantile")
            res[f"{name}_{label}"] = da.isel(replica=0, drop=True).copy(data=values)
            res[f"{name}_{label}"].attrs = {**da.attrs, "long_name": f"{what} over the replicas of {name}"}
    for name in ("omega_up", "omega_down"):
        values = res[name].values
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN: no jump
            spread = np.nanmax(values, axis=-1) - np.nanmin(values, axis=-1)
        res[f"{name}_deterministic"] = res[f"{name}_median"].copy(data=spread <= resolution * (1 + 1e-9))
        res[f"{name}_deterministic"].attrs = {
            "long_name": f"every replica's {name} within one fine step ({resolution:g} rad/s) of every other's"}
    return res


def _plan(ds: xr.Dataset, resolution: float, var: str, config, jump_options) -> dict:
    """The coarse jumps of one dataset and a job per jump (its fine speeds, start state)."""
    check_refinement(resolution, ds["speed"].values, "refine_jumps: resolution")  # before anything is allocated
    config = SweepConfig.from_dict(json.loads(ds.attrs["solver"])) if config is None else config
    jump_speed = jump_options.get("jump_speed", "midpoint")
    coarse = find_jumps(ds, var, **jump_options)
    with warnings.catch_warnings():  # the same warnings as the call above
        warnings.simplefilter("ignore")
        last = find_jumps(ds, var, **{**jump_options, "jump_speed": "last"})
        mid = coarse if jump_speed == "midpoint" else find_jumps(ds, var, **{**jump_options, "jump_speed": "midpoint"})
    curves = _curves(ds[var])
    grid_shape = curves.up.shape[:-1]
    batch = grid_params(ds, curves.grid_dims)
    jobs = _jobs(mid, last, curves, grid_shape, resolution)
    state = np.asarray(ds["end_state"].transpose(*curves.grid_dims, "direction", "speed", "state"))
    state = state[..., np.argsort(np.asarray(ds["speed"])), :]
    directions = [str(d) for d in np.asarray(ds["direction"])]
    flat = {idx: i for i, idx in enumerate(np.ndindex(*grid_shape))}
    branch = (curves.up, curves.down)
    for job in jobs:
        d = directions.index("up" if job["direction"] == 0 else "down")
        job["state"] = state[job["point"] + (d, job["start"])]
        job["member"] = flat[job["point"]]
        job["s0"] = float(curves.speeds[job["start"]])
        job["v0"] = float(branch[job["direction"]][job["point"]][job["start"]])
    return {"coarse": coarse, "jobs": jobs, "members": unstack_params(batch), "curves": curves, "config": config,
            "jump_speed": jump_speed}


def _run_jobs(jobs: list, plans: dict, var: str, replicas: int, seed: int, progress: bool) -> list[list[dict]]:
    """Every replica of every job of every dataset in one batch (replicas of a job side
    by side); per job, its replicas' outputs."""
    members = [plans[n]["members"][j["member"]] for n, j in jobs]
    config = next(iter(plans.values()))["config"]
    schedules = _schedules([j for _, j in jobs], members, config)
    starts = [perturbed_starts(j["state"], float(m.bearing.delta0), j["s0"], replicas,
                               (seed, j["member"], j["region"], j["direction"])) for (_, j), m in zip(jobs, members)]
    rows = np.repeat(np.arange(len(jobs)), replicas)
    params = stack_params([members[i] for i in rows])
    out = run_branches(params, {k: v[rows] for k, v in schedules.items()}, np.concatenate(starts), config,
                       progress=progress, desc="refine jumps")
    return [[{"status": out["status"][i * replicas + r], var: out[var][i * replicas + r]} for r in range(replicas)]
            for i in range(len(jobs))]


def _apply(plan: dict, done: list, resolution: float, var: str, ensemble: dict) -> tuple[xr.Dataset, int]:
    """The coarse result with the jumps the fine runs located, and how many showed no
    abrupt step."""
    coarse = plan["coarse"]
    res = coarse.copy(deep=True)
    for k, long_name in _UNCERTAINTY.items():
        res[k] = coarse["omega_up"].copy(data=np.full(coarse["omega_up"].shape, np.nan))
        res[k].attrs = {"units": coarse["omega_up"].attrs.get("units", "rad/s"), "long_name": long_name}
    threshold = json.loads(coarse.attrs["jump_detection"])
    unresolved = 0
    for job, out in done:
        located = None
        if not np.any(out["status"][: job["speeds"].size]):
            located = _locate(job, out[var], job["v0"], threshold["jump_rtol"], threshold["atol_used"], plan["jump_speed"])
        at = job["point"] + (job["region"],)
        names = ("omega_up", "jump_up", "omega_up_uncertainty") if job["direction"] == 0 else \
            ("omega_down", "jump_down", "omega_down_uncertainty")
        if located is None:
            unresolved += 1
            res[names[2]].values[at] = 0.5 * job["bracket"]
            continue
        for name, value in zip(names, located):
            res[name].values[at] = value
    res["bistable_width"].values[...] = res["omega_up"].values - res["omega_down"].values
    res["bistable_width_uncertainty"].values[...] = (res["omega_up_uncertainty"].values
                                                     + res["omega_down_uncertainty"].values)
    res.attrs["jump_refinement"] = json.dumps(
        {"resolution_rad_s": resolution, "var": var, "jumps": len(done), "unresolved": unresolved,
         "solver": plan["config"].to_dict(), **ensemble}
    )
    return res, unresolved
