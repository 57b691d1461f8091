"""Hand targets of the pushing gaits: from the start pose onto the object, then palms forward.

Both gaits (the paper's stop-and-push, :mod:`mpcpush.control.pushing`, and the continuous one,
:mod:`mpcpush.control.continuous`) bring the palms from where they are when the run starts to
the object's face in ``approach`` seconds (minimum-jerk position, slerp to the palm-forward
orientation), then hold them palm forward at the push height and lateral offset, along x where
the arm impedance (eqs 3-4) puts them.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from mpcpush.control.feet import min_jerk
from mpcpush.models.profile import HAND_FRAMES

PALM_FORWARD = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
"""Hand orientation with the palm (hand -z) facing forward (+x)."""


def hand_pose(x: float, y: float, z: float, rotation: np.ndarray = PALM_FORWARD) -> np.ndarray:
    """The 4x4 world pose of a hand frame at (x, y, z) [m] with ``rotation``."""
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = (x, y, z)
    return pose


class HandTargets:
    """``targets(t, x) -> {frame: 4x4 pose}``: the approach, then the palms at ``x``."""

    def __init__(self, start: Mapping[str, np.ndarray], hand_y: float, hand_height: float,
                 approach: float) -> None:
        """Args:
            start: hand frame -> its 4x4 world pose when the run starts.
            hand_y: lateral palm offset from the middle of the feet [m] (left +, right -).
            hand_height: palm centre height [m].
            approach: time to reach the object [s].
        """
        self.hand_height, self.approach = hand_height, approach
        # per hand: start position, lateral goal, and the slerp to PALM_FORWARD as its first
        # rotation and rotation vector (what Slerp([0, 1], ...)(blend) composes, without its
        # per-call overhead: the same scipy operations, the same bits)
        self._hands: list[tuple[str, list[float], float, Rotation, np.ndarray]] = []
        for f in HAND_FRAMES:
            pose = start[f]
            slerp = Slerp([0.0, 1.0], Rotation.from_matrix([pose[:3, :3], PALM_FORWARD]))
            y = hand_y if f.startswith("left") else -hand_y
            self._hands.append((f, pose[:3, 3].tolist(), y, slerp.rotations[0], slerp.rotvecs[0]))
        self._palm_pose = hand_pose(0.0, 0.0, 0.0)

    def __call__(self, t: float, hand_x: float) -> dict[str, np.ndarray | None]:
        """The hand poses at ``t`` [s] with the palms' x target ``hand_x`` [m]."""
        targets: dict[str, np.ndarray | None] = {}
        blend = min_jerk(t / self.approach) if t < self.approach else 1.0
        for frame, start, y, rot0, rotvec in self._hands:
            goal = (hand_x, y, self.hand_height)
            x, y, z = (a + (b - a) * blend for a, b in zip(start, goal, strict=True))
            if blend < 1.0:
                pose = hand_pose(x, y, z, (rot0 * Rotation.from_rotvec(rotvec * blend)).as_matrix())
            else:
                pose = self._palm_pose.copy()
                pose[:3, 3] = (x, y, z)
            targets[frame] = pose
        return targets
