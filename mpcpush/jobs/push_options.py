"""The main job's inputs: :class:`PushOptions` (object, friction, planner, mode, gait,
duration, disturbances, robot), validated before anything is simulated and resolved against
the robot's profile (:meth:`PushOptions.resolved`), and the parsers of the command line's
disturbance strings (``--disturb``, ``--hold``, ``--push-robot``).

Friction: the object-floor coefficient is ``mu = 0.3`` by default (with the paper's 0.5,
Coulomb friction holds a 15 kg object still at ``f_xd = 70 N``, ``mu m g`` = 73.6 N, although
the paper's 15 kg object moves): ``mu m g`` is 14.7 N for 5 kg and 44.1 N for 15 kg (both slide
at 70 N) and 88 N for 30 kg (too heavy: it stays).
"""

from __future__ import annotations

import contextvars
import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from mpcpush.api_checks import check_field_types
from mpcpush.control.continuous import ContinuousGait
from mpcpush.control.cycle import PushingTiming
from mpcpush.control.force_plan import ForcePlan
from mpcpush.control.impedance import ImpedanceParams
from mpcpush.control.leaning import first_lean
from mpcpush.control.push_end import PUSH_ENDS
from mpcpush.control.pushing import PushingSetup
from mpcpush.control.steer_path import Steering
from mpcpush.errors import ScenarioError
from mpcpush.jobs.provenance import options_from_dict, options_to_dict
from mpcpush.jobs.reach import ArmReach
from mpcpush.jobs.robot import JobRobot, job_robot
from mpcpush.loop.closed_loop import LoopOptions
from mpcpush.scenario.limits import LIMITS
from mpcpush.scenario.model import positive_fields
from mpcpush.sim.objects import PushedObject
from mpcpush.sim.perturbations import ObjectForce, ObjectHold, PelvisPush
from mpcpush.solvers import planner_class

_RESOLVING: contextvars.ContextVar[bool] = contextvars.ContextVar("resolving", default=False)
"""Set while :meth:`PushOptions.resolved` copies checked options with the robot's values in
(the copy's own ``__post_init__`` checks are skipped: the given values were checked, the
robot's come from its validated profile)."""

MODES = ("force", "position")
GAITS = ("stop-and-push", "continuous")
"""The paper's gait (push in double support, then step without pushing) and the continuous
one (push while walking, :mod:`mpcpush.control.continuous`)."""
TRANSFER = 0.4
"""Double support at the start of each pushing phase before the force ramps [s] (cycle.py's
default is 0.2 s): the connection re-solves this first section, and a push-only cycle (no step)
needs the time to turn the COG from leaning back to leaning again (0.2 s took the measured ZMP
to within 1.2 cm of the heel with 30 kg, 0.4 s leaves 5 cm)."""
MIN_STEP = 0.02
"""Push amount below which no step is taken [m]: pressing 70 N into an object that does not move
already moves the hand targets about 1.4 cm (the arm servos' and the contact's compliance)."""
TIP_SAFETY = 1.25
"""Default box depth over the depth below which the push would tip it, ``2 mu h`` [-]."""
STEER_PATCH = 5
"""A steered box stands on a 5 x 5 contact patch (:attr:`PushedObject.patch`): with the box
geom's own four corner contacts a one-handed push at 0.2 m from its centre turns it 0.8 rad per
metre of hand travel, with the patch about twice that (docs/steering.md)."""
ARM_REACH_USE = 0.95
"""Share of the arm length (shoulder to palm) the palms may use [-]."""
CHEST_GAP = 0.05
"""Closest the hand frame comes to the chest's front face [m] (the palm and a clearance)."""


def parse_disturbance(text: str) -> ObjectForce:
    """``"T0:T1:FORCE"`` [s, s, N] -> :class:`ObjectForce` (a constant force on the object
    toward the robot)."""
    parts = text.split(":")
    try:
        t0, t1, force = (float(p) for p in parts)
    except ValueError:
        raise ScenarioError("disturb", text, "expected T0:T1:FORCE, three numbers [s, s, N]") from None
    return ObjectForce(t0, t1, force)


def parse_hold(text: str, default_force: float) -> ObjectHold:
    """``"T0:T1[:FMAX][:active]"`` [s, s, N] -> :class:`ObjectHold` (a person holding the object;
    FMAX defaults to ``default_force``, the desired pushing force, which stops the push;
    ``active``: the person pushes the object toward the robot with FMAX)."""
    parts = text.split(":")
    active = parts[-1] == "active"
    if active:
        parts = parts[:-1]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) not in (2, 3):
        raise ScenarioError("hold", text, "expected T0:T1, T0:T1:FMAX or T0:T1:FMAX:active, "
                            "numbers [s, s, N]")
    t0, t1, fmax = (*values, default_force) if len(values) == 2 else values
    return ObjectHold(t0, t1, fmax, active)


