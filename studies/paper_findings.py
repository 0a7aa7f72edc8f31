"""The paper's ten findings (docs/model.md section 8), measured on the paper study with
jump speeds refined to 1 rad/s over replicated continuations, judged with their
spread, and the findings page ``docs/findings.md`` (generated: never edit it by hand).

    .venv/bin/dualrotor run studies/paper.toml -o paper.h5
    .venv/bin/python studies/paper_findings.py paper.h5 [--resolution 1] [--replicas 32] [--seed 0]
        [--refined paper_refined.h5]   # reuse (or keep) the refined jumps
        [--page docs/findings.md] [--basin-samples 64] [--json findings.json]

Every jump is refined ``--replicas`` times, each continuation from the bracket's
entry state perturbed by 1e-4 clearances (``refine_jumps``): a jump speed or width
is a median with its 5-95 % interval over the replicas, widened by the fine step's
half-width. A trend "holds" ("yes") where the 5-95 % intervals of the lowest and the
highest value of the parameter are disjoint and in the paper's order, and no step
between neighbouring values goes against it with disjoint intervals; "no (within the
spread)" where the ends' intervals overlap; "no (against)" where the values go the
other way beyond their spread. The page also says, for each finding, from how many
replicas on its verdict no longer changes (the verdicts with the first 2, 4, 8, ...
replicas), and shows the basin stability of the defaults' two loops
(``basin_stability``). An unbalance "acts on its region only" where the other
region's run-up jump speed moves by less than a fifth of its own region's.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import re
import warnings

import numpy as np

import dualrotor_jax as dj

#: Where the page goes (relative to the repository).
PAGE = pathlib.Path(__file__).resolve().parents[1] / "docs" / "findings.md"
_UNCERTAINTY = {"omega_up": "omega_up_uncertainty", "omega_down": "omega_down_uncertainty",
                "bistable_width": "bistable_width_uncertainty"}


def _fmt(v, u=None, digits=0) -> str:
    if v is None or not math.isfinite(v):
        return "-"
    text = f"{v:.{digits}f}"
    return text if u is None or not math.isfinite(u) else f"{text} ± {u:.{max(digits, 1)}f}"


def _fmt_interval(lo, mid, hi, digits=1) -> str:
    """``median [lo, hi]``, or the value alone where the interval is a point."""
    if not math.isfinite(mid):
        return "-"
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo < 10 ** -digits:
        return f"{mid:.{digits}f}"
    return f"{mid:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def intervals(j, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(lo, median, hi)`` of a refined variable along the grid axis of ``j`` (one
    region): over a ``replica`` dim, its 5 % / 50 % / 95 % quantiles widened by the
    fine step's half-width; without one, the value +- its uncertainty."""
    da = j[name]
    unc = j[_UNCERTAINTY[name]] if name in _UNCERTAINTY else None
    if "replica" in da.dims:
        values = da.transpose(..., "replica").values
        with warnings.catch_warnings():  # a jump absent at a grid value: NaN in every replica
            warnings.simplefilter("ignore", RuntimeWarning)
            u = np.zeros(values.shape[:-1]) if unc is None else np.nanmedian(unc.transpose(..., "replica").values, -1)
        lo, mid, hi = np.full((3,) + values.shape[:-1], np.nan)
        some = np.any(np.isfinite(values), axis=-1)
        if np.any(some):
            lo[some], mid[some], hi[some] = np.nanquantile(values[some], (0.05, 0.5, 0.95), axis=-1)
        return lo - u, mid, hi + u
    mid = np.asarray(da.values, float)
    u = np.zeros_like(mid) if unc is None else np.nan_to_num(np.asarray(unc.values, float))
    return mid - u, mid, mid + u


