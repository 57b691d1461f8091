"""The closed loop every simulation job runs: one flat control loop, one log row per step.

::

    refs = controller.start(); plant.reset(body.start(refs))
    for each control step:
        m = plant.measure()               # the plant: state at t, sensors
        refs = controller.step(m)         # the controller: replans (logged), references
        cmd = body.command(refs, m)       # the whole body: stabilizer, IK, feed-forward
        plant.actuate(cmd.joints, m.t); plant.advance()
        log one row; hooks (progress, viewer, video); stop on a fall or a divergence

The jobs (walk, push) build the three parts and call :func:`run_loop`; hooks see the simulated
time and the MuJoCo data after every control step.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, TextIO

import placo

from mpcpush.api_checks import check_field_types
from mpcpush.control.interface import Controller
from mpcpush.errors import ScenarioError
from mpcpush.lipm.model import dcm
from mpcpush.loop.log import RunLog
from mpcpush.models.mjcf import SceneOptions
from mpcpush.models.profile import RobotProfile
from mpcpush.models.robots import robot_profile
from mpcpush.scenario.limits import LIMITS, control_rates
from mpcpush.sim.fall import FallThresholds
from mpcpush.sim.joint_map import JointMap
from mpcpush.sim.perturbations import Perturbation
from mpcpush.sim.plant import Plant, PlantOptions
from mpcpush.sim.scene import Scene
from mpcpush.wholebody.controller import WholeBody, WholeBodyOptions
from mpcpush.wholebody.ik import IKWeights
from mpcpush.wholebody.robot import load_profile_robot
from mpcpush.wholebody.stabilizer import DCMGains

Hook = Callable[[float, Any], None]
"""Called after every control step with the simulated time of the new state [s] and the
plant's ``mujoco.MjData`` (to read, never to write: progress, viewer, video, qpos recording)."""

XY, XYZ = (2,), (3,)
LOOP_CHANNELS: dict[str, tuple[int, ...]] = {
    "t": (), "com_ref": XY, "com_vel_ref": XY, "zmp_plan": XY, "com_cmd": XY, "com": XYZ,
    "com_vel": XYZ, "dcm": XY, "zmp": XY, "floor_force": XYZ, "left_force_z": (),
    "right_force_z": (), "left_target": XYZ, "right_target": XYZ, "left_share": (),
    "left_foot": XYZ, "right_foot": XYZ, "support_drift": XY, "q_target": (0,), "base_tilt": ()}
"""The channels of every run, in row order (``q_target`` has one column per joint)."""
HAND_CHANNELS: dict[str, tuple[int, ...]] = {"left_hand": XYZ, "right_hand": XYZ}
"""Measured in scenes whose robot has wrist force sensors."""
OBJECT_CHANNELS: dict[str, tuple[int, ...]] = {"object_pos": XYZ}
"""Measured in scenes with a pushed object."""


