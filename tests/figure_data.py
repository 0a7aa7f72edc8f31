"""Small synthetic results with the names, dims and attrs of the package's own, for
figure tests that need no integration: hysteresis loops of known jump speeds."""

import numpy as np
import xarray as xr

import dualrotor_jax as dj

SPEEDS = np.arange(600.0, 1001.0, 10.0)


def _loop(s, lo, hi, peak, base):
    """A run-up branch that rises to ``peak`` at ``hi`` and drops; a run-down that
    stays low down to ``lo`` and rises onto the same branch."""
    up = np.where(s <= hi, base + peak * np.exp((s - hi) / 40), base)
    down = np.where(s < lo, up, base)
    return up, down


def sweep_dataset(n_grid: int = 1, *, name: str = "synthetic") -> xr.Dataset:
    """A study over ``delta0`` (``n_grid`` values) with two loops per grid point
    (around 680 and 860 rad/s), ``dynamic_load`` (N), ``amplitude_lp`` (m), ``T_r``
    (degC) and a ``status`` bit field."""
    s = SPEEDS
    loads, amps = [], []
    for k in range(n_grid):
        a_up, a_down = _loop(s, 670 + 5 * k, 690 + 5 * k, 300 + 20 * k, 100)
        b_up, b_down = _loop(s, 840, 880 + 5 * k, 400, 0)
        loads.append([a_up + b_up, a_down + b_down])
        amps.append([1e-6 * (a_up + b_up) / 50, 1e-6 * (a_down + b_down) / 50])
    dims = ("delta0", "direction", "speed")
    coords = {"delta0": ("delta0", 6e-6 + 1e-6 * np.arange(n_grid), {"units": "m", "long_name": "radial clearance"}),
              "direction": ["up", "down"], "speed": ("speed", s, {"units": "rad/s", "long_name": "LP rotor speed omega_1"})}
    load = np.array(loads)
    status = np.zeros(load.shape, np.int32)
    status[0, 0, 3] = int(dj.Status.NONFINITE)
    flags = [int(f) for f in dj.Status if f.value]
    ds = xr.Dataset(
        {
            "dynamic_load": (dims, load, {"units": "N", "long_name": "bearing dynamic load F_b (Eq. 3)"}),
            "amplitude_lp": (dims, np.array(amps), {"units": "m", "long_name": "LP rotor RMS amplitude"}),
            "T_r": (dims, 40 + load / 20, {"units": "degC", "long_name": "roller temperature T_r"}),
            "status": (dims, status, {"long_name": "status bit field (0 = ok)", "flag_masks": np.array(flags, np.int32),
                                      "flag_meanings": " ".join(f.name.lower() for f in dj.Status if f.value)}),
        },
        coords=coords,
    )
    ds.attrs["study"] = '{"name": "%s"}' % name
    return ds.squeeze("delta0", drop=False) if n_grid == 1 and False else ds


def single_sweep() -> xr.Dataset:
    """One grid point: a plain sweep (no grid dims)."""
    return sweep_dataset(1).isel(delta0=0, drop=True)


def order_dataset() -> xr.Dataset:
    """A sweep with order tracking: orders 1xLP and 1xHP of a resonance at 700 rad/s."""
    s = SPEEDS
    r = s / 700.0
    amp = 1e-5 * r ** 2 / np.sqrt((1 - r ** 2) ** 2 + (0.1 * r) ** 2)
    lag = np.degrees(np.arctan2(0.1 * r, 1 - r ** 2))
    dims = ("order", "direction", "speed")
    data = {}
    for rotor in ("lp", "hp", "force"):
        unit = "N" if rotor == "force" else "m"
        factor = 1e7 if rotor == "force" else 1.0
        data[f"order_amplitude_{rotor}"] = (dims, factor * np.stack([[amp, amp * 1.02], [0.3 * amp, 0.3 * amp]]),
                                            {"units": unit, "long_name": f"order amplitude {rotor}"})
        data[f"order_phase_{rotor}"] = (dims, np.stack([[lag, lag], [lag / 2, lag / 2]]),
                                        {"units": "degree", "long_name": f"order phase lag {rotor}"})
    data["amplitude_lp"] = (("direction", "speed"), np.stack([amp, amp]), {"units": "m"})
    data["dynamic_load"] = (("direction", "speed"), 1e7 * np.stack([amp, amp]), {"units": "N"})
    return xr.Dataset(data, coords={"order": ["1xLP", "1xHP"], "direction": ["up", "down"],
                                    "speed": ("speed", s, {"units": "rad/s"})})
