"""Turning footholds: yawed soles, their support polygons and a push/step cycle that turns.

The stop-and-push cycle of :mod:`mpcpush.control.cycle` with footholds that carry a yaw: each
foot is a :class:`Foothold` (x, y, yaw) in the world, its sole the ``length`` x ``width``
rectangle rotated by the yaw (:func:`sole_corners`), a double support the convex hull of both
rotated soles. These are the support polygons every planner receives in its
:class:`~mpcpush.planning.interface.PlanningProblem` (analytic, lmpc, herdt: the latter two take
their boxes inside them). While pushing, eq (1)'s ZMP shift for the desired force acts along the
push direction ``u`` = (cos psi, sin psi), so the virtual ZMP leans by ``lean u``: eqs (1)-(2)
with the hand force rotated into world x and y (``f_x = f cos psi``, ``f_y = f sin psi``).

:class:`YawedFeet` gives the sole targets with their yaws (the swing foot's yaw follows the
same minimum-jerk blend as its position).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpcpush.control.cycle import PushingCycle, PushingTiming
from mpcpush.control.feet import TimelineFeet, min_jerk, sole_pose
from mpcpush.control.interface import FeetTarget
from mpcpush.lipm.spline import from_sections, hermite_cubic
from mpcpush.lipm.support import SupportPolygon
from mpcpush.scenario.gait import Phase, PhaseKind, PhaseTimeline
from mpcpush.scenario.types import Side

Point = tuple[float, float]


@dataclass(frozen=True)
class Foothold:
    """A sole on the floor: centre (x, y) [m] and yaw [rad] in the world."""

    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> Point:
        """The centre (x, y) [m]."""
        return (self.x, self.y)


def heading(yaw: float) -> np.ndarray:
    """The unit vector (cos yaw, sin yaw) of a heading ``yaw`` [rad]."""
    return np.array([math.cos(yaw), math.sin(yaw)])


def yaw(quat: np.ndarray) -> np.ndarray:
    """Rotation about the vertical of unit quaternions (w, x, y, z) (N, 4) [rad]."""
    w, x, y, z = (quat[:, k] for k in range(4))
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def wrap(angle: float) -> float:
    """``angle`` [rad] wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def sole_corners(foot: Foothold, length: float, width: float) -> np.ndarray:
    """The four corners (4, 2) of the sole ``length`` x ``width`` [m] at ``foot``, rotated."""
    c, s = math.cos(foot.yaw), math.sin(foot.yaw)
    local = 0.5 * np.array([[length, width], [-length, width], [-length, -width], [length, -width]])
    return local @ np.array([[c, s], [-s, c]]) + np.array(foot.xy)


def sole_polygon(foot: Foothold, length: float, width: float) -> SupportPolygon:
    """Single support on the rotated sole at ``foot``."""
    return SupportPolygon.from_points(sole_corners(foot, length, width))


def soles_polygon(left: Foothold, right: Foothold, length: float, width: float) -> SupportPolygon:
    """Double support: the convex hull of both rotated soles."""
    return SupportPolygon.from_points(np.vstack([sole_corners(left, length, width),
                                                 sole_corners(right, length, width)]))


def stance_footholds(middle: Point, yaw: float, half_width: float) -> tuple[Foothold, Foothold]:
    """Left and right footholds side by side at ``middle`` [m], facing ``yaw`` [rad],
    ``half_width`` [m] either side along the left normal (-sin yaw, cos yaw)."""
    n = np.array([-math.sin(yaw), math.cos(yaw)])
    left, right = np.asarray(middle) + half_width * n, np.asarray(middle) - half_width * n
    return (Foothold(float(left[0]), float(left[1]), yaw), Foothold(float(right[0]), float(right[1]), yaw))


@dataclass(frozen=True)
class TurningCycle(PushingCycle):
    """A :class:`~mpcpush.control.cycle.PushingCycle` whose feet carry yaws.

    Attributes (besides the pushing cycle's, whose ``left``/``right`` are the footholds'
    centres during the pushing phase):
        yaws: per phase of ``timeline``, (left yaw, right yaw) at its start and the swing
            foot's landing yaw (``nan`` outside single support) [rad].
        real: per phase, the polygon of the feet that carry the robot (not moved by the lean).
        direction: the push direction ``u`` (unit, world x, y) along which the lean acts.
        feet: the footholds (left, right) during the pushing phase.
    """

    yaws: tuple[tuple[float, float, float], ...] = ()
    real: tuple[SupportPolygon, ...] = ()
    direction: Point = (1.0, 0.0)
    feet: tuple[Foothold, Foothold] = (Foothold(0.0, 0.0, 0.0), Foothold(0.0, 0.0, 0.0))

    def lean_vector_at(self, t: np.ndarray) -> np.ndarray:
        """The virtual ZMP's shift (N, 2) at times ``t`` [m]: :meth:`lean_at` along ``u``."""
        return np.outer(self.lean_at(t), self.direction)


