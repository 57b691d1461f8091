"""``mpcpush/Walk-v0``: the humanoid walks a planned straight line under an agent's residuals.

The model-based controller is the walk job's :class:`~mpcpush.control.walking.WalkingController`
on the planner's COG plan (:func:`mpcpush.jobs.walk.walk_loop`, planned once per environment);
the action (:data:`~mpcpush.envs.spaces.WALK_ACTION`) shifts its COG reference. Reward per
control step: the COM's progress along x [cm], minus :data:`~mpcpush.envs.base.FALL_PENALTY`
at a fall. The episode lasts the walk and its settling time unless ``duration`` is given.
"""

from __future__ import annotations

from typing import Any

from mpcpush.control.interface import Controller, References
from mpcpush.jobs.walk import WalkOptions, prepare, walk_loop
from mpcpush.loop.closed_loop import ClosedLoop
from mpcpush.planning.scenario_plan import plan
from mpcpush.sim.measurement import Measurement

from .base import ClosedLoopEnv
from .spaces import WALK_ACTION


class WalkEnv(ClosedLoopEnv):
    """The walk job as an environment; ``options`` are :class:`~mpcpush.jobs.walk.WalkOptions`
    fields (``steps``, ``step_length``, ``planner``, ``robot``, ...)."""

    action_components = WALK_ACTION

    def __init__(self, duration: float | None = None, decision_period: float = 0.05,
                 render_mode: str | None = None, render_size: tuple[int, int] = (640, 480),
                 **options: Any) -> None:
        self.options = WalkOptions(**{"steps": 4, **options, "progress": False, "plots": False}).resolved()
        self.scenario, _ = prepare(None, self.options)
        self.plan = plan(self.scenario, self.options.planner, **self.options.planner_options)
        length = self.plan.t[-1] + self.options.settle
        super().__init__(length if duration is None else duration, decision_period, render_mode,
                         render_size)

    def build(self) -> tuple[ClosedLoop, Controller]:
        _, robot = prepare(None, self.options)
        loop, controller, _ = walk_loop(self.scenario, robot, self.options, self.plan)
        return loop, controller

    def reward(self, before: Measurement, after: Measurement, refs: References) -> float:
        return 100.0 * float(after.com[0] - before.com[0])
