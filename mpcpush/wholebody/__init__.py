"""Whole-body control: placo inverse kinematics, gravity feed-forward, stabilizer."""

from .feedforward import FootWrenches, GravityFeedForward
from .ik import IKWeights, WholeBodyIK
from .robot import load_robot
from .stabilizer import DCMGains, DCMStabilizer

__all__ = [
    "DCMGains",
    "DCMStabilizer",
    "FootWrenches",
    "GravityFeedForward",
    "IKWeights",
    "WholeBodyIK",
    "load_robot",
]
