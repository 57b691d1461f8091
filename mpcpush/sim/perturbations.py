"""Perturbations the plant applies during a run: forces on bodies and velocity impulses.

A job builds them from its options and gives them to the :class:`~mpcpush.sim.plant.Plant`;
controllers never touch MuJoCo. Each perturbation is bound to the scene once
(:meth:`Perturbation.bind`), then called at every control step: :meth:`~Perturbation.impulse`
before the state is measured, :meth:`~Perturbation.apply` with the actuation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from mpcpush.errors import ModelError, ScenarioError
from mpcpush.models.mjcf import ROOT_JOINT
from mpcpush.scenario.limits import LIMITS
from mpcpush.sim.objects import OBJECT_BODY
from mpcpush.sim.scene import Scene


def root_joint(model: mujoco.MjModel) -> int:
    """The robot's free joint (named ``root``, :data:`mpcpush.models.mjcf.ROOT_JOINT`)."""
    joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, ROOT_JOINT)
    if joint < 0 or model.jnt_type[joint] != mujoco.mjtJoint.mjJNT_FREE:
        raise ModelError(f"the scene has no free joint named {ROOT_JOINT!r} (the robot's root)")
    return joint


def _check_values(name: str, values: tuple[float, ...]) -> None:
    """Times first, forces last: finite numbers, times within the longest run
    (``limits.sim_duration``) and forces within ``limits.max_force``, else a ScenarioError."""
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
               for v in values):
        raise ScenarioError(name, values, "values must be finite numbers")
    longest = LIMITS.sim_duration[1]
    if any(abs(v) > longest for v in values[:2]):
        raise ScenarioError(name, values, f"times must be within the longest run, {longest:g} s "
                            "(limits.sim_duration)")
    if any(abs(v) > LIMITS.max_force for v in values[2:]):
        raise ScenarioError(name, values, f"forces must be within {LIMITS.max_force:g} N "
                            "(limits.max_force)")


class Perturbation:
    """Base class: a perturbation does nothing unless it overrides a hook."""

    def bind(self, scene: Scene) -> None:
        """Resolve the bodies and joints it acts on (once, before the run)."""

    def impulse(self, data: mujoco.MjData, t: float) -> None:
        """Change the state at time ``t`` [s] (before it is measured)."""

    def apply(self, data: mujoco.MjData, t: float) -> None:
        """Set applied forces for the control step starting at ``t`` [s]."""


