"""The signals recorded at an operating point: the state's displacements and tilts,
and the bearing force of Eq. (2), with their units; which of them are analysed.

The state is Eq. (1)'s: 8 displacements and tilts then their 8 velocities
(:data:`~dualrotor_jax._physics.rotor.N_DOF` = 8).
"""

from __future__ import annotations

import numpy as np

from ..._physics.rotor import N_DOF

__all__ = [
    "STATE_SIGNALS",
    "FORCE_SIGNALS",
    "SPECTRAL_SIGNALS",
    "DISPLACEMENTS",
    "SECTION_DOFS",
    "unit_of",
    "section_coordinates",
]

#: Time-history signals of the state: name -> (state index, units, long_name).
STATE_SIGNALS = {
    "x1": (0, "m", "LP rotor displacement x1 (vertical)"),
    "y1": (1, "m", "LP rotor displacement y1 (horizontal)"),
    "theta_x": (2, "rad", "LP rotor tilt theta_x"),
    "theta_y": (3, "rad", "LP rotor tilt theta_y"),
    "x2": (4, "m", "HP rotor displacement x2 (vertical)"),
    "y2": (5, "m", "HP rotor displacement y2 (horizontal)"),
    "phi_x": (6, "rad", "HP rotor tilt phi_x"),
    "phi_y": (7, "rad", "HP rotor tilt phi_y"),
}
#: The bearing force on the HP rotor: name -> (units, long_name).
FORCE_SIGNALS = {
    "Fx": ("N", "bearing restoring force on the HP rotor, x (vertical), Eq. 2"),
    "Fy": ("N", "bearing restoring force on the HP rotor, y (horizontal), Eq. 2"),
}
#: Signals whose spectra and lines are computed.
SPECTRAL_SIGNALS = ("x1", "y1", "x2", "y2", "Fx", "Fy")
#: The translational displacements (m), whose variance scales the classifier.
DISPLACEMENTS = ("x1", "y1", "x2", "y2")
#: Translational dofs of the Poincare sections, with their state indices.
SECTION_DOFS = {"x1": 0, "y1": 1, "x2": 4, "y2": 5}


def unit_of(name: str) -> str:
    """Units of a recorded signal (``"m"``, ``"rad"`` or ``"N"``)."""
    return FORCE_SIGNALS[name][0] if name in FORCE_SIGNALS else STATE_SIGNALS[name][1]


def section_coordinates(states: np.ndarray):
    """``(positions, velocities)`` of the :data:`SECTION_DOFS` from states of shape
    ``(samples, 16)``: displacements (m) and their velocities (m/s), ``(samples, 4)``."""
    dofs = list(SECTION_DOFS.values())
    return states[:, dofs], states[:, [N_DOF + k for k in dofs]]
