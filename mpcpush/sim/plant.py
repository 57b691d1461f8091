"""The plant: the robot, the floor and the objects in MuJoCo, stepped at the control rate.

One control step is three calls, in this order::

    m = plant.measure()      # mj_step1: the state at t, the sensors' last values
    plant.actuate(command)   # joint position targets, feed-forward, perturbations at t
    plant.advance()          # mj_step2, then the other MuJoCo steps of the control period

The plant knows no controller, gait or planner: it turns a :class:`JointCommand` into
actuator targets (by joint name, through a :class:`~mpcpush.sim.joint_map.JointMap`), applies
the :mod:`perturbations <mpcpush.sim.perturbations>` a job gives it, and reports a
:class:`Measurement` per control step. A simulation that diverges (MuJoCo's "bad QACC"
warning, after which MuJoCo resets the state) is reported by :attr:`Plant.diverged_at` at the
time it happened, never as a reset.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from mpcpush.errors import ModelError
from mpcpush.models.profile import FOOT_FRAMES
from mpcpush.sim.fall import FallDetector, FallThresholds
from mpcpush.sim.joint_map import JointMap
from mpcpush.sim.measurement import FloorReaction, JointCommand, Measurement
from mpcpush.sim.objects import OBJECT_BODY
from mpcpush.sim.perturbations import Perturbation
from mpcpush.sim.scene import Scene
from mpcpush.sim.sensors import HAND_SITES, FloorContactSensor, HandForceSensor, measured_com

MAX_SPEED = 1e3
"""[m/s, rad/s]: a generalised velocity beyond this (or not finite) is a diverged simulation:
no body of a walking robot or a pushed box moves at a kilometre per second, while MuJoCo's own
check (``mjWARN_BADQACC``, accelerations beyond 1e10) can let a blown-up state through."""


def foot_bodies(scene: Scene) -> tuple[str, str]:
    """The left and right foot bodies: those carrying the sole sites (``left_foot``,
    ``right_foot``, :mod:`models.profile`); their contacts with the floor are the support."""
    model = scene.model
    left, right = (model.body(int(model.site_bodyid[scene.site_id(f)])).name for f in FOOT_FRAMES)
    return left, right


@dataclass(frozen=True)
class PlantOptions:
    """Options of :class:`Plant`.

    Attributes:
        control_every: MuJoCo steps per control step [-] (1: control at the MuJoCo rate,
            500 Hz with the default 2 ms step).
        fall: fall thresholds.
    """

    control_every: int = 1
    fall: FallThresholds = field(default_factory=FallThresholds)

    def __post_init__(self) -> None:
        if isinstance(self.control_every, bool) or not isinstance(self.control_every, int) \
                or self.control_every < 1:
            raise ModelError(f"PlantOptions.control_every={self.control_every!r} must be an "
                             "integer >= 1")


class Plant:
    """The MuJoCo scene driven by joint commands, measured once per control step."""

    def __init__(self, scene: Scene, jmap: JointMap, options: PlantOptions | None = None,
                 perturbations: Sequence[Perturbation] = ()) -> None:
        """Args:
            scene: the compiled MuJoCo scene (robot, floor, objects).
            jmap: joint map between the whole body's (pinocchio) model and the scene.
            options: control period and fall thresholds.
            perturbations: forces and impulses applied to the scene during the run.
        """
        self.scene, self.jmap = scene, jmap
        self.options = PlantOptions() if options is None else options
        model = scene.model
        if np.any(jmap.mj_actuator < 0):
            missing = [n for n, a in zip(jmap.names, jmap.mj_actuator, strict=True) if a < 0]
            raise ModelError(f"Plant: joints without actuator: {missing}")
        self.contacts = FloorContactSensor(model, jmap.root_body, foot_bodies(scene))
        self.fall = FallDetector(jmap.root_body, self.options.fall)
        self.sole_sites = [scene.site_id(f) for f in FOOT_FRAMES]
        self.hand_sensor = HandForceSensor(model) if HandForceSensor.present(model) else None
        self._hands = [scene.site_id(h) for h in HAND_SITES] if self.hand_sensor else []
        self.object_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        for p in perturbations:
            p.bind(scene)
        self.perturbations = tuple(perturbations)
        self._floor: FloorReaction | None = None
        self._t0 = 0.0
        self.diverged_at: float | None = None

    @property
    def dt(self) -> float:
        """MuJoCo integration step [s]."""
        return self.scene.dt

    @property
    def dt_control(self) -> float:
        """Control period: ``control_every`` MuJoCo steps [s]."""
        return self.scene.dt * self.options.control_every

    @property
    def time(self) -> float:
        """Time since :meth:`reset` [s]."""
        return float(self.scene.data.time) - self._t0

    def reset(self, command: JointCommand) -> None:
        """Put the robot at rest in the command's configuration, actuated by it, at t = 0."""
        model, data = self.scene.model, self.scene.data
        self.scene.reset()
        data.qpos[:] = self.jmap.qpos_from_q(command.q, data.qpos)
        data.qvel[:] = 0.0
        self._t0 = float(data.time)
        self.diverged_at = None
        self._actuate_joints(command)
        mujoco.mj_forward(model, data)
        self._floor = self.contacts.measure(data)

    def measure(self) -> Measurement:
        """Start a control step: apply the impulses due, run ``mj_step1`` and measure."""
        model, data, t = self.scene.model, self.scene.data, self.time
        for p in self.perturbations:
            p.impulse(data, t)
        mujoco.mj_step1(model, data)
        com, com_vel = measured_com(model, data, self.jmap.root_body)
        sites = data.site_xpos
        hands = self._hands
        assert self._floor is not None, "Plant.measure before Plant.reset"
        return Measurement(
            t, com, com_vel, float(data.xpos[self.jmap.root_body, 2]), self.fall.tilt(data),
            sites[self.sole_sites[0]].copy(), sites[self.sole_sites[1]].copy(), self._floor,
            self.hand_sensor.measure(data) if self.hand_sensor is not None else None,
            sites[hands[0]].copy() if hands else None, sites[hands[1]].copy() if hands else None,
            data.xpos[self.object_body].copy() if self.object_body >= 0 else None)

    def _actuate_joints(self, command: JointCommand) -> np.ndarray:
        data, jmap = self.scene.data, self.jmap
        q_target = command.q[jmap.pin_q]
        data.ctrl[jmap.mj_actuator] = q_target
        data.qfrc_applied[:] = 0.0
        if command.tau is not None:
            data.qfrc_applied[jmap.mj_dof] = command.tau[jmap.pin_v]
        return q_target

    def actuate(self, command: JointCommand, t: float) -> np.ndarray:
        """Send ``command`` to the servos and apply the perturbation forces at ``t`` [s].

        Returns the joint position targets (in ``jmap.names`` order).
        """
        q_target = self._actuate_joints(command)
        data = self.scene.data
        for p in self.perturbations:
            p.apply(data, t)
        return q_target

    def advance(self) -> None:
        """Finish the control step: ``mj_step2``, then the remaining MuJoCo steps of the period
        with the same actuation; measure the floor reaction of the last step.

        If MuJoCo reports a divergence (it then resets the state), or a velocity leaves
        :data:`MAX_SPEED`, :attr:`diverged_at` is set to the time the step started: the run
        must stop.
        """
        model, data = self.scene.model, self.scene.data
        t = self.time
        bad = mujoco.mjtWarning.mjWARN_BADQACC
        before = int(data.warning[bad].number)
        mujoco.mj_step2(model, data)
        extra = self.options.control_every - 1
        if extra:
            mujoco.mj_step(model, data, extra)
        if int(data.warning[bad].number) > before or not (np.abs(data.qvel) < MAX_SPEED).all():
            self.diverged_at = t
        self._floor = self.contacts.measure(data)

    def fallen(self, m: Measurement) -> str | None:
        """Why the robot of measurement ``m`` has fallen (a sentence with the value), else ``None``."""
        return self.fall.check(m.base_height, m.base_tilt)
