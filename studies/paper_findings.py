"""The paper's ten findings (docs/model.md section 8), measured on the paper study with
jump speeds refined to 1 rad/s: a Markdown table with every number and its uncertainty.

    .venv/bin/dualrotor run studies/paper.toml -o paper.h5
    .venv/bin/python studies/paper_findings.py paper.h5 [--resolution 1] [--json findings.json]
        [--refined paper_refined.h5]   # reuse (or keep) the refined jumps

A trend "holds" where it has the paper's sign between the lowest and the highest value
of the parameter by more than the two values' uncertainties together, and no step
between neighbouring values goes against it by more than theirs ("weakly" where the
end-to-end change is at most twice the uncertainty). Jump speeds are ``refine_jumps``
midpoints, +- half the fine step; widths +- the sum of their jump speeds'
uncertainties. A region absent at a grid value is "-". An unbalance "acts on its region
only" where the other region's run-up jump speed moves by less than a fifth of its own
region's over the paper's range.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import warnings

import numpy as np

import dualrotor_jax as dj


def _fmt(v, u=None, digits=0) -> str:
    if v is None or not math.isfinite(v):
        return "-"
    text = f"{v:.{digits}f}"
    return text if u is None or not math.isfinite(u) else f"{text} ± {u:.{max(digits, 1)}f}"


def trend(values, uncertainties, sign: int) -> str:
    """"yes", "weakly", "no" or "n/a" for a trend of ``sign`` (+1 rising, -1 falling)."""
    v, u = np.asarray(values, float), np.asarray(uncertainties, float)
    ok = np.isfinite(v)
    v, u = v[ok], np.where(np.isfinite(u[ok]), u[ok], 0.0)
    if v.size < 2:
        return "n/a"
    total = sign * (v[-1] - v[0])
    against = [sign * (b - a) < -(ua + ub) for a, b, ua, ub in zip(v[:-1], v[1:], u[:-1], u[1:])]
    if total <= u[0] + u[-1] or any(against):
        return "no"
    return "weakly" if total <= 2 * (u[0] + u[-1]) else "yes"


def _series(refined, axis: str, region: str, name: str):
    j = refined.sel(region=region)
    values = [float(x) for x in j[name].values]
    unc_name = {"omega_up": "omega_up_uncertainty", "omega_down": "omega_down_uncertainty",
                "bistable_width": "bistable_width_uncertainty"}.get(name)
    unc = [float(x) for x in j[unc_name].values] if unc_name else [0.0] * len(values)
    return values, unc, [float(x) for x in j[axis].values]


def _row(refined, axis, region, name, digits=0):
    v, u, x = _series(refined, axis, region, name)
    shown = u if name.startswith(("omega", "bistable")) else [None] * len(u)
    return ", ".join(_fmt(a, b, digits) for a, b in zip(v, shown)), v, u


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
        w_text, w, wu = _row(r, axis, region, "omega_up", 1)
        b_text, b, bu = _row(r, axis, region, "bistable_width", 1)
        parts.append(f"{region}: ω_up {w_text}, width {b_text}")
        verdict.append(f"{region} frequency {trend(w, wu, sign)}, interval {trend(b, bu, -sign)}")
    what = "widens the intervals and lowers the jump frequencies; no jumps at 3 µm" if axis == "delta0" else \
        "raises the jump frequencies and narrows the intervals"
    return {"finding": f"{axis} ↑ {what} (Fig. {fig})", "engine": f"{'; '.join(parts)} rad/s for {axis} = {x} {unit}".strip(),
            "holds": "; ".join(verdict)}


def findings(tree, refined) -> list[dict]:
    rows = []
    e1 = json.loads(tree.attrs["parameters"])["e1"]["value"]  # the base point: the defaults
    base = refined["e1"].sel(e1=e1, method="nearest")
    ds0 = tree["e1"].to_dataset().sel(e1=e1, method="nearest")
    text = "; ".join(
        f"{r}: ω_down {_fmt(float(base.sel(region=r).omega_down), float(base.sel(region=r).omega_down_uncertainty), 1)}, "
        f"ω_up {_fmt(float(base.sel(region=r).omega_up), float(base.sel(region=r).omega_up_uncertainty), 1)} rad/s, "
        f"ΔF_b {_fmt(float(base.sel(region=r).jump_up))} N" for r in ("A", "B"))
    two = all(float(base.sel(region=r).omega_down) < float(base.sel(region=r).omega_up) for r in ("A", "B"))
    rows.append({"finding": "two regions; run-up jumps down at ω_up, run-down up at ω_down < ω_up", "engine": text,
                 "holds": "yes" if two else "no"})
    ordered = bool(np.all(ds0.T_r > ds0.T_i) and np.all(ds0.T_i > ds0.T_o))
    rows.append({"finding": "T_r > T_i > T_o (Fig. 10)", "engine": f"ordered at every speed and direction: {ordered}",
                 "holds": "yes" if ordered else "no"})
    qv = float(np.max(np.abs(ds0.heat_viscous.sel(direction="up") - ds0.heat_viscous.sel(direction="down"))))
    ql = float(np.max(np.abs(ds0.heat_load.sel(direction="up") - ds0.heat_load.sel(direction="down"))))
    rows.append({"finding": "only Q_l jumps; Q_v smooth (Fig. 11)", "engine": f"max |Q_v up - down| {qv:.3g} W, max |Q_l up - down| {ql:.3g} W",
                 "holds": "yes" if qv < 1e-9 * max(ql, 1.0) + 1e-12 else "no"})
    lam = tree["lam"].to_dataset()
    t_mean = [float(lam.T_r.sel(lam=v).mean()) for v in lam.lam.values]
    text, wa, ua = _row(refined["lam"], "lam", "A", "omega_up", 1)
    wb = _series(refined["lam"], "lam", "B", "omega_up")[0]
    ratio = ", ".join(_fmt(b / a, None, 3) if math.isfinite(a) and math.isfinite(b) else "-" for a, b in zip(wa, wb))
    rows.append({"finding": "λ ↑ raises T and lowers ω_A; ω_B/ω_A ≈ λ (Fig. 12)",
                 "engine": f"mean T_r {', '.join(f'{t:.0f}' for t in t_mean)} °C; ω_A,up {text}; ω_B/ω_A {ratio} "
                           f"for λ = {', '.join(f'{v:g}' for v in lam.lam.values)}",
                 "holds": f"T {trend(t_mean, [0] * len(t_mean), +1)}; ω_A {trend(wa, ua, -1)}"})
    for axis, region, other, fig in (("e1", "B", "A", 13), ("e2", "A", "B", 14)):
        r = refined[axis]
        w_text, w, wu = _row(r, axis, region, "omega_up", 1)
        a_text, a, _ = _row(r, axis, region, "jump_up")
        b_text, b, bu = _row(r, axis, region, "bistable_width", 1)
        o_text, o, ou = _row(r, axis, other, "omega_up", 1)
        x = ", ".join(f"{v * 1e6:g}" for v in r[axis].values)
        rows.append({"finding": f"{axis} acts on region {region} only; {axis} ↑: jump frequency ↑, amplitude ↑, interval narrower (Fig. {fig})",
                     "engine": f"{region}: ω_up {w_text} rad/s, ΔF_b {a_text} N, width {b_text} rad/s; {other}'s ω_up {o_text} for {axis} = {x} µm",
                     "holds": f"frequency {trend(w, wu, +1)}, amplitude {trend(a, [0] * len(a), +1)}, narrower {trend(b, bu, -1)}; "
                              f"{other} still: {'yes' if _span(o) < 0.2 * _span(w) else 'no'} "
                              f"({other} moves {_span(o):.1f}, {region} {_span(w):.1f} rad/s)"})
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("result", help="the paper study's result file (dualrotor run studies/paper.toml)")
    parser.add_argument("--resolution", default="1 rad/s")
    parser.add_argument("--json", help="also write the rows as JSON")
    parser.add_argument("--refined", help="file of the refined jumps: read if it exists, else written")
    args = parser.parse_args(argv)
    tree = dj.load(args.result)
    if args.refined and pathlib.Path(args.refined).exists():
        refined_tree = dj.load(args.refined)
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            refined_tree = dj.refine_jumps(tree, args.resolution)
        if args.refined:
            dj.save(refined_tree, args.refined)
    refined = {n.name: n.to_dataset() for n in refined_tree.children.values()}
    rows = findings(tree, refined)
    print("| paper's finding | this engine (jump speeds refined to %s) | holds? |" % args.resolution)
    print("|---|---|---|")
    for r in rows:
        print(f"| {r['finding']} | {r['engine']} | {r['holds']} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
