"""Jumps and bi-stable intervals of a run-up / run-down sweep (the paper's Figs. 4, 9-19).

Post-processing (NumPy and xarray): it reads a sweep result with dims
``(..., direction, speed)`` and returns, per grid point and resonance region, the jump
speeds, the jump amplitudes and the bi-stable interval. See :func:`find_jumps` for the
algorithm and :func:`jump_table` for a plain-text summary. Naming the regions after
what drives them (:mod:`.regions`) takes the Campbell diagram of each parameter set
(:mod:`.campbell`, JAX), once per distinct set.
"""

from __future__ import annotations

import json
import math
import warnings
from typing import NamedTuple

import numpy as np
import xarray as xr

from .regions import REGION_VARIABLES, REGIONS, name_regions

__all__ = ["find_jumps", "jump_table"]

#: Output variables, in table order: ``{name: (kind, long_name)}``; kind "speed" takes
#: the speed coordinate's units, "value" the analysed variable's.
_OUTPUTS: dict[str, tuple[str, str]] = {
    "omega_down": ("speed", "run-down jump speed"),
    "omega_up": ("speed", "run-up jump speed"),
    "bistable_width": ("speed", "width omega_up - omega_down of the bi-stable interval [omega_down, omega_up]"),
    "differ_lo": ("speed", "lowest speed at which run-up and run-down differ in the region"),
    "differ_hi": ("speed", "highest speed at which run-up and run-down differ in the region"),
    "jump_up": ("value", "run-up jump amplitude (size of the drop)"),
    "jump_down": ("value", "run-down jump amplitude (size of the rise)"),
}


_SPEED_NOTES = {
    "omega_up": {"midpoint": " (midpoint of the drop)", "last": " (last speed on the upper branch)"},
    "omega_down": {"midpoint": " (midpoint of the rise)", "last": " (last speed on the lower branch)"},
}


class _Region(NamedTuple):
    lo: int  # first index (speed ascending) at which the branches differ
    hi: int  # last such index


def _region_label(i: int) -> str:
    """"A", "B", ..., "Z", "AA", "AB", ... (spreadsheet column names)."""
    s = ""
    i += 1
    while i:
        i, r = divmod(i - 1, 26)
        s = chr(ord("A") + r) + s
    return s