@dataclass(frozen=True)
class LoopOptions:
    """Options of the closed loop shared by the jobs: the plant's and the whole body's.

    Attributes:
        control_every: MuJoCo steps per control step [-] (1: 500 Hz with the 2 ms MuJoCo step).
        fall: fall thresholds; the run stops at the first fall. ``None``: the robot's
            (its profile's ``[fall]`` table).
        stabilizer: DCM feedback gains.
        feedforward: apply the gravity feed-forward torques.
        moment_scale: length weighting foot moments in the feed-forward split [m]; ``None``:
            half the robot's sole length (0.11 m for the built-in robot).
        init_iterations: IK iterations that bring the robot onto the references at t = 0.
        feet_relative: the stabilizer compares the COM with the measured soles (see
            :meth:`~mpcpush.wholebody.controller.WholeBody._drift`).
        anchor_feet: planted feet are held where they landed
            (:class:`~mpcpush.wholebody.anchors.FootAnchors`).
    """

    control_every: int = 1
    fall: FallThresholds | None = None
    stabilizer: DCMGains = field(default_factory=DCMGains)
    feedforward: bool = True
    moment_scale: float | None = None
    init_iterations: int = 300
    feet_relative: bool = True
    anchor_feet: bool = True

    def __post_init__(self) -> None:
        check_field_types(self, "loop.")
        self.plant()  # validates control_every
        self.whole_body(None)
        if self.moment_scale is not None and not self.moment_scale > 0.0:
            raise ScenarioError("loop.moment_scale", self.moment_scale, "must be > 0 m")
        lo, hi = LIMITS.control_dt
        period = self.control_period
        if not lo <= period <= hi:
            raise ScenarioError("loop.control_every", self.control_every,
                                f"a control period of {1e3 * period:g} ms; must be in "
                                f"[{1e3 * lo:g}, {1e3 * hi:g}] ms (limits.control_dt)")

    def for_robot(self, profile: RobotProfile) -> LoopOptions:
        """These options with the robot's fall thresholds and moment scale where ``None``."""
        fall = FallThresholds(profile.fall.min_base_height, profile.fall.max_tilt) \
            if self.fall is None else self.fall
        scale = 0.5 * profile.sole_length if self.moment_scale is None else self.moment_scale
        return self if (fall, scale) == (self.fall, self.moment_scale) else \
            replace(self, fall=fall, moment_scale=scale)

    @classmethod
    def at_rate(cls, rate: float, **options: Any) -> LoopOptions:
        """The options with the controller, the IK, the feed-forward and the stabilizer run at
        ``rate`` [Hz] (``mpcpush push/walk --control-rate``): ``control_every`` MuJoCo steps per
        control step, so ``rate`` must divide the MuJoCo rate (500 Hz with the 2 ms step: 500,
        250, 500/3, 125 or 100 Hz within ``LIMITS.control_dt``); ``options`` are the other
        fields."""
        step = SceneOptions().timestep
        lo, hi = LIMITS.control_dt
        listed = ", ".join(f"{r:.6g}" for r in control_rates(step))
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not (
                math.isfinite(rate) and rate > 0.0):
            raise ScenarioError("control_rate", rate, f"must be a rate in Hz: one of {listed}")
        every = round(1.0 / (rate * step))
        if every < 1 or abs(every * step * rate - 1.0) > 1e-4 or not lo <= every * step <= hi:
            raise ScenarioError("control_rate", rate, f"must divide the MuJoCo rate of {1.0 / step:g} "
                                f"Hz within limits.control_dt: one of {listed} Hz")
        return cls(control_every=every, **options)

    @property
    def control_period(self) -> float:
        """Period of the control steps [s]."""
        return self.control_every * SceneOptions().timestep

    @property
    def control_rate(self) -> float:
        """Rate of the control steps [Hz]."""
        return 1.0 / self.control_period

    def plant(self) -> PlantOptions:
        """The plant's part (the built-in robot's fall thresholds where :attr:`fall` is
        ``None``: resolve them first with :meth:`for_robot`)."""
        return PlantOptions(self.control_every, FallThresholds() if self.fall is None else self.fall)

    def whole_body(self, com_height: float | None) -> WholeBodyOptions:
        """The whole body's part, for a COG height [m] (the home one if ``None``; the
        built-in robot's moment scale where :attr:`moment_scale` is ``None``: resolve it
        first with :meth:`for_robot`)."""
        scale = WholeBodyOptions.moment_scale if self.moment_scale is None else self.moment_scale
        return WholeBodyOptions(com_height=com_height, stabilizer=self.stabilizer,
                                feedforward=self.feedforward, moment_scale=scale,
                                init_iterations=self.init_iterations,
                                feet_relative=self.feet_relative, anchor_feet=self.anchor_feet)


def run_loop(plant: Plant, controller: Controller, body: WholeBody, duration: float,
             hooks: Sequence[Hook] = ()) -> RunLog:
    """Simulate ``duration`` [s] of the closed loop; stop early at a fall or a divergence."""
    refs = controller.start()
    plant.reset(body.start(refs))
    steps = round(duration / plant.dt_control)
    log = RunLog(joint_names=list(plant.jmap.names), dt=plant.dt_control)
    shapes = dict(LOOP_CHANNELS, q_target=(len(plant.jmap.names),))
    hands, objects = plant.hand_sensor is not None, plant.object_body >= 0
    if hands:
        shapes |= HAND_CHANNELS
    if objects:
        shapes |= OBJECT_CHANNELS
    shapes |= controller.channels
    log.start(shapes, capacity=steps, derived=("dcm",))
    measure, step, command, actuate, advance, fallen, add = (
        plant.measure, controller.step, body.command, plant.actuate, plant.advance, plant.fallen,
        log.add)
    data = plant.scene.data
    wall = time.perf_counter()
    for _ in range(steps):
        m = measure()
        refs = step(m)
        cmd = command(refs, m)
        q_target = actuate(cmd.joints, m.t)
        advance()
        f, feet = m.floor, refs.feet
        add(m.t, refs.com, refs.com_vel, refs.zmp, cmd.com_cmd, m.com, m.com_vel, f.zmp, f.force,
            f.left_force_z, f.right_force_z, feet.left[:3, 3], feet.right[:3, 3], feet.left_share,
            m.left_sole, m.right_sole, cmd.drift, q_target, m.base_tilt,
            *((m.left_hand, m.right_hand) if hands else ()), *((m.object_pos,) if objects else ()),
            *controller.row)
        if hooks:
            now = plant.time
            for hook in hooks:
                hook(now, data)
        if plant.diverged_at is not None:
            log.diverged_at = plant.diverged_at
            break
        reason = fallen(m)
        if reason is not None:
            log.fell_at, log.fall_reason = m.t, reason
            break
    log.wall_time = time.perf_counter() - wall
    log.mujoco_warnings = plant.take_warnings()
    log.sim_time = plant.time if log.diverged_at is None else log.diverged_at + plant.dt_control
    log.fill("dcm", dcm(log["com"][:, :2], log["com_vel"][:, :2], body.omega))  # float by float
    return log


