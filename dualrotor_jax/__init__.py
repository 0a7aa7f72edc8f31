"""dualrotor-jax: nonlinear dynamics and thermal behaviour of the inter-shaft roller
bearing of an aero-engine dual-rotor system (Gao, Hou, Chen et al., Nonlinear
Dynamics), as whole parametric studies in one call.

Float64: every public entry point runs under ``jax.enable_x64(True)`` and returns
NumPy/xarray float64 results, leaving the caller's JAX session as it was (see
``dualrotor_jax._engine.x64``).
"""

from ._startup import stop_at_once_while_starting as _stop_at_once_while_starting

_stop_at_once_while_starting()  # the command only: Ctrl-C during the imports below

import logging as _logging  # noqa: E402

from ._version import __version__ as __version__

from ._physics.bearing import RollerGeometry as RollerGeometry
from ._physics.bearing import bearing_force as bearing_force
from ._physics.bearing import hertz_contact as hertz_contact
from ._physics.bearing import roller_geometry as roller_geometry
from ._engine.config import SweepConfig as SweepConfig
from ._engine.cache import enable_compilation_cache as enable_compilation_cache
from ._params.groups import BearingParams as BearingParams
from ._params.groups import OperatingParams as OperatingParams
from ._params.groups import Params as Params
from ._params.groups import RotorParams as RotorParams
from ._params.groups import ThermalParams as ThermalParams
from ._params.groups import default_params as default_params
from ._params.groups import parameter_table as parameter_table
from ._params.groups import parameter_metadata as parameter_metadata
from ._params.groups import format_parameter_table as format_parameter_table
from ._params.groups import resolve_name as resolve_name
from ._params.batch import stack_params as stack_params
from ._params.batch import unstack_params as unstack_params
from ._results.dataset import params_from_dataset as params_from_dataset
from ._physics.rotor import SpeedCase as SpeedCase
from ._physics.rotor import cage_speed as cage_speed
from ._physics.rotor import gravity_equilibrium as gravity_equilibrium
from ._physics.rotor import rotor_vector_field as rotor_vector_field
from ._physics.rotor import speed_case as speed_case
from ._engine.rk4 import RK4 as RK4
from ._engine.status import Status as Status
from ._study.sweep import sweep as sweep
from ._params.units import to_unit as to_unit
from ._params.units import angular_speed as angular_speed
from ._params.errors import InputError as InputError
from ._params.bounds import BOUNDS as BOUNDS
from ._results.files import load as load
from ._results.files import save as save
from ._analysis.jumps import find_jumps as find_jumps
from ._analysis.jumps import jump_table as jump_table
from ._analysis.refine import refine_jumps as refine_jumps
from ._analysis.campbell import campbell as campbell
from ._analysis.campbell import critical_speeds as critical_speeds
from ._analysis.jump_report import jump_frame as jump_frame
from ._study.run import run_study as run_study
from ._study.basin import basin_stability as basin_stability
from ._study.definition import StudyDefinition as StudyDefinition
from ._study.definition import define_study as define_study
from ._study.study_file import read_study as read_study
from ._thermal.response import ThermalFlag as ThermalFlag
from ._thermal.response import thermal_response as thermal_response
from ._thermal.resistances import ThermalOptions as ThermalOptions
from ._analysis.operating_point import analyze_point as analyze_point
from ._analysis.operating_point import classify_response as classify_response
from ._plot.operating_point import plot_branches as plot_branches
from ._plot.operating_point import plot_orbits as plot_orbits
from ._plot.sweep import sweep_figure as sweep_figure
from ._plot.operating_point import plot_response as plot_response
from ._plot.campbell import plot_campbell as plot_campbell
from ._plot.maps import plot_map as plot_map
from ._plot.orders import plot_bode as plot_bode
from ._plot.orders import plot_polar as plot_polar
from ._plot.orders import plot_order_map as plot_order_map

# Silent unless the application configures logging (``logging.basicConfig(level=logging.INFO)``
# shows what ran, how long it took and where files went; ``dualrotor -v`` does it).
_logging.getLogger("dualrotor_jax").addHandler(_logging.NullHandler())
