"""The whole-body simulation loop: references in, IK + feed-forward + stabilizer, MuJoCo out.

The loop knows nothing of planners or gaits. It takes two callables of time:

- ``com_ref(t) -> (com_xy, com_vel_xy)``: the planned COM [m] and its velocity [m/s];
- ``feet(t) -> FeetTarget(left, right, left_share)``: sole frame poses (4x4) and the share of
  the support on the left foot in [0, 1] (1: left single support, 0.5: centred double
  support);

and optionally ``hands(t) -> {frame: pose or None}``. Each control step (every
``ik_every`` MuJoCo steps, 500 Hz by default) it measures the COM and DCM (``mj_step1``),
corrects the COM command with the DCM stabilizer, runs one IK step, sets the joint position
targets and the gravity feed-forward (``qfrc_applied``), finishes the MuJoCo step
(``mj_step2``) and logs the floor reaction measured in that step.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import mujoco
import numpy as np
import placo

from mpcpush.lipm import dcm
from mpcpush.models import humanoid
from mpcpush.sim.fall import FallDetector, FallThresholds
from mpcpush.sim.joint_map import JointMap
from mpcpush.sim.log import SimLog
from mpcpush.sim.measure import FloorContactSensor, measured_com
from mpcpush.sim.scene import Scene
from mpcpush.wholebody.feedforward import GravityFeedForward
from mpcpush.wholebody.ik import IKWeights, WholeBodyIK
from mpcpush.wholebody.robot import load_robot
from mpcpush.wholebody.stabilizer import DCMGains, DCMStabilizer


class FeetTarget(NamedTuple):
    """Sole frame targets at one instant."""

    left: np.ndarray  # 4x4 world pose of the left sole frame
    right: np.ndarray  # 4x4 world pose of the right sole frame
    left_share: float  # share of the support on the left foot [0, 1]


class ComReference(Protocol):
    """Planned COM: ``com_ref(t) -> (com_xy [m], com_vel_xy [m/s])``."""

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]: ...


class FeetSchedule(Protocol):
    """Foot targets: ``feet(t) -> FeetTarget``."""

    def __call__(self, t: float) -> FeetTarget: ...


HandSchedule = Callable[[float], Mapping[str, "np.ndarray | None"]]


@dataclass(frozen=True)
class LoopOptions:
    """Options of :class:`WholeBodySimulation`.

    Attributes:
        ik_every: MuJoCo steps per control (IK) step [-].
        com_height: COM height of the IK target and of the LIPM in the stabilizer [m]; the
            home pose COM height if ``None``.
        stabilizer: DCM feedback gains.
        feedforward: apply the gravity feed-forward torques.
        moment_scale: length weighting foot moments in the feed-forward split [m].
        init_iterations: IK iterations that bring the robot onto the references at t = 0.
        fall: fall thresholds; the run stops at the first fall.
        feet_relative: the stabilizer measures the COM relative to the measured support
            point (share-weighted soles) instead of in the world, so that feet landing off
            their targets do not bias the DCM feedback.
    """

    ik_every: int = 1
    com_height: float | None = None
    stabilizer: DCMGains = field(default_factory=DCMGains)
    feedforward: bool = True
    moment_scale: float = 0.11
    init_iterations: int = 300
    fall: FallThresholds = field(default_factory=FallThresholds)
    feet_relative: bool = True

    def __post_init__(self) -> None:
        if self.ik_every < 1:
            raise ValueError(f"LoopOptions.ik_every={self.ik_every!r} must be >= 1")
        if self.com_height is not None and not self.com_height > 0.0:
            raise ValueError(f"LoopOptions.com_height={self.com_height!r} m must be > 0")


class WholeBodySimulation:
    """The humanoid in MuJoCo driven by placo IK, gravity feed-forward and a DCM stabilizer."""

    def __init__(self, scene: Scene | None = None, robot: placo.HumanoidRobot | None = None,
                 weights: IKWeights | None = None, options: LoopOptions | None = None) -> None:
        """Args:
            scene: MuJoCo scene (the generated humanoid scene if ``None``).
            robot: placo robot of the same humanoid (loaded from the URDF if ``None``).
            weights: IK task weights.
            options: loop options.
        """
        self.scene = Scene.humanoid() if scene is None else scene
        self.robot = load_robot() if robot is None else robot
        self.options = LoopOptions() if options is None else options
        self.jmap = JointMap(self.robot.model, self.scene.model)
        if np.any(self.jmap.mj_actuator < 0):
            missing = [n for n, a in zip(self.jmap.names, self.jmap.mj_actuator, strict=True)
                       if a < 0]
            raise ValueError(f"WholeBodySimulation: joints without actuator: {missing}")
        self.dt_control = self.scene.dt * self.options.ik_every
        self.ik = WholeBodyIK(self.robot, self.dt_control, weights)
        self.com_height = (float(self.robot.com_world()[2]) if self.options.com_height is None
                           else self.options.com_height)
        self.stabilizer = DCMStabilizer(self.com_height, self.options.stabilizer)
        self.feedforward = GravityFeedForward(self.robot, self.options.moment_scale)
        model = self.scene.model
        self.contacts = FloorContactSensor(
            model, self.jmap.root_body,
            {"left": "left_foot_link", "right": "right_foot_link"})
        self.fall = FallDetector(self.jmap.root_body, self.options.fall)
        self.foot_sites = [self.scene.site_id(f) for f in humanoid.FOOT_FRAMES]
        self._tau = np.zeros(model.nv)

    @property
    def omega(self) -> float:
        """LIPM natural frequency sqrt(g / z_c) [1/s]."""
        return self.stabilizer.omega

    def _targets(self, com_xy: np.ndarray, feet: FeetTarget,
                 hands: Mapping[str, np.ndarray | None] | None) -> None:
        self.ik.set_com(np.array([com_xy[0], com_xy[1], self.com_height]))
        self.ik.set_feet(feet.left, feet.right)
        for frame, pose in (hands or {}).items():
            self.ik.set_hand(frame, pose)

    def _apply(self, left_share: float) -> np.ndarray:
        """Joint targets and feed-forward of the IK state to MuJoCo; returns the joint targets."""
        data, jmap = self.scene.data, self.jmap
        q_target = self.ik.q[jmap.pin_q]
        data.ctrl[jmap.mj_actuator] = q_target
        data.qfrc_applied[:] = 0.0
        if self.options.feedforward:
            tau = self.feedforward.solve(min(max(float(left_share), 0.0), 1.0)).tau
            data.qfrc_applied[jmap.mj_dof] = tau[jmap.pin_v]
        return q_target

    def _drift(self, target: FeetTarget) -> np.ndarray:
        """Measured minus planned support point (share-weighted soles), xy [m].

        With ``LoopOptions.feet_relative`` the stabilizer subtracts it from the measured COM, so
        it compares the COM with the feet where they really are, not where they were planned.
        """
        s = target.left_share
        sites = self.scene.data.site_xpos
        ml, mr = sites[self.foot_sites[0]].tolist(), sites[self.foot_sites[1]].tolist()
        pl, pr = target.left[:2, 3].tolist(), target.right[:2, 3].tolist()
        return np.array([(s * ml[a] + (1 - s) * mr[a]) - (s * pl[a] + (1 - s) * pr[a])
                         for a in range(2)])

    def _log_shapes(self) -> dict[str, tuple[int, ...]]:
        """The channels of :meth:`run`'s log, in its row order."""
        xy, xyz = (2,), (3,)
        return {"t": (), "com_ref": xy, "com_vel_ref": xy, "com_cmd": xy, "com": xyz,
                "com_vel": xyz, "dcm": xy, "zmp": xy, "floor_force": xyz, "left_force_z": (),
                "right_force_z": (), "left_target": xyz, "right_target": xyz, "left_share": (),
                "left_foot": xyz, "right_foot": xyz, "support_drift": xy,
                "q_target": (len(self.jmap.names),), "base_tilt": ()}

    def reset(self, com_ref: ComReference, feet: FeetSchedule,
              hands: HandSchedule | None = None) -> None:
        """Bring the IK onto the references at t = 0 and copy that pose, at rest, to MuJoCo."""
        com_xy, _ = com_ref(0.0)
        target = feet(0.0)
        self._targets(np.asarray(com_xy), target, hands(0.0) if hands else None)
        for _ in range(self.options.init_iterations):
            self.ik.solve()
        model, data = self.scene.model, self.scene.data
        self.scene.reset()
        data.qpos[:] = self.jmap.qpos_from_q(self.ik.q, data.qpos)
        data.qvel[:] = 0.0
        self._apply(target.left_share)
        mujoco.mj_forward(model, data)

    def run(self, duration: float, com_ref: ComReference, feet: FeetSchedule,
            hands: HandSchedule | None = None, reset: bool = True,
            on_step: Callable[[float], None] | None = None) -> SimLog:
        """Simulate ``duration`` [s]; stop early at a fall. Returns the log.

        ``on_step(t)``, if given, is called after every MuJoCo step (progress, viewer sync).
        """
        if not duration > 0.0:
            raise ValueError(f"WholeBodySimulation.run: duration={duration!r} s must be > 0")
        if reset:
            self.reset(com_ref, feet, hands)
        model, data = self.scene.model, self.scene.data
        n_steps = round(duration / self.scene.dt)
        log = SimLog(joint_names=list(self.jmap.names))
        log.start(self._log_shapes(), capacity=n_steps)
        k, omega, root = self.options.ik_every, self.omega, self.jmap.root_body
        sites, left_site, right_site = data.site_xpos, self.foot_sites[0], self.foot_sites[1]
        t0 = float(data.time)
        drift = np.zeros(2)
        com_cmd = np.asarray(com_ref(0.0)[0], dtype=float)
        target = feet(0.0)
        q_target = self.ik.q[self.jmap.pin_q]
        wall = time.perf_counter()
        for i in range(n_steps):
            t = float(data.time) - t0
            mujoco.mj_step1(model, data)
            com, com_vel = measured_com(model, data, root)
            c_ref, v_ref = com_ref(t)
            c_ref, v_ref = np.asarray(c_ref, dtype=float), np.asarray(v_ref, dtype=float)
            if i % k == 0:
                target = feet(t)
                drift = self._drift(target)
                com_meas = com[:2] - drift if self.options.feet_relative else com[:2]
                com_cmd = self.stabilizer.command(c_ref, v_ref, com_meas, com_vel[:2])
                self._targets(com_cmd, target, hands(t) if hands else None)
                self.ik.solve()
                q_target = self._apply(target.left_share)
            mujoco.mj_step2(model, data)
            reaction = self.contacts.measure(data)
            tilt = self.fall.tilt(data)
            (cx, cy, _), (vx, vy, _) = com.tolist(), com_vel.tolist()
            log.add(t, c_ref, v_ref, com_cmd, com, com_vel, (dcm(cx, vx, omega), dcm(cy, vy, omega)),
                    reaction.zmp, reaction.force, reaction.foot_force_z["left"],
                    reaction.foot_force_z["right"], target.left[:3, 3], target.right[:3, 3],
                    target.left_share, sites[left_site], sites[right_site], drift, q_target, tilt)
            if on_step is not None:
                on_step(t)
            reason = self.fall.check(data, tilt)
            if reason is not None:
                log.fell_at, log.fall_reason = t, reason
                break
        log.wall_time = time.perf_counter() - wall
        log.sim_time = float(data.time) - t0
        return log
