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
from mpcpush.sim.objects import OBJECT_BODY
from mpcpush.sim.scene import Scene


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
    """A constant force holding the pushed object back: ``force`` [N] along -x (towards the
    robot) between ``t0`` and ``t1`` [s], applied at the object's centre of mass.

    It acts whether or not the object moves: released on an object that is not pushed, it
    pushes the object towards the robot.
    """

    t0: float
    t1: float
    force: float
    _body: int = field(default=-1, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        values = (self.t0, self.t1, self.force)
        if not all(math.isfinite(v) for v in values):
            raise ScenarioError("disturb", values, "values must be finite")
        if self.t0 < 0.0 or self.t1 <= self.t0:
            raise ScenarioError("disturb", values, "needs 0 <= T0 < T1 [s]")
        if self.force < 0.0:
            raise ScenarioError("disturb", values, "FORCE holds the object back: it must be >= 0 N")

    def at(self, t: float) -> float:
        """The force along x on the object at ``t`` [N] (negative: towards the robot)."""
        return -self.force if self.t0 <= t < self.t1 else 0.0

    def bind(self, scene: Scene) -> None:
        object.__setattr__(self, "_body", scene.body_id(OBJECT_BODY))

    def apply(self, data: mujoco.MjData, t: float) -> None:
        data.xfrc_applied[self._body, 0] = self.at(t)


class VelocityKick(Perturbation):
    """COG velocity jumps: at each time ``t_k`` [s] the robot's free-joint linear velocity (world
    axes) changes by ``delta_k`` [m/s], which changes the velocity of every body, hence of the
    COM, by the same amount (a scenario's ``disturbances``)."""

    def __init__(self, kicks: list[tuple[float, tuple[float, float]]]) -> None:
        self.pending = sorted(((float(t), np.asarray(dv, dtype=float)) for t, dv in kicks),
                              key=lambda k: k[0])
        self.applied: list[float] = []
        self._dof = -1

    def bind(self, scene: Scene) -> None:
        model = scene.model
        root = int(model.jnt_bodyid[0]) if model.njnt else -1
        joint = int(model.body_jntadr[root]) if root >= 0 else -1
        if joint < 0 or model.jnt_type[joint] != mujoco.mjtJoint.mjJNT_FREE:
            raise ModelError("VelocityKick: the robot's root body has no free joint")
        self._dof = int(model.jnt_dofadr[joint])

    def impulse(self, data: mujoco.MjData, t: float) -> None:
        while self.pending and t >= self.pending[0][0] - 1e-9:
            when, delta = self.pending.pop(0)
            data.qvel[self._dof:self._dof + 2] += delta
            self.applied.append(when)
