"""Controllers: ``step(measurement) -> References`` with replans as explicit, logged events.

The pushing controller (arm impedance eqs 3-4, the push/step cycle of Fig. 2, eq 1's lean) and
the walking controller (a plan and its feet schedule). No MuJoCo in this layer.
"""

from mpcpush.control.interface import Controller, FeetTarget, References, Replan
from mpcpush.control.plan_reference import PlanReference

from .feet import SwitchedFeet, TimelineFeet
from .pushing import PushingController, PushingSetup, StartPose
from .walking import WalkingController

__all__ = [
    "Controller",
    "FeetTarget",
    "PlanReference",
    "PushingController",
    "PushingSetup",
    "References",
    "Replan",
    "StartPose",
    "SwitchedFeet",
    "TimelineFeet",
    "WalkingController",
]
