"""Robot and scene models: the built-in humanoid described once in Python (exported to URDF and
MJCF), and robot profiles (TOML) for other robots, built for MuJoCo with ``MjSpec``
(:mod:`models.spec`, imported on demand: it needs MuJoCo)."""

from .description import ModelError, RobotDescription, forward_kinematics
from .humanoid import (
    FOOT_FRAMES,
    HAND_FRAMES,
    SOLE_LENGTH,
    SOLE_WIDTH,
    TRUNK_FRAME,
    home_base_position,
    humanoid_description,
    humanoid_mjcf,
    humanoid_urdf,
    write_models,
)
from .mjcf import SceneOptions
from .profile import ProfileError, RobotProfile, load_profile_file
from .robots import KnownRobot, known_robots, robot_profile
from .source import RobotNotFound

__all__ = [  # ModelError is mpcpush.errors.ModelError, re-exported
    "FOOT_FRAMES",
    "HAND_FRAMES",
    "SOLE_LENGTH",
    "SOLE_WIDTH",
    "TRUNK_FRAME",
    "KnownRobot",
    "ModelError",
    "ProfileError",
    "RobotDescription",
    "RobotNotFound",
    "RobotProfile",
    "SceneOptions",
    "forward_kinematics",
    "home_base_position",
    "humanoid_description",
    "humanoid_mjcf",
    "humanoid_urdf",
    "known_robots",
    "load_profile_file",
    "robot_profile",
    "write_models",
]
