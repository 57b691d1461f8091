"""The Gymnasium environment: a random policy against the baseline (the model-based controller).

``python examples/gym/random_and_baseline.py [SECONDS] [ENV_ID]`` (needs ``pip install ".[gym]"``):
one episode of each policy on ``mpcpush/Push-v0`` (default) or ``mpcpush/Walk-v0``, SECONDS long
(default 6), and the frame of its last step with ``render_mode="rgb_array"``.
"""

import sys

import numpy as np

try:
    import gymnasium as gym
except ImportError:
    sys.exit('this example needs Gymnasium: pip install ".[gym]"')

import mpcpush.envs  # registers mpcpush/Push-v0 and mpcpush/Walk-v0
from mpcpush.envs import baseline_policy

seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 6.0
env_id = sys.argv[2] if len(sys.argv) > 2 else "mpcpush/Push-v0"
env = gym.make(env_id, duration=seconds, render_mode="rgb_array", render_size=(320, 240))
env.action_space.seed(0)
policies = {"random": lambda obs: env.action_space.sample(),
            "baseline": lambda obs: baseline_policy(obs, env.unwrapped)}
for name, policy in policies.items():
    obs, info = env.reset(seed=0)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total, done = total + reward, terminated or truncated
    frame = env.render()
    print(f"{name:>8}: return {total:7.2f} after {info['t']:.2f} s ({info['ended'] or 'time limit'}); "
          f"last frame {frame.shape}, mean {np.mean(frame):.0f}")
print(f"observation: {', '.join(mpcpush.envs.names(mpcpush.envs.OBSERVATION)[:6])}, ... "
      f"({env.observation_space.shape[0]} entries)")
env.close()