def _runs(mask: np.ndarray) -> list[_Region]:
    """Maximal runs of True in a 1-D boolean mask."""
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(m))
    return [_Region(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def _steps(v: np.ndarray, jump_rtol: float, thr_abs: float) -> np.ndarray:
    """``v[k] - v[k+1]`` where that step is abrupt (larger than ``jump_rtol`` times the
    local level ``max(|v[k]|, |v[k+1]|)`` and than ``thr_abs``), else 0. Positive: the
    value falls with rising speed (a run-up drop, or a run-down rise)."""
    step = v[:-1] - v[1:]
    level = np.maximum(np.abs(v[:-1]), np.abs(v[1:]))
    abrupt = (step > jump_rtol * level) & (step > thr_abs)
    return np.where(abrupt, step, 0.0)


def _composite(falls: np.ndarray, order: range, lo: int, hi: int) -> tuple[int, int] | None:
    """The run of consecutive abrupt falls ``falls[k_lo..k_hi]`` (steps k, between
    speeds k and k+1) nearest the region end: the first abrupt step met along
    ``order``, grown both ways while neighbouring steps are abrupt too, within
    steps ``lo..hi``. ``None`` where no step along ``order`` is abrupt."""
    for k in order:
        if falls[k] > 0:
            k_lo = k_hi = k
            while k_lo - 1 >= lo and falls[k_lo - 1] > 0:
                k_lo -= 1
            while k_hi + 1 <= hi and falls[k_hi + 1] > 0:
                k_hi += 1
            return k_lo, k_hi
    return None


def _point(
    s: np.ndarray,
    up: np.ndarray,
    down: np.ndarray,
    *,
    rtol: float,
    thr_abs: float,
    jump_rtol: float,
    min_speeds: int,
    min_gap: int,
    require_jump: bool,
    jump_speed: str,
) -> list[dict[str, float]]:
    """All regions of one grid point (1-D curves on ascending speeds ``s``), in order
    of speed, each a dict of the ``_OUTPUTS`` values."""
    ok = np.isfinite(up) & np.isfinite(down)
    s, up, down = s[ok], up[ok], down[ok]
    n = s.size
    if n < 2:
        return []
    gap = np.abs(up - down)
    differ = (gap > rtol * np.maximum(np.abs(up), np.abs(down))) & (gap > thr_abs)
    regions: list[_Region] = []
    for r in _runs(differ):
        if regions and r.lo - regions[-1].hi - 1 < min_gap:
            regions[-1] = _Region(regions[-1].lo, r.hi)
        else:
            regions.append(r)
    regions = [r for r in regions if r.hi - r.lo + 1 >= min_speeds]

    drops_up = _steps(up, jump_rtol, thr_abs)  # run-up falls as the speed rises
    rises_down = _steps(down, jump_rtol, thr_abs)  # run-down rises as the speed falls
    found = []
    for j, r in enumerate(regions):
        prev_hi = regions[j - 1].hi if j > 0 else 0
        next_lo = regions[j + 1].lo if j + 1 < len(regions) else n - 1
        row = dict.fromkeys(_OUTPUTS, math.nan)
        row["differ_lo"], row["differ_hi"] = float(s[r.lo]), float(s[r.hi])
        # Run-up: the abrupt drop nearest the region's upper end, searched from the
        # step leaving the region back into it.
        steps = range(min(r.hi, n - 2), r.lo - 1, -1)
        c = _composite(drops_up, steps, r.lo, next_lo - 1)
        if c is not None:
            k_lo, k_hi = c
            row["omega_up"] = float(s[k_lo] if jump_speed == "last" else 0.5 * (s[k_lo] + s[k_hi + 1]))
            row["jump_up"] = float(up[k_lo] - up[k_hi + 1])
        # Run-down (travels towards lower speeds): the abrupt rise nearest the region's
        # lower end, searched from the step leaving the region back into it.
        steps = range(max(r.lo - 1, 0), r.hi)
        c = _composite(rises_down, steps, prev_hi, r.hi - 1)
        if c is not None:
            k_lo, k_hi = c
            row["omega_down"] = float(s[k_hi + 1] if jump_speed == "last" else 0.5 * (s[k_lo] + s[k_hi + 1]))
            row["jump_down"] = float(down[k_lo] - down[k_hi + 1])
        if require_jump and math.isnan(row["omega_up"]) and math.isnan(row["omega_down"]):
            continue
        row["bistable_width"] = row["omega_up"] - row["omega_down"]
        found.append(row)
    return found


class _Curves(NamedTuple):
    """The two branches of the analysed variable, speeds ascending, grid dims first."""

    speeds: np.ndarray  # (speed,)
    speed_units: str
    grid_dims: tuple[str, ...]
    up: np.ndarray  # grid + (speed,)
    down: np.ndarray


def _input_curve(ds, var: str) -> tuple[xr.DataArray, str, dict]:
    """``(DataArray, its name, attrs to carry)`` of ``find_jumps``'s input, validated."""
    if isinstance(ds, xr.DataArray):
        da, attrs = ds, dict(ds.attrs)
        name = ds.name if ds.name is not None else var
    elif isinstance(ds, xr.Dataset):
        if var not in ds.data_vars:
            raise ValueError(f"find_jumps: no variable {var!r} in the dataset; it has {sorted(ds.data_vars)}.")
        da, attrs, name = ds[var], dict(ds.attrs), var
    else:
        raise TypeError(f"find_jumps: expected an xarray Dataset or DataArray, got {type(ds).__name__}.")
    for dim in ("direction", "speed"):
        if dim not in da.dims:
            raise ValueError(f"find_jumps: {name!r} has dims {da.dims}; it needs 'direction' and 'speed'.")
    if "direction" not in da.coords or not {"up", "down"} <= set(np.asarray(da["direction"]).tolist()):
        raise ValueError("find_jumps: the 'direction' dim needs coords 'up' and 'down'.")
    return da, name, attrs


def _check_options(options: dict, max_regions: int, regions) -> None:
    o = options
    if o["rtol"] < 0 or o["atol_frac"] < 0 or o["jump_rtol"] < 0 or (o["atol"] is not None and o["atol"] < 0):
        raise ValueError("find_jumps: rtol, atol, atol_frac and jump_rtol must be >= 0.")
    if o["jump_speed"] not in ("midpoint", "last"):
        raise ValueError(f"find_jumps: jump_speed must be 'midpoint' or 'last', got {o['jump_speed']!r}.")
    if o["min_speeds"] < 1 or o["min_gap"] < 1 or max_regions < 1:
        raise ValueError("find_jumps: min_speeds, min_gap and max_regions must be >= 1.")
    if regions not in ("auto", "physical", "order"):
        raise ValueError(f"find_jumps: regions must be 'auto', 'physical' or 'order', got {regions!r}.")


def _resolve_regions(regions: str, ds, max_regions: int) -> str:
    """"physical" or "order" (see ``find_jumps``'s step 7)."""
    recorded = isinstance(ds, xr.Dataset) and "parameters" in ds.attrs
    if regions == "auto":
        regions = "physical" if recorded else "order"
    if regions == "physical":
        if not recorded:
            raise ValueError(
                "find_jumps: regions='physical' needs the parameters a result records (the "
                "Dataset of sweep or run_study, not a bare DataArray); pass regions='order'."
            )
        if max_regions != 2:
            raise ValueError(f"find_jumps: max_regions={max_regions} applies to regions='order'; "
                             "the physical regions are A and B.")
    return regions


def _curves(da: xr.DataArray) -> _Curves:
    if "speed" in da.coords:
        da = da.sortby("speed")
        speeds = np.asarray(da["speed"], dtype=np.float64)
        speed_units = da["speed"].attrs.get("units", "rad/s")
    else:
        speeds = np.arange(da.sizes["speed"], dtype=np.float64)
        speed_units = "1"  # speed indices
    grid_dims = tuple(d for d in da.dims if d not in ("direction", "speed"))
    up = np.asarray(da.sel(direction="up").transpose(*grid_dims, "speed"), dtype=np.float64)
    down = np.asarray(da.sel(direction="down").transpose(*grid_dims, "speed"), dtype=np.float64)
    return _Curves(speeds, speed_units, grid_dims, up, down)


def _threshold(curves: _Curves, atol: float | None, atol_frac: float) -> float:
    """The absolute threshold of step 2: ``atol``, or ``atol_frac`` times the largest
    ``|value|`` of the whole input."""
    if atol is not None:
        return float(atol)
    finite = np.abs(np.concatenate([curves.up.ravel(), curves.down.ravel()]))
    finite = finite[np.isfinite(finite)]
    return atol_frac * float(finite.max()) if finite.size else 0.0


def _by_order(found: dict, n_regions: np.ndarray, max_regions: int, name: str) -> dict[str, np.ndarray]:
    """Step 7, ``regions="order"``: the first ``max_regions`` loops in order of speed."""
    out = {k: np.full(n_regions.shape + (max_regions,), np.nan) for k in _OUTPUTS}
    for idx, rows in found.items():
        for j, row in enumerate(rows[:max_regions]):
            for k, v in row.items():
                out[k][idx + (j,)] = v
    n_over = int(np.sum(n_regions > max_regions))
    if n_over:
        warnings.warn(
            f"find_jumps: {n_over} grid point(s) of {name!r} have more than max_regions="
            f"{max_regions} regions (up to {int(n_regions.max())}); those at the highest "
            "speeds were dropped.",
            UserWarning,
            stacklevel=3,
        )
    return out


_REGION_NAMES = {
    "order": "resonance region, in order of speed",
    "physical": "resonance region: A driven by the HP unbalance (1xHP), B by the LP unbalance (1xLP), "
                "through the contact mode",
}


def _jumps_dataset(out: dict, n_regions, extra: dict, da, curves: _Curves, name: str, jump_speed: str,
                   regions: str) -> xr.Dataset:
    dims = curves.grid_dims + ("region",)
    value_units = da.attrs.get("units")
    res = xr.Dataset()
    for k, (kind, long_name) in _OUTPUTS.items():
        res[k] = (dims, out[k])
        a = {"long_name": f"{long_name} of {name}" if kind == "value" else long_name}
        if k in _SPEED_NOTES:
            a["long_name"] += _SPEED_NOTES[k][jump_speed]
        units = curves.speed_units if kind == "speed" else value_units
        if units is not None:
            a["units"] = units
        res[k].attrs.update(a)
    res["n_regions"] = (curves.grid_dims, n_regions)
    res["n_regions"].attrs.update(units="1", long_name="number of regions found (before naming or max_regions)")
    for k, values in extra.items():
        res[k] = (dims if values.ndim == len(dims) else curves.grid_dims, values)
        res[k].attrs.update(units=REGION_VARIABLES[k][0], long_name=REGION_VARIABLES[k][1])
    labels = list(REGIONS) if regions == "physical" else [_region_label(i) for i in range(out["omega_up"].shape[-1])]
    res = res.assign_coords(region=("region", labels))
    res["region"].attrs.update(long_name=_REGION_NAMES[regions])  # a string coordinate: no units (CF)
    keep = {c: da.coords[c] for c in da.coords if set(da.coords[c].dims) <= set(curves.grid_dims)}
    return res.assign_coords(keep)


def find_jumps(
    ds: xr.Dataset | xr.DataArray,
    var: str = "dynamic_load",
    *,
    rtol: float = 0.3,
    atol: float | None = None,
    atol_frac: float = 0.1,
    jump_rtol: float = 0.25,
    min_speeds: int = 1,
    min_gap: int = 2,
    max_regions: int = 2,
    require_jump: bool = True,
    jump_speed: str = "midpoint",
    regions: str = "auto",
) -> xr.Dataset:
    """Jump speeds, jump amplitudes and bi-stable intervals of a run-up / run-down sweep.

    The paper's measures of its hysteresis loops (Figs. 4, 9-19; docs/model.md section 8):
    in each resonance region the run-up jumps down at ``omega_up`` and the run-down
    jumps up at ``omega_down < omega_up``; between them both branches exist.

    **Algorithm**, per grid point (every index of the dims of ``ds[var]`` other than
    ``direction`` and ``speed``), on the speeds in ascending order:

    1. Speeds where either branch is NaN (a failed member, a diverged speed) are
       dropped; the remaining speeds are treated as neighbours. A grid point with
       fewer than two valid speeds has no regions.
    2. The branches *differ* at a speed where ``|up - down| > rtol * max(|up|, |down|)``
       **and** ``|up - down| > atol``. ``atol`` (units of ``var``) defaults to
       ``atol_frac`` times the largest ``|value|`` of the whole input (all grid points,
       both branches), so that noise on a low baseline (the roller-passing scatter
       above ~950 rad/s) does not count, and every grid point of a study is judged by
       the same threshold (a grid point with no resonance would otherwise be judged by
       its own noise). Pass ``atol`` where grid points differ in level by much more
       than ``1/atol_frac``, or for a single curve without a resonance peak.
    3. Maximal runs of differing speeds are candidate regions; runs separated by fewer
       than ``min_gap`` agreeing speeds are merged (a stray agreeing speed inside a
       loop), then regions with fewer than ``min_speeds`` speeds are dropped.
       ``differ_lo`` / ``differ_hi`` are a region's first / last differing speed.
    4. A step between neighbouring speeds is *abrupt* where its size exceeds
       ``jump_rtol`` times the local level ``max(|v_k|, |v_k+1|)`` and also ``atol``.
       The run-up jump is the abrupt **drop** (with rising speed) nearest the region's
       upper end: the steps are searched from the one leaving the region (last
       differing speed to the next) back into the region; the first abrupt drop found
       is grown both ways while neighbouring steps are abrupt drops too (a jump
       smeared over two steps), within the region and the gap up to the next region.
       ``jump_up`` is the total drop (positive, units of ``var``): the run-up's value
       at the speed where the drop starts (the last speed on the upper branch) less
       its value where the drop ends.
       The run-down jump is found likewise at the region's lower end: the abrupt
       **rise** (with falling speed, the run-down's direction of travel) nearest the
       first differing speed; ``jump_down`` is the total rise (positive).
    5. Jump speeds. With ``jump_speed="midpoint"`` (default), ``omega_up`` and
       ``omega_down`` are the midpoints of the speed interval the jump spans (the
       jump happened somewhere in it: the estimate is good to half a step, and does
       not lean towards either sweep direction). With ``jump_speed="last"``, each is
       the last speed, in its sweep's direction of travel, before the jump: for the
       run-up the last speed on the upper branch, for the run-down the last speed on
       the lower branch; the bi-stable interval so defined lies inside the sampled
       speeds where the branches differ, and a loop that only one grid speed resolves
       has zero width. For a clean one-step jump on a grid of step h, "midpoint" gives
       ``omega_down = differ_lo - h/2``, ``omega_up = differ_hi + h/2``, "last"
       gives ``omega_down = differ_lo``, ``omega_up = differ_hi``.
       ``bistable_width = omega_up - omega_down`` (NaN where either jump is missing;
       it would be negative only for curves that are not hysteresis loops).
    6. With ``require_jump`` (default), a region with neither a run-up drop nor a
       run-down rise is discarded: branches that differ without jumping (a speed on a
       steep flank that one branch has not yet settled at, or noise) are no loop.
       A region with one jump is kept, the other jump NaN (e.g. a loop cut by the end
       of the speed grid).
    7. Regions are named. ``regions="physical"``: "A" is the loop the HP unbalance
       drives through the contact mode, "B" the loop the LP unbalance drives (the
       paper's regions), each loop named after the contact mode's critical speed it
       lies nearer to (its centre ``sqrt(differ_lo differ_hi)`` below or above
       ``sqrt(omega_A* omega_B*)``, the critical speeds of the 1xHP and 1xLP lines;
       see :mod:`dualrotor_jax._analysis.regions`). A region with no loop is NaN,
       whatever the other region holds; where two loops fall on one side, the one with
       the larger total jump is kept, with a ``UserWarning``. The parameters come
       from the result's ``parameters`` attr and its grid coordinates.
       ``regions="order"``: "A", "B", ... in order of speed at each grid point, the
       first ``max_regions``; where a grid point has more regions, those at the
       highest speeds are dropped with a ``UserWarning`` (``n_regions`` still counts
       them); where it has fewer, the rest are NaN. These labels are ordinal: where a
       parameter removes the lower loop, the remaining loop is labelled "A".
       ``regions="auto"`` (default): "physical" for a Dataset that records its
       parameters (a result of ``sweep`` or ``run_study``), else "order".

    Jump speeds are read off the speed grid: they are known to about one speed step.

    Parameters
    ----------
    ds : xarray.Dataset or xarray.DataArray
        A sweep result (:func:`dualrotor_jax.sweep`) with dims ``direction`` (coords
        ``"up"``, ``"down"``) and ``speed`` (rad/s; sorted here if it is not
        ascending), and any leading grid dims. A DataArray is analysed as given and
        ``var`` is ignored.
    var : str
        The variable of ``ds`` to analyse (default ``"dynamic_load"``, N).
    rtol : float
        Relative difference of the branches that marks a region (default 0.3).
    atol : float or None
        Absolute difference of the branches (units of ``var``) that marks a region, and
        the least size of a jump step. Default None: ``atol_frac`` times the largest
        ``|value|`` of the input.
    atol_frac : float
        See ``atol`` (default 0.1).
    jump_rtol : float
        Least size of an abrupt step, as a fraction of the local level (default 0.25).
    min_speeds : int
        Least number of differing speeds of a region (default 1).
    min_gap : int
        Least number of agreeing speeds that separates two regions (default 2: regions
        one agreeing speed apart are merged).
    max_regions : int
        Size of the ``region`` dim with ``regions="order"`` (default 2; the physical
        regions are always A and B).
    require_jump : bool
        Discard regions with no jump at either end (default True).
    jump_speed : {"midpoint", "last"}
        How a jump speed is read off the speed grid (default "midpoint"; see step 5).
    regions : {"auto", "physical", "order"}
        How regions are named (default "auto"; see step 7).

    Returns
    -------
    xarray.Dataset
        Dims: the grid dims of ``ds[var]`` (their coords kept) and ``region``
        (coords ``"A"``, ``"B"``, ...). Variables ``omega_up``, ``omega_down``,
        ``bistable_width``, ``differ_lo``, ``differ_hi`` (units of ``speed``,
        rad/s), ``jump_up``, ``jump_down`` (units of ``var``; no ``units`` attr where
        ``var`` has none), NaN where a region or its jump is absent, and ``n_regions``
        (regions found at each grid point, before ``max_regions``). The thresholds
        used are in the ``jump_detection`` attr (JSON). With physical names also
        ``critical_speed`` (grid, region; rad/s: the contact mode's 1xHP critical speed
        for A, 1xLP for B), ``region_boundary`` (rad/s) and ``contact_stiffness``
        (N/m, the bearing stiffness of those critical speeds).
    """
    options = dict(rtol=rtol, atol=atol, atol_frac=atol_frac, jump_rtol=jump_rtol, min_speeds=min_speeds,
                   min_gap=min_gap, require_jump=require_jump, jump_speed=jump_speed)
    da, name, attrs = _input_curve(ds, var)
    _check_options(options, max_regions, regions)
    regions = _resolve_regions(regions, ds, max_regions)
    curves = _curves(da)
    grid_shape = curves.up.shape[:-1]
    thr_abs = _threshold(curves, atol, atol_frac)
    point_options = {k: v for k, v in options.items() if k not in ("atol", "atol_frac")}
    found = {
        idx: _point(curves.speeds, curves.up[idx], curves.down[idx], thr_abs=thr_abs, **point_options)
        for idx in np.ndindex(*grid_shape)
    }
    n_regions = np.array([len(found[idx]) for idx in np.ndindex(*grid_shape)], dtype=np.int64).reshape(grid_shape)
    if regions == "order":
        out, extra = _by_order(found, n_regions, max_regions, name), {}
    else:
        out, extra = name_regions(found, list(_OUTPUTS), ds, curves.grid_dims, grid_shape, curves.speeds, name)
    res = _jumps_dataset(out, n_regions, extra, da, curves, name, jump_speed, regions)
    attrs["jump_detection"] = json.dumps(
        {"var": str(name), "max_regions": max_regions, **options, "atol_used": thr_abs, "regions": regions}
    )
    res.attrs.update(attrs)
    return res


def _fmt(v, width: int, spec: str) -> str:
    if isinstance(v, (float, np.floating)):
        text = "-" if np.isnan(v) else format(float(v), spec)
    else:
        text = str(v)
    return text.rjust(width)


def jump_table(jumps: xr.Dataset, *, skip_empty: bool = False) -> str:
    """A plain-text table of :func:`find_jumps`'s result: a header, then one line per
    grid point and region, with the grid coordinates (dimension coords, and 1-D coords
    along a grid dim such as a parameter varied over ``member``), the jump speeds, the
    bi-stable interval and the jump amplitudes; ``-`` where a value is NaN. With
    ``skip_empty``, regions with no jump at all are left out."""
    grid_dims = [d for d in jumps["omega_up"].dims if d != "region"]
    label_coords = [
        c
        for c in jumps.coords
        if c != "region" and jumps.coords[c].ndim == 1 and jumps.coords[c].dims[0] in grid_dims
    ]
    for d in grid_dims:  # a dim without coords is labelled by its index
        if d not in label_coords:
            label_coords.insert(0, d)

    def head(name: str) -> str:
        u = jumps[name].attrs.get("units") if name in jumps.variables else None
        return f"{name} [{u}]" if u and u not in ("-", "1") else name

    cols = [(c, head(c), ".6g") for c in label_coords] + [("region", "region", "")]
    cols += [(k, head(k), ".1f" if kind == "speed" else ".4g") for k, (kind, _) in _OUTPUTS.items()]
    rows = []
    shape = tuple(jumps.sizes[d] for d in grid_dims)
    for idx in np.ndindex(*shape):
        point = jumps.isel(dict(zip(grid_dims, idx)))
        labels = []
        for c in label_coords:
            labels.append(point[c].item() if c in point.coords else idx[grid_dims.index(c)])
        for r in range(jumps.sizes["region"]):
            vals = [point[k].values[r].item() for k in _OUTPUTS]
            if skip_empty and np.isnan(vals[1]) and np.isnan(vals[0]):
                continue
            rows.append(labels + [str(jumps["region"].values[r])] + vals)
    widths = [max([len(h)] + [len(_fmt(row[i], 0, spec)) for row in rows]) for i, (_, h, spec) in enumerate(cols)]
    lines = ["  ".join(h.rjust(w) for (_, h, _), w in zip(cols, widths))]
    for row in rows:
        lines.append("  ".join(_fmt(v, w, spec) for v, (_, _, spec), w in zip(row, cols, widths)))
    return "\n".join(lines)
