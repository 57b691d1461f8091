r"""Sole targets and support share along a gait :class:`~mpcpush.scenario.gait.PhaseTimeline`.

The timeline is the planner's (a footstep timeline, or the stepping and pushing phases of
:mod:`mpcpush.control.cycle`), so the feet and the COG plan share one timing. In a single
support the ``swing`` foot moves from its position at the phase start to ``landing``:
horizontally along a minimum-jerk blend, vertically along :math:`h \sin^2(\pi s)`, so its
velocity is zero at lift-off and at touchdown. Every other foot stays where the phase puts it.

The support share of the left foot follows the reference ZMP of the phase (a cubic with zero
end velocities from ``zmp_begin`` to ``zmp_end``): in single support it is 1 on the stance foot
(0 when the left foot swings); otherwise it is where the ZMP lies between the soles, its
projection on the segment from the right to the left sole, clipped to [0, 1].

:class:`TimelineFeet` gives ``feet(t) -> FeetTarget``; :class:`SwitchedFeet` chains the timelines
of successive replans.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np

from mpcpush.control.interface import FeetTarget
from mpcpush.errors import ControlError
from mpcpush.scenario.gait import Phase, PhaseTimeline


def min_jerk(s: float) -> float:
    """Minimum-jerk blend 0 → 1 for s in [0, 1] (zero velocity and acceleration at the ends)."""
    s = min(max(s, 0.0), 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def cubic_blend(s: float) -> float:
    """The cubic 0 → 1 with zero end velocities, ``3 s² - 2 s³``, for s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def sole_pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """The 4x4 world pose of a sole frame at (x, y, z) [m], rotated by ``yaw`` [rad] about z."""
    pose = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    pose[:2, :2] = [[c, -s], [s, c]]
    pose[:3, 3] = (x, y, z)
    return pose


def _same(a: float, b: float) -> bool:
    """Whether two floats have the same bits (equal, and of the same sign if zero; NaN never)."""
    return a == b and (a != 0.0 or math.copysign(1.0, a) == math.copysign(1.0, b))


def _projection(offset: np.ndarray, axis: np.ndarray, norm2: float) -> float:
    """``offset @ axis / norm2`` clipped to [0, 1]; 0.5 for coincident soles (``norm2`` ~ 0)."""
    if norm2 < 1e-12:
        return 0.5
    return min(max(float(offset @ axis / norm2), 0.0), 1.0)


class TimelineFeet:
    """Sole targets and left support share along a :class:`PhaseTimeline` (a ``FeetSchedule``).

    Before the timeline it holds the first phase's start, after it the last phase's end.
    """

    def __init__(self, timeline: PhaseTimeline, step_height: float = 0.05, z: float = 0.0,
                 yaw: float = 0.0) -> None:
        """Args:
            timeline: gait phases (feet, swing, landing and ZMP end points of each phase).
            step_height: swing-foot apex height above ``z`` [m], >= 0.
            z: height of the sole frames on the floor [m].
            yaw: yaw of both soles [rad] (the timelines have axis-aligned feet).
        """
        if not (math.isfinite(step_height) and step_height >= 0.0):
            raise ControlError(f"TimelineFeet: step_height={step_height!r} m must be >= 0")
        if not timeline.phases:
            raise ControlError("TimelineFeet: the timeline has no phases")
        self.timeline = timeline
        self.step_height = float(step_height)
        self.z = float(z)
        self.yaw = float(yaw)
        self._template = sole_pose(0.0, 0.0, 0.0, self.yaw)  # the rotation; x, y, z set per call
        self._last: list[tuple[float, float, float, np.ndarray] | None] = [None, None]  # per side
        # double support: the sole axis right → left of each phase and its squared length
        self._axes: list[tuple[np.ndarray, float]] = []
        for p in timeline.phases:
            axis = np.asarray(p.left, dtype=float) - np.asarray(p.right, dtype=float)
            self._axes.append((axis, float(axis @ axis)))
        # per phase what a call reads, fetched once: the knots (phase k holds
        # [knots[k], knots[k + 1])) and the phase's fields
        self._knots = timeline.knots.tolist()
        self._phases = [(p.t_begin, p.duration, p.left, p.right, p.swing if p.landing is not None
                         else None, p.landing, p.zmp_begin, p.zmp_end) for p in timeline.phases]
        self._k = 0

    @property
    def duration(self) -> float:
        """End of the timeline [s]."""
        return self.timeline.tf

    def phase_at(self, t: float) -> Phase:
        """The gait phase at ``t`` [s]."""
        return self.timeline.phases[self._phase_index(t)]

    def _phase_index(self, t: float) -> int:
        """``timeline.phase_index(t)``, checking first the phase of the last call."""
        k, knots = self._k, self._knots
        if not knots[k] <= t < knots[k + 1]:
            self._k = k = self.timeline.phase_index(t)
        return k

    def _pose(self, side: int, x: float, y: float, lift: float) -> np.ndarray:
        """The sole pose of ``side`` (0 left, 1 right), read-only: the previous call's array when
        its position is the same floats (a planted foot: the IK then keeps its target)."""
        z = self.z + lift
        last = self._last[side]
        if last is not None:
            px, py, pz, previous = last
            # equal floats have equal bits unless they are zeros of opposite signs
            if x == px and y == py and z == pz and (
                    (x and y and z) or (_same(x, px) and _same(y, py) and _same(z, pz))):
                return previous
        pose = self._template.copy()
        pose[0, 3], pose[1, 3], pose[2, 3] = x, y, z
        pose.flags.writeable = False
        self._last[side] = (x, y, z, pose)
        return pose

    def __call__(self, t: float) -> FeetTarget:
        """Sole poses and left support share at time ``t`` [s] (plain floats per axis).

        The poses are read-only arrays (copy one to change it).
        """
        k = self._phase_index(t)
        t_begin, duration, (lx, ly), (rx, ry), swing, landing, zmp_begin, zmp_end = self._phases[k]
        s = min(max((t - t_begin) / duration, 0.0), 1.0)
        lift_left = lift_right = 0.0
        if swing is not None:
            assert landing is not None
            blend, (gx, gy) = min_jerk(s), landing
            lift = self.step_height * math.sin(math.pi * s) ** 2
            if swing == "left":
                lx, ly, lift_left = lx + (gx - lx) * blend, ly + (gy - ly) * blend, lift
            else:
                rx, ry, lift_right = rx + (gx - rx) * blend, ry + (gy - ry) * blend, lift
            share = 0.0 if swing == "left" else 1.0
        else:
            blend, (bx, by), (ex, ey) = cubic_blend(s), zmp_begin, zmp_end
            zx, zy = bx + (ex - bx) * blend, by + (ey - by) * blend
            share = _projection(np.array((zx - rx, zy - ry)), *self._axes[k])
        return FeetTarget(self._pose(0, lx, ly, lift_left), self._pose(1, rx, ry, lift_right), share)


