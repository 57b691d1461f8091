"""The robot a job simulates, by name or TOML path, and what the jobs read off its model.

A job names its robot (``PushOptions.robot``, ``WalkOptions.robot``): ``builtin``, ``g1``,
``talos`` or the path of a ``*.toml`` profile (:func:`~mpcpush.models.robots.robot_profile`).
:func:`job_robot` loads it once per process (cached by name, a TOML file by its path and
modification time) as a :class:`JobRobot`: the profile, the mass of its whole-body model
(eq 1), its soles, its COM height and the reach of its legs and arms at home. Each run gets
its own placo model (:meth:`JobRobot.placo`: the whole body moves it) and its own scene
(:meth:`JobRobot.scene`).

The chest's front face comes from the MuJoCo geometry (placo loads no geometry): the farthest
x, at home, of the geoms of the chest body (the child of the profile's last chest joint, or the
trunk frame's link for a robot without chest joints) and of the bodies welded to it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import placo

from mpcpush.jobs.reach import ArmReach, LegReach
from mpcpush.loop.closed_loop import LoopOptions
from mpcpush.models.profile import ProfileError, RobotProfile
from mpcpush.models.robots import robot_profile
from mpcpush.models.spec import SceneObject
from mpcpush.sim.scene import Scene
from mpcpush.wholebody.robot import load_profile_robot


@dataclass(frozen=True)
class JobRobot:
    """A robot as the jobs use it: its profile and the numbers read off its model at home.

    Attributes:
        profile: the robot profile.
        mass: total mass of the whole-body (placo) model [kg] (eq 1).
        left_sole, right_sole: sole centres (x, y) at home [m].
        com_height: COM height above the soles of walks and pushes [m]: the profile's
            ``com.height``, else the home posture's.
        legs: leg reach (:class:`~mpcpush.jobs.reach.LegReach`).
        arms: arm and chest geometry (:class:`~mpcpush.jobs.reach.ArmReach`); ``None`` for a
            robot without arms.
    """

    profile: RobotProfile
    mass: float
    left_sole: tuple[float, float]
    right_sole: tuple[float, float]
    com_height: float
    legs: LegReach
    arms: ArmReach | None

    @property
    def name(self) -> str:
        """The robot's name."""
        return self.profile.name

    @property
    def sole(self) -> tuple[float, float]:
        """Sole length (x) and width (y) [m]."""
        return self.profile.sole_length, self.profile.sole_width

    @property
    def mid_x(self) -> float:
        """x of the middle of the sole centres at home [m]."""
        return 0.5 * (self.left_sole[0] + self.right_sole[0])

    def placo(self) -> placo.HumanoidRobot:
        """A fresh placo model at home (the whole body's IK model of one run)."""
        return load_profile_robot(self.profile)

    def scene(self, obj: SceneObject | None = None) -> Scene:
        """A fresh MuJoCo scene of the robot with ``obj`` in front of it
        (:meth:`~mpcpush.sim.scene.Scene.of`)."""
        return Scene.of(self.profile, obj)

    def loop(self, options: LoopOptions) -> LoopOptions:
        """``options`` with this robot's fall thresholds and moment scale where ``None``."""
        return options.for_robot(self.profile)

    def describe(self) -> dict[str, Any]:
        """What a summary records about the robot (JSON values)."""
        return {"name": self.name, "summary": self.profile.summary, "mass": self.mass,
                "sole": list(self.sole), "com_height": self.com_height,
                "home_com_height": self.legs.home_com_height}


def chest_front(scene: Scene, profile: RobotProfile) -> float:
    """World x of the chest's front face in ``scene``'s current state [m] (module docstring)."""
    model, data = scene.model, scene.data
    chest = profile.limbs["chest"]
    body = int(model.joint(chest[-1]).bodyid[0]) if chest else scene.body_id(profile.frames["trunk"].link)
    welded = {body}
    for b in range(body + 1, model.nbody):  # MuJoCo numbers children after their parents
        if int(model.body_parentid[b]) in welded and int(model.body_jntnum[b]) == 0:
            welded.add(b)
    front = -np.inf
    for g in range(model.ngeom):
        if int(model.geom_bodyid[g]) in welded:
            row = data.geom_xmat[g].reshape(3, 3)[0]
            center, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
            front = max(front, float(data.geom_xpos[g, 0] + row @ center + np.abs(row) @ half))
    if not np.isfinite(front):
        where, value = ("joints.chest", chest[-1]) if chest else ("frames.trunk.link",
                                                                  profile.frames["trunk"].link)
        raise ProfileError(where, value, f"robot {profile.name!r}: the chest (that joint's body and "
                           "the bodies welded to it) has no geometry for the arms to clear")
    return front


def _load(profile: RobotProfile) -> JobRobot:
    robot = load_profile_robot(profile)
    base = float(robot.get_T_world_fbase()[2, 3])
    if profile.fall.min_base_height >= base:
        raise ProfileError("fall.min_base_height", profile.fall.min_base_height,
                           f"robot {profile.name!r}: not below the root body's height at home, "
                           f"{base:.3f} m (the robot would count as fallen at once)")
    left, right = robot.get_T_world_left()[:3, 3], robot.get_T_world_right()[:3, 3]
    legs = LegReach.of(robot, profile)
    arms = None
    if profile.limbs["left_arm"]:
        arms = ArmReach.of(robot, profile, chest_front(Scene.of(profile), profile))
    com = legs.home_com_height if profile.com.height is None else profile.com.height
    return JobRobot(profile, float(robot.total_mass()), (float(left[0]), float(left[1])),
                    (float(right[0]), float(right[1])), float(com), legs, arms)


@lru_cache(maxsize=8)
def _cached(name: str, mtime_ns: int) -> JobRobot:
    return _load(robot_profile(name))


def job_robot(robot: str | Path | RobotProfile = "builtin") -> JobRobot:
    """The :class:`JobRobot` of a known name, a TOML profile path or a profile (module
    docstring); raises the profile's errors (unknown name, missing package, bad TOML)."""
    if isinstance(robot, RobotProfile):
        return _load(robot)
    name = str(robot)
    if name.endswith(".toml"):  # a profile file: loaded again when it changes
        path = Path(name)
        if path.is_file():
            return _cached(str(path.resolve()), path.stat().st_mtime_ns)
    return _cached(name, 0)
