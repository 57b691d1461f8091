"""Feet that stay where they land: the IK holds each planted foot at its measured landing.

The IK integrates its own state and believes every planted foot is at its planned landing. A
foot that lands ``delta`` off its target then offsets the whole real robot by ``delta`` from the
IK's world, so the next swing lands at ``plan + delta`` plus its own error: the errors add up
step after step (73 mm after eight 0.17 m steps of the push job, 80 mm short after ten 0.25 m
steps of a walk). :class:`FootAnchors` removes the inheritance:

- at touchdown (the planned sole target back on the floor and the measured sole carrying
  more than :attr:`AnchorOptions.touchdown_force`) it captures the offset
  ``o = measured sole - planned sole`` (horizontal);
- while the foot stays planted the IK target is ``plan + b(w) o``, ``w`` rising from 0 to 1
  over :attr:`AnchorOptions.fade` seconds, ``b`` the minimum-jerk blend;
- when the planned target lifts off, ``w`` falls back to 0 over the same time, so the swing
  aims at the planned landing relative to where the stance foot really is.

COG and hand targets are unchanged; the logs keep the planned targets.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpcpush.control.feet import min_jerk
from mpcpush.control.interface import FeetTarget
from mpcpush.errors import ControlError
from mpcpush.sim.measurement import Measurement

ON_FLOOR = 1e-6
"""A sole target at most this high above the floor is a planted foot [m]."""


@dataclass(frozen=True)
class AnchorOptions:
    """Options of :class:`FootAnchors`.

    Attributes:
        fade: time to blend the landing offset in after touchdown and out after lift-off [s].
        touchdown_force: vertical force on a sole that makes it landed [N].
    """

    fade: float = 0.15
    touchdown_force: float = 50.0

    def __post_init__(self) -> None:
        if not (self.fade > 0.0 and self.touchdown_force > 0.0):
            raise ControlError(f"AnchorOptions: fade={self.fade!r} s and touchdown_force="
                               f"{self.touchdown_force!r} N must be > 0")


class FootAnchors:
    """Per foot: planted or not, the blend weight and the captured landing offset."""

    def __init__(self, dt: float, options: AnchorOptions | None = None) -> None:
        """Args:
            dt: control period [s].
            options: blend time and touchdown force.
        """
        self.options = AnchorOptions() if options is None else options
        self.dt = dt
        self._step = dt / self.options.fade  # blend per control step
        self.planted = [True, True]
        self.weight = [0.0, 0.0]
        self.offset = [np.zeros(2), np.zeros(2)]
        # per foot: the last anchored pose and what it was made of (planned pose, blend, offset)
        self._made: list[tuple[np.ndarray, float, np.ndarray, np.ndarray] | None] = [None, None]

    def update(self, feet: FeetTarget, m: Measurement) -> FeetTarget:
        """The sole targets of the IK for the planned ``feet`` and the measurement ``m``.

        An anchored pose is read-only, and the previous call's array when it is made of the
        same read-only planned pose, blend and offset (a planted foot).
        """
        step = self._step
        forces = (m.floor.left_force_z, m.floor.right_force_z)
        soles = (m.left_sole, m.right_sole)
        poses = []
        for i, pose in enumerate((feet.left, feet.right)):
            if pose[2, 3] > ON_FLOOR:  # swinging: the offset fades out
                if self.planted[i]:
                    self.planted[i], self.weight[i] = False, 1.0
                self.weight[i] = max(self.weight[i] - step, 0.0)
            elif not self.planted[i] and forces[i] > self.options.touchdown_force:
                self.planted[i], self.weight[i] = True, 0.0
                self.offset[i] = soles[i][:2] - pose[:2, 3]
            elif self.planted[i]:
                self.weight[i] = min(self.weight[i] + step, 1.0)
            w = min_jerk(self.weight[i])
            if w == 0.0:
                poses.append(pose)
                continue
            made, offset = self._made[i], self.offset[i]
            if made is not None and made[0] is pose and made[1] == w and made[2] is offset \
                    and not pose.flags.writeable:  # the same read-only plan: the same anchor
                poses.append(made[3])
                continue
            anchored = pose.copy()
            anchored[:2, 3] += w * offset
            anchored.flags.writeable = False
            self._made[i] = (pose, w, offset, anchored)
            poses.append(anchored)
        return FeetTarget(poses[0], poses[1], feet.left_share)