class SwitchedFeet:
    """Feet over successive timelines (replans), each in force from its start time.

    A replan may move the landing of the foot swinging at that instant: the swing then goes on
    from where it is, its offset to the new timeline's swing fading along the minimum-jerk
    blend to zero at touchdown (position continuous, landing and zero final velocity exact).
    """

    def __init__(self, schedules: Sequence[tuple[float, TimelineFeet]]) -> None:
        """Args:
            schedules: ``(t_switch [s], feet)`` in increasing time; the first one's time is
                ignored (it is in force from the start).
        """
        if not schedules:
            raise ControlError("SwitchedFeet: no schedules")
        times = [t for t, _ in schedules[1:]]
        if np.any(np.diff(times) <= 0.0):
            raise ControlError(f"SwitchedFeet: switch times {times} must increase")
        self.times = times
        self.schedules = [f for _, f in schedules]
        self._offsets: list[tuple[Phase, float, np.ndarray] | None] = [None]
        for k, ts in enumerate(times, start=1):
            new = self.schedules[k]
            p = new.timeline.phase_at(ts)
            if p.swing is None or ts <= p.t_begin:
                self._offsets.append(None)
                continue
            old_pose = getattr(self._at(k - 1, ts), p.swing)
            delta = old_pose[:2, 3] - getattr(new(ts), p.swing)[:2, 3]
            self._offsets.append((p, min_jerk((ts - p.t_begin) / p.duration), delta))

    @property
    def duration(self) -> float:
        """End of the last timeline [s]."""
        return self.schedules[-1].duration

    def _at(self, k: int, t: float) -> FeetTarget:
        target = self.schedules[k](t)
        offset = self._offsets[k]
        if offset is None:
            return target
        p, b0, delta = offset
        if not p.t_begin <= t < p.t_end or p.swing is None:
            return target
        w = 1.0 - (min_jerk((t - p.t_begin) / p.duration) - b0) / (1.0 - b0)
        pose = getattr(target, p.swing).copy()
        pose[:2, 3] += w * delta
        return target._replace(**{p.swing: pose})

    def __call__(self, t: float) -> FeetTarget:
        """Sole poses and left support share at time ``t`` [s]."""
        return self._at(bisect.bisect_right(self.times, t), t)

    def phase_at(self, t: float) -> Phase:
        """The gait phase at ``t`` [s] of the timeline in force."""
        return self.schedules[bisect.bisect_right(self.times, t)].phase_at(t)
