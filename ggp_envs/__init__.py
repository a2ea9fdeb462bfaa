"""ggp's games as Gymnasium environments, registered on import.

>>> import gymnasium as gym
>>> import ggp_envs
>>> env = gym.make("ggp/FlappyBird-v0")
>>> obs, info = env.reset(seed=0)

Without a prior import: ``gym.make("ggp_envs:ggp/FlappyBird-v0")``.
"""

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

#: Every id this package registers, with its entry point and registration settings.
ENVS = {
    "ggp/FlappyBird-v0": dict(
        entry_point="ggp_envs.flappy_bird:FlappyBirdEnv",
        vector_entry_point="ggp_envs.vector.flappy_bird:FlappyBirdVectorEnv",
        max_episode_steps=10_000, reward_threshold=145.0
    ),
    "ggp/Pong-v0": dict(
        entry_point="ggp_envs.pong.single:PongEnv",
        vector_entry_point="ggp_envs.vector.pong:PongVectorEnv",
        max_episode_steps=20_000,
        reward_threshold=5.0,
    ),
    "ggp/Snake-v0": dict(
        entry_point="ggp_envs.snake:SnakeEnv",
        vector_entry_point="ggp_envs.vector.snake:SnakeVectorEnv",
        max_episode_steps=20_000,
        reward_threshold=19.0,
    ),
    "ggp/Platformer-v0": dict(
        entry_point="ggp_envs.platformer.env:PlatformerEnv", max_episode_steps=10_000, reward_threshold=130.0
    ),
    "ggp/PlatformerGen-v0": dict(
        entry_point="ggp_envs.platformer.generated:PlatformerGenEnv", max_episode_steps=10_000, reward_threshold=130.0
    ),
    "ggp/Platformer-v1": dict(
        entry_point="ggp_envs.platformer.v1:PlatformerV1Env", max_episode_steps=10_000, reward_threshold=130.0
    ),
    "ggp/PlatformerGen-v1": dict(
        entry_point="ggp_envs.platformer.v1:PlatformerGenV1Env", max_episode_steps=10_000, reward_threshold=130.0
    ),
    "ggp/DoublePole-v0": dict(
        entry_point="ggp_envs.double_pole:DoublePoleEnv", max_episode_steps=100_000, reward_threshold=100_000.0
    ),
    "ggp/DoublePoleNoVel-v0": dict(
        entry_point="ggp_envs.double_pole:DoublePoleEnv",
        kwargs={"velocities": False},
        max_episode_steps=100_000,
        reward_threshold=100_000.0,
    ),
}

for _id, _kwargs in ENVS.items():
    if _id not in registry:
        register(id=_id, **{k: v for k, v in _kwargs.items() if v is not None})

import os as _os  # noqa: E402

_audio = _os.environ.get("SDL_AUDIODRIVER")
from ggp_envs.pong_v0 import register_pettingzoo as _register_pettingzoo  # noqa: E402

if _audio is not None:  # importing pettingzoo overwrites it with "dsp"; keep the user's choice
    _os.environ["SDL_AUDIODRIVER"] = _audio
_register_pettingzoo()  # "ggp/pong_v0" in PettingZoo's registry (PettingZoo >= 1.28)

__all__ = ["ENVS", "__version__"]
