"""Every figure of the README and the docs (``docs/figures/*.png``), from runs of the
package, each checked for legibility (no text over another, none cut off) as it is
written.

    python examples/make_figures.py                 # the paper's speed grid (10 rad/s)
    python examples/make_figures.py --step 20       # a coarser grid: a quicker look
    python examples/make_figures.py --out /tmp/f    # somewhere else

What runs (with the package's compilation cache, so a second run starts warm):

- the paper's one-at-a-time study (``paper``: Figs. 12-19, lambda, e1, e2, delta0, Kb,
  Nb, nu, T_inf each varied alone) over 400-1400 rad/s; its base point (lambda = 1.2,
  the defaults) gives Figs. 4, 9, 10 and 11;
- a product study over delta0 x e1 (3 x 2) near region B (800-960 rad/s): the map of
  its run-up jump speed;
- the Campbell diagram of the defaults (0-1400 rad/s);
- a run-up and run-down at the defaults over 300-1000 rad/s with the order 2xHP-1xLP
  tracked besides 1xLP and 1xHP: the LP rotor's 1xLP Bode plot and its order map.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

import dualrotor_jax as dj
from dualrotor_jax._engine.cache import compilation_cache
from dualrotor_jax._plot.campbell import plot_campbell
from dualrotor_jax._plot.sweep import plot_sweep, sweep_figure
from dualrotor_jax._plot.text_check import text_problems

FIGURES = pathlib.Path(__file__).resolve().parents[1] / "docs" / "figures"

#: The paper's figure of each parameter of the one-at-a-time study.
PAPER_FIGURES = {"lam": "fig12", "e1": "fig13", "e2": "fig14", "delta0": "fig15", "Kb": "fig16", "Nb": "fig17",
                 "nu": "fig18", "T_inf": "fig19"}
#: Figures of the defaults: ``{file stem: variable}`` (the paper's Figs. 4, 9, 10, 11).
DEFAULT_FIGURES = {"fig04_amplitude_lp": "amplitude_lp", "fig09_dynamic_load": "dynamic_load",
                   "fig10_T_r": "T_r", "fig11_heat_load": "heat_load"}
#: The variables the figures of a thermal-only parameter show (nu and T_inf move no dynamics).
THERMAL_ONLY = ("nu", "T_inf")


def _checked(fig, path: pathlib.Path) -> pathlib.Path:
    """Write ``fig`` to ``path`` after checking its text; a problem is reported, not hidden."""
    for problem in text_problems(fig):
        print(f"  {path.name}: {problem}", file=sys.stderr)
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")
    return path


def paper_figures(out: pathlib.Path, step: float) -> None:
    """Figs. 4, 9-19 from the paper's one-at-a-time study."""
    study = dj.read_study("paper").replace(speeds=np.arange(400.0, 1400.0 + step / 2, step))
    result = study.run(progress=True)
    for group, fig in PAPER_FIGURES.items():
        ds = result[group].to_dataset()
        variables = ("T_r",) if group in THERMAL_ONLY else ("T_r", "dynamic_load")
        for var in variables:
            title = f"{fig[:3].capitalize()}. {fig[3:]}: " + sweep_figure(ds, var).axes[0].get_title()
            _checked(sweep_figure(ds, var, title=title), out / f"{fig}_{group}_{var}.png")
    base = result["lam"].to_dataset().sel(lam=1.2)  # the defaults
    for stem, var in DEFAULT_FIGURES.items():
        title = f"Fig. {stem[3:5].lstrip('0')}: " + sweep_figure(base, var).axes[0].get_title()
        _checked(sweep_figure(base, var, title=title), out / f"{stem}.png")


def map_figure(out: pathlib.Path, step: float) -> None:
    """The run-up jump speed of region B over delta0 x e1."""
    grid = dj.run_study({"delta0": ["5 um", "8 um", "10 um"], "e1": ["3 um", "4 um"]},
                        np.arange(800.0, 960.0 + step / 2, step), name="clearance_unbalance", progress=True)
    _checked(dj.plot_map(dj.find_jumps(grid), "omega_up", x="delta0", y="e1", region="B"), out / "map_omega_up_B.png")


def campbell_figure(out: pathlib.Path) -> None:
    """The Campbell diagram of the defaults."""
    _checked(plot_campbell(dj.campbell(dj.default_params(), np.arange(0.0, 1401.0, 10.0))), out / "campbell.png")


def order_figures(out: pathlib.Path, step: float) -> None:
    """The LP rotor's 1xLP Bode plot and order map of a run-up and run-down."""
    run = dj.sweep(dj.default_params(), np.arange(300.0, 1000.0 + step / 2, step),
                   config=dj.SweepConfig(orders=((-1, 2),)), thermal=False, progress=True)
    _checked(dj.plot_bode(run, "1xLP", "lp", title="Bode plot: LP rotor, order 1xLP (defaults)"),
             out / "bode_1xLP_lp.png")
    _checked(dj.plot_order_map(run, "lp", direction=None, title="Order map: LP rotor (defaults)"),
             out / "order_map_lp.png")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=FIGURES, help=f"folder of the figures (default {FIGURES})")
    parser.add_argument("--step", type=float, default=10.0, help="speed step of the sweeps, rad/s (default 10)")
    parser.add_argument("--only", choices=("paper", "map", "campbell", "orders"), action="append",
                        help="draw only these figures (repeatable; default: all)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    jobs = {"campbell": lambda: campbell_figure(args.out), "orders": lambda: order_figures(args.out, args.step),
            "map": lambda: map_figure(args.out, args.step), "paper": lambda: paper_figures(args.out, args.step)}
    with compilation_cache():
        for name in args.only or jobs:
            jobs[name]()
    return 0


if __name__ == "__main__":
    sys.exit(main())
