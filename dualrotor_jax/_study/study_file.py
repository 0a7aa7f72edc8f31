"""Study files (TOML): what to vary, over which speeds, with which solver settings.

::

    [study]
    name = "fig15-clearance"
    mode = "product"            # or "zip", "one-at-a-time"
    [grid]
    delta0 = ["3 um", "5 um", "8 um", "10 um"]
    [speeds]
    start = "400 rad/s"
    stop = "1400 rad/s"
    step = "10 rad/s"           # or: values = [400, 410, ...]
    [params]                    # overrides of the defaults, by name or paper symbol
    lam = 1.2
    [solver]                    # optional overrides of SweepConfig
    settle_time = "0.35 s"
    [plot]                      # optional: what `dualrotor run --plot` draws
    vars = ["dynamic_load", "T_r"]

Files are parsed with :mod:`tomllib` only (no code is ever evaluated). Every
problem is reported as one :class:`StudyFileError` line naming the file, the
section and the key, before anything is compiled.
"""

from __future__ import annotations

import difflib
import pathlib
import tomllib

import numpy as np

from .._engine.config import SweepConfig
from .._engine.schedule import check_speeds
from .._params.groups import default_params
from .._params.spec import default_speeds
from .._params.units import to_unit
from .._thermal.response import check_thermal_method
from .axes import MODES, build_axes
from .definition import GridPointError, StudyDefinition, define_study
from .shipped import shipped_studies, shipped_study

__all__ = ["StudyDefinition", "StudyFileError", "read_study", "parse_study", "default_study"]

_SECTIONS = {
    "study": {"name", "mode", "description", "chunk_size", "thermal_method"},
    "grid": None,  # parameter names, checked separately
    "speeds": {"start", "stop", "step", "values"},
    "params": None,
    "solver": {"steps_per_period", "max_dt", "settle_time", "record_revolutions", "amplitude_bound"},
    "plot": {"vars"},
}
_SOLVER_UNITS = {"max_dt": "s", "settle_time": "s", "amplitude_bound": "m"}
_SOLVER_INTS = {"steps_per_period", "record_revolutions"}


class StudyFileError(ValueError):
    """A study file is invalid; the message is one line naming file, section and key."""


def _suggest(word, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.5)
    return f" Did you mean {close[0]!r}?" if close else ""


def _err(path, where, msg) -> StudyFileError:
    return StudyFileError(f"{path}: {where}: {msg}")


def _parse_speeds(path, sec: dict) -> np.ndarray:
    keys = set(sec)
    if "values" in keys:
        if keys - {"values"}:
            raise _err(path, "[speeds]", "give either 'values' or 'start'/'stop'/'step', not both.")
        vals = sec["values"]
        if not isinstance(vals, list) or not vals:
            raise _err(path, "[speeds] values", "expected a non-empty list of speeds.")
        speeds = np.array([to_unit(v, "rad/s", name="speeds.values") for v in vals], dtype=np.float64)
    else:
        missing = {"start", "stop", "step"} - keys
        if missing:
            raise _err(path, "[speeds]", f"missing {', '.join(sorted(missing))} (or give 'values').")
        start, stop, step = (to_unit(sec[k], "rad/s", name=f"speeds.{k}") for k in ("start", "stop", "step"))
        for k, v in (("start", start), ("stop", stop), ("step", step)):
            if not isinstance(v, (int, float)) or not np.isfinite(v):
                raise _err(path, f"[speeds] {k}", f"expected a speed, got {sec[k]!r}.")
        if step <= 0:
            raise _err(path, "[speeds] step", f"must be > 0, got {sec['step']!r}.")
        if stop < start:
            raise _err(path, "[speeds]", f"stop ({sec['stop']!r}) is below start ({sec['start']!r}).")
        n = int(np.floor((stop - start) / step + 1e-9)) + 1
        speeds = start + step * np.arange(n)
    try:
        return check_speeds(speeds)
    except ValueError as exc:
        raise _err(path, "[speeds]", str(exc)) from None


def _parse_solver(path, sec: dict) -> dict:
    out = {}
    for key, value in sec.items():
        if key in _SOLVER_INTS:
            if not isinstance(value, int) or isinstance(value, bool):
                raise _err(path, f"[solver] {key}", f"expected an integer, got {value!r}.")
            out[key] = value
        else:
            out[key] = float(to_unit(value, _SOLVER_UNITS[key], name=f"solver.{key}"))
    try:
        SweepConfig(**out)
    except ValueError as exc:
        raise _err(path, "[solver]", str(exc)) from None
    return out


