"""Where to take the object: a goal pose or waypoints, the object's path, and its follower.

:class:`Steering` is the input (``mpcpush push --goal X,Y,YAW_DEG`` or ``--path FILE``): a
goal pose of the object's centre and heading in the world, or waypoints of its centre. From
the object's start pose it becomes an :class:`ObjectPath`: for a goal, the cubic Bezier curve
from the start pose to the goal pose (control points a third of the chord along the start
heading and half of it along the goal heading, a longer straight into the goal), for waypoints
the polyline through the start and them. Both are refused (one line, exit 2) when following
them would need the robot to pull: a goal or waypoint behind the object's face, or a turn
tighter than the robot can push (:attr:`Steering.min_radius`).

:class:`PathFollower` is pure pursuit on the object: the heading from the object's centre to
the path point ``lookahead`` ahead of its projection (which also brings a cross-track error
back) minus the object's heading is the heading error; it becomes the left/right hand-force
difference (``yaw_gain`` N/rad: the right hand pushing harder turns the object to the left,
torque ``(f_R - f_L) hand_y`` about its centre against the floor friction of its contact
patch) and the push amount of the phase shrinks with the heading error and the curvature ahead
(``slow_angle``) and with the distance left to the path's end. Desired forces are never
negative: the robot never pulls.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mpcpush.control.turning import heading, wrap
from mpcpush.errors import ScenarioError
from mpcpush.input_files import parse_toml, read_text

Pose = tuple[float, float, float]  # x [m], y [m], yaw [rad]


@dataclass(frozen=True)
class Steering:
    """Where the object goes, and how the follower steers it.

    Attributes:
        goal: the object's final centre and heading (x [m], y [m], yaw [deg]), world frame.
        path: waypoints of the object's centre [(x, y), ...] [m] (instead of ``goal``).
        lookahead: pure-pursuit distance along the path [m].
        yaw_gain: hand-force difference per radian of heading error [N/rad].
        max_difference: largest hand-force difference, a fraction of ``f_xd`` [-] (< 1: both
            hands keep pushing).
        slow_angle: heading error (or turn over the lookahead) at which the push amount is
            halved [deg].
        tolerance: the object is there when its centre is this close to the path's end [m].
        yaw_tolerance: ... and its heading this close to the path's end heading [deg].
        max_turn: the largest heading change asked of one push [deg] (the hands' travels
            differ by ``2 hand_y`` times it).
        turn_gain: the turn asked per radian of heading error [-] (the object slides about
            the held hand: measured, it turns by about half the travel difference over
            ``2 hand_y``).
        turn_slide: how far the object slides per radian it is turned [m/rad] (measured: the
            5 kg box turned by 7.2 deg in place slid 0.135 m, 1.07 m/rad): the follower stops
            advancing and only turns once the path left is this times the end heading error
            (within ``lookahead`` of the end).
        min_radius: tightest turn of the object's centre the robot follows [m].
    """

    goal: tuple[float, float, float] | None = None
    path: tuple[tuple[float, float], ...] = ()
    lookahead: float = 0.4
    yaw_gain: float = 400.0
    max_difference: float = 0.9
    slow_angle: float = 30.0
    tolerance: float = 0.01
    yaw_tolerance: float = 3.0
    max_turn: float = 20.0
    turn_gain: float = 3.0
    turn_slide: float = 1.0
    min_radius: float = 0.5

    def __post_init__(self) -> None:
        if (self.goal is None) == (not self.path):
            raise ScenarioError("steer", self.goal if self.goal is not None else self.path,
                                "give a goal (x, y, yaw_deg) or a path of waypoints, not both")
        if self.goal is not None:
            goal = tuple(self.goal)
            if len(goal) != 3 or not all(_finite(v) for v in goal):
                raise ScenarioError("goal", self.goal, "expected X,Y,YAW_DEG, three finite numbers")
            object.__setattr__(self, "goal", tuple(float(v) for v in goal))
        if self.path:
            points = tuple(tuple(p) for p in self.path)
            if not all(len(p) == 2 and all(_finite(v) for v in p) for p in points):
                raise ScenarioError("path", self.path, "expected waypoints [x, y] of finite numbers [m]")
            object.__setattr__(self, "path", tuple((float(p[0]), float(p[1])) for p in points))
        for name, unit in (("lookahead", "m"), ("yaw_gain", "N/rad"), ("slow_angle", "deg"),
                           ("tolerance", "m"), ("min_radius", "m"), ("yaw_tolerance", "deg"),
                           ("max_turn", "deg"), ("turn_gain", "-"),
                           ("turn_slide", "m/rad")):
            value = getattr(self, name)
            if not (_finite(value) and value > 0.0):
                raise ScenarioError(f"steer.{name}", value, f"must be > 0 {unit}")
        if not (_finite(self.max_difference) and 0.0 < self.max_difference < 1.0):
            raise ScenarioError("steer.max_difference", self.max_difference, "must be in (0, 1)")

    def object_path(self, start: Pose) -> ObjectPath:
        """The path of the object's centre from its ``start`` pose, refused (ScenarioError)
        where it would need a pull."""
        x0, y0, yaw0 = start
        if self.goal is not None:
            gx, gy, gyaw = self.goal
            chord = math.hypot(gx - x0, gy - y0)
            h0, h1 = heading(yaw0), heading(math.radians(gyaw))
            if (np.array([gx - x0, gy - y0]) @ h0) <= 0.0:
                raise ScenarioError("goal", self.goal, "is behind the object's face: reaching it "
                                    "needs a pull")
            a = np.array([x0, y0])
            d = np.array([gx, gy])
            b, c = a + chord / 3.0 * h0, d - chord / 2.0 * h1
            s = np.linspace(0.0, 1.0, 201)[:, None]
            points = (1 - s) ** 3 * a + 3 * (1 - s) ** 2 * s * b + 3 * (1 - s) * s**2 * c + s**3 * d
            path = ObjectPath(points)
            if path.min_radius() < self.min_radius:
                raise ScenarioError("goal", self.goal,
                                    f"turns with a radius of {path.min_radius():.2f} m, tighter than "
                                    f"{self.min_radius:g} m: the object would have to be pulled")
            return path
        points = np.vstack([[x0, y0], np.asarray(self.path)])
        seg = np.diff(points, axis=0)
        if np.any(np.hypot(seg[:, 0], seg[:, 1]) < 1e-6):
            raise ScenarioError("path", self.path, "has two equal consecutive waypoints")
        yaws = np.arctan2(seg[:, 1], seg[:, 0])
        turns = np.abs([wrap(b - a) for a, b in zip([yaw0, *yaws[:-1]], yaws, strict=True)])
        if turns.max() >= math.radians(90.0):
            k = int(np.argmax(turns))
            raise ScenarioError("path", self.path, f"turns by {math.degrees(turns[k]):.0f} deg at "
                                f"waypoint {k}: going back needs a pull (at most 90 deg)")
        return ObjectPath(points)


def _finite(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


class ObjectPath:
    """A planar polyline of the object's centre, with arc length, projection and curvature;
    beyond its end it goes on straight along its last heading."""

    def __init__(self, points: np.ndarray) -> None:
        self.points = np.asarray(points, dtype=float)
        seg = np.diff(self.points, axis=0)
        self.lengths = np.hypot(seg[:, 0], seg[:, 1])
        self.s = np.concatenate([[0.0], np.cumsum(self.lengths)])
        self.yaws = np.arctan2(seg[:, 1], seg[:, 0])

    @property
    def length(self) -> float:
        """Arc length [m]."""
        return float(self.s[-1])

    @property
    def end_yaw(self) -> float:
        """Heading of the last segment [rad]."""
        return float(self.yaws[-1])

    def project(self, p: np.ndarray) -> tuple[float, float]:
        """Arc length of the point of the path nearest to ``p`` [m] and the signed cross-track
        distance (> 0: ``p`` left of the path) [m]."""
        a, seg = self.points[:-1], np.diff(self.points, axis=0)
        r = np.asarray(p, dtype=float)[:2] - a
        along = np.clip(np.einsum("ij,ij->i", r, seg) / self.lengths**2, 0.0, 1.0)
        offset = r - along[:, None] * seg
        dist = np.hypot(offset[:, 0], offset[:, 1])
        k = int(np.argmin(dist))
        side = seg[k, 0] * r[k, 1] - seg[k, 1] * r[k, 0]
        return float(self.s[k] + along[k] * self.lengths[k]), float(math.copysign(dist[k], side))

    def cross_track(self, p: np.ndarray) -> np.ndarray:
        """Unsigned distance of each point ``p`` (N, 2) to the path [m]."""
        return np.array([abs(self.project(q)[1]) for q in np.asarray(p)])

    def point(self, s: float) -> np.ndarray:
        """The path point at arc length ``s`` [m] (beyond the end: straight on)."""
        if s >= self.length:
            return self.points[-1] + (s - self.length) * heading(self.end_yaw)
        k = int(np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.lengths) - 1))
        return self.points[k] + (s - self.s[k]) / self.lengths[k] * (self.points[k + 1] - self.points[k])

    def yaw(self, s: float) -> float:
        """The path's heading at arc length ``s`` [rad]."""
        if s >= self.length:
            return self.end_yaw
        k = int(np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.lengths) - 1))
        return float(self.yaws[k])

    def min_radius(self) -> float:
        """Smallest turning radius (heading change per length, over 5 cm windows) [m]."""
        turn = np.abs(np.diff(np.unwrap(self.yaws)))
        if not turn.size or turn.max() == 0.0:
            return math.inf
        return float(np.min(0.5 * (self.lengths[1:] + self.lengths[:-1]) / np.maximum(turn, 1e-12)))


