"""The main job: a humanoid pushes an object while its gait is replanned from the hand force.

:class:`PushOptions` holds the inputs (object, friction, planner, mode, duration,
disturbance), validated before anything is simulated; :func:`run_push` builds the plant (robot
and object in MuJoCo, the disturbance), the :class:`~mpcpush.control.pushing.PushingController`
and the whole body, runs the closed loop (:func:`~mpcpush.jobs.harness.run_loop`) and returns a
:class:`PushResult` (summary numbers and logged arrays, the qpos at the video rate, the video
if one was asked: :class:`~mpcpush.jobs.video.Video`); :func:`write_outputs` writes
``summary.json``, ``log.npz`` and the figures of Figs 7-10 and more.

Friction: the object-floor coefficient is ``mu = 0.3`` by default (with the paper's 0.5,
Coulomb friction holds a 15 kg object still at ``f_xd = 70 N``, ``mu m g`` = 73.6 N, although
the paper's 15 kg object moves): ``mu m g`` is 14.7 N for 5 kg and 44.1 N for 15 kg (both slide
at 70 N) and 88 N for 30 kg (too heavy: it stays).
"""

from __future__ import annotations

import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from mpcpush.control.continuous import ContinuousGait, ContinuousPushingController
from mpcpush.control.cycle import PushingTiming
from mpcpush.control.impedance import ImpedanceParams
from mpcpush.control.pushing import PushingController, PushingSetup, StartPose
from mpcpush.errors import ScenarioError
from mpcpush.jobs.harness import ClosedLoop, Hook, LoopOptions, ProgressLine
from mpcpush.jobs.log import RunLog
from mpcpush.jobs.metrics import (
    final_com_error,
    loaded_support_margin,
    single_support_hand_force,
    sole_slip,
    stepping_object_motion,
    tracking_ok,
)
from mpcpush.jobs.outcome import TRACKING_BOUND
from mpcpush.jobs.provenance import options_from_dict, options_to_dict, versions
from mpcpush.jobs.reach import ArmReach
from mpcpush.jobs.robot import JobRobot, job_robot
from mpcpush.jobs.video import Recording, Video
from mpcpush.limits import LIMITS
from mpcpush.models.profile import HAND_FRAMES
from mpcpush.outputs import OutputDir
from mpcpush.scenario import positive_fields
from mpcpush.sim.objects import PushedObject
from mpcpush.sim.perturbations import ObjectForce, ObjectHold, PelvisPush
from mpcpush.sim.scene import Scene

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
    """``"T0:T1[:FMAX]"`` [s, s, N] -> :class:`ObjectHold` (a person holding the object; FMAX
    defaults to ``default_force``, the desired pushing force, which stops the push)."""
    parts = text.split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) not in (2, 3):
        raise ScenarioError("hold", text, "expected T0:T1 or T0:T1:FMAX, numbers [s, s, N]")
    t0, t1, fmax = (*values, default_force) if len(values) == 2 else values
    return ObjectHold(t0, t1, fmax)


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

    def __post_init__(self) -> None:
        given = ("friction", "duration", "hand_height", "position_step", "distance")
        positive_fields(self, {n: u for n, u in zip(given, ("-", "s", "m", "m", "m"), strict=True)
                               if getattr(self, n) is not None})
        if self.mass is not None and (isinstance(self.mass, bool) or not isinstance(self.mass, (int, float))
                                      or not (math.isfinite(self.mass) and self.mass >= 0.0)):
            raise ScenarioError("mass", self.mass, "must be >= 0 kg (0: no object)")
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
        if self.gait == "continuous" and self.mode != "force":
            raise ScenarioError("mode", self.mode, "the continuous gait pushes by force (impedance)")
        for name, start in (("disturb", self.disturbance), ("hold", self.hold),
                            ("push_robot", self.push_robot)):
            t0 = None if start is None else getattr(start, "t0", getattr(start, "t", None))
            if t0 is not None and t0 >= self.duration:
                raise ScenarioError(name, start, f"starts after the run ends ({self.duration:g} s)")
        if self.mass == 0.0 and (self.disturbance is not None or self.hold is not None):
            raise ScenarioError("mass", 0.0, "no object (mass 0) to disturb or hold")
        from mpcpush.solvers import planner_class

        planner_class(self.planner)  # PlannerNotFound for unknown or unavailable names
        body = self.body  # RobotNotFound / ProfileError for a bad robot
        if body.arms is None:
            raise ScenarioError("robot", self.robot, "has no arms to push with (joints.left_arm)")
        if self.resolved() is self:  # else the resolved options checked themselves
            obj = self.object
            if obj is not None:
                obj.check(self.push_height)
            self.check_reach()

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
            out = replace(self, **values)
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
                            height=p.object_height, near_face=self.near_face)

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
        return PushingSetup(self.near_face, self.mode, self.impedance_params,
                            typing.cast(PushingTiming, r.timing), self.push_height,
                            hand_y=body.profile.push.hand_y, hand_reach=self.hand_reach(),
                            position_step=typing.cast(float, r.position_step),
                            step_height=body.profile.walk.step_height, robot_mass=body.mass,
                            sole=body.sole, palm_reach=body.profile.palm_reach)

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


