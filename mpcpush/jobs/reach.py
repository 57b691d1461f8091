r"""Reach: fit a scenario to a humanoid (leg reach, placement on its soles), generated walks,
and the arm geometry the pushing job checks an object against.

Legs: a leg is never straighter than ``knee_margin`` of its length :math:`\ell` (hip to ankle,
:func:`~mpcpush.wholebody.limbs.limb_lengths`; straight knees are singular for the IK). In
double support the hips are at height :math:`h` above the ankles, half-way between the feet,
so two soles ``d`` apart (``d`` counted from the hips' own spacing) need
:math:`(d/2)^2 + h^2 \le (k \ell)^2`: the longest step is

.. math:: d_{max} = 2 \sqrt{(k \ell)^2 - h^2},

about 0.28 m for the built-in humanoid at its home COM height (h = 0.55 m, k = 0.95,
l = 0.6 m), and the COM cannot be raised more than :math:`k \ell - h` above its home height.
A robot profile may state its own bounds instead (``com.min_height``, ``com.max_height``,
``walk.max_step_length``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import placo

from mpcpush.errors import ScenarioError
from mpcpush.examples import resolve
from mpcpush.models import humanoid
from mpcpush.models.profile import RobotProfile
from mpcpush.planning.scenario_plan import event_timelines
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import Scenario
from mpcpush.scenario.validation import read_json
from mpcpush.wholebody.limbs import limb_lengths


@dataclass(frozen=True)
class LegReach:
    """Leg geometry of a humanoid at its home pose.

    Attributes:
        leg_length: hip to ankle, the leg straight [m].
        hip_width: distance between the hip joints (y) [m].
        home_hip_height: hip joints above the ankle joints at home [m].
        home_com_height: COM height above the soles at home [m].
        sole_width: sole width (y) [m]; the soles may not overlap.
        knee_margin: largest hip-to-ankle distance as a fraction of ``leg_length`` [-].
        min_com_lowering: deepest admissible crouch below the home COM height [m].
        min_height, max_height: the robot's stated COM bounds [m] (``None``: derived).
        max_step: the robot's stated longest step [m] (``None``: derived).
        robot: the robot's name (for the messages).
    """

    leg_length: float
    hip_width: float
    home_hip_height: float
    home_com_height: float
    sole_width: float
    knee_margin: float = 0.95
    min_com_lowering: float = 0.15
    min_height: float | None = None
    max_height: float | None = None
    max_step: float | None = None
    robot: str = "builtin"

    @classmethod
    def of(cls, robot: placo.HumanoidRobot, profile: RobotProfile | None = None) -> LegReach:
        """The reach of a placo humanoid of ``profile`` (the built-in one if ``None``) in its
        current (home) configuration: hips and ankles are the first and last joints of the
        profile's legs, the lengths :func:`~mpcpush.wholebody.limbs.limb_lengths`'."""
        profile = humanoid.humanoid_profile() if profile is None else profile
        legs = profile.limbs["left_leg"], profile.limbs["right_leg"]
        hip = [robot.get_T_world_frame(leg[0])[:3, 3] for leg in legs]
        ankle = robot.get_T_world_frame(legs[0][-1])[2, 3]
        sole = robot.get_T_world_left()[2, 3]
        limbs = limb_lengths(robot, profile)
        return cls(limbs.leg_length, float(hip[0][1] - hip[1][1]), float(hip[0][2] - ankle),
                   float(robot.com_world()[2] - sole), profile.sole_width,
                   min_height=profile.com.min_height, max_height=profile.com.max_height,
                   max_step=profile.walk.max_step_length, robot=profile.name)

    @property
    def max_com_height(self) -> float:
        """Highest COM height the bent legs reach [m] (or the robot's stated bound)."""
        if self.max_height is not None:
            return self.max_height
        return self.home_com_height + self.knee_margin * self.leg_length - self.home_hip_height

    @property
    def min_com_height(self) -> float:
        """Lowest admissible COM height [m] (or the robot's stated bound)."""
        return self.home_com_height - self.min_com_lowering if self.min_height is None else self.min_height

    def max_step_length(self, com_height: float) -> float:
        """Longest distance between the soles in double support at ``com_height`` [m] (or the
        robot's stated bound)."""
        if self.max_step is not None:
            return self.max_step
        h = self.home_hip_height + com_height - self.home_com_height
        r = self.knee_margin * self.leg_length
        return 2.0 * math.sqrt(max(r * r - h * h, 0.0))

    def check(self, sc: Scenario) -> None:
        """Raise a ScenarioError naming the first footstep or height the legs cannot reach.

        Every footstep timeline of the scenario is checked: the initial one and the one after
        each replan (which also validates the events).
        """
        lo, hi = self.min_com_height, self.max_com_height
        if not lo <= sc.com_height <= hi:
            raise ScenarioError("com_height", sc.com_height,
                                f"the {self.robot} robot's COM reaches [{lo:.3f}, {hi:.3f}] m")
        self.check_timeline(FootstepTimeline.from_scenario(sc), sc.com_height)
        for t, kind, _, timeline in event_timelines(sc):
            if kind == "replan":
                self.check_timeline(timeline, sc.com_height, f"replans (t = {t} s): ")

    def check_timeline(self, timeline: FootstepTimeline, com_height: float,
                       where: str = "") -> None:
        """Raise a ScenarioError naming the first footstep of ``timeline`` out of reach."""
        longest = self.max_step_length(com_height)
        for p in timeline.phases:
            if p.swing is None or p.landing is None or p.step_index is None:
                continue
            feet = {"left": np.asarray(p.left), "right": np.asarray(p.right),
                    p.swing: np.asarray(p.landing)}
            gap = feet["left"][1] - feet["right"][1]
            field = f"{where}footsteps[{p.step_index}]"
            value = {"side": p.swing, "x": round(p.landing[0], 4), "y": round(p.landing[1], 4)}
            if gap < self.sole_width:
                raise ScenarioError(field, value, f"the soles would overlap or cross (left - right y = "
                                    f"{gap:.3f} m < sole width {self.sole_width:.3f} m)")
            step = math.hypot(feet["left"][0] - feet["right"][0], gap - self.hip_width)
            if step > longest:
                raise ScenarioError(field, value, f"a {step:.3f} m step is longer than the legs reach "
                                    f"({longest:.3f} m at com_height {com_height:.3f} m)")


@dataclass(frozen=True)
class ArmReach:
    """Arm and chest geometry of a humanoid at home, for the pushing reach checks.

    Attributes:
        shoulder: the left arm's first joint at home, world (x, z) [m].
        arm_length: shoulder to palm centre, the arm stretched [m]
            (:func:`~mpcpush.wholebody.limbs.limb_lengths`).
        chest_front: world x of the chest's front face at home [m].
        palm_reach: hand frame (palm centre) to the palm's contact face [m].
    """

    shoulder: tuple[float, float]
    arm_length: float
    chest_front: float
    palm_reach: float

    @classmethod
    def of(cls, robot: placo.HumanoidRobot, profile: RobotProfile, chest_front: float) -> ArmReach:
        """The arms of a placo humanoid of ``profile`` at home; ``chest_front`` [m] from the
        robot's geometry (the placo model has none)."""
        arm = profile.limbs["left_arm"]
        if not arm:
            raise ScenarioError("robot", profile.name, "has no arms to push with (joints.left_arm)")
        shoulder = robot.get_T_world_frame(arm[0])[:3, 3]
        return cls((float(shoulder[0]), float(shoulder[2])), limb_lengths(robot, profile).arm_reach,
                   float(chest_front), profile.palm_reach)


def robot_scenario(source: str | Path | Mapping[str, Any] | Scenario,
                   foot: tuple[float, float]) -> Scenario:
    """The scenario of ``source`` (:func:`~mpcpush.scenario.model.load_scenario`'s), with the
    robot's sole ``foot`` (length, width) [m] unless the scenario states its own ``foot``."""
    if isinstance(source, Scenario):
        return source
    raw = source if isinstance(source, Mapping) else read_json(resolve(source))
    if isinstance(raw, Mapping) and "foot" not in raw:
        raw = {**raw, "foot": {"length": foot[0], "width": foot[1]}}
    return Scenario.from_dict(raw)  # a file's JSON that is not an object is an error, never a name


def _shifted(raw: Mapping[str, Any], offset: np.ndarray) -> dict[str, Any]:
    """The scenario dict translated by ``offset`` (x, y) [m]: feet, footsteps, COM and ZMP."""
    move = lambda p: [float(p[0] + offset[0]), float(p[1] + offset[1])]  # noqa: E731
    steps = lambda fs: [dict(s, x=s["x"] + offset[0], y=s["y"] + offset[1]) for s in fs]  # noqa: E731
    out = dict(raw)
    out["initial"] = dict(raw["initial"], com=move(raw["initial"]["com"]),
                          zmp=move(raw["initial"]["zmp"]))
    out["feet"] = {k: move(v) for k, v in raw["feet"].items()}
    out["footsteps"] = steps(raw["footsteps"])
    out["replans"] = [dict(r, footsteps=steps(r["footsteps"])) for r in raw.get("replans", [])]
    return out


def place_on_robot(sc: Scenario, left: np.ndarray, right: np.ndarray,
                   tolerance: float = 0.005) -> Scenario:
    """``sc`` translated so that its initial feet are the robot's soles ``left``/``right`` (x, y).

    The robot starts where it stands, so only a translation is free: the distance between the
    scenario's feet must match the robot's within ``tolerance`` [m].
    """
    left, right = np.asarray(left, dtype=float)[:2], np.asarray(right, dtype=float)[:2]
    want = left - right
    got = np.asarray(sc.left_foot) - np.asarray(sc.right_foot)
    if np.linalg.norm(got - want) > tolerance:
        raise ScenarioError("feet", {"left": list(sc.left_foot), "right": list(sc.right_foot)},
                            f"the robot stands with its soles {want.round(3).tolist()} m apart "
                            f"(left - right); the scenario's feet are {got.round(3).tolist()} m")
    offset = 0.5 * (left + right) - 0.5 * (np.asarray(sc.left_foot) + np.asarray(sc.right_foot))
    if np.allclose(offset, 0.0, atol=1e-12):
        return sc
    return Scenario.from_dict(_shifted(sc.to_dict(), offset))


def generated_walk(left: np.ndarray, right: np.ndarray, com_height: float, steps: int = 6,
                   step_length: float = 0.17, single_support: float = 0.7,
                   double_support: float = 0.3, initial_stop: float = 1.0,
                   final_stop: float = 1.0, dt: float = 0.005,
                   foot: tuple[float, float] = (humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH)) -> Scenario:
    """A straight walk from the soles ``left``/``right`` (x, y) [m], starting at rest.

    ``steps`` steps of ``step_length`` [m] along x, the right foot first, each landing
    ``step_length`` ahead of the stance foot; then the trailing foot closes beside the leading
    one. The COM and ZMP start between the feet; ``initial_stop`` [s] of standing first.
    ``foot`` is the sole (length, width) [m]; the defaults are the built-in robot's (the walk
    job passes the robot profile's ``[walk]`` timing and ``[soles]``).
    """
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ScenarioError("steps", steps, "need at least 1 step")
    if not (math.isfinite(step_length) and step_length > 0.0):
        raise ScenarioError("step_length", step_length, "must be > 0 m")
    feet = {"left": [float(left[0]), float(left[1])], "right": [float(right[0]), float(right[1])]}
    mid = [0.5 * (feet["left"][0] + feet["right"][0]), 0.5 * (feet["left"][1] + feet["right"][1])]
    footsteps = []
    for k in range(1, steps + 2):
        side = "right" if k % 2 else "left"
        x = feet[side][0] + min(k, steps) * step_length
        footsteps.append({"side": side, "x": x, "y": feet[side][1]})
    return Scenario.from_dict({
        "description": f"{steps} steps of {step_length} m from the robot's soles",
        "com_height": com_height,
        "dt": dt,
        "initial": {"com": mid, "com_vel": [0.0, 0.0], "zmp": mid},
        "feet": feet,
        "foot": {"length": foot[0], "width": foot[1]},
        "footsteps": footsteps,
        "timing": {"single_support": single_support, "double_support": double_support,
                   "final_stop": final_stop, "initial_stop": initial_stop},
    })