class SteerCommand(NamedTuple):
    """What the follower asks of one control step.

    Attributes:
        difference: right minus left desired hand force [N] (> 0 turns the object left).
        push_scale: the share of the push cap to push this phase [-] (0: the object is there).
        remaining: path length left to the end [m]. cross_track: signed error [m].
        heading_error: desired minus measured object heading [rad].
        turn: the heading change to make in this push (> 0: left) [rad].
    """

    difference: float
    push_scale: float
    remaining: float
    cross_track: float
    heading_error: float
    turn: float


class PathFollower:
    """Pure pursuit on the object (module docstring)."""

    def __init__(self, path: ObjectPath, steering: Steering, desired_force: float,
                 max_push: float) -> None:
        self.path, self.steering = path, steering
        self.max_difference = steering.max_difference * desired_force
        self.max_push = max_push

    def __call__(self, pose: Pose) -> SteerCommand:
        """The command for the object at ``pose`` (centre x, y [m], heading [rad])."""
        st, path = self.steering, self.path
        p = np.array(pose[:2])
        s, e = path.project(p)
        target = path.point(s + st.lookahead)
        desired = math.atan2(target[1] - p[1], target[0] - p[0])
        if np.hypot(*(target - p)) < 1e-9:
            desired = path.end_yaw
        error = wrap(desired - pose[2])
        difference = min(max(st.yaw_gain * error, -self.max_difference), self.max_difference)
        remaining = max(path.length - s, 0.0)
        # slow for the heading error and for the turn of the path over the lookahead
        turn = abs(wrap(path.yaw(s + st.lookahead) - path.yaw(s)))
        scale = 1.0 / (1.0 + max(abs(error), turn) / math.radians(st.slow_angle))
        end_error = wrap(path.end_yaw - pose[2])
        # close enough that turning to the end heading slides it the rest of the way: turn only
        if remaining <= min(st.tolerance + st.turn_slide * abs(end_error), st.lookahead):
            scale, error = 0.0, end_error
            difference = min(max(st.yaw_gain * error, -self.max_difference), self.max_difference)
        else:
            scale = min(scale, remaining / self.max_push)
        limit = math.radians(st.max_turn)
        gain = 1.0 if scale == 0.0 else st.turn_gain  # turning only: no more than the error
        turn = min(max(gain * error, -limit), limit)
        if scale == 0.0 and abs(error) < math.radians(st.yaw_tolerance):
            turn = 0.0
        return SteerCommand(difference, scale, remaining, e, error, turn)


