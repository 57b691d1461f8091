"""Robot and scene models: the humanoid described once in Python, exported to URDF and MJCF."""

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

__all__ = [  # ModelError is mpcpush.errors.ModelError, re-exported
    "FOOT_FRAMES",
    "HAND_FRAMES",
    "SOLE_LENGTH",
    "SOLE_WIDTH",
    "TRUNK_FRAME",
    "ModelError",
    "RobotDescription",
    "SceneOptions",
    "forward_kinematics",
    "home_base_position",
    "humanoid_description",
    "humanoid_mjcf",
    "humanoid_urdf",
    "write_models",
]