def _check_sections(path, raw: dict) -> None:
    for sec, value in raw.items():
        if sec not in _SECTIONS:
            raise _err(path, f"[{sec}]", f"unknown section.{_suggest(sec, _SECTIONS)}")
        if not isinstance(value, dict):
            raise _err(path, sec, "expected a [section] table.")
        allowed = _SECTIONS[sec]
        if allowed is not None:
            for key in value:
                if key not in allowed:
                    raise _err(path, f"[{sec}] {key}", f"unknown key.{_suggest(key, allowed)}")


def _parse_options(path, study: dict) -> dict:
    """The [study] table: name, mode, description, chunk_size, thermal_method."""
    name = study.get("name", pathlib.Path(path).stem)
    if not isinstance(name, str) or not name:
        raise _err(path, "[study] name", "expected a non-empty string.")
    mode = study.get("mode", "product")
    if mode not in MODES:
        raise _err(path, "[study] mode", f"{mode!r} is not one of {', '.join(MODES)}.{_suggest(str(mode), MODES)}")
    chunk = study.get("chunk_size", 64)
    if not isinstance(chunk, int) or isinstance(chunk, bool) or chunk < 1:
        raise _err(path, "[study] chunk_size", f"expected an integer >= 1, got {chunk!r}.")
    try:
        method = check_thermal_method(study.get("thermal_method", "direct"))
    except ValueError as exc:
        raise _err(path, "[study] thermal_method", str(exc)) from None
    description = study.get("description", "")
    if not isinstance(description, str):
        raise _err(path, "[study] description", f"expected a string, got {description!r}.")
    return {"name": name, "mode": mode, "chunk_size": chunk, "thermal_method": method, "description": description}


def _parse_section(path, where: str, parse, *args):
    try:
        return parse(*args)
    except ValueError as exc:
        raise _err(path, where, str(exc)) from None


def parse_study(raw: dict, path: str = "<study>") -> StudyDefinition:
    """Validate a parsed TOML mapping into a :class:`StudyDefinition`; every problem
    is one :class:`StudyFileError` naming the file, the section and the key."""
    _check_sections(path, raw)
    options = _parse_options(path, raw.get("study", {}))
    _parse_section(path, "[grid]", build_axes, raw.get("grid", {}))
    overrides = dict(raw.get("params", {}))
    _parse_section(path, "[params]", lambda: default_params(**overrides))
    speeds = _parse_speeds(path, raw["speeds"]) if "speeds" in raw else default_speeds()
    config = SweepConfig(**_parse_solver(path, raw.get("solver", {})))
    plot_vars = raw.get("plot", {}).get("vars", [])
    if not isinstance(plot_vars, list) or not all(isinstance(v, str) for v in plot_vars):
        raise _err(path, "[plot] vars", "expected a list of variable names.")
    try:  # every grid value must also be a valid parameter value about this base
        return define_study(
            raw.get("grid", {}), speeds, overrides=overrides, config=config, plot_vars=tuple(plot_vars),
            source=str(path), **options,
        )
    except GridPointError as exc:
        raise _err(path, f"[grid] {exc.key}", str(exc)) from None


def read_study(path) -> StudyDefinition:
    """Read and validate a study file: a path, or the bare name of a study shipped
    with the package (``"default"``, ``"paper.toml"``: :mod:`.shipped`)."""
    p = pathlib.Path(path)
    if not p.is_file():
        p = shipped_study(path) or p
    if not p.is_file():
        raise StudyFileError(f"{path}: no such study file (shipped studies: {', '.join(shipped_studies())}).")
    try:
        raw = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise StudyFileError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise StudyFileError(f"{path}: not a text file.") from None
    return parse_study(raw, str(path))


def default_study() -> StudyDefinition:
    """The main job on the embedded defaults: the default run-up / run-down over
    400-1400 rad/s in 10 rad/s steps (``parameters.json``, section ``sweep``)."""
    return parse_study(
        {"study": {"name": "defaults", "description": "run-up / run-down at the default parameters"}},
        "<defaults>",
    )