def turning_cycle(t0: float, start: tuple[Foothold, Foothold], goal: tuple[Foothold, Foothold],
                  first: Side, zmp_start: Point, lean: float, direction: float,
                  desired_force: float, timing: PushingTiming, length: float,
                  width: float, stepping: bool = True) -> TurningCycle:
    """The cycle from ``t0``: (if ``stepping``) the ``first`` foot, then the other, each from
    its ``start`` foothold to its ``goal`` one (release double support, single support, double
    support, single support), then the pushing phase on the goal footholds: transfer, force
    ramp with the virtual ZMP leaning by ``lean`` [m] along ``direction`` [rad] (eq 1), hold,
    ramp down (as :func:`~mpcpush.control.cycle.pushing_cycle`)."""
    phases: list[Phase] = []
    forces: list[np.ndarray] = []
    yaws: list[tuple[float, float, float]] = []
    real: list[SupportPolygon] = []
    feet = {"left": start[0], "right": start[1]}
    target = {"left": goal[0], "right": goal[1]}
    t, zmp = t0, zmp_start

    def add(kind: PhaseKind, duration: float, zmp_end: Point, support: SupportPolygon,
            carrying: SupportPolygon, f_begin: float = 0.0, f_end: float = 0.0,
            swing: Side | None = None) -> None:
        nonlocal t, zmp
        landing = None if swing is None else target[swing]
        phases.append(Phase(kind, t, t + duration, feet["left"].xy, feet["right"].xy, zmp, zmp_end,
                            support, swing=swing, landing=None if landing is None else landing.xy))
        yaws.append((feet["left"].yaw, feet["right"].yaw, math.nan if landing is None else landing.yaw))
        real.append(carrying)
        forces.append(hermite_cubic([f_begin], [f_end], duration))
        t += duration
        zmp = zmp_end

    if stepping:
        ss = timing.step - timing.step_double_support
        other: Side = "right" if first == "left" else "left"
        for k, (swing, stance) in enumerate(((first, other), (other, first))):
            both = soles_polygon(feet["left"], feet["right"], length, width)
            add("double", timing.release if k == 0 else timing.step_double_support,
                feet[stance].xy, both, both)
            sole = sole_polygon(feet[stance], length, width)
            add("single", ss, feet[stance].xy, sole, sole, swing=swing)
            feet[swing] = target[swing]
    left, right = feet["left"], feet["right"]
    u = heading(direction)
    middle = (0.5 * (left.x + right.x), 0.5 * (left.y + right.y))
    leaned = (middle[0] + lean * float(u[0]), middle[1] + lean * float(u[1]))
    both = soles_polygon(left, right, length, width)
    corners = both.vertices
    moved = corners + lean * u
    shifted, ramp = SupportPolygon.from_points(moved), SupportPolygon.from_points(np.vstack([corners, moved]))
    push_begin = t
    hold = timing.push - timing.transfer - 2 * timing.force_ramp
    add("double", timing.transfer, middle, both, both)
    add("push", timing.force_ramp, leaned, ramp, both, 0.0, desired_force)
    add("push", hold, leaned, shifted, both, desired_force, desired_force)
    add("push", timing.force_ramp, middle, ramp, both, desired_force, 0.0)
    timeline = PhaseTimeline(tuple(phases), length, width)
    force = from_sections(timeline.knots, forces)
    step = float(np.hypot(*(np.array(left.xy) - np.array(start[0].xy)))) if stepping else 0.0
    return TurningCycle(timeline, force, step, push_begin, t, left.xy, right.xy, lean, desired_force,
                        tuple(yaws), tuple(real), (float(u[0]), float(u[1])), (left, right))


def turning_margins(cycle: TurningCycle, zmp: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Signed distance [m] of the plan's ZMP ``zmp`` (N, 2) at times ``t`` to the feet that
    carry the robot, the lean (eq 1, along the push direction) taken off while pushing: the
    turning form of :func:`~mpcpush.control.cycle.planned_zmp_margins`."""
    real_zmp = np.asarray(zmp, dtype=float) - cycle.lean_vector_at(t)
    tl = cycle.timeline
    idx = np.clip(np.searchsorted(tl.knots, t, side="right") - 1, 0, len(tl.phases) - 1)
    out = np.empty(len(t))
    for j in np.unique(idx):
        sel = idx == j
        out[sel] = cycle.real[j].margin(real_zmp[sel])
    return out


class YawedFeet(TimelineFeet):
    """:class:`~mpcpush.control.feet.TimelineFeet` with each sole's yaw from a
    :class:`TurningCycle`'s ``yaws`` (the swing foot turns along its minimum-jerk blend); a
    standing phase before the cycle holds the first phase's yaws."""

    def __init__(self, timeline: PhaseTimeline, yaws: tuple[tuple[float, float, float], ...],
                 step_height: float = 0.05) -> None:
        super().__init__(timeline, step_height)
        extra = len(timeline.phases) - len(yaws)  # the standing phase of plan_timeline
        self.yaws = (yaws[0],) * extra + tuple(yaws)

    def yaw_at(self, t: float) -> tuple[float, float]:
        """The (left, right) sole yaws at ``t`` [s]."""
        k = self._phase_index(t)
        phase = self.timeline.phases[k]
        left, right, landing = self.yaws[k]
        if phase.swing is not None and phase.landing is not None:
            blend = min_jerk((t - phase.t_begin) / phase.duration)
            if phase.swing == "left":
                left += wrap(landing - left) * blend
            else:
                right += wrap(landing - right) * blend
        return left, right

    def __call__(self, t: float) -> FeetTarget:
        """Sole poses (rotated by their yaws) and left support share at ``t`` [s]."""
        target = super().__call__(t)
        left, right = self.yaw_at(t)
        poses = [sole_pose(float(p[0, 3]), float(p[1, 3]), float(p[2, 3]), yaw)
                 for p, yaw in ((target.left, left), (target.right, right))]
        return FeetTarget(poses[0], poses[1], target.left_share)
