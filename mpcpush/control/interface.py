"""The controller interface: ``step(measurement) -> References``, replans as logged events.

A controller turns each :class:`~mpcpush.sim.measurement.Measurement` into the references of
that control step: COG, feet, hands, the support share and the phase. It replans in plain
sight (as placo's walk loop does, ``if can_replan: trajectory = walk.replan(...)``) and
records every replan as a :class:`Replan` with its time and cost. Controllers never touch
MuJoCo; the whole body (:mod:`mpcpush.wholebody`) turns references into joint commands.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from mpcpush.lipm.trajectory import Trajectory
from mpcpush.sim.measurement import Measurement


class FeetTarget(NamedTuple):
    """Sole frame targets at one instant."""

    left: np.ndarray  # 4x4 world pose of the left sole frame
    right: np.ndarray  # 4x4 world pose of the right sole frame
    left_share: float  # share of the support on the left foot [0, 1]


@dataclass(frozen=True, slots=True)
class References:
    """What the controller asks of the whole body at time ``t``.

    Attributes:
        t: time [s].
        com, com_vel: planned COG (x, y) [m] and its velocity [m/s].
        zmp: the plan's ZMP (eq 6 of the planned COG) (x, y) [m].
        feet: sole targets and the left support share.
        hands: hand frame → 4x4 target pose, ``None`` to release a hand task; ``None`` for
            no hand tasks.
        phase: the gait phase (``"stop"``, ``"double"``, ``"single"``, ``"push"``).
        hand_weight: IK weight of the hand position tasks [-]; ``None`` keeps the IK's.
        hand_force: the force the hands apply to the object (x, y, z) [N] for the static
            feed-forward (:mod:`~mpcpush.wholebody.hand_wrench`); ``None``: gravity only.
        trunk_yaw: heading of the trunk orientation task [rad]; ``None`` keeps the IK's.
    """

    t: float
    com: np.ndarray
    com_vel: np.ndarray
    zmp: np.ndarray
    feet: FeetTarget
    hands: Mapping[str, np.ndarray | None] | None = None
    phase: str = ""
    hand_weight: float | None = None
    hand_force: np.ndarray | None = None
    trunk_yaw: float | None = None


@dataclass(frozen=True)
class Replan:
    """One replan: when, what it cost, why, and how continuous the new plan is at ``t``.

    Attributes:
        t: the connection time [s].
        solve_time: planner wall time [s].
        reason: what triggered it (e.g. ``"push end"``).
        jump_com, jump_com_vel, jump_zmp: largest difference between the old and the new
            plan at ``t`` [m, m/s, m] (continuity of Section V).
        detail: the controller's figure of the replan (e.g. the push amount [m]).
    """

    t: float
    solve_time: float
    reason: str
    jump_com: float = 0.0
    jump_com_vel: float = 0.0
    jump_zmp: float = 0.0
    detail: float = float("nan")

    @classmethod
    def between(cls, old: Trajectory, new: Trajectory, t: float, solve_time: float, reason: str,
                detail: float = float("nan")) -> Replan:
        """The replan from plan ``old`` to plan ``new`` connected at ``t`` [s]: the jumps of
        COG, COG velocity and ZMP (eq 6) between them there."""
        before, after = old.evaluate(t), new.evaluate(t)
        w = old.omega
        return cls(t, solve_time, reason, float(np.abs(before.com - after.com).max()),
                   float(np.abs(before.com_vel - after.com_vel).max()),
                   float(np.abs(before.zmp(w) - after.zmp(w)).max()), detail)


class Controller(ABC):
    """Maps each measurement to the references of that control step.

    Subclasses set :attr:`channels` (their own log channels, name → row shape) and fill
    :attr:`row` with the values of one row at every :meth:`step`.
    """

    channels: ClassVar[Mapping[str, tuple[int, ...]]] = {}

    def __init__(self) -> None:
        self.replans: list[Replan] = []
        self.row: tuple[object, ...] = ()

    @abstractmethod
    def start(self) -> References:
        """The references at t = 0, before the first measurement (the initial posture)."""

    @abstractmethod
    def step(self, m: Measurement) -> References:
        """The references for measurement ``m`` (replanning first if it is due)."""

    @property
    def duration(self) -> float | None:
        """How long the controller's plan lasts [s], ``None`` if it runs until stopped."""
        return None