def spread_trend(lo, mid, hi, sign: int) -> str:
    """"yes", "no (within the spread)", "no (against)" or "n/a" for a trend of ``sign``
    (+1 rising, -1 falling) of values with intervals ``[lo, hi]`` about ``mid``."""
    lo, mid, hi = (np.asarray(x, float) for x in (lo, mid, hi))
    ok = np.isfinite(mid)
    lo, mid, hi = lo[ok], mid[ok], hi[ok]
    if mid.size < 2:
        return "n/a"

    def beyond(a, b):  # b's interval lies wholly on the trend's side of a's
        return lo[b] > hi[a] if sign > 0 else hi[b] < lo[a]

    against = any(beyond(k + 1, k) for k in range(mid.size - 1)) or beyond(-1, 0)
    if against:
        return "no (against)"
    return "yes" if beyond(0, -1) else "no (within the spread)"


def trend(values, uncertainties, sign: int) -> str:
    """The rule for values +- uncertainties (one refinement, as the calibration scores
    it): :func:`spread_trend` with the intervals ``value +- uncertainty``, its "yes"
    told "weakly" where the end-to-end change is at most twice the ends'
    uncertainties, and every other verdict "no" (or "n/a")."""
    v = np.asarray(values, float)
    u = np.nan_to_num(np.asarray(uncertainties, float))
    verdict = spread_trend(v - u, v, v + u, sign)
    if verdict != "yes":
        return verdict if verdict == "n/a" else "no"
    ok = np.isfinite(v)
    v, u = v[ok], u[ok]
    return "weakly" if sign * (v[-1] - v[0]) <= 2 * (u[0] + u[-1]) else "yes"


def _series(refined, axis: str, region: str, name: str):
    j = refined.sel(region=region)
    lo, mid, hi = intervals(j, name)
    return lo, mid, hi, [float(x) for x in j[axis].values]


def _row(refined, axis, region, name, digits=0):
    lo, mid, hi, _ = _series(refined, axis, region, name)
    text = ", ".join(_fmt_interval(a, b, c, digits) for a, b, c in zip(lo, mid, hi))
    return text, (lo, mid, hi)


def _span(values) -> float:
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    return float(v.max() - v.min()) if v.size else math.nan


#: The bearing axes of Figs. 15-17: ``{axis: (figure, display scale, unit, sign of the
#: paper's jump-frequency trend)}``; the intervals go the other way.
BEARING_AXES = {"delta0": (15, 1e6, "µm", -1), "Kb": (16, 1e-8, "e8", +1), "Nb": (17, 1, "", +1)}


def parameter_row(refined, axis: str) -> dict:
    """The row of one bearing axis (``delta0``, ``Kb`` or ``Nb``; Figs. 15-17) from its
    refined jumps ``refined[axis]``: jump frequencies and interval widths of both regions."""
    fig, scale, unit, sign = BEARING_AXES[axis]
    r = refined[axis]
    x = ", ".join(f"{v * scale:g}" for v in r[axis].values)
    parts, verdict = [], []
    for region in ("A", "B"):
        w_text, w = _row(r, axis, region, "omega_up", 1)
        b_text, b = _row(r, axis, region, "bistable_width", 1)
        parts.append(f"{region}: ω_up {w_text}, width {b_text}")
        verdict.append(f"{region} frequency {spread_trend(*w, sign)}, interval {spread_trend(*b, -sign)}")
    what = "widens the intervals and lowers the jump frequencies; no jumps at 3 µm" if axis == "delta0" else \
        "raises the jump frequencies and narrows the intervals"
    return {"finding": f"{axis} ↑ {what} (Fig. {fig})", "engine": f"{'; '.join(parts)} rad/s for {axis} = {x} {unit}".strip(),
            "holds": "; ".join(verdict)}


def _base_text(base) -> str:
    parts = []
    for r in ("A", "B"):
        j = base.sel(region=r).expand_dims(_one=[0])
        cells = [_fmt_interval(*(float(v[0]) for v in intervals(j, n)), 1) for n in ("omega_down", "omega_up", "bistable_width")]
        jump = _fmt_interval(*(float(v[0]) for v in intervals(j, "jump_up")), 0)
        parts.append(f"{r}: ω_down {cells[0]}, ω_up {cells[1]}, width {cells[2]} rad/s, ΔF_b {jump} N")
    return "; ".join(parts)


