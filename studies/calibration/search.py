"""The calibration search (docs/calibration.md): candidate sets of
the calibrated rotor parameters, screened in batches on the Nb axis.

    .venv/bin/python studies/calibration/search.py [--design oat|combo] [--batch 11]
        [-o studies/calibration/results_oat.json]

Each batch is ONE batched ``dj.sweep`` over (candidate x Nb = 12, 16, 20,
24) at 600-960 rad/s, the calibrated defaults (the baseline) always among its
candidates, so that every candidate is compared with a baseline integrated in the
same batch (same step, same companions). The jumps are refined to
1 rad/s (``dj.refine_jumps``) and each candidate is scored as ``score.py``'s screening
does: the Nb finding (``paper_findings.parameter_row``), the two loops at Nb = 24
and their positions. Candidates out of the physical bounds (``score.check_bounds``)
are listed with the bound they break and not run. The table is written (JSON and
Markdown) after every batch.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time
import warnings

import numpy as np

import dualrotor_jax as dj

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import score  # noqa: E402

NB = (12, 16, 20, 24)

#: One-at-a-time design: factors on each calibrated parameter, sized so that the loops
#: stay near their windows (the contact mode's critical speeds move by about 5 % or
#: less) and within the bounds (Jp2 <= 2 Jd2, contact damping ratio 1-5 %).
OAT = {
    "k1": (0.8, 1.25), "k2": (0.8, 1.25), "k3": (0.93, 1.07),
    "c1": (0.7, 1.5), "c2": (0.7, 1.5), "c3": (0.7, 1.5),
    "m2": (0.95, 1.05), "Jd2": (0.9, 1.15), "Jp2": (0.93, 1.1),
    "l3": (0.7, 1.4), "l4": (0.95, 1.05),
}


def oat_design() -> list[tuple[str, dict]]:
    base = score.rotor_values({})
    return [(f"{n} x{f:g}", {n: base[n] * f}) for n, fs in OAT.items() for f in fs]


def combo_design(path) -> list[tuple[str, dict]]:
    """Candidates of a JSON file ``[{"label": ..., "factors": {name: factor}}]``."""
    base = score.rotor_values({})
    return [(c["label"], {n: base[n] * f for n, f in c["factors"].items()})
            for c in json.loads(pathlib.Path(path).read_text())]


def run_batch(cands: list[tuple[str, dict]], speeds=score.SCREEN_SPEEDS):
    """One batched ``dj.sweep`` over ``cands`` x :data:`NB`; ``{label: refined jumps over Nb}``."""
    members = [dj.default_params(**o, Nb=nb) for _, o in cands for nb in NB]
    tree = dj.sweep(members, speeds)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        refined = dj.refine_jumps(tree, "1 rad/s")
    out = {}
    for i, (label, _) in enumerate(cands):
        part = refined.isel(member=slice(i * len(NB), (i + 1) * len(NB)))
        out[label] = part.assign_coords(Nb=("member", list(NB))).swap_dims(member="Nb")
    return out


def score_candidate(r) -> dict:
    row = score.paper_findings.parameter_row({"Nb": r}, "Nb")
    base = r.sel(Nb=24)
    two = all(float(base.sel(region=g).omega_down) < float(base.sel(region=g).omega_up) for g in ("A", "B"))
    out = {"Nb_holds": score.row_holds(row["holds"]), "Nb_verdict": row["holds"], "two_regions": two,
           "loops": score.loop_positions(base)}
    for name in ("omega_up", "omega_down", "bistable_width", "bistable_width_uncertainty"):
        out[name] = {g: [float(x) for x in r.sel(region=g)[name].values] for g in ("A", "B")}
    return out


def _fmt(v):
    return "/".join("-" if not np.isfinite(x) else f"{x:g}" for x in v)


def markdown(rows: list[dict]) -> str:
    lines = ["| candidate | contact ζ A/B % | A ω_down-ω_up | B ω_down-ω_up | loops ok | widths A (Nb 12/16/20/24) | "
             "widths B | Nb verdict | Nb holds |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "bounds_violations" in r:
            lines.append(f"| {r['label']} | out of bounds: {'; '.join(r['bounds_violations'])} | | | | | | | |")
            continue
        z = r["contact_zeta"]
        lo = r["loops"]
        lines.append(f"| {r['label']} | {100 * z['A']:.2f}/{100 * z['B']:.2f} | {lo['A'][0]:g}-{lo['A'][1]:g} | "
                     f"{lo['B'][0]:g}-{lo['B'][1]:g} | {'yes' if lo['ok'] else 'no'} | {_fmt(r['bistable_width']['A'])} | "
                     f"{_fmt(r['bistable_width']['B'])} | {r['Nb_verdict']} | {'**yes**' if r['Nb_holds'] else 'no'} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", default="oat", help="'oat' or a JSON file of combinations (see combo_design)")
    parser.add_argument("--batch", type=int, default=11, help="candidates per batch, besides the baseline")
    parser.add_argument("--only", nargs="*", help="run only these labels")
    parser.add_argument("-o", "--output", default=str(HERE / "results_oat.json"))
    args = parser.parse_args(argv)
    cands = oat_design() if args.design == "oat" else combo_design(args.design)
    if args.only:
        cands = [c for c in cands if c[0] in args.only]
    rows, runnable = [], []
    for label, o in cands:
        b = score.check_bounds(o)
        if b["ok"]:
            runnable.append((label, o, b["damping"]))
        else:
            rows.append({"label": label, "overrides": o, "bounds_violations": b["violations"]})
    base_damping = score.check_bounds({})["damping"]
    out_path = pathlib.Path(args.output)
    for k in range(0, len(runnable), args.batch):
        chunk = [("baseline", {}, base_damping)] + runnable[k:k + args.batch]
        t = time.time()
        results = run_batch([(lab, o) for lab, o, _ in chunk])
        seconds = time.time() - t
        for lab, o, damping in chunk:
            rows.append({"label": lab if lab != "baseline" else f"baseline (batch {k // args.batch + 1})",
                         "overrides": o, "contact_zeta": damping["contact_zeta"],
                         "critical_speed": damping["critical_speed"], **score_candidate(results[lab]),
                         "batch_seconds": round(seconds, 1)})
        out_path.write_text(json.dumps(rows, indent=1))
        out_path.with_suffix(".md").write_text(markdown(rows))
        print(f"batch {k // args.batch + 1}: {len(chunk)} candidates in {seconds:.0f} s", flush=True)
    out_path.write_text(json.dumps(rows, indent=1))
    out_path.with_suffix(".md").write_text(markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