@dataclass
class ClosedLoop:
    """A plant and the whole body of the same robot, ready to run a controller.

    Attributes:
        plant: the MuJoCo plant.
        body: the whole body (IK model, stabilizer, feed-forward).
    """

    plant: Plant
    body: WholeBody

    @classmethod
    def humanoid(cls, scene: Scene | None = None, robot: placo.HumanoidRobot | None = None,
                 weights: IKWeights | None = None, loop: LoopOptions | None = None,
                 perturbations: Sequence[Perturbation] = (),
                 com_height: float | None = None,
                 profile: str | RobotProfile = "builtin") -> ClosedLoop:
        """A humanoid (the built-in one unless ``profile`` names another robot, its name, TOML
        path or profile): ``scene`` (the robot alone if ``None``), its placo model (the
        profile's at home if ``None``), the IK ``weights``, the ``loop`` options (``None``
        entries from the profile: :meth:`LoopOptions.for_robot`), the plant's
        ``perturbations`` and the COG height of the whole body [m] (the home pose's if
        ``None``)."""
        profile = robot_profile(profile)
        scene = Scene.of(profile) if scene is None else scene
        robot = load_profile_robot(profile) if robot is None else robot
        loop = (LoopOptions() if loop is None else loop).for_robot(profile)
        plant = Plant(scene, JointMap(robot.model, scene.model), loop.plant(), perturbations)
        return cls(plant, WholeBody(robot, plant.dt_control, weights, loop.whole_body(com_height)))

    @property
    def robot(self) -> placo.HumanoidRobot:
        """The whole body's placo robot."""
        return self.body.robot

    def run(self, controller: Controller, duration: float, hooks: Sequence[Hook] = ()) -> RunLog:
        """:func:`run_loop` of ``controller`` on this plant and whole body."""
        return run_loop(self.plant, controller, self.body, duration, hooks)


class ProgressLine:
    """A hook: the run's progress in simulated time on stderr, fitted to where stderr goes.

    On a terminal, a tqdm bar rewritten in place every ``every`` [s] of simulated time, with
    the simulated time, the wall-clock time so far and the ETA; elsewhere (a file, a pipe, a
    CI log) one plain line every ``plain_every`` [s] of wall-clock time (and one at the end),
    never carriage returns.
    """

    def __init__(self, label: str, total: float, stream: TextIO | None = None,
                 every: float = 0.1, plain_every: float = 5.0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        """Args:
            label: what runs (``push [force, 5 kg]``).
            total: simulated time of the run [s].
            stream: where to write (default ``sys.stderr``).
            every: simulated time between two updates [s].
            plain_every: wall-clock time between two plain lines [s].
            clock: the wall clock [s] (tests pass their own).
        """
        self.label, self.total, self.every, self.plain_every = label, total, every, plain_every
        self.stream = sys.stderr if stream is None else stream
        self.clock = clock
        self._start = clock()
        self._next = 0.0
        self._next_line = self._start + plain_every
        self._t = 0.0
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty()) if callable(isatty) else False
        self._bar: Any = None
        if self.tty:
            from tqdm import tqdm  # start-up cost (~0.1 s): only with a terminal to draw on

            self._bar = tqdm(total=round(total, 2), desc=label, unit="s", file=self.stream,
                             dynamic_ncols=True, leave=True,
                             bar_format="{desc}: {bar} t = {n:.2f} / {total:.2f} s "
                             "[{elapsed} < {remaining}]")

    def __call__(self, t: float, data: Any = None) -> None:
        self._t = t
        if t < self._next:
            return
        self._next = t + self.every
        if self._bar is not None:
            self._show(t)
            return
        now = self.clock()
        if now >= self._next_line:
            self._next_line = now + self.plain_every
            self._line(t, now)

    def _show(self, t: float) -> None:
        self._bar.n = round(min(t, self.total), 2)
        self._bar.refresh()

    def _line(self, t: float, now: float, done: bool = False) -> None:
        elapsed = now - self._start
        if done:
            tail = f"finished in {elapsed:.0f} s wall-clock"
        else:
            eta = elapsed * (self.total - t) / t if t > 0.0 else math.nan
            tail = f"{elapsed:.0f} s wall-clock, ETA {eta:.0f} s"
        self.stream.write(f"{self.label}: t = {t:.2f} / {self.total:.2f} s, {tail}\n")
        self.stream.flush()

    def close(self) -> None:
        """End the bar (or write the last plain line)."""
        if self._bar is not None:
            self._show(self._t)
            self._bar.close()
            return
        self._line(self._t, self.clock(), done=True)
