"""The closed loop as a Gymnasium environment: an agent's action every ``decision_period``.

Each :meth:`ClosedLoopEnv.step` runs ``decision_period / control period`` control steps of the
loop of :func:`mpcpush.loop.closed_loop.run_loop` (measure, the model-based controller's references
plus the action's residual (:func:`~mpcpush.envs.spaces.apply_residual`), the whole body, the
plant) and returns the observation of the next measurement
(:func:`~mpcpush.envs.spaces.observe`). An episode ends (``terminated``) when the robot falls or
the simulation diverges, and is cut (``truncated``) at ``duration``. :meth:`reset` builds the
scene, the robot and the controller again (about a second): every episode starts from the same
state, bit for bit. ``render_mode="rgb_array"`` renders the side camera of the videos
(:class:`~mpcpush.sim.render.FrameRenderer`; set ``MUJOCO_GL=egl`` before importing mujoco on a
machine without a display).
"""

from __future__ import annotations

from abc import abstractmethod
from typing import Any

import gymnasium
import numpy as np

from mpcpush.control.interface import Controller, References
from mpcpush.errors import ScenarioError
from mpcpush.loop.closed_loop import ClosedLoop
from mpcpush.output.video import default_follow
from mpcpush.sim.measurement import Measurement
from mpcpush.sim.render import FrameRenderer

from .spaces import OBSERVATION, Component, apply_residual, bounds, observe, size

FALL_PENALTY = 100.0
"""Subtracted from the reward of the step in which the robot falls or the simulation diverges,
in the rewards' unit (cm of progress): a metre, more than the baseline pushes the 5 kg box in a
20 s episode (~0.8 m), so that falling onto the object does not pay (with 10, random residuals
that shook the box 67 cm forward in 3.2 s before a fall out-scored the baseline's 17 in 6 s)."""


class ClosedLoopEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """Base of the mpcpush environments; subclasses build the loop and give the reward."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 20}  # noqa: RUF012 (gymnasium's)
    action_components: tuple[Component, ...] = ()

    def __init__(self, duration: float, decision_period: float = 0.05, render_mode: str | None = None,
                 render_size: tuple[int, int] = (640, 480)) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ScenarioError("render_mode", render_mode,
                                f"expected one of {self.metadata['render_modes']}")
        if not (np.isfinite(duration) and duration > 0):
            raise ScenarioError("duration", duration, "must be > 0 s")
        if not (np.isfinite(decision_period) and decision_period > 0):
            raise ScenarioError("decision_period", decision_period, "must be > 0 s")
        self.duration, self.decision_period = float(duration), float(decision_period)
        self.render_mode, self.render_size = render_mode, render_size
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.decision_period}
        n = size(self.action_components)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (n,), np.float32)
        high = bounds(OBSERVATION)
        self.observation_space = gymnasium.spaces.Box(-high, high, dtype=np.float64)
        self.loop: ClosedLoop | None = None
        self.controller: Controller | None = None
        self._m: Measurement | None = None
        self._refs: References | None = None
        self._renderer: Any = None
        self._every = 1

    @abstractmethod
    def build(self) -> tuple[ClosedLoop, Controller]:
        """A new closed loop and model-based controller, ready to start at t = 0."""

    @abstractmethod
    def reward(self, before: Measurement, after: Measurement, refs: References) -> float:
        """Reward of one control step from ``before`` to ``after`` under ``refs``."""

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.close_renderer()
        self.loop, self.controller = self.build()
        refs = self.controller.start()
        self.loop.plant.reset(self.loop.body.start(refs))
        self._every = max(1, round(self.decision_period / self.loop.plant.dt_control))
        self._m, self._refs = self.loop.plant.measure(), refs
        return observe(self._m, refs), self.info(None)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.loop is None or self.controller is None or self._m is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        plant, body, ctl = self.loop.plant, self.loop.body, self.controller
        total, ended, refs = 0.0, None, self._refs
        for _ in range(self._every):
            m = self._m
            refs = apply_residual(ctl.step(m), action, self.action_components)
            plant.actuate(body.command(refs, m).joints, m.t)
            plant.advance()
            ended = "diverged" if plant.diverged_at is not None else plant.fallen(m)
            self._m, self._refs = plant.measure(), refs
            total += self.reward(m, self._m, refs)
            if ended is not None:
                total -= FALL_PENALTY
                break
        truncated = ended is None and self._m.t >= self.duration - 1e-9
        assert refs is not None
        return observe(self._m, refs), float(total), ended is not None, truncated, self.info(ended)

    def info(self, ended: str | None) -> dict[str, Any]:
        """``t`` [s], ``phase`` of the controller, ``ended`` (why the episode terminated)."""
        assert self._m is not None and self._refs is not None
        return {"t": float(self._m.t), "phase": self._refs.phase, "ended": ended}

    def render(self) -> np.ndarray | None:
        """The side camera's RGB frame (height, width, 3) with ``render_mode="rgb_array"``."""
        if self.render_mode is None or self.loop is None:
            return None
        if self._renderer is None:
            model = self.loop.plant.scene.model
            self._renderer = FrameRenderer(model, self.render_size, default_follow(model))
        return self._renderer.render(self.loop.plant.scene.data.qpos)

    def close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def close(self) -> None:
        self.close_renderer()
        super().close()


def baseline_policy(observation: np.ndarray, env: ClosedLoopEnv) -> np.ndarray:
    """The documented baseline: no residual, i.e. the model-based controller alone."""
    return np.zeros(size(env.action_components), dtype=np.float32)