def _two_regions(base) -> bool:
    def mid(r, n):
        return float(intervals(base.sel(region=r).expand_dims(_one=[0]), n)[1][0])

    return all(mid(r, "omega_down") < mid(r, "omega_up") for r in ("A", "B"))


def _unbalance_row(refined, axis, region, other, fig) -> dict:
    r = refined[axis]
    w_text, w = _row(r, axis, region, "omega_up", 1)
    a_text, a = _row(r, axis, region, "jump_up")
    b_text, b = _row(r, axis, region, "bistable_width", 1)
    o_text, o = _row(r, axis, other, "omega_up", 1)
    x = ", ".join(f"{v * 1e6:g}" for v in r[axis].values)
    return {"finding": f"{axis} acts on region {region} only; {axis} ↑: jump frequency ↑, amplitude ↑, interval narrower (Fig. {fig})",
            "engine": f"{region}: ω_up {w_text} rad/s, ΔF_b {a_text} N, width {b_text} rad/s; {other}'s ω_up {o_text} for {axis} = {x} µm",
            "holds": f"frequency {spread_trend(*w, +1)}, amplitude {spread_trend(*a, +1)}, narrower {spread_trend(*b, -1)}; "
                     f"{other} still: {'yes' if _span(o[1]) < 0.2 * _span(w[1]) else 'no'} "
                     f"({other} moves {_span(o[1]):.1f}, {region} {_span(w[1]):.1f} rad/s)"}


def findings(tree, refined) -> list[dict]:
    """The ten rows ``{finding, engine, holds}`` from the study ``tree`` and its refined
    jumps ``refined`` (``{axis: dataset}``, with or without a ``replica`` dim)."""
    rows = []
    e1 = json.loads(tree.attrs["parameters"])["e1"]["value"]  # the base point: the defaults
    base = refined["e1"].sel(e1=e1, method="nearest")
    ds0 = tree["e1"].to_dataset().sel(e1=e1, method="nearest")
    rows.append({"finding": "two regions; run-up jumps down at ω_up, run-down up at ω_down < ω_up",
                 "engine": _base_text(base), "holds": "yes" if _two_regions(base) else "no"})
    ordered = bool(np.all(ds0.T_r > ds0.T_i) and np.all(ds0.T_i > ds0.T_o))
    rows.append({"finding": "T_r > T_i > T_o (Fig. 10)", "engine": f"ordered at every speed and direction: {ordered}",
                 "holds": "yes" if ordered else "no"})
    qv = float(np.max(np.abs(ds0.heat_viscous.sel(direction="up") - ds0.heat_viscous.sel(direction="down"))))
    ql = float(np.max(np.abs(ds0.heat_load.sel(direction="up") - ds0.heat_load.sel(direction="down"))))
    rows.append({"finding": "only Q_l jumps; Q_v smooth (Fig. 11)", "engine": f"max |Q_v up - down| {qv:.3g} W, max |Q_l up - down| {ql:.3g} W",
                 "holds": "yes" if qv < 1e-9 * max(ql, 1.0) + 1e-12 else "no"})
    lam = tree["lam"].to_dataset()
    t_mean = np.array([float(lam.T_r.sel(lam=v).mean()) for v in lam.lam.values])
    text, wa = _row(refined["lam"], "lam", "A", "omega_up", 1)
    wb = _series(refined["lam"], "lam", "B", "omega_up")[1]
    ratio = ", ".join(_fmt(b / a, None, 3) if math.isfinite(a) and math.isfinite(b) else "-" for a, b in zip(wa[1], wb))
    rows.append({"finding": "λ ↑ raises T and lowers ω_A; ω_B/ω_A ≈ λ (Fig. 12)",
                 "engine": f"mean T_r {', '.join(f'{t:.0f}' for t in t_mean)} °C; ω_A,up {text}; ω_B/ω_A {ratio} "
                           f"for λ = {', '.join(f'{v:g}' for v in lam.lam.values)}",
                 "holds": f"T {spread_trend(t_mean, t_mean, t_mean, +1)}; ω_A {spread_trend(*wa, -1)}"})
    for axis, region, other, fig in (("e1", "B", "A", 13), ("e2", "A", "B", 14)):
        rows.append(_unbalance_row(refined, axis, region, other, fig))
    for axis in ("delta0", "Kb", "Nb"):
        rows.append(parameter_row(refined, axis))
    moved = []
    for axis in ("nu", "T_inf"):
        ds = tree[axis].to_dataset()
        moved.append(axis not in ds.dynamic_load.dims and bool(np.all(np.diff(ds.T_r.mean(["direction", "speed"]).values) > 0)))
    rows.append({"finding": "ν ↑ or T∞ ↑ raise the temperatures only (Figs. 18-19)",
                 "engine": "thermal-only axes: no integration, the dynamics and jumps unchanged; mean T_r rises with each",
                 "holds": "yes" if all(moved) else "no"})
    return rows


