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
from mpcpush.models.profile import FOOT_FRAMES, HAND_FRAMES
from mpcpush.sim import mujoco_log
from mpcpush.sim.fall import FallDetector, FallThresholds, tilt_angle
from mpcpush.sim.joint_map import JointMap
from mpcpush.sim.measurement import FloorReaction, JointCommand, Measurement
from mpcpush.sim.objects import OBJECT_BODY
from mpcpush.sim.perturbations import Perturbation
from mpcpush.sim.scene import Scene
from mpcpush.sim.sensors import HandForceSensor, floor_sensor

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
        mujoco_log.record()
        model = scene.model
        if np.any(jmap.mj_actuator < 0):
            missing = [n for n, a in zip(jmap.names, jmap.mj_actuator, strict=True) if a < 0]
            raise ModelError(f"Plant: joints without actuator: {missing}")
        self.contacts = floor_sensor(model, jmap.root_body, foot_bodies(scene))
        self.fall = FallDetector(jmap.root_body, self.options.fall)
        self.sole_sites = [scene.site_id(f) for f in FOOT_FRAMES]
        self.hand_sensor = HandForceSensor(model) if HandForceSensor.present(model) else None
        self._hands = [scene.site_id(h) for h in HAND_FRAMES] if self.hand_sensor else []
        self.object_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        for p in perturbations:
            p.bind(scene)
        self.perturbations = tuple(perturbations)
        self._floor: FloorReaction | None = None
        self._t0 = 0.0
        self.diverged_at: float | None = None
        self.per_hand = False  # measure each hand's force and the object's orientation too
        self._io: _StepIO | None = None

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
        self._io = _StepIO(self)
        self._actuate_joints(command)
        mujoco.mj_forward(model, data)
        self._floor = self.contacts.measure(data)

    def measure(self) -> Measurement:
        """Start a control step: apply the impulses due, run ``mj_step1`` and measure."""
        model, data, io = self.scene.model, self.scene.data, self._io
        assert io is not None and self._floor is not None, "Plant.measure before Plant.reset"
        t = float(data.time) - self._t0
        for p in self.perturbations:
            p.impulse(data, t)
        mujoco.mj_step1(model, data)
        mujoco.mj_subtreeVel(model, data)  # the COM velocity below
        sites = io.site_xpos[io.sites]  # soles, then palms: one copy
        hand = self.hand_sensor
        return Measurement(
            t, io.com.copy(), io.com_vel.copy(), float(io.root_pos[2]), tilt_angle(float(io.root_xmat[8])),
            sites[0], sites[1], self._floor, hand.measure(data) if hand is not None else None,
            sites[2] if io.hands else None, sites[3] if io.hands else None,
            io.object_pos.copy() if io.object_pos is not None else None,
            *self._steering_io(data, io))

    def _steering_io(self, data: mujoco.MjData, io: _StepIO) -> tuple[np.ndarray | None, ...]:
        """The measurement's per-hand forces and object orientation when :attr:`per_hand` is
        set (a steering controller's), else none (the default measurement is unchanged)."""
        if not self.per_hand:
            return ()
        hand = self.hand_sensor
        return (hand.per_hand(data) if hand is not None else None,
                io.object_quat.copy() if io.object_quat is not None else None)

    def _actuate_joints(self, command: JointCommand) -> np.ndarray:
        io = self._io
        assert io is not None
        q_target = command.q[io.pin_q]
        io.ctrl[io.actuators] = q_target
        io.qfrc[:] = 0.0
        if command.tau is not None:
            io.qfrc[io.dofs] = command.tau[io.pin_v]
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
        with the same actuation (in C, ``mj_step(model, data, n)``); measure the floor reaction
        of the last step.

        If MuJoCo reports a divergence (it then resets the state), or a velocity leaves
        :data:`MAX_SPEED`, :attr:`diverged_at` is set to the time the step started: the run
        must stop.
        """
        model, data, io = self.scene.model, self.scene.data, self._io
        assert io is not None
        t = float(data.time) - self._t0
        before = int(io.warnings[io.bad_qacc])
        mujoco.mj_step2(model, data)
        extra = self.options.control_every - 1
        if extra:
            mujoco.mj_step(model, data, extra)
        if int(io.warnings[io.bad_qacc]) > before or not (np.abs(data.qvel) < MAX_SPEED).all():
            self.diverged_at = t
        self._floor = self.contacts.measure(data)

    def fallen(self, m: Measurement) -> str | None:
        """Why the robot of measurement ``m`` has fallen (a sentence with the value), else ``None``."""
        return self.fall.check(m.base_height, m.base_tilt)

    @staticmethod
    def take_warnings() -> list[str]:
        """MuJoCo's warnings since the last call (the scene's compilation and the steps so
        far), forgotten here: see :mod:`mpcpush.sim.mujoco_log`."""
        return mujoco_log.take()


def _index(ix: np.ndarray) -> slice | np.ndarray:
    """``ix`` as the slice it spans when it is a run of consecutive indices (the same elements,
    basic instead of fancy indexing), else itself."""
    ix = np.asarray(ix)
    if ix.ndim == 1 and ix.size and np.array_equal(ix, np.arange(ix[0], ix[0] + ix.size)):
        return slice(int(ix[0]), int(ix[0]) + ix.size)
    return ix


class _StepIO:
    """What a control step reads and writes, bound once per run: views on the ``MjData``
    buffers (their memory is fixed) and the joint map's indices as slices where they can be."""

    def __init__(self, plant: Plant) -> None:
        data, jmap, root = plant.scene.data, plant.jmap, plant.jmap.root_body
        self.com, self.com_vel = data.subtree_com[root], data.subtree_linvel[root]
        self.root_pos, self.root_xmat = data.xpos[root], data.xmat[root]
        self.site_xpos = data.site_xpos
        self.hands = bool(plant._hands)
        self.sites = np.array([*plant.sole_sites, *plant._hands])
        self.object_pos = data.xpos[plant.object_body] if plant.object_body >= 0 else None
        self.object_quat = data.xquat[plant.object_body] if plant.object_body >= 0 else None
        self.ctrl, self.qfrc = data.ctrl, data.qfrc_applied
        self.pin_q, self.actuators = _index(jmap.pin_q), _index(jmap.mj_actuator)
        self.pin_v, self.dofs = _index(jmap.pin_v), _index(jmap.mj_dof)
        self.warnings, self.bad_qacc = data.warning.number, int(mujoco.mjtWarning.mjWARN_BADQACC)
