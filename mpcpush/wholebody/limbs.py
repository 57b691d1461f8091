"""Limb lengths of a robot profile, from its kinematics at zero angles (placo / pinocchio).

The reach checks of the walking and pushing jobs need a leg length (hip to ankle, the legs
straight), the distance between the hips, and the arm reach (shoulder to palm centre, the arm
stretched). Every profile lists its legs hip to ankle and its arms shoulder to wrist
(:mod:`models.profile`), so these are read off the model instead of being constants:

- leg length: distance from the first to the last leg joint at zero angles (the legs of the
  robots here are straight at zero: the built-in robot's 0.30 + 0.30 m);
- hip width: lateral distance between the first joints of both legs;
- arm reach: ``push.arm_reach`` if the profile states it, else the sum of the distances between
  successive arm joints and the palm frame at zero angles (an upper bound, exact when the joint
  origins line up with the arm stretched, as on the built-in robot: 0.25 + 0.22 + 0.04 m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import placo

from mpcpush.models.profile import HAND_FRAMES, RobotProfile


@dataclass(frozen=True)
class LimbLengths:
    """Leg and arm geometry [m] (see the module docstring)."""

    leg_length: float
    hip_width: float
    arm_reach: float


def _origins(robot: placo.HumanoidRobot, names: tuple[str, ...] | list[str]) -> np.ndarray:
    return np.array([robot.get_T_world_frame(n)[:3, 3] for n in names])


def limb_lengths(robot: placo.HumanoidRobot, profile: RobotProfile) -> LimbLengths:
    """Limb lengths of ``robot`` (a placo robot of ``profile``); its state is left unchanged."""
    saved = robot.state.q.copy()
    try:
        q = saved.copy()
        q[7:] = 0.0
        robot.state.q = q
        robot.update_kinematics()
        legs = [_origins(robot, profile.limbs[leg]) for leg in ("left_leg", "right_leg")]
        leg = max(float(np.linalg.norm(p[-1] - p[0])) for p in legs)
        hips = abs(float(legs[0][0][1] - legs[1][0][1]))
        reach = profile.push.arm_reach
        if reach is None:
            arms = [(profile.limbs[arm], hand) for arm, hand in zip(("left_arm", "right_arm"), HAND_FRAMES,
                                                                     strict=True)]
            reach = min((float(np.sum(np.linalg.norm(np.diff(_origins(robot, [*joints, hand]), axis=0),
                                                     axis=1)))
                         for joints, hand in arms if joints), default=0.0)  # no arms: no reach
    finally:
        robot.state.q = saved
        robot.update_kinematics()
    return LimbLengths(leg, hips, reach)
