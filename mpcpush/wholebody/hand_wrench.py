r"""The hand force's generalized forces for the static feed-forward (eq 1's force on the arms).

A humanoid pushing with force :math:`f` (the paper's, the force the hands apply to the object,
world axes) receives :math:`-f` at the hands. In static equilibrium with the floor wrenches
:math:`w_i` (:mod:`~mpcpush.wholebody.feedforward`):

.. math:: g = S^T \tau + \sum_i J_i^T w_i - \sum_h J_h^T \frac{f}{n_h},

the force split evenly between the :math:`n_h` hand frames (:math:`J_h`: the linear rows of each
hand frame's Jacobian, world axes). The feed-forward then solves the floor wrenches and torques
for :math:`g + \sum_h J_h^T f / n_h` in place of :math:`g`: the arm joints carry the push
(without it their position servos hold it as a tracking error, 16 to 30 mm at 70 to 125 N on the
built-in robot) and the floor wrenches take the push's moment (eq 1 on the feet).
"""

from __future__ import annotations

import numpy as np
import placo

from mpcpush.models.profile import HAND_FRAMES


def hand_generalized_force(robot: placo.HumanoidRobot, force: np.ndarray,
                           frames: tuple[str, ...] = HAND_FRAMES) -> np.ndarray:
    """:math:`\\sum_h J_h^T f / n_h` [N, N m] (pinocchio ``v`` order) for the total hand force
    ``force`` (x, y, z) [N] the hands apply, at the robot's current kinematics."""
    share = np.asarray(force, dtype=float) / len(frames)
    out = np.zeros(robot.model.nv)
    for frame in frames:
        out += robot.frame_jacobian(frame, "local_world_aligned")[:3].T @ share
    return out