def replicas_needed(tree, refined) -> list[int | None]:
    """Per finding, the smallest replica count of 2, 4, 8, ... (up to all of them) from
    which its verdict is the verdict of every replica; None without a ``replica`` dim."""
    n = min(ds.sizes.get("replica", 1) for ds in refined.values())
    if n < 2:
        return [None] * len(findings(tree, refined))
    ladder = sorted({m for m in (2 ** k for k in range(1, 20)) if m < n} | {n})
    verdicts = [[r["holds"] for r in findings(tree, {a: ds.isel(replica=slice(0, m)) for a, ds in refined.items()})]
                for m in ladder]
    needed = []
    for i in range(len(verdicts[-1])):
        k = len(ladder) - 1
        while k > 0 and verdicts[k - 1][i] == verdicts[-1][i]:
            k -= 1
        needed.append(ladder[k])
    return needed


def basin_picture(config, samples: int, seed: int, base, step: float = 5.0):
    """Basin stability of the defaults across both loops: every ``step`` rad/s from 10
    rad/s below each loop's run-down jump to 10 above its run-up jump (the medians)."""
    speeds = []
    for r in ("A", "B"):
        j = base.sel(region=r).expand_dims(_one=[0])
        down, up = (float(intervals(j, n)[1][0]) for n in ("omega_down", "omega_up"))
        if math.isfinite(down) and math.isfinite(up):
            speeds.extend(np.arange(step * math.floor((down - 10) / step), up + 10 + step / 2, step))
    return dj.basin_stability(dj.default_params(), np.unique(speeds), samples=samples, seed=seed, config=config,
                              progress=True)


def _verdict_class(holds: str) -> str:
    if "against" in holds or re.search(r"\bno\b(?! \(within)", holds):
        return "against"
    if "within the spread" in holds or "n/a" in holds:
        return "within the spread"
    return "real"


