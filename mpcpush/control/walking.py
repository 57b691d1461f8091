"""The walking controller: a planner's COG plan and the feet of the same footstep timeline.

The plan is made before the run (:func:`mpcpush.plan`, with the scenario's replans and
disturbances as events already connected), so each control step only samples it: the COG
reference on the control grid (:class:`~mpcpush.control.plan_reference.PlanReference`) and the sole
targets and support share of the timeline in force (:class:`~mpcpush.control.feet.SwitchedFeet`).
"""

from __future__ import annotations

from mpcpush.control.feet import SwitchedFeet
from mpcpush.control.interface import Controller, References
from mpcpush.control.plan_reference import PlanReference
from mpcpush.sim.measurement import Measurement


class WalkingController(Controller):
    """COG and feet references of a plan made ahead (open loop; the whole body stabilises)."""

    def __init__(self, reference: PlanReference, feet: SwitchedFeet, duration: float) -> None:
        """Args:
            reference: the COG plan on the control grid.
            feet: sole targets of the footstep timelines (one per replan of the scenario).
            duration: how long to run [s] (the plan plus a settling time).
        """
        super().__init__()
        self.reference, self.feet = reference, feet
        self._duration = float(duration)

    @property
    def duration(self) -> float:
        """Length of the walk's plan [s]."""
        return self._duration

    def _references(self, t: float) -> References:
        com, com_vel, zmp = self.reference.sample(t)
        return References(t, com, com_vel, zmp, self.feet(t), None, self.feet.phase_at(t).kind)

    def start(self) -> References:
        """The references at t = 0."""
        return self._references(0.0)

    def step(self, m: Measurement) -> References:
        """The plan's references at the measurement's time."""
        return self._references(m.t)
