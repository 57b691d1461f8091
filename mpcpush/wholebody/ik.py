"""Whole-body inverse kinematics: a thin wrapper around placo's ``KinematicsSolver``.

Tasks: both feet (6D frame tasks, hard by default), the COM (3D), the trunk orientation, a
posture (joints) task towards the home pose, regularisation; joint position and velocity limits.
Hand tasks are optional and added with :meth:`WholeBodyIK.set_hand`. Each :meth:`solve` is one
QP step that integrates the robot state by ``dt`` (the IK model is the joint-target generator).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import placo

from mpcpush.errors import ControlError


@dataclass(frozen=True)
class IKWeights:
    """Task weights and limits of :class:`WholeBodyIK` (soft tasks are weighted least squares).

    Attributes:
        feet_hard: feet as hard equality tasks (otherwise soft with weight ``feet``).
        feet: foot frame task weight when soft [-] (position in m, orientation in rad).
        com: COM task weight [-] (error in m).
        trunk: trunk orientation weight [-] (error in rad).
        posture: posture (joints) task weight [-] (error in rad).
        regularization: weight on the squared joint step [-].
        hand_position: hand position weight [-] (error in m).
        hand_orientation: hand orientation weight [-] (error in rad).
        velocity_limit: joint velocity limit [rad/s].
    """

    feet_hard: bool = True
    feet: float = 1000.0
    com: float = 10.0
    trunk: float = 1.0
    posture: float = 1e-2
    regularization: float = 1e-4
    hand_position: float = 1.0
    hand_orientation: float = 0.1
    velocity_limit: float = 6.0

    def __post_init__(self) -> None:
        for name in ("feet", "com", "trunk", "posture", "regularization", "hand_position",
                     "hand_orientation", "velocity_limit"):
            if not getattr(self, name) >= 0.0:
                raise ControlError(f"IKWeights.{name}={getattr(self, name)!r} must be >= 0")


class WholeBodyIK:
    """Feet, COM, trunk, posture (and optional hands) IK on a placo ``HumanoidRobot``.

    The robot state (``robot.state.q``) is the output: one :meth:`solve` moves it by one QP
    step of duration ``dt`` towards the task targets.
    """

    def __init__(self, robot: placo.HumanoidRobot, dt: float,
                 weights: IKWeights | None = None,
                 posture: Mapping[str, float] | None = None) -> None:
        """Create the solver and its tasks, targets at the current robot state.

        Args:
            robot: placo robot, whose current state is the initial configuration.
            dt: IK step [s] (used by the velocity limits).
            weights: task weights (defaults if ``None``).
            posture: joint angles of the posture task [rad] (the current ones if ``None``).
        """
        if not dt > 0.0:
            raise ControlError(f"WholeBodyIK: dt={dt!r} s must be positive")
        self.robot = robot
        self.weights = IKWeights() if weights is None else weights
        w = self.weights
        robot.update_kinematics()
        robot.set_velocity_limits(w.velocity_limit)
        solver = placo.KinematicsSolver(robot)
        solver.dt = dt
        solver.mask_fbase(False)
        solver.enable_joint_limits(True)
        solver.enable_velocity_limits(True)
        priority = "hard" if w.feet_hard else "soft"
        self.left_foot = solver.add_frame_task("left_foot", robot.get_T_world_left())
        self.left_foot.configure("left_foot", priority, w.feet, w.feet)
        self.right_foot = solver.add_frame_task("right_foot", robot.get_T_world_right())
        self.right_foot.configure("right_foot", priority, w.feet, w.feet)
        self.com = solver.add_com_task(robot.com_world())
        self.com.configure("com", "soft", w.com)
        self.trunk = solver.add_orientation_task("trunk", np.eye(3))
        self.trunk.configure("trunk", "soft", w.trunk)
        self.posture = solver.add_joints_task()
        names = list(robot.joint_names())
        ref = {n: float(robot.get_joint(n)) for n in names}
        if posture is not None:
            unknown = set(posture) - set(names)
            if unknown:
                raise ControlError(f"WholeBodyIK: posture names unknown joints {sorted(unknown)}")
            ref |= dict(posture)
        self.posture.set_joints(ref)
        self.posture.configure("posture", "soft", w.posture)
        self.regularization = solver.add_regularization_task(w.regularization)
        self.solver = solver
        self._hands: dict[str, placo.FrameTask] = {}
        self._hand_weight = w.hand_position
        self._feet: tuple[np.ndarray | None, np.ndarray | None] = (None, None)

    @property
    def q(self) -> np.ndarray:
        """Current IK configuration (pinocchio order, free flyer x, y, z, qx, qy, qz, qw)."""
        return self.robot.state.q

    def set_feet(self, left: np.ndarray, right: np.ndarray) -> None:
        """Targets of the sole frames (4x4 world poses).

        A read-only pose that is the one set last is not sent again (a planted foot's target,
        the same array from tick to tick: :class:`~mpcpush.control.feet.TimelineFeet`).
        """
        last_left, last_right = self._feet
        if left is not last_left or left.flags.writeable:
            self.left_foot.T_world_frame = left
        if right is not last_right or right.flags.writeable:
            self.right_foot.T_world_frame = right
        self._feet = (left, right)

    def set_com_xyz(self, x: float, y: float, z: float) -> None:
        """Target of the whole-body COM in the world [m]."""
        self.com.target_world = np.array((x, y, z))

    def set_trunk_yaw(self, yaw: float) -> None:
        """Target of the trunk orientation task: upright, turned by ``yaw`` [rad] about z."""
        c, s = float(np.cos(yaw)), float(np.sin(yaw))
        self.trunk.R_world_frame = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def set_hand(self, frame: str, pose: np.ndarray | None) -> None:
        """Target pose (4x4) of hand ``frame``; ``None`` removes the hand task."""
        task = self._hands.get(frame)
        if pose is None:
            if task is not None:
                self.solver.remove_task(task)
                del self._hands[frame]
            return
        if task is None:
            if frame not in self.robot.frame_names():
                raise ControlError(f"WholeBodyIK.set_hand: no frame named {frame!r}")
            task = self.solver.add_frame_task(frame, pose)
            task.configure(frame, "soft", self._hand_weight, self.weights.hand_orientation)
            self._hands[frame] = task
        task.T_world_frame = pose

    def set_hand_weight(self, weight: float) -> None:
        """Weight of every hand position task [-] (``IKWeights.hand_position`` by default)."""
        if weight == self._hand_weight:
            return
        if not weight >= 0.0:
            raise ControlError(f"WholeBodyIK.set_hand_weight: weight={weight!r} must be >= 0")
        self._hand_weight = float(weight)
        for frame, task in self._hands.items():
            task.configure(frame, "soft", self._hand_weight, self.weights.hand_orientation)

    def solve(self) -> np.ndarray:
        """One IK step: solve the QP, integrate the robot state, update its kinematics."""
        self.solver.solve(True)
        self.robot.update_kinematics()
        return self.robot.state.q
