"""The README's order-tracking figures: a run-up and run-down at the default parameters
over 300-1000 rad/s with the package's default windows, its LP 1xLP Bode plot and
the LP order map (1xLP, 1xHP and 2xHP-1xLP).

    python examples/order_figures.py            # writes docs/figures/bode_1xLP_lp.png, order_map_lp.png
"""

from __future__ import annotations

import pathlib

import numpy as np

import dualrotor_jax as dj

FIGURES = pathlib.Path(__file__).resolve().parents[1] / "docs" / "figures"


def main() -> None:
    run = dj.sweep(dj.default_params(), np.arange(300.0, 1001.0, 10.0), config=dj.SweepConfig(orders=((-1, 2),)),
                   thermal=False, progress=True)
    dj.plot_bode(run, "1xLP", "lp", FIGURES / "bode_1xLP_lp.png",
                 title="Bode plot, LP rotor, order 1xLP (defaults; run-up solid, run-down dashed)")
    dj.plot_order_map(run, "lp", FIGURES / "order_map_lp.png", direction=None,
                      title="Order map, LP rotor (defaults; run-up solid, run-down dashed)")
    print(f"wrote {FIGURES / 'bode_1xLP_lp.png'} and {FIGURES / 'order_map_lp.png'}")


if __name__ == "__main__":
    main()