def push_scene(options: PushOptions) -> Scene:
    """The scene of a push: the robot and the object of ``options`` (none for mass 0)."""
    return options.body.scene(options.object)


@dataclass
class PushResult:
    """Outcome of :func:`run_push`.

    Attributes:
        summary: JSON-ready numbers. arrays: the log, one row per control step (and
        ``replan_t``). video_log: ``t_video``, ``qpos_video``, ``scene_sha256`` (the qpos at
        the video rate, :class:`~mpcpush.jobs.video.Recording`). video: the MP4 written.
    """

    summary: dict[str, Any]
    arrays: dict[str, np.ndarray]
    video_log: dict[str, np.ndarray] = field(default_factory=dict)
    video: Path | None = None


def _summary(options: PushOptions, ctl: PushingController | ContinuousPushingController,
             arrays: dict[str, np.ndarray],
             log: RunLog) -> dict[str, Any]:
    sim_time = float(log.sim_time)
    taken = ctl.steps_taken(sim_time)
    feet = 0.5 * (arrays["left_foot"][:, 0] + arrays["right_foot"][:, 0])
    margin = arrays["zmp_margin"]
    replans = ctl.replans
    error = np.linalg.norm(arrays["com"][:, :2] - arrays["com_ref"], axis=1)
    final = final_com_error(arrays)
    has_object = "object_pos" in arrays
    obj = arrays["object_pos"] if has_object else None
    return {
        "outcome": log.outcome, "fell": log.fell, "fall_reason": log.fall_reason,
        "fell_at": log.fell_at, "diverged_at": log.diverged_at,
        "tracking_ok": tracking_ok(float(error.max()), final, TRACKING_BOUND),
        "tracking_bound_m": TRACKING_BOUND,
        "com_tracking_error_max": float(error.max()), "final_com_error": final,
        "mode": options.mode, "planner": options.planner,
        "object_mass": options.object_mass, "friction": options.friction,
        "friction_force": 0.0 if options.object is None else options.object.friction_force,
        "desired_force": options.desired_force,
        "object_displacement": float(obj[-1, 0] - obj[0, 0]) if obj is not None else 0.0,
        "push_amounts": [float(a) for a in ctl.push_amounts],
        "step_lengths": [float(s) for s in taken],
        "walking_distance": float(feet[-1] - feet[0]),
        "mean_walking_speed": float((feet[-1] - feet[0]) / sim_time) if sim_time > 0 else 0.0,
        "max_tilt_deg": float(np.degrees(np.max(arrays["base_tilt"]))),
        "min_zmp_margin": float(np.nanmin(margin)) if np.any(np.isfinite(margin)) else float("nan"),
        "planned_zmp_margin_min": ctl.planned_margin(sim_time),
        "max_hand_force_single_support": single_support_hand_force(arrays),
        "object_motion_while_stepping": stepping_object_motion(arrays) if has_object else 0.0,
        "max_sole_slip": sole_slip(arrays),
        "replan_times": [r.t for r in replans],
        "replan_times_us": [1e6 * r.solve_time for r in replans],
        "max_replan_jump": {k: max((getattr(r, k) for r in replans), default=0.0)
                            for k in ("jump_com", "jump_com_vel", "jump_zmp")},
        "disturbance": None if options.disturbance is None else options_to_dict(options.disturbance),
        "control_period": log.dt,
        "sim_time": sim_time, "wall_time": float(log.wall_time),
        "real_time_factor": float(log.real_time_factor),
        **ctl.gait_summary(sim_time),
        "options": options.to_dict(),
        "robot": options.body.describe(),
        "versions": versions(),
    }


