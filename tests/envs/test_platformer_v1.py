"""ggp/Platformer-v1 and ggp/PlatformerGen-v1: no wall climbing, a wider window, enemy velocities."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ggp_envs  # noqa: F401
from ggp_envs.platformer.env import PlatformerEnv, heuristic
from ggp_envs.platformer.generator import generate_checked
from ggp_envs.platformer.level import ROWS, TILE, load_level, parse_level
from ggp_envs.platformer.observation import ENEMY_VMAX, V0, V1, layout_of, tile_at
from ggp_envs.platformer.physics import PLAYER_HW
from ggp_envs.platformer.reachability import completion, replay
from ggp_envs.platformer.v1 import PlatformerGenV1Env, PlatformerV1Env


def _level(edit=None, cols=40):
    rows = [["."] * cols for _ in range(ROWS)]
    for c in range(cols):
        rows[13][c] = rows[14][c] = "X"
    rows[12][2] = "S"
    rows[4][cols - 6] = "F"
    if edit:
        edit(rows)
    return parse_level("@time 600\n" + "\n".join("".join(r) for r in rows))


def _wall(height):
    def edit(rows):
        for r in range(13 - height, 13):
            rows[r][15] = "H"
    return edit


@pytest.mark.parametrize("height", [6, 9])
def test_v1_does_not_climb_a_wall_that_v0_climbs(height):
    level = _level(_wall(height))
    assert completion(level, budget=60_000) is not None, "v0's physics climbs it (the bug v1 fixes)"
    assert completion(level, budget=60_000, env_class=PlatformerV1Env) is None


def test_the_shipped_levels_are_completable_in_v1():
    for n in (1, 2, 3):
        assert completion(load_level(n), env_class=PlatformerV1Env) is not None, n


def test_v1_still_jumps_a_wall_a_jump_clears():
    assert completion(_level(_wall(4)), budget=20_000, env_class=PlatformerV1Env) is not None


def test_a_wall_face_is_not_a_floor_in_v1_but_is_in_v0():
    level = _level(_wall(9))
    # falling beside the wall, pushed 2.1 px into its face (as a run into it does)
    x, y = 15 * TILE - PLAYER_HW + 2.1, 7.7 * TILE
    old, new = PlatformerEnv(level=level), PlatformerV1Env(level=level)
    for env in (old, new):
        env.reset(seed=0)
        env.place_player(x, y, vx=0.0, vy=170.0)
    assert old.on_ground and not new.on_ground
    # on the floor beside the same wall, pushed into it, both stand
    for env in (old, new):
        env.place_player(x, 13 * TILE - 7.0, vx=0.0, vy=0.0)
        assert env.on_ground


def test_v1_observation_layout():
    env = gym.make("ggp/Platformer-v1")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (63,) == env.observation_space.shape
    assert len(env.unwrapped.observation_names) == 63 == len(V1.names)
    assert layout_of(obs) is V1
    assert layout_of(np.zeros(46)) is V0
    with pytest.raises(ValueError, match="46, 63 entries, not 50"):
        layout_of(np.zeros(50))
    assert V1.names[V1.tile_index(1, 8)] == "tile_r+1_c+8"
    assert V1.names[55:59] == ("enemy1_dx", "enemy1_dy", "enemy1_vx", "enemy1_present")


def test_v1_sees_eight_columns_ahead():
    def block(rows):
        rows[12][10] = "H"  # 8 columns ahead of the start column (2)
    level = _level(block)
    new, old = PlatformerV1Env(level=level), PlatformerEnv(level=level)
    obs1, _ = new.reset(seed=0)
    obs0, _ = old.reset(seed=0)
    assert tile_at(obs1, 0, 8) == 1.0 and tile_at(obs1, 0, 7) == 0.0
    assert all(tile_at(obs0, 0, dc) == 0.0 for dc in range(1, 6)), "v0's window ends 5 ahead"


@pytest.mark.parametrize("direction", [1, -1])
def test_v1_observes_an_enemys_velocity(direction):
    env = PlatformerV1Env(level=_level())
    env.reset(seed=0)
    env.place_enemies([(env.x + 48.0, env.y, direction, 30.0)])
    obs = env.observation()
    assert obs[55:59] == pytest.approx([48.0 / 160.0, 0.0, direction * 30.0 / ENEMY_VMAX, 1.0])
    assert obs[59:63].tolist() == [0.0, 0.0, 0.0, 0.0]
    env.place_enemies([(env.x + 48.0, env.y, direction, 99.0)])  # faster than any start: clipped
    assert env.observation()[57] == direction


def test_v1_plays_v0s_game_elsewhere():
    """Away from walls v1 moves exactly as v0 (the same physics and rules): the scripted player's
    episodes on level 1 are step for step the same, rewards and infos included."""
    old, new = gym.make("ggp/Platformer-v0", level=1), gym.make("ggp/Platformer-v1", level=1)
    for seed in (0, 1):
        o0, _ = old.reset(seed=seed)
        o1, _ = new.reset(seed=seed)
        done = False
        while not done:
            a = heuristic(o0)
            assert heuristic(o1) == a
            o0, r0, t0, tr0, i0 = old.step(a)
            o1, r1, t1, tr1, i1 = new.step(a)
            assert (r0, t0, tr0, i0) == (r1, t1, tr1, i1)
            assert np.array_equal(o0[:5], o1[:5])
            done = t0 or tr0


@pytest.mark.parametrize("difficulty, seeds", [("easy", range(40)), ("medium", range(15)), ("hard", range(15))])
def test_generated_levels_for_v1_replay_their_proof_in_v1(difficulty, seeds):
    for seed in seeds:
        found = generate_checked(seed, difficulty, env_class=PlatformerV1Env)
        assert found.witness.continuous or replay(PlatformerV1Env(level=found.level), found.witness.actions), seed


def test_platformer_gen_v1_levels_are_proven_in_v1s_rules():
    env = PlatformerGenV1Env(num_levels=5)
    for seed in range(5):
        env.reset(seed=seed)
        found = generate_checked(env.level_index, env.difficulty, env_class=PlatformerV1Env)
        assert env.level == found.level
        assert found.witness.continuous or replay(PlatformerV1Env(level=found.level), found.witness.actions)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (63,)
