"""The optimized platformer plays exactly the trajectories the code before it played.

Digests of whole trajectories (every observation's float32 bytes, every reward's float64 bytes,
the end flags and the whole ``info`` of every step, resets included), recorded with the
platformer of commit 69cef89 (before the step, the physics loop and the observation were made
faster) on pymunk 7.4.0: three levels and a generated level set, three seeds, three players
(the scripted one, uniformly random actions, a fixed cycle of all seven actions), 3,000 steps
each. A change to the physics or the rules shows up here as a changed digest; to re-record
after a deliberate change (a new ``-vN``), print ``digest(...)`` for each case.
"""

import hashlib

import gymnasium as gym
import numpy as np
import pytest

import ggp_envs  # noqa: F401  (registers the ids)
from ggp_envs.platformer import heuristic

CYCLE = [3, 4, 4, 3, 1, 2, 5, 0, 6]  # every action, each held for 7 steps

RECORDED = {
    ('ggp/Platformer-v0', (('level', 1),), 0, 'heuristic'): '78174fe7ef2b25fd',
    ('ggp/Platformer-v0', (('level', 1),), 0, 'random'): 'db93068e60b811a5',
    ('ggp/Platformer-v0', (('level', 1),), 0, 'cycle'): '62f21cebf9b2a514',
    ('ggp/Platformer-v0', (('level', 1),), 1, 'heuristic'): '630232a10f19d26c',
    ('ggp/Platformer-v0', (('level', 1),), 1, 'random'): '7b16f500ef2c1dc8',
    ('ggp/Platformer-v0', (('level', 1),), 1, 'cycle'): '66d12ea20c082c62',
    ('ggp/Platformer-v0', (('level', 1),), 2, 'heuristic'): '4b14df2b65e16ca7',
    ('ggp/Platformer-v0', (('level', 1),), 2, 'random'): 'b068f5815297a798',
    ('ggp/Platformer-v0', (('level', 1),), 2, 'cycle'): 'a168dbf3f9327e7d',
    ('ggp/Platformer-v0', (('level', 2),), 0, 'heuristic'): '22859c49f24f9b4e',
    ('ggp/Platformer-v0', (('level', 2),), 0, 'random'): '8b79b8c66c7f780e',
    ('ggp/Platformer-v0', (('level', 2),), 0, 'cycle'): 'cf918ccd3c630e39',
    ('ggp/Platformer-v0', (('level', 2),), 1, 'heuristic'): 'ea95780c7d1e734a',
    ('ggp/Platformer-v0', (('level', 2),), 1, 'random'): '6fcb252a08567f88',
    ('ggp/Platformer-v0', (('level', 2),), 1, 'cycle'): '073bbee9eba80256',
    ('ggp/Platformer-v0', (('level', 2),), 2, 'heuristic'): '03dcbd01aa823024',
    ('ggp/Platformer-v0', (('level', 2),), 2, 'random'): 'c9abac1262c9bd02',
    ('ggp/Platformer-v0', (('level', 2),), 2, 'cycle'): '251a2504ce83424f',
    ('ggp/Platformer-v0', (('level', 3),), 0, 'heuristic'): '5dbb0934ac0bcd46',
    ('ggp/Platformer-v0', (('level', 3),), 0, 'random'): '15de6cf78366deb5',
    ('ggp/Platformer-v0', (('level', 3),), 0, 'cycle'): 'ced5c1af6b509310',
    ('ggp/Platformer-v0', (('level', 3),), 1, 'heuristic'): '3e309149a5368e0d',
    ('ggp/Platformer-v0', (('level', 3),), 1, 'random'): 'facca39c169a01a6',
    ('ggp/Platformer-v0', (('level', 3),), 1, 'cycle'): '98180dc32c03e560',
    ('ggp/Platformer-v0', (('level', 3),), 2, 'heuristic'): '5a6132b76478ade2',
    ('ggp/Platformer-v0', (('level', 3),), 2, 'random'): 'f26738223540e0f3',
    ('ggp/Platformer-v0', (('level', 3),), 2, 'cycle'): '7dc60544b45d4644',
    ('ggp/PlatformerGen-v0', (('num_levels', 5), ('difficulty', 'medium')), 0, 'heuristic'): '090d4d7e36a75c3a',
    ('ggp/PlatformerGen-v0', (('num_levels', 5), ('difficulty', 'medium')), 0, 'random'): '4b210c02a2b55868',
    ('ggp/PlatformerGen-v0', (('num_levels', 5), ('difficulty', 'medium')), 0, 'cycle'): 'b81c2942eb2e5343',
    ('ggp/PlatformerGen-v0', (('num_levels', 5), ('difficulty', 'medium')), 1, 'heuristic'): '7645b7e4611d7431',
    ('ggp/PlatformerGen-v0', (('num_levels', 5), ('difficulty', 'medium')), 1, 'random'): '06bfa475ab329134',
    ('ggp/PlatformerGen-v0', (('num_levels', 5), ('difficulty', 'medium')), 1, 'cycle'): '58bed9338e188367',
    ('ggp/PlatformerGen-v0', (('num_levels', 5), ('difficulty', 'medium')), 2, 'heuristic'): '1def2557bfef7ed5',
    ('ggp/PlatformerGen-v0', (('num_levels', 5), ('difficulty', 'medium')), 2, 'random'): '5113a144944541d9',
    ('ggp/PlatformerGen-v0', (('num_levels', 5), ('difficulty', 'medium')), 2, 'cycle'): 'b967aa30b5d3c6aa',
}


def digest(env_id: str, kwargs: tuple, seed: int, player: str, steps: int = 3000) -> str:
    """The first 16 hex digits of the SHA-256 of a ``steps``-step trajectory (resets included)."""
    env = gym.make(env_id, **dict(kwargs))
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    h.update(obs.tobytes())
    h.update(repr(sorted(info.items())).encode())
    rng = np.random.default_rng(seed)
    for i in range(steps):
        if player == "heuristic":
            a = heuristic(obs)
        elif player == "random":
            a = int(rng.integers(7))
        else:
            a = CYCLE[(i // 7) % len(CYCLE)]
        obs, reward, terminated, truncated, info = env.step(a)
        h.update(obs.tobytes())
        h.update(np.float64(reward).tobytes())
        h.update(bytes([terminated, truncated]))
        h.update(repr(sorted(info.items())).encode())
        if terminated or truncated:
            obs, info = env.reset()
            h.update(obs.tobytes())
            h.update(repr(sorted(info.items())).encode())
    env.close()
    return h.hexdigest()[:16]


@pytest.mark.parametrize("case", list(RECORDED), ids=lambda c: f"{c[0]}-{dict(c[1])}-seed{c[2]}-{c[3]}")
def test_trajectories_are_bit_identical_to_the_recorded_ones(case):
    env_id, kwargs, seed, player = case
    assert digest(env_id, kwargs, seed, player) == RECORDED[case]
