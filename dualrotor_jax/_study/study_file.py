"""Study files (TOML): what to vary, over which speeds, with which solver settings.

::

    [study]
    name = "fig15-clearance"
    mode = "product"            # or "zip", "one-at-a-time"
    allow_out_of_bounds = false # true admits values outside the physical bounds
    [grid]
    delta0 = ["3 um", "5 um", "8 um", "10 um"]
    [speeds]
    start = "400 rad/s"
    stop = "1400 rad/s"
    step = "10 rad/s"           # or: values = [400, 410, ...]; also "rpm", "Hz" (x 2 pi)
    [params]                    # overrides of the defaults, by name or paper symbol
    lam = 1.2
    [solver]                    # optional overrides of SweepConfig
    settle_time = "0.35 s"
    orders = [[-1, 2]]          # tracked besides 1xLP and 1xHP: 2 omega2 - omega1
    [plot]                      # optional: what `dualrotor run --plot` draws
    vars = ["dynamic_load", "T_r"]
    [jumps]                     # optional: `dualrotor run` refines the jump speeds
    resolution = "1 rad/s"      # (dualrotor_jax.refine_jumps)
    replicas = 32               # optional: perturbed continuations per jump (default 1)

Files are parsed with :mod:`tomllib` only (no code is ever evaluated). Every
problem is reported as one :class:`StudyFileError` line naming the file, the
section and the key, before anything is compiled. Values are never coerced across
types: a boolean is not a number, a string is not a boolean, a float is not an
integer; numbers are SI (speeds rad/s), strings carry units.
"""

from __future__ import annotations

import difflib
import pathlib
import tomllib

import numpy as np

from .._engine.config import SweepConfig
from .._engine.schedule import check_speeds
from .._params.errors import InputError
from .._params.groups import OPTIONS, default_params, resolve_name
from .._params.limits import check_refinement, speed_range
from .._params.spec import default_speeds
from .._params.units import angular_speed, to_unit
from .._thermal.response import check_thermal_method
from .axes import MODES, build_axes
from .definition import GridPointError, StudyDefinition, check_jump_resolution, check_plot_vars, define_study
from .shipped import shipped_studies, shipped_study

__all__ = ["StudyDefinition", "StudyFileError", "read_study", "parse_study", "default_study"]

_SECTIONS = {
    "study": {"name", "mode", "description", "chunk_size", "thermal_method", "allow_out_of_bounds"},
    "grid": None,  # parameter names, checked separately
    "speeds": {"start", "stop", "step", "values"},
    "params": None,
    "solver": {"steps_per_period", "max_dt", "settle_time", "record_revolutions", "amplitude_bound", "orders"},
    "plot": {"vars"},
    "jumps": {"resolution", "replicas"},
}
_SOLVER_UNITS = {"max_dt": "s", "settle_time": "s", "amplitude_bound": "m"}
_SOLVER_INTS = {"steps_per_period", "record_revolutions"}


class StudyFileError(InputError):
    """A study file is invalid; the message is one line naming file, section and key."""


def _suggest(word, choices) -> str:
    close = difflib.get_close_matches(str(word), list(choices), n=1, cutoff=0.5)
    return f" Did you mean {close[0]!r}?" if close else ""


def _err(path, where, msg) -> StudyFileError:
    return StudyFileError(f"{path}: {where}: {msg}")


def _within(path, where: str, parse, *args):
    """``parse(*args)``, any refusal re-raised as one line naming ``where``."""
    try:
        return parse(*args)
    except InputError as exc:
        raise _err(path, where, str(exc)) from None


def _speed_range(path, sec: dict) -> np.ndarray:
    """``start``/``stop``/``step`` (``stop`` included), counted before anything is allocated."""
    missing = {"start", "stop", "step"} - set(sec)
    if missing:
        raise _err(path, "[speeds]", f"missing {', '.join(sorted(missing))} (or give 'values').")
    start, stop, step = (
        _within(path, f"[speeds] {k}", lambda k=k: angular_speed(sec[k], name=f"speeds.{k}")) for k in ("start", "stop", "step")
    )
    return _within(path, "[speeds]", speed_range, start, stop, step, "start, stop, step")


