"""The parameters of the stop-and-push controller (:class:`~mpcpush.control.pushing.PushingController`)
and the robot's start pose; re-exported by :mod:`mpcpush.control.pushing`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from mpcpush.control.cycle import PushingTiming
from mpcpush.control.force_plan import ForcePlan
from mpcpush.control.impedance import ImpedanceParams
from mpcpush.control.lean import lean_offset
from mpcpush.control.push_end import PUSH_ENDS
from mpcpush.errors import ScenarioError
from mpcpush.models import humanoid
from mpcpush.scenario.model import positive_fields

__all__ = ["PushingSetup", "StartPose"]


@dataclass(frozen=True)
class PushingSetup:
    """What the controller needs besides the robot's start pose and the planner.

    Attributes:
        near_face: x of the object's face the palms push, at the start [m] (the palms go there
            even without an object: then they push air).
        mode: ``"force"`` (impedance, steps = push amounts) or ``"position"`` (fixed steps).
        impedance: eqs 3-4 parameters (``f_xd``, cap).
        timing: cycle durations (Tp, Ts, the release).
        hand_height: palm centre height [m]. hand_y: lateral palm offset from the feet [m].
        hand_reach: the hand frame's x range relative to the middle of the feet [m]: from the
            chest (closer, the leaning chest would touch the hands) to the arms' reach at the
            push height (the lean added while pushing); the only hard limits of eq (3).
        approach: time to bring the palms onto the object before the first push [s].
        position_step: step length and hand travel of the position baseline [m].
        plan_dt: control period given to the planners [s].
        step_height: swing-foot apex [m].
        approach_gap: gap left between the palms and the object after the approach [m].
        terminal: terminal condition of each cycle's plan (``"dcm"``: converges after the
            push end without the ZMP bump that ``"rest"`` needs in the short final ramp).
        lean_margin: distance the planned lean keeps from the toes [m] (see :attr:`lean`).
        back_off_gap: how far the hands back off from the object before a foot lifts [m].
        back_off_time: time of the back-off, inside the release double support [s].
        hand_weight: IK weight of the hands while they touch the object [-].
        free_hand_weight: IK weight of the hands while they are off the object (stepping) [-]:
            held in the world at full weight while the feet move, the arms' reaction flexes the
            leg servos and the feet land 6-12 mm off.
        robot_mass: the robot's mass [kg] (eq 1).
        sole: the robot's sole length (x) and width (y) [m] (support polygons, lean cap).
        palm_reach: distance from the hand frame (palm centre) to the palm's contact face [m].
        force_plan: planned re-contact and eq (1) with the measured force
            (:mod:`mpcpush.control.force_plan`; ``ForcePlan(enabled=False)``: the paper's plan).
        push_end: ``"fixed"`` (the paper's: every pushing phase lasts Tp) or ``"cap"`` (the
            hold ends when the hands reach the push cap, :mod:`mpcpush.control.push_end`).

    The robot's numbers default to the built-in robot's; the pushing job passes its robot
    profile's (:meth:`~mpcpush.jobs.push_options.PushOptions.setup`).
    """

    near_face: float
    mode: str = "force"
    impedance: ImpedanceParams = field(default_factory=ImpedanceParams)
    timing: PushingTiming = field(default_factory=PushingTiming)
    hand_height: float = 0.95
    hand_y: float = 0.2
    hand_reach: tuple[float, float] = (0.14, 0.4075)
    approach: float = 1.0
    position_step: float = 0.17
    plan_dt: float = 0.01
    step_height: float = 0.05
    approach_gap: float = 0.0
    terminal: str = "dcm"
    lean_margin: float = 0.03
    back_off_gap: float = 0.05
    back_off_time: float = 0.3
    hand_weight: float = 30.0
    free_hand_weight: float = 6.0
    robot_mass: float = field(default_factory=lambda: humanoid.humanoid_description().total_mass())
    sole: tuple[float, float] = (humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH)
    palm_reach: float = field(default_factory=lambda: humanoid.humanoid_profile().palm_reach)
    force_plan: ForcePlan = field(default_factory=ForcePlan)
    push_end: str = "fixed"

    def __post_init__(self) -> None:
        positive_fields(self, {"hand_height": "m", "approach": "s", "position_step": "m",
                               "plan_dt": "s", "back_off_time": "s", "hand_weight": "-",
                               "free_hand_weight": "-", "robot_mass": "kg", "palm_reach": "m"}, "setup.")
        if not all(math.isfinite(v) and v > 0.0 for v in self.sole):
            raise ScenarioError("setup.sole", self.sole, "needs a length and a width > 0 [m]")
        if self.mode not in ("force", "position"):
            raise ScenarioError("mode", self.mode, "expected 'force' or 'position'")
        if self.push_end not in PUSH_ENDS:
            raise ScenarioError("push_end", self.push_end, f"expected one of {list(PUSH_ENDS)}")
        if self.back_off_time > self.timing.release:
            raise ScenarioError("setup.back_off_time", self.back_off_time,
                                f"must fit in the release double support ({self.timing.release} s)")
        lo, hi = self.hand_reach
        if not lo < hi:
            raise ScenarioError("setup.hand_reach", self.hand_reach, "needs lower < upper [m]")

    @property
    def contact_x(self) -> float:
        """x of the hand frames with the palms on the object's near face [m]."""
        return self.near_face - self.palm_reach - self.approach_gap

    @property
    def lean(self) -> float:
        """Forward COG shift while pushing [m]: eq (1)'s offset for ``f_xd``, at most
        ``lean_margin`` inside the toes, so that the ZMP stays in the feet for any hand force
        between 0 (the object slid away from the palms stopped at the push cap) and ``f_xd``
        (an object that does not move): for the built-in robot, with f_xd = 70 N at 0.95 m,
        eq (1) asks 0.117 m, the sole reaches 0.11 m ahead of the feet's middle; 0.08 m leaves
        the ZMP in [-0.037, 0.08] m. With :attr:`force_plan` this is the first push's lean; the
        later pushes lean for the force the last one measured
        (:func:`~mpcpush.control.force_plan.planned_force`)."""
        full = lean_offset(self.impedance.desired_force, self.hand_height, self.robot_mass)
        return min(full, 0.5 * self.sole[0] - self.lean_margin)


class StartPose(NamedTuple):
    """The robot's posture when the run starts (from the whole body's model).

    Attributes:
        left_foot, right_foot: sole positions (x, y) [m].
        com: COG (x, y) [m].
        hands: hand frame → 4x4 world pose.
    """

    left_foot: tuple[float, float]
    right_foot: tuple[float, float]
    com: np.ndarray
    hands: Mapping[str, np.ndarray]
