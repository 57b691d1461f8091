"""The Gymnasium environments: Gymnasium's own checker, episodes to their end, the baseline.

Each episode is a few simulated seconds (``duration``); the checker and the episodes simulate,
so they are slow (CI runs them with the gym extra installed).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason='needs pip install ".[gym]"')

import mpcpush.envs  # noqa: E402
from mpcpush.envs import OBSERVATION, PUSH_ACTION, baseline_policy, names  # noqa: E402
from mpcpush.envs.spaces import bounds  # noqa: E402


def episode(env, policy) -> tuple[int, float, bool, bool, dict]:
    """Run ``policy(obs)`` from a reset to the episode's end: steps, return, how it ended."""
    obs, info = env.reset(seed=1)
    steps, total = 0, 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        steps, total = steps + 1, total + reward
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            return steps, total, terminated, truncated, info


def test_observation_is_the_documented_vector() -> None:
    """The observation has one entry per documented name, within its documented bounds."""
    env = gymnasium.make("mpcpush/Push-v0", duration=1.0)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (len(names(OBSERVATION)),)
    assert np.all(np.abs(obs) <= bounds(OBSERVATION))
    env.close()


def test_action_is_the_documented_residual() -> None:
    """Push-v0's action space is [-1, 1] per documented residual entry."""
    env = gymnasium.make("mpcpush/Push-v0", duration=1.0)
    assert env.action_space.shape == (len(names(PUSH_ACTION)),)
    assert (env.action_space.low.min(), env.action_space.high.max()) == (-1.0, 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(mpcpush.envs.ENVIRONMENTS))
def test_check_env_passes(name: str) -> None:
    """gymnasium.utils.env_checker.check_env passes, rendering included, with no warning."""
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(name, duration=0.5, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


@pytest.fixture(scope="module")
def random_push() -> tuple[int, float, bool, bool, dict]:
    """Random residuals (seed 0) on Push-v0 for at most 6 s."""
    env = gymnasium.make("mpcpush/Push-v0", duration=6.0)
    env.action_space.seed(0)
    return episode(env, lambda obs: env.action_space.sample())


@pytest.mark.slow
def test_random_episode_runs_to_its_end(random_push) -> None:
    """Random residuals on Push-v0: the episode ends (a fall or the 6 s limit) with a finite
    return, within the 120 decisions of 6 s."""
    steps, total, terminated, truncated, _ = random_push
    assert (terminated or truncated) and np.isfinite(total) and steps <= 120


@pytest.fixture(scope="module")
def baseline_push() -> tuple[int, float, bool, bool, dict]:
    """The baseline policy (the model-based controller) on Push-v0 for 6 s."""
    env = gymnasium.make("mpcpush/Push-v0", duration=6.0)
    return episode(env, lambda obs: baseline_policy(obs, env.unwrapped))


@pytest.fixture(scope="module")
def baseline_walk() -> tuple[int, float, bool, bool, dict]:
    """The baseline policy on Walk-v0, a walk of 2 steps."""
    env = gymnasium.make("mpcpush/Walk-v0", steps=2)
    return episode(env, lambda obs: baseline_policy(obs, env.unwrapped))


@pytest.mark.slow
def test_baseline_push_runs_to_the_time_limit(baseline_push) -> None:
    """The baseline pushes for the whole 6 s (120 steps of 0.05 s) without a fall."""
    steps, _, terminated, truncated, info = baseline_push
    assert (truncated, terminated, steps) == (True, False, 120), info


@pytest.mark.slow
def test_baseline_push_moves_the_box(baseline_push) -> None:
    """The baseline's return is the box's progress: positive (measured ~16 cm, one push)."""
    assert baseline_push[1] > 5.0


@pytest.mark.slow
def test_baseline_beats_random_residuals(baseline_push, random_push) -> None:
    """The reward ranks the model-based controller above random residuals (measured: 17.4
    against -32.7, a fall after the box was shaken 67 cm: the fall penalty outweighs it)."""
    assert baseline_push[1] > random_push[1] + 10.0


@pytest.mark.slow
def test_baseline_walk_runs_to_its_end(baseline_walk) -> None:
    """The baseline walks to the end of the walk without a fall."""
    _, _, terminated, truncated, info = baseline_walk
    assert truncated and not terminated, info


@pytest.mark.slow
def test_baseline_walk_moves_forward(baseline_walk) -> None:
    """The walk's return, the COM's progress, is over 20 cm (two 0.17 m steps: ~34 cm)."""
    assert baseline_walk[1] > 20.0


@pytest.mark.slow
def test_rgb_array_frame() -> None:
    """render() returns an RGB frame of the requested size that is not blank."""
    env = gymnasium.make("mpcpush/Push-v0", duration=1.0, render_mode="rgb_array", render_size=(160, 120))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8 and frame.std() > 1.0
    env.close()
