"""Controllers: ``step(measurement) -> References`` with replans as explicit, logged events.

The pushing controller (arm impedance eqs 3-4, the push/step cycle of Fig. 2, eq 1's lean) and
the walking controller (a plan and its feet schedule). No MuJoCo in this layer.
"""

from .feet import SwitchedFeet, TimelineFeet
from .pushing import PushingController, PushingSetup, StartPose
from .reference import PlanReference
from .references import Controller, FeetTarget, References, Replan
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