def _parse_speeds(path, sec: dict, allow_out_of_bounds: bool) -> np.ndarray:
    def checked(speeds):
        return check_speeds(speeds, allow_out_of_bounds=allow_out_of_bounds)

    if "values" in sec:
        if set(sec) - {"values"}:
            raise _err(path, "[speeds]", "give either 'values' or 'start'/'stop'/'step', not both.")
        vals = sec["values"]
        if not isinstance(vals, list) or not vals:
            raise _err(path, "[speeds] values", f"expected a non-empty list of speeds, got {vals!r}.")
        return _within(path, "[speeds] values", checked, vals)
    return _within(path, "[speeds]", checked, _speed_range(path, sec))


def _parse_solver(path, sec: dict) -> dict:
    out = {}
    for key, value in sec.items():
        where = f"[solver] {key}"
        if key == "orders":
            ok = isinstance(value, list) and all(
                isinstance(o, list) and len(o) == 2 and all(isinstance(c, int) and not isinstance(c, bool) for c in o) for o in value
            )
            if not ok:
                raise _err(path, where, f"expected a list of [p, q] integer pairs (orders p omega1 + q omega2), got {value!r}.")
            out[key] = tuple(tuple(o) for o in value)
        elif key in _SOLVER_INTS:
            if not isinstance(value, int) or isinstance(value, bool):
                raise _err(path, where, f"expected an integer, got {value!r}.")
            out[key] = value
        else:
            out[key] = float(_within(path, where, lambda: to_unit(value, _SOLVER_UNITS[key], name=f"solver.{key}")))
        _within(path, where, lambda: SweepConfig(**{key: out[key]}))
    return out


def _check_sections(path, raw: dict) -> None:
    for sec, value in raw.items():
        if sec not in _SECTIONS:
            raise _err(path, f"[{sec}]", f"unknown section.{_suggest(sec, _SECTIONS)}")
        if not isinstance(value, dict):
            raise _err(path, f"[{sec}]", f"expected a table, got {value!r}.")
        allowed = _SECTIONS[sec]
        if allowed is not None:
            for key in value:
                if key not in allowed:
                    raise _err(path, f"[{sec}] {key}", f"unknown key.{_suggest(key, allowed)}")


def _parse_options(path, study: dict) -> dict:
    """The [study] table: name, mode, description, chunk_size, thermal_method, allow_out_of_bounds."""
    name = study.get("name", pathlib.Path(path).stem)
    if not isinstance(name, str) or not name.strip() or not name.isprintable():
        raise _err(path, "[study] name", f"expected a non-empty one-line string, got {name!r}.")
    mode = study.get("mode", "product")
    if not isinstance(mode, str) or mode not in MODES:
        raise _err(path, "[study] mode", f"{mode!r} is not one of {', '.join(MODES)}.{_suggest(mode, MODES)}")
    chunk = study.get("chunk_size", 64)
    if not isinstance(chunk, int) or isinstance(chunk, bool) or chunk < 1:
        raise _err(path, "[study] chunk_size", f"expected an integer >= 1, got {chunk!r}.")
    method = _within(path, "[study] thermal_method", check_thermal_method, study.get("thermal_method", "direct"))
    description = study.get("description", "")
    if not isinstance(description, str):
        raise _err(path, "[study] description", f"expected a string, got {description!r}.")
    allow = study.get("allow_out_of_bounds", False)
    if not isinstance(allow, bool):
        raise _err(path, "[study] allow_out_of_bounds", f"expected true or false, got {allow!r}.")
    return {
        "name": name, "mode": mode, "chunk_size": chunk, "thermal_method": method, "description": description,
        "allow_out_of_bounds": allow,
    }


