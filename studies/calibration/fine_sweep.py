"""The Nb axis swept directly at 1 rad/s over each loop (no coarse grid, no
refinement): does the bi-stable width of the calibration search depend on how the
jump speeds were found? docs/calibration.md, "The run-down jump is path-dependent".

    .venv/bin/python studies/calibration/fine_sweep.py [--step 1] [--candidates baseline "k1 x1.25"]
        [--design combo.json] [--regions A B] [-o studies/calibration/fine_sweep.json]

Per candidate of ``search.py``'s design and Nb = 12, 16, 20, 24: one batched
``dj.sweep`` over 630-720 rad/s (loop A) and one over 780-960 rad/s (loop B), both in
steps of ``--step``; ``dj.find_jumps`` (midpoints, +- half the step) gives the jump
speeds and widths, scored with ``paper_findings.trend`` as the screening does.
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
import search  # noqa: E402

WINDOWS = {"A": (630.0, 720.0), "B": (780.0, 960.0)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--step", type=float, default=1.0)
    parser.add_argument("--candidates", nargs="*", default=["baseline", "k1 x1.25"])
    parser.add_argument("--design", help="also take candidates from this JSON file of combinations (search.combo_design)")
    parser.add_argument("--regions", nargs="*", default=list(WINDOWS), help="loops to sweep (A, B)")
    parser.add_argument("-o", "--output", default=str(HERE / "fine_sweep.json"))
    args = parser.parse_args(argv)
    design = dict([("baseline", {})] + search.oat_design() + (search.combo_design(args.design) if args.design else []))
    cands = [(c, design[c]) for c in args.candidates]
    members = [dj.default_params(**o, Nb=nb) for _, o in cands for nb in search.NB]
    out = {"step": args.step, "Nb": list(search.NB), "candidates": {c: {} for c, _ in cands}}
    for region in args.regions:
        lo, hi = WINDOWS[region]
        t = time.time()
        ds = dj.sweep(members, np.arange(lo, hi + 0.5 * args.step, args.step))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            j = dj.find_jumps(ds)
        seconds = time.time() - t
        for i, (label, _) in enumerate(cands):
            part = j.isel(member=slice(i * len(search.NB), (i + 1) * len(search.NB))).sel(region=region)
            # one loop in the window: whichever name the regions gave it
            if not np.isfinite(part.omega_up.values).any():
                part = j.isel(member=slice(i * len(search.NB), (i + 1) * len(search.NB))).sel(
                    region="B" if region == "A" else "A")
            up, down = [float(x) for x in part.omega_up.values], [float(x) for x in part.omega_down.values]
            width = [u - d for u, d in zip(up, down)]
            u = [args.step] * len(width)  # +- half a step on each jump speed
            out["candidates"][label][region] = {
                "omega_up": up, "omega_down": down, "width": width,
                "frequency": score.paper_findings.trend(up, [args.step / 2] * len(up), +1),
                "interval": score.paper_findings.trend(width, u, -1), "seconds": round(seconds, 1)}
        pathlib.Path(args.output).write_text(json.dumps(out, indent=1))
        print(f"{region}: {seconds:.0f} s", flush=True)
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
