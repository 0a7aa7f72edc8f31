"""A study, defined once: what it varies, about which base, over which speeds, how.

:func:`define_study` validates everything a study needs before anything is
allocated or compiled (axes, base parameters and their overrides, every grid point,
speeds, solver settings, options) and returns a frozen :class:`StudyDefinition`,
which :func:`~dualrotor_jax._study.run.run_study` consumes as it is. A study file
(:mod:`~dualrotor_jax._study.study_file`) and Python arguments build the same object.
Its :meth:`~StudyDefinition.to_record` is what a result stores in ``attrs["study"]``;
:meth:`StudyDefinition.from_record` re-creates the same study from it.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._engine.config import SweepConfig
from .._engine.schedule import check_speeds
from .._params.errors import InputError
from .._params.groups import Params, default_params, overrides_of
from .._params.units import angular_speed
from .._results.dataset import ORDER_VARIABLES, VARIABLES
from .._results.display import RESULT_SYMBOLS
from .._thermal.response import THERMAL_VARIABLES, check_thermal_method
from .._version import __version__
from .axes import MODES, StudyAxis, axis_points, build_axes, check_zip_points
from .plan import StudyPlan, build_plan
from .size import check_size

__all__ = ["StudyDefinition", "define_study", "GridPointError"]


class GridPointError(InputError):
    """A grid value that is not a valid parameter value about the study's base;
    ``key`` is the axis."""

    def __init__(self, key: str, message: str):
        super().__init__(message)
        self.key = key


@dataclass(frozen=True)
class StudyDefinition:
    """A validated study. Build it with :func:`define_study` (or read one with
    :func:`~dualrotor_jax.read_study`); run it with :meth:`run`.

    Attributes
    ----------
    name, description : str
        Recorded in the result; ``name`` also names the CLI's default output.
    mode : {"product", "zip", "one-at-a-time"}
        How the axes combine.
    axes : tuple of StudyAxis
        The varied parameters and their values (SI units), in order.
    speeds : numpy.ndarray (rad/s)
        LP speeds of the run-up, strictly increasing.
    base : Params
        The parameter set the axes vary (the defaults with ``overrides`` applied).
    overrides : dict
        The base's overrides of the defaults (SI units, field names): the ``[params]``
        of a study file, or what a Python ``params=`` set changes.
    config : SweepConfig
        Step rule and windows.
    chunk_size : int
        Dynamic members integrated per compiled call.
    thermal_method : {"direct", "gauss-seidel"}
        Solver of the thermal network, Eq. (8).
    plot_vars : tuple of str
        What ``dualrotor run --plot`` and ``dualrotor plot`` draw.
    jump_resolution : float or None
        The speed step (rad/s) ``dualrotor run`` refines the jumps to
        (:func:`~dualrotor_jax.refine_jumps`; ``[jumps] resolution``); None: no refinement.
        Not part of the dynamics (nor of the digest).
    jump_replicas : int
        Continuations per jump of that refinement (``[jumps] replicas``; default 1),
        each from the stored state perturbed (:func:`~dualrotor_jax.refine_jumps`).
        Not part of the digest.
    source : str
        The file it came from, if any (not part of the record).
    plan : StudyPlan
        Its views and distinct dynamic members, every grid point validated
        (:func:`~dualrotor_jax._study.plan.build_plan`; not part of the record).
    """

    name: str
    mode: str
    axes: tuple
    speeds: np.ndarray
    base: Params
    overrides: dict
    config: SweepConfig
    chunk_size: int = 64
    thermal_method: str = "direct"
    description: str = ""
    plot_vars: tuple = ()
    jump_resolution: float | None = None
    jump_replicas: int = 1
    source: str = ""
    plan: StudyPlan | None = field(default=None, compare=False, repr=False)

    # -- views of the definition -----------------------------------------------------
    @property
    def grid(self) -> dict:
        """``{parameter: [values]}`` in SI units."""
        return {a.name: list(a.values) for a in self.axes}

    @cached_property
    def base_record(self) -> dict:
        """The base's parameter record (``Params.to_dict``), computed once; callers copy
        before changing it."""
        return self.base.to_dict()

    def to_record(self) -> dict:
        """Everything needed to re-run the study (JSON-able, SI units)."""
        return {
            "name": self.name,
            "description": self.description,
            "mode": self.mode,
            "grid": self.grid,
            "units": {a.name: a.meta.unit for a in self.axes},
            "speeds_rad_s": self.speeds.tolist(),
            "params": dict(self.overrides),
            "solver": self.config.to_dict(),
            "chunk_size": int(self.chunk_size),
            "thermal_method": self.thermal_method,
            "plot_vars": list(self.plot_vars),
            **({} if self.jump_resolution is None else {"jump_resolution_rad_s": self.jump_resolution}),
            **({} if self.jump_replicas == 1 else {"jump_replicas": self.jump_replicas}),
        }

    @classmethod
    def from_record(cls, record: Mapping | str) -> StudyDefinition:
        """The study a result's ``attrs["study"]`` (a dict or its JSON) describes."""
        r = json.loads(record) if isinstance(record, str) else dict(record)
        return define_study(
            r.get("grid", {}),
            r["speeds_rad_s"],
            overrides=r.get("params", {}),
            mode=r.get("mode", "product"),
            config=SweepConfig.from_dict(r.get("solver", {})),
            chunk_size=r.get("chunk_size", 64),
            thermal_method=r.get("thermal_method", "direct"),
            name=r.get("name", ""),
            description=r.get("description", ""),
            plot_vars=r.get("plot_vars", ()),
            jump_resolution=r.get("jump_resolution_rad_s"),
            jump_replicas=r.get("jump_replicas", 1),
        )

    def digest(self) -> str:
        """Hash of everything that determines the result, and the package version
        (a checkpoint is resumed only into the study it was written for)."""
        payload = {k: v for k, v in self.to_record().items()
                   if k not in ("name", "plot_vars", "jump_resolution_rad_s", "jump_replicas")}
        payload["base_parameters"] = {k: e["value"] for k, e in self.base_record.items()}
        payload["version"] = __version__
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]

    def replace(self, **changes) -> StudyDefinition:
        """A copy with some parts changed (any argument of :func:`define_study`:
        ``chunk_size=``, ``speeds=``, ``grid=``, ``params=``, ...), validated again."""
        parts = {
            "grid": self.grid, "speeds": self.speeds, "overrides": self.overrides, "mode": self.mode,
            "config": self.config, "chunk_size": self.chunk_size, "thermal_method": self.thermal_method,
            "name": self.name, "description": self.description, "plot_vars": self.plot_vars, "source": self.source,
            "jump_resolution": self.jump_resolution, "jump_replicas": self.jump_replicas,
        }
        if "params" in changes:
            parts.pop("overrides")
        parts.update(changes)
        return define_study(parts.pop("grid"), parts.pop("speeds"), **parts)

    def run(self, **options):
        """Run the study: :func:`~dualrotor_jax.run_study` with this definition
        (``output=``, ``resume=``, ``overwrite=``, ``executor=``, ``threads=``,
        ``progress=``, ``report=``)."""
        from .run import run_study  # run imports this module: the one real cycle

        return run_study(self, **options)


