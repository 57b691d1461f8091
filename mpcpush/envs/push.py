"""``mpcpush/Push-v0``: the humanoid pushes a box (the paper's job) under an agent's residuals.

The model-based controller is :class:`~mpcpush.control.pushing.PushingController` (or the
continuous gait's) of :func:`mpcpush.jobs.push.push_loop`; the action
(:data:`~mpcpush.envs.spaces.PUSH_ACTION`) shifts its COG reference and its hand targets.
Reward per control step: the object's progress along x [cm], minus ``RULE_PENALTY`` per second
of hand force above ``RULE_FORCE`` in single support (the paper's rule: push only in double
support), minus :data:`~mpcpush.envs.base.FALL_PENALTY` at a fall.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from mpcpush.control.interface import Controller, References
from mpcpush.jobs.push import PushOptions, push_loop
from mpcpush.loop.closed_loop import ClosedLoop
from mpcpush.sim.measurement import Measurement

from .base import ClosedLoopEnv
from .spaces import PUSH_ACTION

RULE_FORCE = 10.0
"""Hand force along x above which a single support breaks the pushing rule [N]."""
RULE_PENALTY = 1.0
"""Penalty per second of broken rule [1/s]."""


class PushEnv(ClosedLoopEnv):
    """The push job as an environment; ``options`` are :class:`~mpcpush.jobs.push.PushOptions`
    fields (``mass``, ``friction``, ``planner``, ``robot``, ``gait``, ...), ``duration`` the
    episode's length [s]."""

    action_components = PUSH_ACTION

    def __init__(self, duration: float = 20.0, decision_period: float = 0.05,
                 render_mode: str | None = None, render_size: tuple[int, int] = (640, 480),
                 **options: Any) -> None:
        super().__init__(duration, decision_period, render_mode, render_size)
        self.options = replace(PushOptions(**options), duration=self.duration).resolved()

    def build(self) -> tuple[ClosedLoop, Controller]:
        return push_loop(self.options)

    def reward(self, before: Measurement, after: Measurement, refs: References) -> float:
        progress = 0.0
        if before.object_pos is not None and after.object_pos is not None:
            progress = 100.0 * float(after.object_pos[0] - before.object_pos[0])
        force = 0.0 if after.hand_force is None else abs(float(after.hand_force[0]))
        broken = refs.phase == "single" and force > RULE_FORCE
        return progress - (RULE_PENALTY * (after.t - before.t) if broken else 0.0)
