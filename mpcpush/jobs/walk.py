"""The walk job: the humanoid walks in MuJoCo on any registered planner's COG plan.

:func:`walk` fits the scenario to the robot (or generates a straight walk from its soles),
validates everything (planner name, leg reach, durations) before the first simulated step,
plans the COG with the planner named in :class:`WalkOptions` through :func:`mpcpush.plan`,
and runs the closed loop (:func:`~mpcpush.loop.closed_loop.run_loop`) with the
:class:`~mpcpush.control.walking.WalkingController` on that plan and the feet of the same
footstep timeline. It records the qpos at the video rate, and the run's MP4 when a
:class:`~mpcpush.output.recording.Video` is asked. With an output directory it writes
``summary.json``, ``log.npz``, ``walk.png`` and the ``scenario.json`` it walked.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import time
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import placo

from mpcpush.api_checks import check_field_types, instance
from mpcpush.control.feet import SwitchedFeet, TimelineFeet
from mpcpush.control.plan_reference import PlanReference
from mpcpush.control.walking import WalkingController
from mpcpush.errors import ScenarioError
from mpcpush.files import OutputDir
from mpcpush.jobs.metrics import WalkSummary, loaded_support_margin, summarize
from mpcpush.jobs.outcome import TRACKING_BOUND
from mpcpush.jobs.provenance import options_from_dict, options_to_dict, versions
from mpcpush.jobs.reach import generated_walk, place_on_robot, robot_scenario
from mpcpush.jobs.robot import JobRobot, job_robot
from mpcpush.loop.closed_loop import ClosedLoop, Hook, LoopOptions
from mpcpush.loop.contacts import ContactRecorder, phase_schedule, planned_footsteps, timeline_footsteps
from mpcpush.loop.log import RunLog
from mpcpush.output.recording import Video, run_recorded
from mpcpush.planning.interface import Plan
from mpcpush.planning.scenario_plan import event_timelines
from mpcpush.planning.scenario_plan import plan as plan_scenario
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.limits import LIMITS
from mpcpush.scenario.model import Scenario, positive_fields
from mpcpush.sim.perturbations import PelvisPush, Perturbation, VelocityKick
from mpcpush.sim.scene import Scene
from mpcpush.sim.viewer import check_display
from mpcpush.solvers import planner_class


@dataclass(frozen=True)
class WalkOptions:
    """Options of :func:`walk`.

    Attributes:
        planner: registry name of the COG planner (``mpcpush planners``).
        planner_options: keyword arguments of the planner's constructor.
        steps: number of steps of a generated walk (no scenario given) [-], >= 1.
        step_length: step length of a generated walk [m], > 0 and within the legs' reach;
            ``None``: the robot's (its profile's ``walk.step_length``, 0.17 m for the built-in
            robot).
        dt: planner sampling / control period [s]; ``None`` keeps the scenario's.
        step_height: swing-foot apex height [m]; ``None``: the robot's (0.05 m).
        settle: simulated time after the end of the plan [s].
        loop: closed-loop options (control period, stabilizer, feed-forward, fall limits: the
            robot's fall limits and moment scale where ``None``); the COG height is the
            scenario's.
        push_robot: a force on the robot's pelvis during the walk.
        progress: the progress on stderr (:class:`~mpcpush.loop.closed_loop.ProgressLine`: a bar
            on a terminal, a plain line every 5 s otherwise).
        viewer: show the run in MuJoCo's passive viewer, paced to real time (needs a display).
        plots: write ``walk.png`` next to the summary.
        robot: ``builtin``, ``g1``, ``talos`` or the path of a ``.toml`` robot profile
            (``mpcpush robots``); a generated walk takes the robot's COM height, step timing and
            soles, a scenario without ``foot`` the robot's soles.
    """

    planner: str = "analytic"
    planner_options: Mapping[str, Any] = field(default_factory=dict)
    steps: int = 6
    step_length: float | None = None
    dt: float | None = None
    step_height: float | None = None
    settle: float = 0.5
    loop: LoopOptions = field(default_factory=LoopOptions)
    push_robot: PelvisPush | None = None
    progress: bool = True
    viewer: bool = False
    plots: bool = True
    robot: str = "builtin"

    def __post_init__(self) -> None:
        check_field_types(self)
        most = LIMITS.max_walk_steps
        if isinstance(self.steps, bool) or not isinstance(self.steps, int) or not 1 <= self.steps <= most:
            raise ScenarioError("steps", self.steps, f"need 1 to {most} steps (limits.max_walk_steps)")
        positive_fields(self, {n: u for n, u in (("step_length", "m"), ("dt", "s"))
                               if getattr(self, n) is not None})
        lo, hi = LIMITS.planner_dt
        if self.dt is not None and not lo <= self.dt <= hi:
            raise ScenarioError("dt", self.dt, f"must be in [{lo:g}, {hi:g}] s (limits.dt)")
        for name in ("step_height", "settle"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v >= 0.0):
                raise ScenarioError(name, v, "must be >= 0")

        planner_class(self.planner)  # PlannerNotFound for unknown or unavailable names
        if not isinstance(self.robot, str) or not self.robot:
            raise ScenarioError("robot", self.robot, "expected a robot name or a .toml profile path")
        job_robot(self.robot)  # RobotNotFound / ProfileError for a bad robot

    @property
    def body(self) -> JobRobot:
        """The robot (:func:`~mpcpush.jobs.robot.job_robot`, loaded once per process)."""
        return job_robot(self.robot)

    def resolved(self) -> WalkOptions:
        """These options with the robot's step length, step height and loop options where
        ``None``."""
        body = self.body
        w = body.profile.walk
        values: dict[str, Any] = {
            "step_length": w.step_length if self.step_length is None else self.step_length,
            "step_height": w.step_height if self.step_height is None else self.step_height,
            "loop": body.loop(self.loop)}
        if all(getattr(self, k) is v for k, v in values.items()):
            return self
        return replace(self, **values)

    def to_dict(self) -> dict[str, Any]:
        """Every option as JSON values (:func:`~mpcpush.jobs.provenance.options_to_dict`)."""
        return options_to_dict(self)

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any]) -> WalkOptions:
        """The options of a ``summary.json``'s ``options`` (without its ``scenario``)."""
        return options_from_dict(cls, {k: v for k, v in raw.items() if k != "scenario"})


@dataclass(frozen=True)
class WalkResult:
    """A walk: what was planned, what the simulation measured, and the files written.

    Attributes:
        scenario: the scenario walked (placed on the robot's soles).
        plan: the planner's COG plan.
        timeline: the footstep timeline of both the plan and the feet (after the last replan).
        log: the run's log (one row per control step).
        zmp_margin: distance of the measured ZMP inside the loaded soles per row [m].
        summary: figures of merit.
        contacts: the contact channels (:class:`~mpcpush.loop.contacts.ContactRecorder`),
            ``footsteps_planned`` and ``phase_schedule``.
        video_log: ``t_video``, ``qpos_video``, ``scene_sha256`` (the qpos at the video rate,
            :class:`~mpcpush.output.recording.Recording`).
        files: written files by kind (``summary``, ``log``, ``plot``, ``scenario``, ``video``).
    """

    scenario: Scenario
    plan: Plan
    timeline: FootstepTimeline
    log: RunLog
    zmp_margin: np.ndarray
    summary: WalkSummary
    contacts: dict[str, np.ndarray] = field(default_factory=dict)
    video_log: dict[str, np.ndarray] = field(default_factory=dict)
    files: dict[str, Path] = field(default_factory=dict)


def walk_scene(robot: str = "builtin") -> Scene:
    """The scene of every walk: the robot alone on the floor."""
    return job_robot(robot).scene()


def prepare(scenario: str | Path | Mapping[str, Any] | Scenario | None,
            options: WalkOptions) -> tuple[Scenario, placo.HumanoidRobot]:
    """The scenario to walk (placed on the robot, checked against its reach) and the robot's
    placo model at home."""
    options = options.resolved()
    body = options.body
    robot = body.placo()
    left, right = robot.get_T_world_left()[:2, 3], robot.get_T_world_right()[:2, 3]
    reach = body.legs
    if scenario is None:
        w = body.profile.walk
        sc = generated_walk(left, right, body.com_height, options.steps,
                            typing.cast(float, options.step_length), w.single_support,
                            w.double_support, foot=body.sole)
    else:
        sc = place_on_robot(robot_scenario(scenario, body.sole), left, right)
    if options.dt is not None:
        sc = replace(sc, dt=options.dt)
    reach.check(sc)
    hi = LIMITS.sim_duration[1]
    duration = FootstepTimeline.from_scenario(sc).tf + options.settle
    if duration > hi:
        raise ScenarioError("scenario", f"{duration:g} s", f"a walk of at most {hi:g} s can be "
                            "simulated (limits.sim_duration)")
    return sc, robot


def walk(scenario: str | Path | Mapping[str, Any] | Scenario | None = None,
         options: WalkOptions | None = None, out: str | Path | None = None,
         hooks: tuple[Hook, ...] = (), video: Video | None = None) -> WalkResult:
    """Plan and walk ``scenario`` (a generated straight walk if ``None``); write to ``out``.

    Every input error (unknown planner, unreachable step, bad duration, an unusable ``out``,
    a video that cannot be written) raises an :class:`~mpcpush.errors.MpcpushError` before the
    simulation starts; ``out`` is checked and locked before any work and its files are written
    atomically, ``summary.json`` last (:class:`~mpcpush.files.OutputDir`). ``hooks`` are
    called with the simulated time and the MuJoCo data after every control step; ``video``
    records the run's MP4 (``files["video"]``).
    """
    options = WalkOptions() if options is None else options
    instance("options", options, WalkOptions, "a WalkOptions (or None)")
    instance("out", out, (str, os.PathLike, type(None)), "a directory path (or None)")
    instance("hooks", hooks, tuple, "a tuple of callables hook(t, data)")
    options = options.resolved()
    if options.viewer:
        check_display()
    sc, robot = prepare(scenario, options)
    if video is not None:
        video.check()
    with contextlib.ExitStack() as stack:
        target = None if out is None else stack.enter_context(OutputDir(out))
        result = _walk(sc, robot, options, hooks, video)
        if target is not None:
            result.files.update(write(result, target, options.plots))
    return result


def _walk(sc: Scenario, robot: placo.HumanoidRobot, options: WalkOptions,
          hooks: tuple[Hook, ...], video: Video | None) -> WalkResult:
    if options.progress:  # a receding-horizon planner takes seconds to plan a whole walk
        print(f"walk: planning with {options.planner} ...", file=sys.stderr, flush=True)
    wall = time.perf_counter()
    plan = plan_scenario(sc, options.planner, **options.planner_options)
    if options.progress:
        print(f"walk: planned in {time.perf_counter() - wall:.1f} s", file=sys.stderr, flush=True)
    loop, controller, timelines = walk_loop(sc, robot, options, plan)
    timeline = timelines[-1][1]
    body = options.body
    recorder = ContactRecorder(loop.plant.scene,
                               capacity=round(controller.duration / loop.plant.dt_control))
    log, recording = run_recorded(loop, controller, controller.duration, f"walk [{plan.planner}]",
                                  body.sole, video, options.viewer, options.progress,
                                  (*hooks, recorder))
    margins = loaded_support_margin({**log.arrays(), **recorder.arrays()}, *body.sole)
    contacts = {**recorder.arrays(),
                "footsteps_planned": planned_footsteps(timeline_footsteps(timelines, log.sim_time)),
                "phase_schedule": phase_schedule(timelines, log.sim_time)}
    summary = summarize(plan.planner, log, {**log.arrays(), "zmp_margin": margins, **contacts},
                        body.sole, plan.com, len(timeline.footsteps),
                        plan.timings.get("solve_s", math.nan), TRACKING_BOUND)
    ran = replace(options, loop=options.loop.for_robot(body.profile))
    summary = replace(summary, options={**options.to_dict(), "scenario": sc.to_dict()},
                      effective_options=ran.to_dict(), robot=body.describe(), versions=versions())
    result = WalkResult(sc, plan, timeline, log, margins, summary, contacts, recording.arrays())
    if recording.path is not None:
        result.files["video"] = recording.path
    return result


def walk_loop(sc: Scenario, robot: placo.HumanoidRobot, options: WalkOptions,
              plan: Plan) -> tuple[ClosedLoop, WalkingController,
                                   list[tuple[float, FootstepTimeline]]]:
    """The closed loop of a walk (the robot alone, the scenario's kicks and ``options``'
    pelvis push as perturbations), the :class:`WalkingController` on ``plan`` with the feet of
    the scenario's timelines, and those timelines with the times they start (the first at
    0, then one per replan); ``sc`` and ``robot`` from :func:`prepare`, ``options`` resolved."""
    timelines = [(0.0, FootstepTimeline.from_scenario(sc))]
    timelines += [(t, tl) for t, kind, _, tl in event_timelines(sc) if kind == "replan"]
    perturbations: list[Perturbation] = []
    if sc.disturbances:
        perturbations.append(VelocityKick([(d.t, d.com_vel_delta) for d in sc.disturbances]))
    if options.push_robot is not None:
        perturbations.append(options.push_robot)
    body = options.body
    scene = body.scene()
    loop = ClosedLoop.humanoid(scene, robot=robot, loop=options.loop, perturbations=perturbations,
                               com_height=sc.com_height, profile=body.profile)
    z = float(robot.get_T_world_left()[2, 3])
    height = typing.cast(float, options.step_height)
    feet = SwitchedFeet([(t, TimelineFeet(tl, height, z)) for t, tl in timelines])
    duration = timelines[-1][1].tf + options.settle
    controller = WalkingController(PlanReference(plan, loop.plant.dt_control), feet, duration)
    return loop, controller, timelines


def write(result: WalkResult, out: OutputDir, plots: bool = True) -> dict[str, Path]:
    """Write ``scenario.json``, ``log.npz`` (and ``walk.png``) and, last, ``summary.json``
    into ``out``, each file atomically."""
    log, plan = result.log, result.plan
    files = {"scenario": out.write_json("scenario.json", result.scenario.to_dict())}
    arrays = log.arrays()
    arrays["zmp_ref"] = result.timeline.zmp_reference()(np.minimum(arrays["t"], plan.t[-1]))
    arrays["zmp_margin"] = result.zmp_margin
    steps = result.timeline.footsteps
    arrays.update(result.contacts)
    arrays.update(result.video_log)  # the channels stay on disk: written a block at a time
    files["log"] = out.write_npz("log.npz", arrays.with_extra({
        "joint_names": np.array(log.joint_names),
        "plan_t": plan.t, "plan_com": plan.com, "plan_com_vel": plan.com_vel,
        "plan_zmp": plan.zmp, "plan_zmp_ref": plan.zmp_ref, "knots": result.timeline.knots,
        "footsteps": np.array([[s.x, s.y] for s in steps]),
        "footstep_sides": np.array([s.side for s in steps]),
        "fell_at": math.nan if log.fell_at is None else log.fell_at}), compressed=True)
    if plots:
        from mpcpush.output.figures import save_figure  # matplotlib, ~1 s of start-up
        from mpcpush.output.figures.walk import walk_figure

        files["plot"] = out.write_figure("walk.png", walk_figure(result, arrays),
                                           save_figure)
    files["summary"] = out.write_summary(result.summary.to_dict())
    return files
