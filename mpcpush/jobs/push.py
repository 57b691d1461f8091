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
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mpcpush.control.continuous import ContinuousGait, ContinuousPushingController
from mpcpush.control.cycle import PushingTiming
from mpcpush.control.impedance import ImpedanceParams
from mpcpush.control.pushing import PALM_REACH, PushingController, PushingSetup, StartPose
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
from mpcpush.jobs.video import Recording, Video
from mpcpush.limits import LIMITS
from mpcpush.models import humanoid
from mpcpush.models.description import forward_kinematics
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

    Attributes:
        mass: object mass [kg]; 0 for no object (the hands push air). friction: object-floor
        friction [-]. duration: simulated time [s]. planner: registry name. mode: ``"force"``
        or ``"position"``. disturbance: a constant force on the object toward the robot.
        hold: a person holding the object (dry friction up to a force). push_robot: a force on
        the robot's pelvis.
        distance: x of the object's near face from the feet's sole centres [m].
        depth: box extent along x [m]; by default 0.8 m, deeper when the friction asks for it
        (``TIP_SAFETY`` times ``2 mu h``) so that the push slides the box rather than tips it.
        hand_height: palm height [m]. impedance, timing: eqs 3-4 and cycle parameters (Tp =
        2.7 s, Ts = 0.8 s; ``TRANSFER`` and no step below ``MIN_STEP`` by default).
        position_step: fixed step of the position baseline [m].
        loop: closed-loop options (control period, stabilizer, feed-forward, fall limits).
        gait: ``"stop-and-push"`` (the paper's) or ``"continuous"`` (push while walking).
        continuous: the continuous gait's parameters (used with ``gait="continuous"``).
    """

    mass: float = 5.0
    friction: float = 0.3
    duration: float = 20.0
    planner: str = "analytic"
    mode: str = "force"
    disturbance: ObjectForce | None = None
    hold: ObjectHold | None = None
    push_robot: PelvisPush | None = None
    distance: float = 0.28
    depth: float | None = None
    hand_height: float = 0.95
    impedance: ImpedanceParams = field(default_factory=ImpedanceParams)
    timing: PushingTiming = field(default_factory=lambda: PushingTiming(transfer=TRANSFER,
                                                                        min_step=MIN_STEP))
    position_step: float = 0.17
    loop: LoopOptions = field(default_factory=LoopOptions)
    gait: str = "stop-and-push"
    continuous: ContinuousGait = field(default_factory=ContinuousGait)

    def __post_init__(self) -> None:
        positive_fields(self, {"friction": "-", "duration": "s", "hand_height": "m",
                               "position_step": "m"})
        if isinstance(self.mass, bool) or not isinstance(self.mass, (int, float)) \
                or not (math.isfinite(self.mass) and self.mass >= 0.0):
            raise ScenarioError("mass", self.mass, "must be >= 0 kg (0: no object)")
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
        if self.object is not None:
            self.object.check(self.hand_height)
        self.check_reach()

    @property
    def near_face(self) -> float:
        """x of the object's near face (where the palms push) [m]."""
        return humanoid.SOLE_OFFSET_X + self.distance

    @property
    def object(self) -> PushedObject | None:
        """The box, ``None`` for mass 0 (the hands push air)."""
        if self.mass == 0.0:
            return None
        depth = self.depth
        if depth is None:
            depth = max(PushedObject.depth, TIP_SAFETY * 2.0 * self.friction * self.hand_height)
        return PushedObject(mass=self.mass, friction=self.friction, depth=depth,
                            near_face=self.near_face)

    @property
    def lean(self) -> float:
        """The forward COG shift while pushing [m] (:attr:`PushingSetup.lean`)."""
        return self.setup().lean

    def hand_reach(self) -> tuple[float, float]:
        """The hand frame's x range relative to the middle of the feet at home [m]
        (:attr:`PushingSetup.hand_reach`): from ``CHEST_GAP`` ahead of the chest to
        ``ARM_REACH_USE`` of the arm at the push height."""
        shoulder, arm, chest_front = arm_geometry()
        rise = self.hand_height - shoulder[2]
        horizontal = math.sqrt(max((ARM_REACH_USE * arm) ** 2 - rise * rise, 0.0))
        mid = humanoid.SOLE_OFFSET_X
        return (float(shoulder[0] + chest_front + CHEST_GAP - mid), float(shoulder[0] + horizontal - mid))

    def check_reach(self) -> None:
        """Refuse an object the palms cannot reach or that the leaning chest would hit."""
        shoulder, arm, chest_front = arm_geometry()
        start = self.near_face - PALM_REACH
        reach = [math.hypot(x - shoulder[0], self.hand_height - shoulder[2])
                 for x in (start, start + self.impedance.max_push - self.lean)]
        if max(reach) > ARM_REACH_USE * arm:
            raise ScenarioError("distance", self.distance,
                                f"object out of reach: the palms would need {max(reach):.3f} m from "
                                f"the shoulder, the arm reaches {ARM_REACH_USE * arm:.3f} m")
        if self.near_face < chest_front + self.lean + 0.02:
            raise ScenarioError("distance", self.distance,
                                f"object too close: the chest leaning by {self.lean:.3f} m would hit it")

    def setup(self) -> PushingSetup:
        """The pushing controller's parameters."""
        return PushingSetup(self.near_face, self.mode, self.impedance, self.timing, self.hand_height,
                            hand_reach=self.hand_reach(), position_step=self.position_step)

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


def arm_geometry() -> tuple[np.ndarray, float, float]:
    """The built-in humanoid's left shoulder at home (world) [m], its arm length (shoulder to
    palm) [m] and the chest's front face ahead of the chest link [m]."""
    d = humanoid.humanoid_description()
    home, zero = forward_kinematics(d, d.home), forward_kinematics(d, {})
    arm = float(np.linalg.norm(zero["left_hand"][:3, 3] - zero["left_shoulder_pitch_link"][:3, 3]))
    shoulder = home["left_shoulder_pitch_link"][:3, 3] + humanoid.home_base_position()
    chest = next(link for _, link in d.links() if link.name == "chest")
    chest_front = max(g.pos[0] + 0.5 * g.size[0] for g in chest.geoms if g.kind == "box")
    return shoulder, arm, float(chest_front)


def push_scene(options: PushOptions) -> Scene:
    """The scene of a push: the humanoid and the object of ``options`` (none for mass 0)."""
    obj = options.object
    return Scene.humanoid(extra_bodies=[obj.mjcf()] if obj is not None else [])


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
        "object_mass": options.mass, "friction": options.friction,
        "friction_force": 0.0 if options.object is None else options.object.friction_force,
        "desired_force": options.impedance.desired_force,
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
    setup = options.setup()
    obj = options.object
    scene = push_scene(options)
    # while pushing the hands must track their targets against the COM lean: hand weight 30,
    # a softer trunk orientation (with equal weights the hands drag the COM onto the box)
    loop = ClosedLoop.humanoid(scene, weights=IKWeights(hand_position=setup.hand_weight, trunk=0.3),
                               loop=options.loop, perturbations=options.perturbations())
    robot = loop.robot
    left, right = robot.get_T_world_left(), robot.get_T_world_right()
    pose = StartPose((float(left[0, 3]), float(left[1, 3])), (float(right[0, 3]), float(right[1, 3])),
                     robot.com_world()[:2].copy(),
                     {f: robot.get_T_world_frame(f).copy() for f in humanoid.HAND_FRAMES})
    planner, dt, w = get_planner(options.planner), loop.plant.dt_control, loop.body.omega
    ctl = (ContinuousPushingController(planner, setup, options.continuous, pose, dt, w)
           if options.gait == "continuous" else PushingController(planner, setup, pose, dt, w))
    with Recording(scene, video) as recording:  # the MP4 is named when the run ends, a fall included
        handle, sync = passive_viewer(scene) if viewer else (None, None)
        label = f"{options.mass:g} kg" if obj is not None else "no object"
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
    arrays["zmp_margin"] = loaded_support_margin(arrays, humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH)
    arrays["replan_t"] = np.array([r.t for r in ctl.replans])
    return PushResult(_summary(options, ctl, arrays, log), arrays, recording.arrays(), recording.path)


def write_outputs(result: PushResult, out: OutputDir | str | Path) -> list[Path]:
    """Write ``log.npz`` (the log and the video log), the figures and, last, ``summary.json``
    into ``out``, each file atomically (:class:`~mpcpush.outputs.OutputDir`; a path is opened
    as one, checked and locked: open it yourself before simulating to fail early)."""
    from mpcpush.figures.push import push_figures

    if not isinstance(out, OutputDir):
        with OutputDir(out) as opened:
            return write_outputs(result, opened)
    paths = [out.write_npz("log.npz", {**result.arrays, **result.video_log})]
    paths += [out.write_figure(f"{name}.png", fig)
              for name, fig in push_figures(result.arrays, result.summary).items()]
    return [out.write_summary(result.summary), *paths]