def _parse_params(path, sec: dict, allow_out_of_bounds: bool) -> dict:
    """The [params] overrides, each key checked alone (so that the error names it),
    then all together (rules that tie parameters, e.g. r_o > r_i)."""
    for key, value in sec.items():  # a count in TOML is an integer: 24, not 24.0
        if key not in OPTIONS and isinstance(value, float) and _within(path, f"[params] {key}", resolve_name, key).rule.startswith("count"):
            raise _err(path, f"[params] {key}", f"expected a whole number (a count), got {value!r}; write {value:.0f}.")
    options = {k: v for k, v in sec.items() if k in OPTIONS}
    for key, value in options.items():
        if not isinstance(value, bool):  # "false" is a string, not false
            raise _err(path, f"[params] {key}", f"expected true or false, got {value!r}.")
    if allow_out_of_bounds:
        options["allow_out_of_bounds"] = True
    for key, value in sec.items():
        if isinstance(value, (list, dict)):
            raise _err(path, f"[params] {key}", f"expected one value, got {value!r}; vary a parameter in [grid].")
        _within(path, f"[params] {key}", lambda: default_params(**{**options, key: value}))
    _within(path, "[params]", lambda: default_params(**{**sec, **options}))
    return dict(sec)


def _parse_grid(path, grid: dict, mode: str) -> dict:
    for key, values in grid.items():
        _within(path, f"[grid] {key}", build_axes, {key: values}, mode)
        counts = isinstance(values, list) and _within(path, f"[grid] {key}", resolve_name, key).rule.startswith("count")
        if counts and any(isinstance(v, float) for v in values):
            raise _err(path, f"[grid] {key}", f"expected whole numbers (counts), got {values!r}.")
    return grid


def _check_given_once(path, grid: dict, params: dict) -> None:
    """A parameter is varied in [grid] or fixed in [params], not both."""
    varied = {resolve_name(k).name: k for k in grid}
    for key in params:
        if key in OPTIONS:
            continue
        name = _within(path, f"[params] {key}", resolve_name, key).name
        if name in varied:
            raise _err(path, f"[params] {key}", f"the parameter {name!r} is also varied in [grid] ({varied[name]!r}); "
                       "give it in one of the two.")


def parse_study(raw: dict, path: str = "<study>") -> StudyDefinition:
    """Validate a parsed TOML mapping into a :class:`StudyDefinition`; every problem
    is one :class:`StudyFileError` naming the file, the section and the key."""
    if not raw:
        raise StudyFileError(f"{path}: an empty study file (no section): nothing to run; give at least [study] "
                             "name and a [grid] or [params] (`dualrotor run` without a file runs the default study).")
    _check_sections(path, raw)
    options = _parse_options(path, raw.get("study", {}))
    grid = _parse_grid(path, raw.get("grid", {}), options["mode"])
    _check_given_once(path, grid, raw.get("params", {}))
    overrides = _parse_params(path, raw.get("params", {}), options["allow_out_of_bounds"])
    speeds = _parse_speeds(path, raw["speeds"], options["allow_out_of_bounds"]) if "speeds" in raw else default_speeds()
    config = SweepConfig(**_parse_solver(path, raw.get("solver", {})))
    plot_vars = raw.get("plot", {}).get("vars", [])
    if not isinstance(plot_vars, list):
        raise _err(path, "[plot] vars", f"expected a list of variable names, got {plot_vars!r}.")
    _within(path, "[plot] vars", check_plot_vars, plot_vars)
    resolution = _within(path, "[jumps] resolution", check_jump_resolution, raw.get("jumps", {}).get("resolution"))
    if resolution is not None:
        _within(path, "[jumps] resolution", check_refinement, resolution, speeds, "resolution")
    replicas = raw.get("jumps", {}).get("replicas", 1)
    if isinstance(replicas, bool) or not isinstance(replicas, int) or replicas < 1:
        raise _err(path, "[jumps] replicas", f"expected a whole number >= 1, got {replicas!r}.")
    try:  # every grid value must also be a valid parameter value about this base
        return define_study(
            grid, speeds, overrides=overrides, config=config, plot_vars=tuple(plot_vars), source=str(path),
            jump_resolution=resolution, jump_replicas=replicas, **options,
        )
    except GridPointError as exc:
        raise _err(path, f"[grid] {exc.key}", str(exc)) from None
    except InputError as exc:  # what is left concerns the grid as a whole: zip lengths, size
        raise _err(path, "[grid]", str(exc)) from None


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