def parse_pelvis_push(text: str) -> PelvisPush:
    """``"T:DURATION:FX,FY"`` [s, s, N, N] -> :class:`PelvisPush` (a force on the pelvis)."""
    try:
        t, duration, force = text.split(":")
        fx, fy = (float(f) for f in force.split(","))
        return PelvisPush(float(t), float(duration), fx, fy)
    except ValueError:
        raise ScenarioError("push_robot", text, "expected T:DURATION:FX,FY, numbers [s, s, N, N]") from None


@dataclass(frozen=True)
class PushOptions:
    """Inputs of one pushing run.

    The robot-dependent inputs default to ``None``: the robot's, from its profile's ``[push]``
    table (:meth:`resolved`; for the built-in robot the numbers in brackets), so that another
    ``robot`` (also on a sweep axis) brings its own.

    Attributes:
        mass: object mass [kg] (5); 0 for no object (the hands push air). friction:
        object-floor friction [-]. duration: simulated time [s]. planner: registry name. mode:
        ``"force"`` or ``"position"``. disturbance: a constant force on the object toward the
        robot. hold: a person holding the object (dry friction up to a force). push_robot: a
        force on the robot's pelvis.
        distance: x of the object's near face from the feet's sole centres [m] (0.28).
        depth: box extent along x [m]; by default 0.8 m, deeper when the friction asks for it
        (``TIP_SAFETY`` times ``2 mu h``) so that the push slides the box rather than tips it.
        hand_height: palm height [m] (0.95). impedance: eqs 3-4 (the robot's desired force
        ``f_xd`` and push cap, 70 N and 0.17 m, with :class:`ImpedanceParams`' mass and
        damping); a given one is used as it is. timing: cycle parameters (Tp = 2.7 s; the
        robot's step time and its double support, 0.8 and 0.2 s; ``TRANSFER`` and no step
        below ``MIN_STEP``); a given one is used as it is.
        position_step: fixed step of the position baseline [m] (the push cap).
        loop: closed-loop options (control period, stabilizer, feed-forward, fall limits; the
        robot's fall limits and moment scale where ``None``).
        robot: ``builtin``, ``g1``, ``talos`` or the path of a ``.toml`` robot profile
        (``mpcpush robots``).
        gait: ``"stop-and-push"`` (the paper's) or ``"continuous"`` (push while walking).
        continuous: the continuous gait's parameters (used with ``gait="continuous"``; by
            default, with that gait, scaled to the robot by :meth:`ContinuousGait.for_robot`:
            its push cap, leg reach, sole width and step timing); a given one is used as it is.
        force_plan: the stop-and-push gait's planned re-contact and lean for the measured force
            (:mod:`mpcpush.control.force_plan`; ``ForcePlan(enabled=False)``: the paper's plan).
        steer: a goal pose or a path for the object (``--goal``, ``--path``;
            :mod:`mpcpush.control.steering`, docs/steering.md); ``None`` pushes straight ahead.
        push_end: when a pushing phase of the stop-and-push gait ends: ``"fixed"`` (after Tp,
            the paper's) or ``"cap"`` (``force_ramp`` after the hands reach the push cap, so
            lighter objects cycle faster: :mod:`mpcpush.control.push_end`).
    """

    mass: float | None = None
    friction: float = 0.3
    duration: float = 20.0
    planner: str = "analytic"
    mode: str = "force"
    disturbance: ObjectForce | None = None
    hold: ObjectHold | None = None
    push_robot: PelvisPush | None = None
    distance: float | None = None
    depth: float | None = None
    hand_height: float | None = None
    impedance: ImpedanceParams | None = None
    timing: PushingTiming | None = None
    position_step: float | None = None
    loop: LoopOptions = field(default_factory=LoopOptions)
    robot: str = "builtin"
    gait: str = "stop-and-push"
    continuous: ContinuousGait | None = None
    force_plan: ForcePlan = field(default_factory=ForcePlan)
    steer: Steering | None = None
    push_end: str = "fixed"

    def __post_init__(self) -> None:
        if _RESOLVING.get():  # the copy resolved() makes of checked options: it checks the rest
            return
        check_field_types(self)
        given = ("friction", "duration", "hand_height", "position_step", "distance")
        positive_fields(self, {n: u for n, u in zip(given, ("-", "s", "m", "m", "m"), strict=True)
                               if getattr(self, n) is not None})
        if self.mass is not None and (isinstance(self.mass, bool) or not isinstance(self.mass, (int, float))
                                      or not (math.isfinite(self.mass) and self.mass >= 0.0)):
            raise ScenarioError("mass", self.mass, "must be >= 0 kg (0: no object)")
        if self.mass is not None and self.mass > LIMITS.object_mass:
            raise ScenarioError("mass", self.mass, f"must be <= {LIMITS.object_mass:g} kg "
                                "(limits.object_mass)")
        if isinstance(self.friction, (int, float)) and self.friction > LIMITS.friction:
            raise ScenarioError("friction", self.friction, f"must be <= {LIMITS.friction:g} "
                                "(limits.friction)")
        if not isinstance(self.robot, str) or not self.robot:
            raise ScenarioError("robot", self.robot, "expected a robot name or a .toml profile path")
        lo, hi = LIMITS.sim_duration
        if not lo <= self.duration <= hi:
            raise ScenarioError("duration", self.duration, f"must be in [{lo:g}, {hi:g}] s "
                                "(limits.sim_duration)")
        if self.mode not in MODES:
            raise ScenarioError("mode", self.mode, f"expected one of {list(MODES)}")
        if self.gait not in GAITS:
            raise ScenarioError("gait", self.gait, f"expected one of {list(GAITS)}")
        if self.push_end not in PUSH_ENDS:
            raise ScenarioError("push_end", self.push_end, f"expected one of {list(PUSH_ENDS)}")
        if self.push_end != "fixed" and (self.gait != "stop-and-push" or self.mode != "force"):
            raise ScenarioError("push_end", self.push_end,
                                "ends the pushing phases of the stop-and-push gait in force mode")
        if self.gait == "continuous" and self.mode != "force":
            raise ScenarioError("mode", self.mode, "the continuous gait pushes by force (impedance)")
        for name, start in (("disturb", self.disturbance), ("hold", self.hold),
                            ("push_robot", self.push_robot)):
            t0 = None if start is None else getattr(start, "t0", getattr(start, "t", None))
            if t0 is not None and t0 >= self.duration:
                raise ScenarioError(name, start, f"starts after the run ends ({self.duration:g} s)")
        if self.mass == 0.0 and (self.disturbance is not None or self.hold is not None):
            raise ScenarioError("mass", 0.0, "no object (mass 0) to disturb or hold")

        planner_class(self.planner)  # PlannerNotFound for unknown or unavailable names
        body = self.body  # RobotNotFound / ProfileError for a bad robot
        if body.arms is None:
            raise ScenarioError("robot", self.robot, "has no arms to push with (joints.left_arm)")
        # what depends on the robot's values, once, on the resolved options (a sweep builds
        # thousands of these before its first run)
        resolved = self.resolved()
        obj = resolved.object
        if obj is not None:
            obj.check(resolved.push_height)
        resolved.check_reach()
        if self.steer is not None:
            self.check_steer()

    def check_steer(self) -> None:
        """Refuse a steering run the stop-and-push steering cannot do (one line, exit 2): another
        gait or mode, no object, a goal or path that needs a pull."""
        steer = typing.cast(Steering, self.steer)
        if self.gait != "stop-and-push" or self.mode != "force":
            raise ScenarioError("goal" if steer.goal is not None else "path", steer.goal or "file",
                                "steering needs the stop-and-push gait in force mode")
        obj = self.object
        if obj is None:
            raise ScenarioError("mass", 0.0, "no object (mass 0) to steer")
        steer.object_path((obj.near_face + 0.5 * obj.depth, 0.0, 0.0))

    @property
    def body(self) -> JobRobot:
        """The robot (:func:`~mpcpush.jobs.robot.job_robot`, loaded once per process)."""
        return job_robot(self.robot)

    def resolved(self) -> PushOptions:
        """These options with every ``None`` robot-dependent input set to the robot's."""
        if "_resolved" in self.__dict__:
            return typing.cast(PushOptions, self.__dict__["_resolved"])
        body = self.body
        p = body.profile.push
        impedance = self.impedance if self.impedance is not None else \
            ImpedanceParams(desired_force=p.desired_force, max_push=p.max_push)
        timing = self.timing if self.timing is not None else \
            PushingTiming(step=p.step_time, step_double_support=p.step_double_support,
                          transfer=TRANSFER, min_step=MIN_STEP)
        continuous = self.continuous
        if continuous is None and self.gait == "continuous":
            continuous = ContinuousGait.for_robot(
                impedance.max_push, body.legs.max_step_length(body.com_height), body.sole[1],
                p.step_time, p.step_double_support)
        values: dict[str, Any] = {
            "mass": p.object_mass if self.mass is None else self.mass,
            "distance": p.distance if self.distance is None else self.distance,
            "hand_height": p.hand_height if self.hand_height is None else self.hand_height,
            "impedance": impedance, "timing": timing,
            "position_step": impedance.max_push if self.position_step is None else self.position_step,
            "loop": body.loop(self.loop), "continuous": continuous}
        out = self
        if any(getattr(self, k) is not v for k, v in values.items()):
            token = _RESOLVING.set(True)  # the given values are checked; the robot's are its own
            try:
                out = replace(self, **values)
            finally:
                _RESOLVING.reset(token)
            out.__dict__["_resolved"] = out
        self.__dict__["_resolved"] = out
        return out

    @property
    def object_mass(self) -> float:
        """The object's mass [kg] (0: no object)."""
        return typing.cast(float, self.resolved().mass)

    @property
    def push_height(self) -> float:
        """The palms' height while pushing [m]."""
        return typing.cast(float, self.resolved().hand_height)

    @property
    def impedance_params(self) -> ImpedanceParams:
        """Eqs 3-4 parameters (the robot's desired force and push cap unless given)."""
        return typing.cast(ImpedanceParams, self.resolved().impedance)

    @property
    def desired_force(self) -> float:
        """The desired pushing force ``f_xd`` [N]."""
        return self.impedance_params.desired_force

    @property
    def near_face(self) -> float:
        """x of the object's near face (where the palms push) [m]."""
        return self.body.mid_x + typing.cast(float, self.resolved().distance)

    @property
    def object(self) -> PushedObject | None:
        """The box, ``None`` for mass 0 (the hands push air)."""
        mass = self.object_mass
        if mass == 0.0:
            return None
        depth = self.depth
        if depth is None:
            depth = max(PushedObject.depth, TIP_SAFETY * 2.0 * self.friction * self.push_height)
        p = self.body.profile.push
        return PushedObject(mass=mass, friction=self.friction, depth=depth, width=p.object_width,
                            height=p.object_height, near_face=self.near_face,
                            patch=0 if self.steer is None else STEER_PATCH)

    @property
    def lean(self) -> float:
        """The forward COG shift while pushing [m] (:attr:`PushingSetup.lean`)."""
        return self.setup().lean

    def hand_reach(self) -> tuple[float, float]:
        """The hand frame's x range relative to the middle of the feet at home [m]
        (:attr:`PushingSetup.hand_reach`): from ``CHEST_GAP`` ahead of the chest to
        ``ARM_REACH_USE`` of the arm at the push height."""
        body = self.body
        arms = typing.cast(ArmReach, body.arms)
        (sx, sz), arm = arms.shoulder, arms.arm_length
        rise = self.push_height - sz
        horizontal = math.sqrt(max((ARM_REACH_USE * arm) ** 2 - rise * rise, 0.0))
        mid = body.mid_x
        return (float(arms.chest_front + CHEST_GAP - mid), float(sx + horizontal - mid))

    def check_reach(self) -> None:
        """Refuse an object the palms cannot reach or that the leaning chest would hit."""
        r = self.resolved()
        arms = typing.cast(ArmReach, self.body.arms)
        (sx, sz), arm = arms.shoulder, arms.arm_length
        start = self.near_face - arms.palm_reach
        if r.force_plan.lean:  # the leaning COG carries the shoulders forward (the IK's approach)
            sx += first_lean(self.setup())
        reach = [math.hypot(x - sx, self.push_height - sz)
                 for x in (start, start + self.impedance_params.max_push - self.lean)]
        if max(reach) > ARM_REACH_USE * arm:
            raise ScenarioError("distance", r.distance,
                                f"object out of reach: the palms would need {max(reach):.3f} m from "
                                f"the shoulder, the {self.body.name} robot's arm reaches "
                                f"{ARM_REACH_USE * arm:.3f} m")
        if self.near_face < arms.chest_front + self.lean + 0.02:
            raise ScenarioError("distance", r.distance,
                                f"object too close: the chest leaning by {self.lean:.3f} m would hit it")

    def setup(self) -> PushingSetup:
        """The pushing controller's parameters."""
        r, body = self.resolved(), self.body
        hand_y = body.profile.push.hand_y
        if self.steer is not None and body.profile.push.steer_hand_y is not None:
            hand_y = body.profile.push.steer_hand_y  # the steering's lever (docs/steering.md)
        return PushingSetup(self.near_face, self.mode, self.impedance_params,
                            typing.cast(PushingTiming, r.timing), self.push_height,
                            hand_y=hand_y, hand_reach=self.hand_reach(),
                            position_step=typing.cast(float, r.position_step),
                            step_height=body.profile.walk.step_height, robot_mass=body.mass,
                            sole=body.sole, palm_reach=body.profile.palm_reach,
                            force_plan=self.force_plan, push_end=self.push_end)

    def perturbations(self) -> list[ObjectForce | ObjectHold | PelvisPush]:
        """What the plant applies during the run."""
        return [p for p in (self.disturbance, self.hold, self.push_robot) if p is not None]

    def to_dict(self) -> dict[str, Any]:
        """Every option as JSON values (:func:`~mpcpush.jobs.provenance.options_to_dict`)."""
        return options_to_dict(self)

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any]) -> PushOptions:
        """The options of a ``summary.json``'s ``options``: the same run again."""
        return options_from_dict(cls, raw)