def page(rows, needed, basin, settings: dict) -> str:
    """The Markdown of ``docs/findings.md``."""
    lines = ["# The paper's findings, with their spread", "",
             "Generated by `studies/paper_findings.py` (do not edit: run it again). Settings of this page:", ""]
    lines += [f"- {k}: {v}" for k, v in settings.items()]
    lines += ["", "Jump speeds and widths are medians over the replicas with their 5-95 % interval in brackets "
              "(widened by the fine step's half-width); a value alone has a point interval. "
              "A trend is real (\"yes\") where the lowest and highest values' intervals are disjoint in the "
              "paper's order and no neighbouring step goes against it beyond both intervals.", "",
              "| paper's finding | this engine | holds? | replicas the verdict needs |", "|---|---|---|---|"]
    for r, m in zip(rows, needed):
        lines.append(f"| {r['finding']} | {r['engine']} | {r['holds']} | {'-' if m is None else m} |")
    groups = {"real": [], "within the spread": [], "against": []}
    for r in rows:
        groups[_verdict_class(r["holds"])].append(r["finding"].split(" (Fig.")[0])
    lines += ["", "## Which findings are real", ""]
    lines += [f"- **{k}** ({len(v)}): {'; '.join(v) if v else 'none'}" for k, v in groups.items()]
    lines += ["", "A finding counts as real only where every trend of its row holds beyond the spread; "
              "\"within the spread\" means at least one of its trends is not resolved by the replicas.", ""]
    if basin is not None:
        lines += ["## Basin stability of the defaults' two loops", "",
                  f"{basin.sizes['sample']} start states per speed, uniform in the box about the gravity equilibrium "
                  "(each rotor's centre within ±3 clearances, its velocity within ±3 δ0 ω1), integrated through the "
                  "sweep's windows and classified onto the run-up / run-down branches (`basin_stability`). "
                  "Probability with its 95 % Wilson interval.", "",
                  "| ω1 [rad/s] | bistable | P(upper) | P(lower) | P(single) | P(neither) |", "|---|---|---|---|---|---|"]
        for s in basin.speed.values:
            at = basin.sel(speed=s)
            cells = [f"{float(at.probability.sel(basin=b)):.2f} [{float(at.probability_lo.sel(basin=b)):.2f}, "
                     f"{float(at.probability_hi.sel(basin=b)):.2f}]" for b in ("upper", "lower", "single", "neither")]
            lines.append(f"| {s:g} | {'yes' if bool(at.bistable) else 'no'} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _refine(tree, args):
    if args.refined and pathlib.Path(args.refined).exists():
        return dj.load(args.refined)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        refined_tree = dj.refine_jumps(tree, args.resolution, replicas=args.replicas, seed=args.seed, progress=True)
    if args.refined:
        dj.save(refined_tree, args.refined)
    return refined_tree


def _speed_arg(text: str):
    """A bare number is rad/s; a string carries its unit."""
    try:
        return float(text)
    except ValueError:
        return text


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("result", help="the paper study's result file (dualrotor run studies/paper.toml)")
    parser.add_argument("--resolution", default="1 rad/s", type=_speed_arg, help="fine step (rad/s, or with a unit)")
    parser.add_argument("--replicas", type=int, default=32, help="continuations per jump (default 32)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--basin-samples", type=int, default=64, help="start states per speed (0: no basin picture)")
    parser.add_argument("--page", default=str(PAGE), help="the findings page to write (default docs/findings.md)")
    parser.add_argument("--json", help="also write the rows as JSON")
    parser.add_argument("--refined", help="file of the refined jumps: read if it exists, else written")
    args = parser.parse_args(argv)
    tree = dj.load(args.result)
    refined = {n.name: n.to_dataset() for n in _refine(tree, args).children.values()}
    rows, needed = findings(tree, refined), replicas_needed(tree, refined)
    replicas = min(ds.sizes.get("replica", 1) for ds in refined.values())
    config = dj.SweepConfig.from_dict(json.loads(tree["e1"].to_dataset().attrs["solver"]))
    e1 = json.loads(tree.attrs["parameters"])["e1"]["value"]
    basin = None
    if args.basin_samples > 0:
        basin = basin_picture(config, args.basin_samples, args.seed, refined["e1"].sel(e1=e1, method="nearest"))
    speeds = tree["e1"].to_dataset().speed.values
    settings = {"study": f"`{pathlib.Path(args.result).name}` ({tree.attrs.get('study_digest', '?')}), "
                         f"{speeds[0]:g}-{speeds[-1]:g} rad/s in {speeds.size} speeds",
                "solver": f"settle {config.settle_time:g} s, record {config.record_revolutions} revolutions, "
                          f"{config.steps_per_period} steps per period",
                "jump refinement": f"{dj.angular_speed(args.resolution):g} rad/s, {replicas} replica(s), seed {args.seed}",
                "basin stability": f"{args.basin_samples} samples per speed, seed {args.seed}" if basin is not None else "not run"}
    text = page(rows, needed, basin, settings)
    pathlib.Path(args.page).write_text(text)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            json.dump([{**r, "replicas_needed": m} for r, m in zip(rows, needed)], f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
