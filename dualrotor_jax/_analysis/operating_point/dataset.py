"""The operating point's xarray result: the recorded window's time histories,
Poincare sections, spectra, lines, window statistics and response type, with units,
long names and the provenance attrs of :func:`~dualrotor_jax.sweep`; and the two
branches stacked along ``branch``.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..._engine.config import SweepConfig
from ..._params.groups import Params
from ..._results.dataset import VARIABLES, provenance_attrs
from .classify import ClassifierOptions, Response
from .driver import RecordedWindow, Recording
from .signals import FORCE_SIGNALS, SECTION_DOFS, SPECTRAL_SIGNALS, STATE_SIGNALS, section_coordinates, unit_of
from .spectrum import LineOptions, Spectrum

__all__ = ["operating_point_dataset", "concat_branches"]


def _var(dims, values, units, long_name):
    return (dims, values, {"units": units, "long_name": long_name})


def _poincare_sections(recording: Recording, window: RecordedWindow) -> dict:
    """States once per LP revolution, once per HP revolution and (lambda rational)
    once per common period: key -> (dim, states, what the sample is once per)."""
    lp = recording.states[:: window.revolution_stride]
    sections = {"lp": ("revolution", lp, "LP revolution"),
                "hp": ("hp_revolution", recording.hp_states, "HP revolution")}
    if window.ratio is not None:
        sections["common"] = ("common_period", lp[:: window.ratio[1]], "common period")
    return sections


def _history_and_section_variables(signals: dict, sections: dict) -> dict:
    data = {}
    for name, (_, units, long_name) in STATE_SIGNALS.items():
        data[name] = _var("time", signals[name], units, long_name)
    for name, (units, long_name) in FORCE_SIGNALS.items():
        data[name] = _var("time", signals[name], units, long_name)
    for key, (dim, states, text) in sections.items():
        positions, velocities = section_coordinates(states)
        data[f"poincare_{key}_position"] = _var((dim, "dof"), positions, "m",
                                                f"displacement once per {text} (Poincare section)")
        data[f"poincare_{key}_velocity"] = _var((dim, "dof"), velocities, "m/s",
                                                f"velocity once per {text} (Poincare section)")
    return data


def _line_column(lines: list, key: str, dtype) -> np.ndarray:
    return np.array([r[key] for r in lines], dtype=dtype).reshape(len(lines))


def _spectrum_variables(spectrum: Spectrum) -> dict:
    data = {}
    for name in SPECTRAL_SIGNALS:
        data[f"spectrum_{name}"] = _var("frequency", spectrum.amplitudes[name], unit_of(name),
                                        f"amplitude spectrum of {name} (Blackman-Harris window)")
    lines = spectrum.lines
    data["line_frequency"] = _var("line", _line_column(lines, "frequency", np.float64), "rad/s",
                                  "frequency of the spectral line")
    data["line_p"] = _var("line", _line_column(lines, "p", np.int64), "-", "multiple p of f_L in p f_L + q f_H")
    data["line_q"] = _var("line", _line_column(lines, "q", np.int64), "-", "multiple q of f_H in p f_L + q f_H")
    data["line_identified"] = _var("line", _line_column(lines, "identified", bool), "-",
                                   "line identified as p f_L + q f_H")
    for name in SPECTRAL_SIGNALS:
        amps = np.array([r["amps"][name] for r in lines], dtype=np.float64).reshape(len(lines))
        data[f"line_amplitude_{name}"] = _var("line", amps, unit_of(name), f"amplitude of the line in {name}")
    return data


def _statistics_variables(statistics: dict, blocks: dict, record_revolutions: int) -> dict:
    data = {}
    for name, value in statistics.items():
        units, long_name = VARIABLES[name]
        data[name] = _var((), value, units, f"{long_name}, over the recorded window")
    R = record_revolutions  # block 0 *is* the sweep's record window
    for name, values in blocks.items():
        units, long_name = VARIABLES[name]
        data[f"record_{name}"] = _var((), values[0], units, f"{long_name}, over the sweep's record window at "
                                      f"this speed (the window's first {R} LP revolutions)")
        data[f"block_{name}"] = _var("block", np.array(values), units,
                                     f"{long_name}, over consecutive blocks of {R} LP revolutions")
    return data


def _response_variables(response: Response, status: int) -> dict:
    data = {
        "response_type": _var((), response.response_type, "-", "response type (periodic / quasi-periodic / other)"),
        "period_revolutions": _var((), np.int64(response.period_revolutions), "-",
                                   "period of the response in LP revolutions (0: not periodic)"),
        "line_power_fraction": _var((), response.line_power_fraction, "-",
                                    "share of the displacement variance in the identified combination lines"),
    }
    for key, count in (("lp", response.section_points_lp), ("hp", response.section_points_hp)):
        data[f"poincare_points_{key}"] = _var((), np.int64(count), "-", f"visibly distinct points once per "
                                              f"{key.upper()} revolution (1 % of the RMS displacement apart)")
    data["poincare_return_error"] = _var("lag", response.return_errors, "-",
                                         "max |P(k + lag) - P(k)| of the LP-revolution section over the RMS displacement")
    data["status"] = _var((), np.int32(status), "-", "status bit field (0 = ok)")
    return data


def _coordinates(recording: Recording, sections: dict, spectrum: Spectrum, n_blocks: int, response: Response,
                 speed: float, branch: str) -> dict:
    coords = {
        "time": ("time", recording.time, {"units": "s", "long_name": "time from the start of the recorded window"}),
        "revolution": ("revolution", np.arange(sections["lp"][1].shape[0]), {"units": "1", "long_name": "LP revolution"}),
        "hp_revolution": ("hp_revolution", np.arange(recording.hp_states.shape[0]),
                          {"units": "1", "long_name": "HP revolution"}),
        "dof": ("dof", np.array(list(SECTION_DOFS)), {"long_name": "degree of freedom"}),
        "frequency": ("frequency", np.arange(spectrum.amplitudes["x1"].size) * spectrum.frequency_step,
                      {"units": "rad/s", "long_name": "angular frequency"}),
        "line": ("line", np.arange(len(spectrum.lines)), {"long_name": "spectral line"}),
        "line_label": ("line", _line_column(spectrum.lines, "label", str), {"long_name": "combination p f_L + q f_H"}),
        "block": ("block", np.arange(n_blocks), {"units": "1", "long_name": "block of the sweep's record length"}),
        "lag": ("lag", np.arange(1, response.return_errors.size + 1), {"units": "1", "long_name": "lag in LP revolutions"}),
        "speed": ((), speed, {"units": "rad/s", "long_name": "LP rotor speed omega_1"}),
        "branch": ((), branch, {"long_name": "branch (up: run-up, down: run-down)"}),
    }
    if "common" in sections:
        coords["common_period"] = ("common_period", np.arange(sections["common"][1].shape[0]),
                                   {"units": "1", "long_name": "common period"})
    return coords


def _attributes(window: RecordedWindow, speeds: np.ndarray, lines: LineOptions,
                classifier: ClassifierOptions) -> dict:
    speed, ratio = window.speed, window.ratio
    return dict(
        title="dualrotor-jax operating point: time histories, Poincare sections, spectrum (Figs. 5-8)",
        speed_rad_s=speed,
        hp_speed_rad_s=window.f_H * 2 * np.pi,
        speed_ratio=window.lam,
        common_period=(f"lambda = {ratio[0]}/{ratio[1]}: {ratio[1]} LP revolutions = {ratio[0]} HP revolutions"
                       if ratio else "none (lambda is not a ratio of small integers)"),
        continuation_speeds=np.asarray(speeds, dtype=np.float64),
        continuation=(
            f"the sweep's schedule over {speeds.size} speeds {speeds[0]}..{speeds[-1]} rad/s: "
            f"branch up = run-up to {speed} rad/s; branch down = the whole run-up, then the "
            "run-down to it; then the recorded window at that speed"
        ),
        window=window.record(),
        spectrum="amplitude about the window mean, 4-term Blackman-Harris window normalised by sum(w); "
                 "line amplitudes by a least-squares sinusoid fit at the identified frequencies",
        line_identification=lines.record(),
        classifier=classifier.record(),
    )


def operating_point_dataset(params: Params, config: SweepConfig, branch: str, speeds: np.ndarray, *,
                            window: RecordedWindow, recording: Recording, spectrum: Spectrum, statistics: dict,
                            blocks: dict, response: Response, lines: LineOptions,
                            classifier: ClassifierOptions) -> xr.Dataset:
    """The dataset of one branch at the operating point (see
    :func:`~dualrotor_jax.analyze_point` for its variables), from the continuation's
    ``speeds`` (rad/s), the recorded window and its analyses."""
    sections = _poincare_sections(recording, window)
    data = {
        **_history_and_section_variables(recording.signals(), sections),
        **_spectrum_variables(spectrum),
        **_statistics_variables(statistics, blocks, window.record_revolutions),
        **_response_variables(response, recording.status),
    }
    n_blocks = len(next(iter(blocks.values())))
    coords = _coordinates(recording, sections, spectrum, n_blocks, response, window.speed, branch)
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(provenance_attrs(params, config))
    ds["status"].attrs["flag_meanings"] = ds.attrs["status_codes"]
    ds.attrs.update(_attributes(window, speeds, lines, classifier))
    return ds


def concat_branches(results: list[xr.Dataset]) -> xr.Dataset:
    """Stack branch datasets along ``branch``; the line lists (of different lengths)
    are padded (label ``""``, NaN frequency and amplitudes, not identified)."""
    n = max(ds.sizes["line"] for ds in results)
    padded = []
    for ds in results:
        k = ds.sizes["line"]
        if k < n:
            line_vars = [v for v in ds.variables if "line" in ds[v].dims and v != "line"]
            pad = {}
            for v in line_vars:
                a = ds[v].values
                fill = {"f": np.nan, "i": 0, "b": False, "U": ""}[a.dtype.kind]
                pad[v] = np.concatenate([a, np.full(n - k, fill, dtype=a.dtype)])
            ds = ds.drop_vars(line_vars + ["line"]).assign_coords(line=np.arange(n))
            for v, a in pad.items():
                src = results[0][v] if v in results[0] else None
                ds[v] = ("line", a, dict(src.attrs) if src is not None else {})
            ds = ds.set_coords("line_label")
        padded.append(ds)
    return xr.concat(padded, dim="branch", data_vars="all", coords="different", compat="equals",
                     join="outer", combine_attrs="override")
