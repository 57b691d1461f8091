"""The main job: a humanoid pushes an object while its gait is replanned from the hand force.

:class:`~mpcpush.jobs.push_options.PushOptions` holds the inputs (re-exported here);
:func:`run_push` builds the plant (robot and object in MuJoCo, the disturbances), the
controller of the gait (:class:`~mpcpush.control.pushing.PushingController`, the paper's
stop-and-push, or :class:`~mpcpush.control.continuous.ContinuousPushingController`) and the
whole body, runs the closed loop (:func:`~mpcpush.loop.closed_loop.run_loop`) and returns a
:class:`PushResult` (summary numbers and logged arrays, the qpos at the video rate, the video
if one was asked: :class:`~mpcpush.output.recording.Video`); :func:`write_outputs` writes
``summary.json``, ``log.npz`` and the figures of Figs 7-10 and more.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Mapping, MutableMapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from mpcpush.api_checks import instance
from mpcpush.control.continuous import ContinuousGait, ContinuousPushingController
from mpcpush.control.leaning import lean_controller
from mpcpush.control.pushing import PushingController, StartPose
from mpcpush.control.steering import SteeringController
from mpcpush.files import OutputDir
from mpcpush.jobs.heavy import lean_hooks, lean_summary
from mpcpush.jobs.metrics import (
    final_com_error,
    loaded_support_margin,
    pushing_figures,
    stepping_figures,
    tracking_ok,
)
from mpcpush.jobs.outcome import TRACKING_BOUND
from mpcpush.jobs.provenance import options_to_dict, versions
from mpcpush.jobs.push_options import (
    GAITS,
    MIN_STEP,
    MODES,
    TRANSFER,
    PushOptions,
    parse_disturbance,
    parse_hold,
    parse_pelvis_push,
)
from mpcpush.jobs.steer_metrics import steering_figures
from mpcpush.loop.closed_loop import ClosedLoop, Hook
from mpcpush.loop.contacts import ContactRecorder, phase_schedule, planned_footsteps, timeline_footsteps
from mpcpush.loop.log import LogArrays, RunLog
from mpcpush.models.profile import HAND_FRAMES
from mpcpush.output.recording import Video, run_recorded
from mpcpush.sim.scene import Scene
from mpcpush.sim.viewer import check_display
from mpcpush.solvers import get_planner
from mpcpush.wholebody.ik import IKWeights

__all__ = ["GAITS", "MIN_STEP", "MODES", "TRANSFER", "PushOptions", "PushResult", "parse_disturbance",
           "parse_hold", "parse_pelvis_push", "push_loop", "push_scene", "run_push", "write_outputs"]


def push_scene(options: PushOptions) -> Scene:
    """The scene of a push: the robot and the object of ``options`` (none for mass 0)."""
    return options.body.scene(options.object)


@dataclass
class PushResult:
    """Outcome of :func:`run_push`.

    Attributes:
        summary: JSON-ready numbers. arrays: the log, one row per control step (and
        ``replan_t``). video_log: ``t_video``, ``qpos_video``, ``scene_sha256`` (the qpos at
        the video rate, :class:`~mpcpush.output.recording.Recording`). video: the MP4 written.
    """

    summary: dict[str, Any]
    arrays: MutableMapping[str, np.ndarray]
    video_log: dict[str, np.ndarray] = field(default_factory=dict)
    video: Path | None = None


def _summary(options: PushOptions, ctl: PushingController | ContinuousPushingController,
             arrays: Mapping[str, np.ndarray], log: RunLog,
             effective: dict[str, Any]) -> dict[str, Any]:
    sim_time = float(log.sim_time)
    feet = 0.5 * (arrays["left_foot"][:, 0] + arrays["right_foot"][:, 0])
    replans = ctl.replans
    error = log.com_error()
    final = final_com_error(arrays)
    obj = arrays.get("object_pos")
    setup, sole = ctl.setup, options.body.sole
    return {
        "outcome": log.outcome, "fell": log.fell, "fall_reason": log.fall_reason,
        "fell_at": log.fell_at, "diverged_at": log.diverged_at,
        "mujoco_warnings": list(log.mujoco_warnings),
        "tracking_ok": tracking_ok(float(error.max()), final, TRACKING_BOUND),
        "tracking_bound_m": TRACKING_BOUND,
        "com_tracking_error_max": float(error.max()), "final_com_error": final,
        "mode": options.mode, "planner": options.planner,
        "object_mass": options.object_mass, "friction": options.friction,
        "friction_force": 0.0 if options.object is None else options.object.friction_force,
        "desired_force": options.desired_force,
        "object_displacement": float(obj[-1, 0] - obj[0, 0]) if obj is not None else 0.0,
        "push_amounts": [float(a) for a in ctl.push_amounts],
        "walking_distance": float(feet[-1] - feet[0]),
        "mean_walking_speed": float((feet[-1] - feet[0]) / sim_time) if sim_time > 0 else 0.0,
        "max_tilt_deg": float(np.degrees(np.max(arrays["base_tilt"]))),
        **stepping_figures(arrays, *sole),
        **pushing_figures(arrays, *sole, setup.hand_height, setup.robot_mass),
        "replan_times": [r.t for r in replans],
        "replan_times_us": [1e6 * r.solve_time for r in replans],
        "max_replan_jump": {k: max((getattr(r, k) for r in replans), default=0.0)
                            for k in ("jump_com", "jump_com_vel", "jump_zmp")},
        "disturbance": None if options.disturbance is None else options_to_dict(options.disturbance),
        "hold": None if options.hold is None else options_to_dict(options.hold),
        "control_period": log.dt,
        "sim_time": sim_time, "wall_time": float(log.wall_time),
        "real_time_factor": float(log.real_time_factor),
        **ctl.gait_summary(sim_time),
        "options": options.to_dict(),
        "effective_options": effective,
        "robot": options.body.describe(),
        "versions": versions(),
    }


def _effective_options(options: PushOptions, ctl: PushingController | ContinuousPushingController,
                       loop: ClosedLoop) -> dict[str, Any]:
    """Every option as the controllers ran it: the impedance the arms ran (the continuous gait
    runs its own damping), the loop with the robot's values filled in, and the controller's
    :class:`~mpcpush.control.pushing.PushingSetup`."""
    impedance = ctl.impedance.params
    ran = replace(options, impedance=impedance, loop=options.loop.for_robot(options.body.profile))
    return {**ran.to_dict(), "setup": options_to_dict(replace(ctl.setup, impedance=impedance))}


def run_push(options: PushOptions, progress: bool = False, viewer: bool = False,
             hooks: tuple[Hook, ...] = (), video: Video | None = None) -> PushResult:
    """Simulate ``options`` (the robot stops early if it falls) and summarise the run.

    ``progress`` writes the simulated time on stderr; ``viewer`` shows the run in MuJoCo's
    passive viewer, paced to real time (needs a display); ``hooks`` are called with the
    simulated time and the MuJoCo data after every control step; ``video`` records the run's MP4
    (checked before simulating). The qpos at the video rate are recorded in any case.
    """
    instance("options", options, PushOptions, "a PushOptions")
    for name, flag in (("progress", progress), ("viewer", viewer)):
        instance(name, flag, bool, "true or false")
    instance("hooks", hooks, tuple, "a tuple of callables hook(t, data)")
    if viewer:
        check_display()  # before anything is built or simulated
    if video is not None:
        video.check()
    options = options.resolved()
    loop, ctl = push_loop(options)
    label = f"{options.object_mass:g} kg" if options.object is not None else "no object"
    contacts = ContactRecorder(loop.plant.scene,
                               capacity=round(options.duration / loop.plant.dt_control))
    hooks = (*hooks, *lean_hooks(ctl, options))  # the leaning controller's (jobs/heavy.py)
    log, recording = run_recorded(loop, ctl, options.duration, f"push [{options.mode}, {label}]",
                                  options.body.sole, video, viewer, progress, (*hooks, contacts))
    arrays = log.arrays()
    contact_arrays = contacts.arrays()
    arrays["zmp_margin"] = loaded_support_margin({**arrays, **contact_arrays}, *options.body.sole)
    arrays["replan_t"] = np.array([r.t for r in ctl.replans])
    arrays.update(contact_arrays)
    plans = list(zip(ctl.starts, ctl.timelines, strict=True))
    arrays["footsteps_planned"] = planned_footsteps(timeline_footsteps(plans, log.sim_time))
    arrays["phase_schedule"] = phase_schedule(plans, log.sim_time)
    summary = _summary(options, ctl, arrays, log, _effective_options(options, ctl, loop))
    if isinstance(ctl, SteeringController):
        goal = ctl.steering.goal  # the goal's heading, else the path's last one
        summary["steering"] = steering_figures(arrays, ctl.follower.path.points.tolist(),
                                               ctl.follower.path.end_yaw if goal is None else
                                               math.radians(goal[2]))
    summary.update(lean_summary(ctl, arrays, options.body.sole, hooks))  # jobs/heavy.py
    return PushResult(summary, arrays, recording.arrays(), recording.path)


def push_loop(options: PushOptions) -> tuple[ClosedLoop, PushingController | ContinuousPushingController]:
    """The closed loop (plant with the robot, the object and the disturbances; the whole body)
    and the controller of the gait of ``options`` (resolved: :meth:`PushOptions.resolved`),
    ready to run from t = 0."""
    body = options.body
    setup = options.setup()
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
    ctl: PushingController | ContinuousPushingController
    if options.steer is not None and options.object is not None:
        loop.plant.per_hand = True  # the steering reads each hand's force and the object's yaw
        ctl = SteeringController(planner, setup, pose, dt, w, options.steer, options.object.depth)
    else:
        ctl = (ContinuousPushingController(planner, setup, gait, pose, dt, w)
               if options.gait == "continuous" else lean_controller(setup)(planner, setup, pose, dt, w))
    return loop, ctl


def object_box(options: PushOptions) -> tuple[float, float] | None:
    """Depth (x) and width (y) of the pushed box [m], the figures' outline of it; ``None`` for a
    run without an object."""
    obj = options.object
    return None if obj is None else (obj.depth, obj.width)


def write_outputs(result: PushResult, out: OutputDir | str | Path, figures: bool = True) -> list[Path]:
    """Write ``log.npz`` (the log and the video log), the figures (unless ``figures`` is false)
    and, last, ``summary.json`` into ``out``, each file atomically
    (:class:`~mpcpush.files.OutputDir`; a path is opened as one, checked and locked: open it
    yourself before simulating to fail early)."""
    from mpcpush.output.figures import save_figure  # matplotlib, ~1 s of start-up: only for figures
    from mpcpush.output.figures.push import push_figures

    if not isinstance(out, OutputDir):
        with OutputDir(out) as opened:
            return write_outputs(result, opened, figures)
    log = result.arrays.with_extra(result.video_log) if isinstance(result.arrays, LogArrays) \
        else {**result.arrays, **result.video_log}
    paths = [out.write_npz("log.npz", log, compressed=True)]  # a block of rows at a time
    if figures:
        box = object_box(PushOptions.from_dict(result.summary["options"]))
        drawn = push_figures(result.arrays, result.summary, box)
        if "steer_path" in result.summary:  # a steering run's top view (docs/steering.md)
            from mpcpush.output.figures.steer import steer_view  # matplotlib, as push_figures

            drawn["steer"] = steer_view(result.arrays, result.summary, box)
        paths += [out.write_figure(f"{name}.png", fig, save_figure) for name, fig in drawn.items()]
    return [out.write_summary(result.summary), *paths]