@dataclass(frozen=True)
class ObjectForce(Perturbation):
    """A constant force on the pushed object: ``force`` [N] along -x (towards the robot) between
    ``t0`` and ``t1`` [s], applied at the object's centre of mass.

    It acts whether or not the object moves: above the floor friction ``mu m g`` it drives the
    object back into the robot, also while the robot steps with its hands off it. A person
    holding the object is :class:`ObjectHold`.
    """

    t0: float
    t1: float
    force: float
    _body: int = field(default=-1, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        values = (self.t0, self.t1, self.force)
        _check_values("disturb", values)
        if self.t0 < 0.0 or self.t1 <= self.t0:
            raise ScenarioError("disturb", values, "needs 0 <= T0 < T1 [s]")
        if self.force < 0.0:
            raise ScenarioError("disturb", values, "FORCE holds the object back: it must be >= 0 N")

    def at(self, t: float) -> float:
        """The force along x on the object at ``t`` [N] (negative: towards the robot)."""
        return -self.force if self.t0 <= t < self.t1 else 0.0

    def bind(self, scene: Scene) -> None:
        """Find the object's body in ``scene``."""
        object.__setattr__(self, "_body", scene.body_id(OBJECT_BODY))

    def apply(self, data: mujoco.MjData, t: float) -> None:
        """Apply the force at time ``t`` [s] to the object."""
        data.xfrc_applied[self._body, 0] = self.at(t)


class VelocityKick(Perturbation):
    """COG velocity jumps: at each time ``t_k`` [s] the robot's free-joint linear velocity (world
    axes) changes by ``delta_k`` [m/s], which changes the velocity of every body, hence of the
    COM, by the same amount (a scenario's ``disturbances``)."""

    def __init__(self, kicks: list[tuple[float, tuple[float, float]]]) -> None:
        self.pending = sorted(((float(t), np.asarray(dv, dtype=float)) for t, dv in kicks),
                              key=lambda k: k[0])
        self._dof = -1

    def bind(self, scene: Scene) -> None:
        """Find the robot's free joint in ``scene``."""
        self._dof = int(scene.model.jnt_dofadr[root_joint(scene.model)])

    def impulse(self, data: mujoco.MjData, t: float) -> None:
        """Add the kicks due by time ``t`` [s] to the base velocity."""
        while self.pending and t >= self.pending[0][0] - 1e-9:
            _, delta = self.pending.pop(0)
            data.qvel[self._dof:self._dof + 2] += delta


ACTIVE_RAMP = 0.2
"""[s]: an active hold's force rises from 0 to its full value, and falls back, over this."""


@dataclass(frozen=True)
class ObjectHold(Perturbation):
    """A person holds the pushed object between ``t0`` and ``t1`` [s]: dry friction of up to
    ``max_force`` [N] on the object's x translation.

    Implemented as MuJoCo's joint friction loss on the x degree of freedom of the object's free
    joint (an implicit, dissipative constraint: it opposes the motion and the net load that
    would cause it, up to ``max_force``, and never exceeds that load), so the hold stops or
    slows a push but never pushes the object toward the robot, and leaves nothing stored when
    it ends. ``solref = (2 timestep, 1)`` and ``solimp[:2] = 0.99`` make it stiff.

    ``active``: the person pushes the object toward the robot instead, with ``max_force`` [N]
    along -x (rising and falling over :data:`ACTIVE_RAMP`, a person's push, not a step), applied
    at its centre of mass whatever the object does (:meth:`at`).
    """

    t0: float
    t1: float
    max_force: float
    active: bool = False
    _dof: int = field(default=-1, init=False, repr=False, compare=False)
    _body: int = field(default=-1, init=False, repr=False, compare=False)
    _model: list[mujoco.MjModel] = field(default_factory=list, init=False, repr=False,
                                         compare=False)

    def __post_init__(self) -> None:
        values = (self.t0, self.t1, self.max_force)
        _check_values("hold", values)
        if self.t0 < 0.0 or self.t1 <= self.t0:
            raise ScenarioError("hold", values, "needs 0 <= T0 < T1 [s]")
        if self.max_force <= 0.0:
            raise ScenarioError("hold", values, "FMAX must be > 0 N")

    def bind(self, scene: Scene) -> None:
        """Find the object's sliding joint in ``scene``."""
        model = scene.model
        body = scene.body_id(OBJECT_BODY)
        object.__setattr__(self, "_dof", int(model.jnt_dofadr[model.body_jntadr[body]]))
        object.__setattr__(self, "_body", body)
        self._model[:] = [model]
        model.dof_frictionloss[self._dof] = 0.0

    def at(self, t: float) -> float:
        """The active hold's force along x on the object at ``t`` [s] [N] (negative: towards the
        robot; 0 for a passive hold): ``max_force`` between the ramps of :data:`ACTIVE_RAMP`."""
        if not self.active or not self.t0 <= t < self.t1:
            return 0.0
        rise = min(1.0, (t - self.t0) / ACTIVE_RAMP, (self.t1 - t) / ACTIVE_RAMP)
        return -self.max_force * rise

    def apply(self, data: mujoco.MjData, t: float) -> None:
        """Set the object's friction loss at time ``t`` [s]: the hold's force while it lasts, else 0
        (an active hold: the force of :meth:`at` on the object)."""
        if self.active:
            data.xfrc_applied[self._body, 0] = self.at(t)
            return
        model, dof = self._model[0], self._dof
        loss = self.max_force if self.t0 <= t < self.t1 else 0.0
        if model.dof_frictionloss[dof] != loss:
            model.dof_frictionloss[dof] = loss
            model.dof_solref[dof] = (2.0 * model.opt.timestep, 1.0)
            model.dof_solimp[dof, :2] = 0.99


@dataclass(frozen=True)
class PelvisPush(Perturbation):
    """A push on the robot: the horizontal force ``(fx, fy)`` [N, world axes] on the root body
    (the pelvis) between ``t`` and ``t + duration`` [s], through ``xfrc_applied``."""

    t: float
    duration: float
    fx: float
    fy: float
    _body: int = field(default=-1, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        values = (self.t, self.duration, self.fx, self.fy)
        _check_values("push_robot", values)
        if self.t < 0.0 or self.duration <= 0.0:
            raise ScenarioError("push_robot", values, "needs T >= 0 and DURATION > 0 [s]")

    def bind(self, scene: Scene) -> None:
        """Find the robot's base body in ``scene``."""
        object.__setattr__(self, "_body", int(scene.model.jnt_bodyid[root_joint(scene.model)]))

    def apply(self, data: mujoco.MjData, t: float) -> None:
        """Apply the push's force to the pelvis while it lasts, else none, at time ``t`` [s]."""
        on = self.t <= t < self.t + self.duration
        data.xfrc_applied[self._body, :2] = (self.fx, self.fy) if on else (0.0, 0.0)
