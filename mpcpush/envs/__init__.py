"""Gymnasium environments of mpcpush (``pip install ".[gym]"``): ``import mpcpush.envs`` registers

- ``mpcpush/Push-v0`` (:class:`~mpcpush.envs.push.PushEnv`): the humanoid pushes a box;
- ``mpcpush/Walk-v0`` (:class:`~mpcpush.envs.walk.WalkEnv`): it walks a planned straight line.

::

    import gymnasium as gym
    import mpcpush.envs
    env = gym.make("mpcpush/Push-v0", duration=10.0, mass=5.0, render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Observation: the measurement vector and the baseline's references; action: residuals on the
model-based references (:mod:`mpcpush.envs.spaces`); the zero action is the model-based
controller, the baseline policy (:func:`baseline_policy`). Keyword arguments of ``make`` are the
environment's (``duration`` [s], ``decision_period`` [s], ``render_mode``, ``render_size``) and
the job's options (:class:`~mpcpush.jobs.push.PushOptions`, :class:`~mpcpush.jobs.walk.WalkOptions`).
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError:  # the extra is missing: one line saying how to get it
    raise ImportError('mpcpush.envs needs Gymnasium: pip install ".[gym]"') from None

from .base import FALL_PENALTY, ClosedLoopEnv, baseline_policy
from .push import PushEnv
from .spaces import OBSERVATION, PUSH_ACTION, WALK_ACTION, names
from .walk import WalkEnv

ENVIRONMENTS = {"mpcpush/Push-v0": "mpcpush.envs.push:PushEnv",
                "mpcpush/Walk-v0": "mpcpush.envs.walk:WalkEnv"}
for _id, _entry in ENVIRONMENTS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry)

__all__ = ["ENVIRONMENTS", "FALL_PENALTY", "OBSERVATION", "PUSH_ACTION", "WALK_ACTION", "ClosedLoopEnv",
           "PushEnv", "WalkEnv", "baseline_policy", "names"]
