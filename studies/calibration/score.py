"""Score one candidate set of the calibrated rotor parameters against the paper's ten
findings and the loop positions (docs/calibration.md).

    .venv/bin/python studies/calibration/score.py candidate.json [--mode screen|full]
        [-o score.json] [--keep result.h5]
    .venv/bin/python studies/calibration/score.py candidate.json --mode full --result paper.h5 --refined refined.h5

A candidate is a JSON or TOML table of overrides of the calibrated rotor parameters
(:data:`CALIBRATED`), SI numbers: ``{"c3": 450.0, "k3": 1.2e7}``; ``{}`` is the
calibrated defaults. Any other name is refused (:class:`CandidateError`).

* **Bounds** (:func:`check_bounds`, no integration): every value > 0 and within
  ``dj.BOUNDS``; ``Jp <= 2 Jd`` for each rotor; the damping ratio of the contact mode
  (the linearised mode that makes both loops, ``dj.campbell`` with the bearing the
  whirl-secant spring that names the regions, at its two critical speeds omega_A*,
  omega_B*) within 1-5 %.
* **screen** (about 2-4 min on 2 busy cores): the Nb axis (12, 16, 20, 24; the base is
  Nb = 24) and the Kb axis of ``studies/paper.toml`` over 600-960 rad/s, refined to
  1 rad/s: findings "Nb" and "Kb" (``paper_findings.parameter_row``), the two loops at
  the base point and their positions.
* **full** (about 15-30 min): ``studies/paper.toml`` as it is (400-1400 rad/s, all eight
  axes), refined to 1 rad/s, all ten rows of ``paper_findings.findings`` plus the loop
  positions.

A finding *holds* where every verdict of its row is "yes" or "weakly"
(:func:`row_holds`). Loop positions: region A's ``omega_down >= 640``,
``omega_up <= 720`` and ``omega_down < 675 < omega_up``; region B's ``omega_down >= 820``
and ``omega_up <= 920`` rad/s, at the base point.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import re
import sys
import time
import tomllib
import warnings

import numpy as np

import dualrotor_jax as dj
from dualrotor_jax._analysis.regions import PENETRATION, whirl_contact_stiffness

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
import paper_findings  # noqa: E402  (studies/paper_findings.py)

#: The calibrated rotor parameters a candidate may override.
CALIBRATED = ("k1", "k2", "k3", "c1", "c2", "c3", "m2", "Jd2", "Jp2", "l3", "l4")
#: Damping-ratio bounds of the contact mode (fractions).
ZETA_BOUNDS = (0.01, 0.05)
#: Loop-position windows at the base point (rad/s).
A_WINDOW, A_INSIDE, B_WINDOW = (640.0, 720.0), 675.0, (820.0, 920.0)
PAPER_STUDY = HERE.parent / "paper.toml"
SCREEN_AXES = ("Nb", "Kb")
SCREEN_SPEEDS = np.arange(600.0, 961.0, 10.0)
FINDING_KEYS = ("two_regions", "temperatures", "heat", "lam", "e1", "e2", "delta0", "Kb", "Nb", "thermal_only")


class CandidateError(ValueError):
    """A candidate file that cannot be scored (unknown name, not a number)."""


def read_candidate(path) -> dict[str, float]:
    """The overrides of a JSON (``.json``) or TOML (any other suffix) candidate file."""
    path = pathlib.Path(path)
    text = path.read_text()
    data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    return check_names(data.get("overrides", data))


def check_names(overrides: dict) -> dict[str, float]:
    """``overrides`` as SI floats; :class:`CandidateError` for a name outside
    :data:`CALIBRATED` or a value that is not a finite number."""
    unknown = sorted(set(overrides) - set(CALIBRATED))
    if unknown:
        raise CandidateError(f"unknown parameter(s) {', '.join(map(repr, unknown))}: a candidate may override only "
                             f"the calibrated rotor parameters {', '.join(CALIBRATED)} (SI numbers).")
    out = {}
    for name, value in overrides.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise CandidateError(f"parameter {name!r}: expected a finite SI number, got {value!r}.")
        out[name] = float(value)
    return out


def rotor_values(overrides: dict) -> dict[str, float]:
    """Every rotor parameter (SI) of the defaults with ``overrides`` applied."""
    rotor = dj.default_params().rotor
    values = {n: float(np.asarray(getattr(rotor, n))) for n in ("m1", "m2", "Jd1", "Jp1", "Jd2", "Jp2", "k1", "k2",
                                                                 "k3", "c1", "c2", "c3", "l1", "l2", "l3", "l4", "l5")}
    values.update(overrides)
    return values


def bound_violations(values: dict, zeta: dict) -> list[str]:
    """The physical bounds a set breaks (empty: within them), from its rotor ``values``
    (SI) and the contact mode's damping ratios ``zeta`` (``{"A": .., "B": ..}``,
    fractions). Pure: no model evaluation."""
    out = []
    for name in CALIBRATED:
        v = values[name]
        b = dj.BOUNDS[name]
        if not v > 0:
            out.append(f"{name} = {v:g} is not positive")
        elif not b.low <= v <= b.high:
            out.append(f"{name} = {v:g} outside {b.low:g}-{b.high:g} ({b.why})")
    for rotor in ("1", "2"):
        jp, jd = values[f"Jp{rotor}"], values[f"Jd{rotor}"]
        if jp > 2 * jd:
            out.append(f"Jp{rotor} = {jp:g} > 2 Jd{rotor} = {2 * jd:g} (no rigid body has Jp > 2 Jd)")
    lo, hi = ZETA_BOUNDS
    for region, z in zeta.items():
        if not (math.isfinite(z) and lo <= z <= hi):
            out.append(f"contact-mode damping ratio at omega_{region}* = {100 * z:.2f} % outside "
                       f"{100 * lo:g}-{100 * hi:g} %")
    return out


def damping_ratios(overrides: dict) -> dict:
    """The linearised contact mode of ``default_params(**overrides)``: its critical
    speeds omega_A* (1xHP line) and omega_B* (1xLP line) and damping ratio at each
    (``dj.campbell`` with the bearing the isotropic whirl-secant spring of
    :mod:`dualrotor_jax._analysis.regions`, the diagram that names the regions), and the
    damping ratio range of every mode crossing an unbalance line in 400-1400 rad/s."""
    from dualrotor_jax._analysis.regions import contact_critical_speeds

    p = dj.default_params(**overrides)
    b = p.bearing
    k = whirl_contact_stiffness(float(b.Kb), float(b.Nb), float(b.delta0), PENETRATION * float(b.delta0))
    speeds = np.linspace(0.0, 2800.0, 97)  # the diagram regions.py takes (2 x the top speed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        crit = dj.critical_speeds(dj.campbell(p, speeds, bearing=k))
        w_a, w_b = contact_critical_speeds(p, speeds, k)
    zeta, speed = {}, {}
    for region, w in (("A", w_a), ("B", w_b)):
        i = int(np.argmin(np.abs(crit["speed"].values - w))) if math.isfinite(w) else None
        zeta[region] = float(crit["damping_ratio"].values[i]) if i is not None else math.nan
        speed[region] = w
    near = (crit["speed"].values >= 400) & (crit["speed"].values <= 1400)
    z_all = crit["damping_ratio"].values[near]
    return {"contact_stiffness": k, "critical_speed": speed, "contact_zeta": zeta,
            "all_modes_zeta_range": [float(np.nanmin(z_all)), float(np.nanmax(z_all))] if z_all.size else None}


def check_bounds(overrides: dict) -> dict:
    """``{"ok", "violations", "damping"}`` of a candidate (see :func:`bound_violations`)."""
    overrides = check_names(overrides)
    values = rotor_values(overrides)
    pre = bound_violations(values, {})
    damping = damping_ratios(overrides) if not pre else None
    violations = pre or bound_violations(values, damping["contact_zeta"])
    return {"ok": not violations, "violations": violations, "damping": damping}


_VERDICT = re.compile(r"\b(yes|weakly|no|n/a)(?![\w/])")


def row_holds(holds: str) -> bool:
    """Whether a ``paper_findings`` row holds: it has at least one verdict and every
    verdict is "yes" or "weakly" ("no" and "n/a" fail)."""
    verdicts = _VERDICT.findall(holds)
    return bool(verdicts) and all(v in ("yes", "weakly") for v in verdicts)


def _value(ds, region, name):
    return float(ds.sel(region=region)[name])


def loop_positions(base) -> dict:
    """The loops at the base point (a refined-jumps dataset with a region dim and no
    other) against the windows of the issue."""
    a_dn, a_up = _value(base, "A", "omega_down"), _value(base, "A", "omega_up")
    b_dn, b_up = _value(base, "B", "omega_down"), _value(base, "B", "omega_up")
    a_ok = A_WINDOW[0] <= a_dn < A_INSIDE < a_up <= A_WINDOW[1]
    b_ok = B_WINDOW[0] <= b_dn < b_up <= B_WINDOW[1]
    return {"A": [a_dn, a_up], "B": [b_dn, b_up], "A_ok": bool(a_ok), "B_ok": bool(b_ok), "ok": bool(a_ok and b_ok)}


def _two_regions(base) -> bool:
    return all(_value(base, r, "omega_down") < _value(base, r, "omega_up") for r in ("A", "B"))


def _refine(tree):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return dj.refine_jumps(tree, "1 rad/s")


def _paper_grid() -> dict:
    return tomllib.loads(PAPER_STUDY.read_text())["grid"]


def run_screen(overrides: dict, axes=SCREEN_AXES, speeds=SCREEN_SPEEDS, keep=None):
    """The screening study of a candidate: ``(tree, refined tree)``."""
    grid = {a: _paper_grid()[a] for a in axes}
    tree = dj.run_study(grid, speeds, params=dj.default_params(**overrides), mode="one-at-a-time", chunk_size=16,
                        output=keep, overwrite=keep is not None)
    return tree, _refine(tree)


def run_full(overrides: dict, keep=None):
    """The paper study (``studies/paper.toml``) of a candidate: ``(tree, refined tree)``."""
    spec = tomllib.loads(PAPER_STUDY.read_text())
    speeds = np.arange(400.0, 1401.0, 10.0)
    tree = dj.run_study(spec["grid"], speeds, params=dj.default_params(**overrides), mode="one-at-a-time",
                        chunk_size=spec["study"]["chunk_size"], output=keep, overwrite=keep is not None)
    return tree, _refine(tree)


def _nodes(refined_tree) -> dict:
    return {n.name: n.to_dataset() for n in refined_tree.children.values()}


def score_screen(refined: dict) -> dict:
    """Scores of a screening result (``{axis: refined jumps}``)."""
    nb = refined["Nb"]
    base = nb.sel(Nb=int(dj.default_params().bearing.Nb))
    rows = {axis: paper_findings.parameter_row(refined, axis) for axis in refined}
    out = {"findings": {"two_regions": _two_regions(base), **{a: row_holds(r["holds"]) for a, r in rows.items()}},
           "rows": rows, "loops": loop_positions(base)}
    out["widths"] = {a: {r: [float(x) for x in refined[a].sel(region=r).bistable_width.values] for r in ("A", "B")}
                     for a in refined}
    out["omega_up"] = {a: {r: [float(x) for x in refined[a].sel(region=r).omega_up.values] for r in ("A", "B")}
                       for a in refined}
    return out


def score_full(tree, refined: dict) -> dict:
    """Scores of a full paper study: the ten findings (:data:`FINDING_KEYS`, in
    ``paper_findings.findings`` order) and the loop positions."""
    rows = paper_findings.findings(tree, refined)
    e1 = json.loads(tree.attrs["parameters"])["e1"]["value"]
    base = refined["e1"].sel(e1=e1, method="nearest")
    found = {k: row_holds(r["holds"]) for k, r in zip(FINDING_KEYS, rows)}
    return {"findings": found, "n_hold": sum(found.values()), "rows": rows, "loops": loop_positions(base)}


def score(overrides: dict, mode: str = "screen", keep=None) -> dict:
    """Bounds and scores of a candidate; the integration is skipped where it is out of bounds."""
    overrides = check_names(overrides)
    out = {"overrides": overrides, "mode": mode, "bounds": check_bounds(overrides)}
    if not out["bounds"]["ok"]:
        return out
    t = time.time()
    if mode == "screen":
        _, refined = run_screen(overrides, keep=keep)
        out.update(score_screen(_nodes(refined)))
    else:
        tree, refined = run_full(overrides, keep=keep)
        out.update(score_full(tree, _nodes(refined)))
    out["seconds"] = round(time.time() - t, 1)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("candidate", help="JSON or TOML file of overrides of the calibrated rotor parameters (SI)")
    parser.add_argument("--mode", choices=("screen", "full", "bounds"), default="screen")
    parser.add_argument("-o", "--output", help="write the score as JSON here (default: stdout)")
    parser.add_argument("--keep", help="also save the study result here (.h5)")
    parser.add_argument("--result", help="--mode full: score this paper-study result instead of running it")
    parser.add_argument("--refined", help="with --result: its refined jumps (read if it exists, else computed)")
    args = parser.parse_args(argv)
    overrides = read_candidate(args.candidate)
    if args.result:
        tree = dj.load(args.result)
        refined = dj.load(args.refined) if args.refined and pathlib.Path(args.refined).exists() else _refine(tree)
        result = {"overrides": overrides, "mode": "full", "result": args.result, "bounds": check_bounds(overrides),
                  **score_full(tree, _nodes(refined))}
    else:
        result = {"overrides": overrides, "bounds": check_bounds(overrides)} if args.mode == "bounds" else \
            score(overrides, args.mode, keep=args.keep)
    text = json.dumps(result, indent=1, default=str)
    if args.output:
        pathlib.Path(args.output).write_text(text)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
