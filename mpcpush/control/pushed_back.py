"""An object pushed at the robot: told from the arm impedance and the measured hand force.

The arm impedance is two-sided (eq 3): an object pushed toward the robot harder than ``f_xd``
drives the hands back at ``(f_x - f_xd) / c``, down to the arms' reach. :func:`pushed_back`
tells that case (the hands yield faster than :data:`YIELD_SPEED`, or the measured force is above
:data:`PUSHED_BACK` times ``f_xd``); the stop-and-push gait does not let go of such an object
for a capture step (:mod:`mpcpush.control.capture_step`): with the hands off it, it would be
driven into the robot.
"""

from __future__ import annotations

import numpy as np

from mpcpush.control.impedance import ArmImpedance

YIELD_SPEED = 0.005
"""[m/s]: hands moving back faster than this (eq 4's last step) are being pushed back."""
PUSHED_BACK = 1.15
"""[-]: a measured hand force above this times ``f_xd`` is an object pushed at the robot."""


def pushed_back(impedance: ArmImpedance, force: np.ndarray | None, desired_force: float) -> bool:
    """Whether the object pushes the hands back: they yield (eq 3) faster than :data:`YIELD_SPEED`
    or the measured force ``force`` [N] exceeds :data:`PUSHED_BACK` ``desired_force``."""
    if force is None:
        return False
    return impedance.velocity < -YIELD_SPEED or float(force[0]) > PUSHED_BACK * desired_force
