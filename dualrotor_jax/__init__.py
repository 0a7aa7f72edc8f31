"""dualrotor-jax: nonlinear dynamics and thermal behaviour of the inter-shaft roller
bearing of an aero-engine dual-rotor system (Gao, Hou, Chen et al., Nonlinear
Dynamics), as whole parametric studies in one call.

Float64: every public entry point runs under ``jax.enable_x64(True)`` and returns
NumPy/xarray float64 results, leaving the caller's JAX session as it was (see
``dualrotor_jax._engine.x64``).

The public names are loaded on first use (PEP 562 module ``__getattr__``):
``import dualrotor_jax`` imports no JAX, xarray, plotting or unit registry, so a
command that refuses its input answers at once; ``dualrotor_jax.plot_map`` imports
matplotlib the first time it is read.
"""

from __future__ import annotations

import importlib as _importlib
import logging as _logging
from typing import TYPE_CHECKING

from ._startup import stop_at_once_while_starting as _stop_at_once_while_starting

_stop_at_once_while_starting()  # the command only: Ctrl-C during the imports that follow

from ._version import __version__ as __version__

#: Each public name, by the module that defines it.
_EXPORTS: dict[str, tuple[str, ...]] = {
    "._params.groups": (
        "BearingParams", "OperatingParams", "Params", "RotorParams", "ThermalParams",
        "default_params", "parameter_table", "parameter_metadata", "format_parameter_table", "resolve_name",
    ),
    "._params.batch": ("stack_params", "unstack_params"),
    "._params.units": ("to_unit", "angular_speed"),
    "._params.errors": ("InputError",),
    "._params.bounds": ("BOUNDS",),
    "._physics.bearing": ("RollerGeometry", "bearing_force", "hertz_contact", "roller_geometry"),
    "._physics.rotor": ("SpeedCase", "cage_speed", "gravity_equilibrium", "rotor_vector_field", "speed_case"),
    "._engine.config": ("SweepConfig",),
    "._engine.cache": ("enable_compilation_cache",),
    "._engine.rk4": ("RK4",),
    "._engine.status": ("Status",),
    "._results.dataset": ("params_from_dataset",),
    "._results.files": ("load", "save"),
    "._thermal.response": ("ThermalFlag", "thermal_response"),
    "._thermal.resistances": ("ThermalOptions",),
    "._analysis.jumps": ("find_jumps", "jump_table"),
    "._analysis.refine": ("refine_jumps",),
    "._analysis.campbell": ("campbell", "critical_speeds"),
    "._analysis.jump_report": ("jump_frame",),
    "._analysis.operating_point": ("analyze_point", "classify_response"),
    "._study.sweep": ("sweep",),
    "._study.run": ("run_study",),
    "._study.basin": ("basin_stability",),
    "._study.definition": ("StudyDefinition", "define_study"),
    "._study.study_file": ("read_study",),
    "._plot.operating_point": ("plot_branches", "plot_orbits", "plot_response"),
    "._plot.sweep": ("sweep_figure",),
    "._plot.campbell": ("plot_campbell",),
    "._plot.maps": ("plot_map",),
    "._plot.orders": ("plot_bode", "plot_polar", "plot_order_map"),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = ["__version__", *_MODULE_OF]


def __getattr__(name: str):
    """Import the module that defines the public ``name`` on first use, and keep it."""
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(_importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # what static type checkers and IDEs see: the same names, eagerly
    from ._params.groups import format_parameter_table as format_parameter_table
    from ._params.groups import parameter_metadata as parameter_metadata
    from ._study.basin import basin_stability as basin_stability
    from ._analysis.campbell import campbell as campbell
    from ._analysis.campbell import critical_speeds as critical_speeds
    from ._analysis.jump_report import jump_frame as jump_frame
    from ._analysis.jumps import find_jumps as find_jumps
    from ._analysis.jumps import jump_table as jump_table
    from ._analysis.operating_point import analyze_point as analyze_point
    from ._analysis.operating_point import classify_response as classify_response
    from ._analysis.refine import refine_jumps as refine_jumps
    from ._engine.cache import enable_compilation_cache as enable_compilation_cache
    from ._engine.config import SweepConfig as SweepConfig
    from ._engine.rk4 import RK4 as RK4
    from ._engine.status import Status as Status
    from ._params.batch import stack_params as stack_params
    from ._params.batch import unstack_params as unstack_params
    from ._params.bounds import BOUNDS as BOUNDS
    from ._params.errors import InputError as InputError
    from ._params.groups import BearingParams as BearingParams
    from ._params.groups import OperatingParams as OperatingParams
    from ._params.groups import Params as Params
    from ._params.groups import RotorParams as RotorParams
    from ._params.groups import ThermalParams as ThermalParams
    from ._params.groups import default_params as default_params
    from ._params.groups import parameter_table as parameter_table
    from ._params.groups import resolve_name as resolve_name
    from ._params.units import angular_speed as angular_speed
    from ._params.units import to_unit as to_unit
    from ._physics.bearing import RollerGeometry as RollerGeometry
    from ._physics.bearing import bearing_force as bearing_force
    from ._physics.bearing import hertz_contact as hertz_contact
    from ._physics.bearing import roller_geometry as roller_geometry
    from ._physics.rotor import SpeedCase as SpeedCase
    from ._physics.rotor import cage_speed as cage_speed
    from ._physics.rotor import gravity_equilibrium as gravity_equilibrium
    from ._physics.rotor import rotor_vector_field as rotor_vector_field
    from ._physics.rotor import speed_case as speed_case
    from ._plot.campbell import plot_campbell as plot_campbell
    from ._plot.maps import plot_map as plot_map
    from ._plot.operating_point import plot_branches as plot_branches
    from ._plot.operating_point import plot_orbits as plot_orbits
    from ._plot.operating_point import plot_response as plot_response
    from ._plot.orders import plot_bode as plot_bode
    from ._plot.orders import plot_order_map as plot_order_map
    from ._plot.orders import plot_polar as plot_polar
    from ._plot.sweep import sweep_figure as sweep_figure
    from ._results.dataset import params_from_dataset as params_from_dataset
    from ._results.files import load as load
    from ._results.files import save as save
    from ._study.definition import StudyDefinition as StudyDefinition
    from ._study.definition import define_study as define_study
    from ._study.run import run_study as run_study
    from ._study.study_file import read_study as read_study
    from ._study.sweep import sweep as sweep
    from ._thermal.resistances import ThermalOptions as ThermalOptions
    from ._thermal.response import ThermalFlag as ThermalFlag
    from ._thermal.response import thermal_response as thermal_response

# Silent unless the application configures logging (``logging.basicConfig(level=logging.INFO)``
# shows what ran, how long it took and where files went; ``dualrotor -v`` does it).
_logging.getLogger("dualrotor_jax").addHandler(_logging.NullHandler())
