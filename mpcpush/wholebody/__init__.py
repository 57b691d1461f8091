"""Whole-body control: references and a measurement in, a joint command out (placo inverse
kinematics, gravity feed-forward, DCM stabilizer). No MuJoCo in this layer."""

from .controller import Command, WholeBody, WholeBodyOptions
from .feedforward import FootWrenches, GravityFeedForward
from .ik import IKWeights, WholeBodyIK
from .robot import load_robot
from .stabilizer import DCMGains, DCMStabilizer

__all__ = [
    "Command",
    "DCMGains",
    "DCMStabilizer",
    "FootWrenches",
    "GravityFeedForward",
    "IKWeights",
    "WholeBody",
    "WholeBodyIK",
    "WholeBodyOptions",
    "load_robot",
]