def parse_goal(text: str) -> tuple[float, float, float]:
    """``"X,Y,YAW_DEG"`` [m, m, deg] -> the goal of :class:`Steering` (ScenarioError else)."""
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ScenarioError("goal", text, "expected X,Y,YAW_DEG, three finite numbers [m, m, deg]")
    return (values[0], values[1], values[2])


def read_path_file(path: str) -> tuple[tuple[float, float], ...]:
    """The waypoints of a ``--path`` file: ``waypoints = [[x, y], ...]`` [m] in TOML, or the
    same key (or a bare list) in JSON (ScenarioError naming the file else)."""
    text = read_text(path, "path")
    if str(path).endswith(".json"):
        try:
            raw: object = json.loads(text)
        except (json.JSONDecodeError, RecursionError) as exc:
            raise ScenarioError("path", path, f"not valid JSON: {exc}") from None
    else:
        raw = parse_toml(text, "path", path)
    points = raw.get("waypoints") if isinstance(raw, dict) else raw
    if not isinstance(points, list) or not points or not all(
            isinstance(p, list) and len(p) == 2 and all(_finite(v) for v in p) for p in points):
        raise ScenarioError("path", path, "expected waypoints = [[x, y], ...], finite numbers [m]")
    return tuple((float(p[0]), float(p[1])) for p in points)
