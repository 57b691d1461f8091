"""Load a humanoid into placo (pinocchio underneath): the built-in one from its generated URDF,
any robot profile from its URDF with the canonical frames added (:func:`load_profile_robot`)."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import placo

from mpcpush.errors import ControlError
from mpcpush.models import humanoid
from mpcpush.models.profile import FOOT_FRAMES, ProfileError, RobotProfile
from mpcpush.models.robots import robot_profile
from mpcpush.models.source import placo_urdf


@contextmanager
def _quiet_stderr() -> Iterator[None]:
    """Silence the process-level stderr (C++ warnings); Python exceptions still propagate."""
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def load_robot(urdf: str | None = None) -> placo.HumanoidRobot:
    """A placo ``HumanoidRobot`` of ``urdf`` (the generated humanoid if ``None``), at home pose.

    The robot is loaded with collisions ignored (primitive geometry, no meshes) and put in the
    home configuration with both soles on the floor.
    """
    text = humanoid.humanoid_urdf() if urdf is None else urdf
    if "<robot" not in text:
        raise ControlError(f"load_robot: urdf does not look like URDF text: {text[:60]!r}")
    with _quiet_stderr():  # placo warns on stderr that the model has no head frames
        robot = placo.HumanoidRobot(str(Path(humanoid.__file__).parent),
                                    placo.Flags.ignore_collisions, text)
    q = robot.state.q.copy()
    q[0:3] = humanoid.home_base_position()
    q[3:7] = (0.0, 0.0, 0.0, 1.0)
    for name, value in humanoid.humanoid_description().home.items():
        q[robot.get_joint_offset(name)] = value
    robot.state.q = q
    robot.update_kinematics()
    return robot


def load_profile_robot(robot: str | RobotProfile = "builtin") -> placo.HumanoidRobot:
    """A placo ``HumanoidRobot`` of a robot profile (name, TOML path or profile) at its home pose.

    Joints at ``home`` (others 0), base upright above the origin, the lower sole on the floor
    plane. The built-in robot is :func:`load_robot`'s.
    """
    profile = robot_profile(robot)
    if profile.model.kind == "builtin":
        return load_robot()
    text = placo_urdf(profile)
    try:
        with _quiet_stderr():
            robot_ = placo.HumanoidRobot(str(Path(profile.model.base)), placo.Flags.ignore_collisions, text)
    except (ValueError, RuntimeError) as exc:  # pinocchio's URDF parser refused the model
        raise ProfileError("model.urdf", profile.model.urdf, f"placo cannot load it: {exc}") from None
    q = robot_.state.q.copy()
    q[0:7] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    for name, value in profile.home.items():
        q[robot_.get_joint_offset(name)] = value
    robot_.state.q = q
    robot_.update_kinematics()
    q[2] = -min(float(robot_.get_T_world_frame(f)[2, 3]) for f in FOOT_FRAMES)
    robot_.state.q = q
    robot_.update_kinematics()
    return robot_