#: What a study can plot: every result variable that is a function of speed and
#: direction (``[plot] vars``, ``dualrotor run --plot``).
PLOTTABLE = (tuple(v for v in VARIABLES if v not in ("steps_per_speed", "dt_settle", "dt_record"))
             + tuple(ORDER_VARIABLES) + tuple(THERMAL_VARIABLES))


def _check_int(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{name}: expected an integer >= {minimum}, got {value!r}.")
    return int(value)


def check_plot_vars(plot_vars) -> tuple:
    """The names of ``[plot] vars`` / ``plot_vars``, each a variable a result can plot."""
    if isinstance(plot_vars, str) or not all(isinstance(v, str) for v in plot_vars):
        raise InputError(f"plot_vars: expected a list of variable names, got {plot_vars!r}.")
    for v in plot_vars:  # a variable name, or its paper symbol (F_b), as `dualrotor plot --var` reads it
        if v not in PLOTTABLE and RESULT_SYMBOLS.get(v) not in PLOTTABLE:
            close = difflib.get_close_matches(v, PLOTTABLE + tuple(RESULT_SYMBOLS), n=1, cutoff=0.5)
            hint = f" Did you mean {close[0]!r}?" if close else f" Plottable: {', '.join(PLOTTABLE)}."
            raise InputError(f"plot_vars: no result variable {v!r}.{hint}")
    return tuple(plot_vars)


def check_jump_resolution(value) -> float | None:
    """``jump_resolution`` / ``[jumps] resolution``: None, or a speed > 0 in rad/s
    (a number, or a string with units such as ``"1 rad/s"``)."""
    if value is None:
        return None
    speed = angular_speed(value, name="jump_resolution")
    if not (math.isfinite(speed) and speed > 0):
        raise InputError(f"jump_resolution = {value!r}: must be a speed > 0 (rad/s).")
    return float(speed)


def _check_base(params, overrides, allow_out_of_bounds) -> tuple[Params, dict]:
    if params is not None and overrides:
        raise InputError("give either params= (a Params set) or overrides= (names and values), not both.")
    if not isinstance(allow_out_of_bounds, (bool, np.bool_)):
        raise InputError(f"allow_out_of_bounds = {allow_out_of_bounds!r}: expected true or false (a boolean).")
    if params is None:
        if not isinstance(overrides, Mapping):
            raise TypeError(f"overrides: expected a mapping of parameter names to values, got {type(overrides).__name__}.")
        if allow_out_of_bounds:  # before the overrides, which it admits
            overrides = {"allow_out_of_bounds": True, **overrides}
        base = default_params(**overrides)
        return base, overrides_of(base, names=list(overrides))
    if not isinstance(params, Params) or params.batch_shape != ():
        raise TypeError("params: expected one Params set (the base of the study).")
    if allow_out_of_bounds:
        params = params.replace(allow_out_of_bounds=True)
    return params, overrides_of(params)


def _check_points(base: Params, axes: Sequence[StudyAxis]) -> None:
    """Every grid value by itself about this base (errors name the axis and the point)."""
    for a in axes:
        for point in axis_points([a]):
            try:
                base.replace(**point)
            except InputError as exc:
                raise GridPointError(a.name, f"grid point {point}: {exc}") from None


def _plan(mode: str, axes: tuple, base: Params) -> StudyPlan:
    """The study's plan, every grid point validated once; a refused value is named
    with its axis (a value refused by itself first, else the combination)."""
    try:
        return build_plan(mode, axes, base)
    except InputError as exc:
        _check_points(base, axes)  # only on refusal: which axis holds a bad value
        raise GridPointError(axes[0].name if axes else "", str(exc)) from None


def _check_mode(mode: str, axes: Sequence[StudyAxis]) -> None:
    if mode == "zip" and axes:
        lengths = {a.name: len(a.values) for a in axes}
        if len(set(lengths.values())) > 1:
            raise InputError(f"grid: zip mode needs lists of equal length, got {lengths}.")
        check_zip_points(axes)
    if mode == "one-at-a-time" and not axes:
        raise InputError("grid: one-at-a-time mode needs at least one parameter.")


def define_study(
    grid: Mapping[str, Sequence],
    speeds,
    *,
    params: Params | None = None,
    overrides: Mapping | None = None,
    mode: str = "product",
    config: SweepConfig | None = None,
    chunk_size: int = 64,
    thermal_method: str = "direct",
    name: str = "",
    description: str = "",
    plot_vars: Sequence[str] = (),
    source: str = "",
    allow_out_of_bounds: bool = False,
    jump_resolution=None,
    jump_replicas: int = 1,
) -> StudyDefinition:
    """Validate a study's parts into a :class:`StudyDefinition` (the one place a study
    is validated, every grid point included: the definition carries its plan). ``params`` (a base set) or ``overrides`` (of the defaults, by
    name or symbol, values with units) give the base; the other arguments are those
    of :func:`~dualrotor_jax.run_study`; ``allow_out_of_bounds=True`` admits base and
    grid values outside the physical bounds (:mod:`~dualrotor_jax._params.bounds`)
    and is recorded with the overrides. The size of the results is checked from the
    axis lengths before any grid point is built. Raises
    :class:`~dualrotor_jax.InputError` (a ``ValueError``) or ``TypeError`` naming the
    argument."""
    if not isinstance(mode, str) or mode not in MODES:
        raise InputError(f"mode: {mode!r} is not one of {', '.join(MODES)}.")
    chunk_size = _check_int("chunk_size", chunk_size, 1)
    thermal_method = check_thermal_method(thermal_method)
    config = SweepConfig() if config is None else config
    if not isinstance(config, SweepConfig):
        raise TypeError(f"config: expected SweepConfig, got {type(config).__name__}.")
    for label, text in (("name", name), ("description", description)):
        if not isinstance(text, str):
            raise InputError(f"{label}: expected a string, got {text!r}.")
    plot_vars = check_plot_vars(plot_vars)
    jump_resolution = check_jump_resolution(jump_resolution)
    jump_replicas = _check_int("jump_replicas", jump_replicas, 1)
    base, recorded = _check_base(params, {} if overrides is None else overrides, allow_out_of_bounds)
    speeds = check_speeds(speeds, allow_out_of_bounds=base.allow_out_of_bounds)
    axes = tuple(build_axes(grid, mode))
    _check_mode(mode, axes)
    check_size(mode, axes, speeds.size)  # from the axis lengths: nothing built yet
    return StudyDefinition(
        name=name, mode=mode, axes=axes, speeds=speeds, base=base, overrides=recorded, config=config,
        chunk_size=chunk_size, thermal_method=thermal_method, description=description,
        plot_vars=plot_vars, jump_resolution=jump_resolution, jump_replicas=jump_replicas, source=str(source), plan=_plan(mode, axes, base),
    )
