"""Run from outside the source tree against the installed wheel: every ggp/ env makes, steps and renders."""

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import gymnasium as gym
import numpy as np

import ggp_envs

assert "site-packages" in ggp_envs.__file__, f"imported from the source tree: {ggp_envs.__file__}"
ids = sorted(i for i in gym.registry if i.startswith("ggp/"))
assert len(ids) >= 4, ids
for env_id in ids:
    env = gym.make(env_id, render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    for _ in range(50):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.std() > 0, env_id
    env.close()
    print(f"wheel ok: {env_id} obs {obs.shape} frame {frame.shape}")
