"""ggp's games batched in numpy, for ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``.

Each class runs ``num_envs`` copies of one game with the same rules as its single env, exactly:
same seeds, same actions, same observations, rewards, flags and scores (tested in
``tests/envs/test_vector.py``), at a fraction of a microsecond per sub-env step.
:class:`GameVectorEnv` is their base class (``step_unchecked``, ``current_info``, ``advance``,
``restart``, ``export``); :class:`UniformStreams` their drawn-ahead random numbers and seed bank.

>>> import gymnasium as gym
>>> from ggp_envs.vector import FlappyBirdVectorEnv
>>> envs = FlappyBirdVectorEnv(num_envs=8)
>>> obs, info = envs.reset(seed=0)
>>> obs.shape
(8, 8)
"""

from ggp_envs.vector._base import GameVectorEnv, UniformStreams
from ggp_envs.vector.flappy_bird import FlappyBirdVectorEnv
from ggp_envs.vector.pong import PongVectorEnv
from ggp_envs.vector.snake import SnakeVectorEnv

__all__ = ["FlappyBirdVectorEnv", "GameVectorEnv", "PongVectorEnv", "SnakeVectorEnv", "UniformStreams"]
