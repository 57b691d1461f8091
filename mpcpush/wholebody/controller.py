"""The whole body: references and a measurement in, a joint command out.

Each control step: the DCM stabilizer corrects the COG reference from the measured COG
(:mod:`~mpcpush.wholebody.stabilizer`), one placo IK step moves the IK model towards the COG,
sole and hand targets (:mod:`~mpcpush.wholebody.ik`), and the static gravity feed-forward splits
the weight between the feet by the support share (:mod:`~mpcpush.wholebody.feedforward`). The
IK configuration is the position servos' target. No MuJoCo here: the plant takes the command.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import placo

from mpcpush.control.interface import FeetTarget, References
from mpcpush.errors import ControlError
from mpcpush.sim.measurement import JointCommand, Measurement
from mpcpush.wholebody.anchors import FootAnchors
from mpcpush.wholebody.feedforward import GravityFeedForward
from mpcpush.wholebody.ik import IKWeights, WholeBodyIK
from mpcpush.wholebody.stabilizer import DCMGains, DCMStabilizer


@dataclass(frozen=True)
class WholeBodyOptions:
    """Options of :class:`WholeBody`.

    Attributes:
        com_height: COM height of the IK target and of the LIPM in the stabilizer [m]; the
            home pose COM height if ``None``.
        stabilizer: DCM feedback gains.
        feedforward: apply the gravity feed-forward torques.
        moment_scale: length weighting foot moments in the feed-forward split [m].
        init_iterations: IK iterations that bring the robot onto the references at t = 0.
        feet_relative: the stabilizer measures the COM relative to the measured support
            point (share-weighted soles) instead of in the world, so that feet landing off
            their targets do not bias the DCM feedback.
        anchor_feet: the IK holds each planted foot where it really landed
            (:class:`~mpcpush.wholebody.anchors.FootAnchors`), so that a landing error is not
            inherited by the next step.
    """

    com_height: float | None = None
    stabilizer: DCMGains = field(default_factory=DCMGains)
    feedforward: bool = True
    moment_scale: float = 0.11
    init_iterations: int = 300
    feet_relative: bool = True
    anchor_feet: bool = True

    def __post_init__(self) -> None:
        if self.com_height is not None and not self.com_height > 0.0:
            raise ControlError(f"WholeBodyOptions.com_height={self.com_height!r} m must be > 0")
        if isinstance(self.init_iterations, bool) or not isinstance(self.init_iterations, int) \
                or self.init_iterations < 0:
            raise ControlError(f"WholeBodyOptions.init_iterations={self.init_iterations!r} "
                               "must be an integer >= 0")


class Command(NamedTuple):
    """A joint command with what the whole body computed on the way (for the log).

    Attributes:
        joints: the command for the plant.
        com_cmd: COG command after the DCM stabilizer (x, y) [m].
        drift: measured minus planned support point (share-weighted soles, x, y) [m].
    """

    joints: JointCommand
    com_cmd: np.ndarray
    drift: np.ndarray


class WholeBody:
    """placo IK, gravity feed-forward and a DCM stabilizer around one placo humanoid."""

    def __init__(self, robot: placo.HumanoidRobot, dt: float, weights: IKWeights | None = None,
                 options: WholeBodyOptions | None = None) -> None:
        """Args:
            robot: placo robot at its home configuration (the IK model).
            dt: control period [s].
            weights: IK task weights.
            options: stabilizer, feed-forward and initialisation options.
        """
        self.robot = robot
        self.options = WholeBodyOptions() if options is None else options
        self.ik = WholeBodyIK(robot, dt, weights)
        o = self.options
        self.com_height = float(robot.com_world()[2]) if o.com_height is None else o.com_height
        self.stabilizer = DCMStabilizer(self.com_height, o.stabilizer)
        self.feedforward = GravityFeedForward(robot, o.moment_scale)
        self.anchors = FootAnchors(dt) if o.anchor_feet else None

    @property
    def omega(self) -> float:
        """LIPM rate of the COG height ``sqrt(g / z_c)`` [1/s] (the stabilizer's)."""
        return self.stabilizer.omega

    def _targets(self, com_xy: Sequence[float], refs: References, feet: FeetTarget) -> None:
        ik = self.ik
        ik.set_com_xyz(float(com_xy[0]), float(com_xy[1]), self.com_height)
        ik.set_feet(feet.left, feet.right)
        if refs.hand_weight is not None:
            ik.set_hand_weight(refs.hand_weight)
        if refs.trunk_yaw is not None:
            ik.set_trunk_yaw(refs.trunk_yaw)
        if refs.hands:
            for frame, pose in refs.hands.items():
                ik.set_hand(frame, pose)

    def _joints(self, left_share: float, q: np.ndarray | None = None,
                hand_force: np.ndarray | None = None) -> JointCommand:
        tau = None
        if self.options.feedforward:
            tau = self.feedforward.torques(min(max(float(left_share), 0.0), 1.0), hand_force)
        return JointCommand(self.ik.q if q is None else q, tau)

    def start(self, refs: References) -> JointCommand:
        """Bring the IK onto ``refs`` (``init_iterations`` steps); the initial command."""
        self._targets(np.asarray(refs.com, dtype=float).tolist(), refs, refs.feet)
        for _ in range(self.options.init_iterations):
            self.ik.solve()
        return self._joints(refs.feet.left_share)

    @staticmethod
    def _drift(target: FeetTarget, m: Measurement) -> list[float]:
        """Measured minus planned support point (share-weighted soles), xy [m].

        With ``WholeBodyOptions.feet_relative`` the stabilizer subtracts it from the measured
        COM, so it compares the COM with the feet where they really are, not where they were
        planned.
        """
        s = target.left_share
        ml, mr = m.left_sole.tolist(), m.right_sole.tolist()
        pl, pr = target.left[:2, 3].tolist(), target.right[:2, 3].tolist()
        return [(s * ml[a] + (1 - s) * mr[a]) - (s * pl[a] + (1 - s) * pr[a]) for a in range(2)]

    def command(self, refs: References, m: Measurement) -> Command:
        """One control step: stabilizer, one IK step, feed-forward.

        In floats per axis (the operations of
        :meth:`~mpcpush.wholebody.stabilizer.DCMStabilizer.command` on arrays, the same bits).
        """
        drift = self._drift(refs.feet, m)
        com, com_vel = m.com.tolist(), m.com_vel.tolist()
        if self.options.feet_relative:
            com_meas = [com[0] - drift[0], com[1] - drift[1]]
        else:
            com_meas = com[:2]
        com_cmd = self.stabilizer.command_xy(np.asarray(refs.com, dtype=float).tolist(),
                                             np.asarray(refs.com_vel, dtype=float).tolist(),
                                             com_meas, com_vel[:2])
        feet = refs.feet if self.anchors is None else self.anchors.update(refs.feet, m)
        self._targets(com_cmd, refs, feet)
        q = self.ik.solve()
        return Command(self._joints(refs.feet.left_share, q, refs.hand_force), np.array(com_cmd),
                       np.array(drift))