def run_push(options: PushOptions, progress: bool = False, viewer: bool = False,
             hooks: tuple[Hook, ...] = (), video: Video | None = None) -> PushResult:
    """Simulate ``options`` (the robot stops early if it falls) and summarise the run.

    ``progress`` writes the simulated time on stderr; ``viewer`` shows the run in MuJoCo's
    passive viewer, paced to real time (needs a display); ``hooks`` are called with the
    simulated time and the MuJoCo data after every control step; ``video`` records the run's MP4
    (checked before simulating). The qpos at the video rate are recorded in any case.
    """
    from mpcpush.sim.viewer import check_display, passive_viewer
    from mpcpush.solvers import get_planner
    from mpcpush.wholebody.ik import IKWeights

    if viewer:
        check_display()  # before anything is built or simulated
    if video is not None:
        video.check()
    options = options.resolved()
    body = options.body
    setup = options.setup()
    obj = options.object
    scene = push_scene(options)
    # while pushing the hands must track their targets against the COM lean: hand weight 30,
    # a softer trunk orientation (with equal weights the hands drag the COM onto the box); the
    # same weights served the built-in robot, G1 and TALOS
    loop = ClosedLoop.humanoid(scene, body.placo(),
                               weights=IKWeights(hand_position=setup.hand_weight, trunk=0.3),
                               loop=options.loop, perturbations=options.perturbations(),
                               com_height=body.profile.com.height, profile=body.profile)
    robot = loop.robot
    left, right = robot.get_T_world_left(), robot.get_T_world_right()
    pose = StartPose((float(left[0, 3]), float(left[1, 3])), (float(right[0, 3]), float(right[1, 3])),
                     robot.com_world()[:2].copy(),
                     {f: robot.get_T_world_frame(f).copy() for f in HAND_FRAMES})
    planner, dt, w = get_planner(options.planner), loop.plant.dt_control, loop.body.omega
    gait = typing.cast(ContinuousGait, options.continuous)
    ctl = (ContinuousPushingController(planner, setup, gait, pose, dt, w)
           if options.gait == "continuous" else PushingController(planner, setup, pose, dt, w))
    with Recording(scene, video) as recording:  # the MP4 is named when the run ends, a fall included
        handle, sync = passive_viewer(scene) if viewer else (None, None)
        label = f"{options.object_mass:g} kg" if obj is not None else "no object"
        line = ProgressLine(f"push [{options.mode}, {label}]", options.duration) if progress else None
        try:
            log = loop.run(ctl, options.duration,
                           [h for h in (line, sync, *hooks, *recording.hooks) if h is not None])
        finally:
            if line is not None:
                line.close()
            if handle is not None:
                handle.close()
    arrays = log.arrays()
    arrays["zmp_margin"] = loaded_support_margin(arrays, *body.sole)
    arrays["replan_t"] = np.array([r.t for r in ctl.replans])
    return PushResult(_summary(options, ctl, arrays, log), arrays, recording.arrays(), recording.path)


def write_outputs(result: PushResult, out: OutputDir | str | Path, figures: bool = True) -> list[Path]:
    """Write ``log.npz`` (the log and the video log), the figures (unless ``figures`` is false)
    and, last, ``summary.json`` into ``out``, each file atomically
    (:class:`~mpcpush.outputs.OutputDir`; a path is opened as one, checked and locked: open it
    yourself before simulating to fail early)."""
    from mpcpush.figures.push import push_figures

    if not isinstance(out, OutputDir):
        with OutputDir(out) as opened:
            return write_outputs(result, opened, figures)
    paths = [out.write_npz("log.npz", {**result.arrays, **result.video_log})]
    if figures:
        paths += [out.write_figure(f"{name}.png", fig)
                  for name, fig in push_figures(result.arrays, result.summary).items()]
    return [out.write_summary(result.summary), *paths]
