"""The platformer's own rules: levels, physics, enemies, rewards, episode end, the scripted player."""

import copy
import pickle
import subprocess
import sys
from importlib import resources

import gymnasium as gym
import numpy as np
import pytest

import ggp_envs  # noqa: F401  (registers the ids)
from ggp_envs.platformer import PlatformerEnv, heuristic
from ggp_envs.platformer.env import (
    COIN_REWARD,
    DEATH_PENALTY,
    FLAG_REWARD,
    SQUASHED,
    TIME_PENALTY,
)
from ggp_envs.platformer.level import LEVELS, ROWS, TILE, load_level, parse_level
from ggp_envs.platformer.observation import I_ENEMIES, tile_at
from ggp_envs.platformer.v1 import PlatformerV1Env

GROUND_Y = 13 * TILE - 7.0  # the player's centre y standing on the ground rows of every level


def fresh(level=1, seed=0):
    env = PlatformerEnv(level=level)
    env.reset(seed=seed)
    return env


def no_enemies(env):
    env.place_enemies([])


def only_enemy(env, x, y=13 * TILE - 7.0, direction=-1, speed=0.0):
    """One enemy left, awake at (x, y)."""
    env.place_enemies([(x, y, direction, speed)])


def put(env, x, y, vx=0.0, vy=0.0):
    """Teleport the player; the teleport itself earns no progress."""
    env.place_player(x, y, vx, vy)


def widest_pit(level):
    ground = level.grid[ROWS - 2]
    widest = run = 0
    for ch in ground:
        run = run + 1 if ch == "." else 0
        widest = max(widest, run)
    return widest


# ------------------------------------------------------------------------------------- levels
def test_levels_load_from_package_data_and_rise_in_difficulty():
    files = resources.files("ggp_envs.platformer").joinpath("levels")
    for n in LEVELS:
        assert files.joinpath(f"level{n}.txt").is_file()
        lv = load_level(n)
        assert len(lv.grid) == ROWS and lv.cols >= 100
        assert lv.time_limit > 0 and lv.coins and lv.enemies and widest_pit(lv) >= 2
        assert lv.flag[1] > lv.cols - 15, "the flag stands at the right end"
        assert any(set(lv.grid[r][c] for r in range(ROWS)) & set("P") for c in range(lv.cols)), "pipes"
    levels = [load_level(n) for n in LEVELS]
    assert [len(lv.enemies) for lv in levels] == sorted(len(lv.enemies) for lv in levels)
    assert widest_pit(levels[0]) < widest_pit(levels[1]) < widest_pit(levels[2])
    assert not levels[0].spikes and levels[2].spikes


@pytest.mark.parametrize("bad", [0, 4, -1, "1", 1.0, True, None])
def test_unknown_level_is_a_value_error_listing_the_levels(bad):
    with pytest.raises(ValueError, match=r"invalid level=.*expected one of 1, 2, 3"):
        PlatformerEnv(level=bad)
    with pytest.raises(ValueError, match=r"expected one of 1, 2, 3"):
        gym.make("ggp/Platformer-v0", level=bad)


def test_bad_level_text_is_a_clear_error():
    rows = ["." * 20] * (ROWS - 1) + ["X" * 20]
    with pytest.raises(ValueError, match="exactly one 'S'"):
        parse_level("@time 10\n" + "\n".join(rows))
    with pytest.raises(ValueError, match="unknown tile 'Z'"):
        parse_level("@time 10\n" + "\n".join(["Z" + "." * 19] + rows[1:]))
    with pytest.raises(ValueError, match="expected 15 map rows"):
        parse_level("@time 10\n" + "\n".join(rows[:3]))


def test_solid_tiles_are_merged_into_few_shapes():
    lv = load_level(1)
    solid = sum(ch in "XBHP?" for line in lv.grid for ch in line)
    covered = sum((c1 - c0) * (r1 - r0) for c0, r0, c1, r1 in lv.rects)
    assert covered == solid
    assert len(lv.rects) < solid / 10
    env = fresh(1)
    assert len(env.space.shapes) == len(lv.rects) + 3  # + two side walls + the player


# ---------------------------------------------------------------------------------- physics
def rise_after_holding_jump(steps):
    env = fresh(1)
    no_enemies(env)
    y0 = top = env.y
    for t in range(40):
        env.step(5 if t < steps else 0)
        top = min(top, env.y)
    return (y0 - top) / TILE


def test_holding_jump_longer_jumps_higher():
    heights = [rise_after_holding_jump(k) for k in (1, 4, 8, 16)]
    assert heights == sorted(heights) and heights[-1] > heights[0] + 2.5
    assert 1.0 < heights[0] < 2.0 and 4.5 < heights[-1] < 6.0  # a 4-tile pipe can be cleared


def test_running_has_momentum_and_a_higher_top_speed():
    speeds = {}
    for action in (1, 3):  # right, right+run
        env = fresh(1)
        no_enemies(env)
        vx = []
        for _ in range(15):
            env.step(action)
            vx.append(env.vx)
        assert vx == sorted(vx) and vx[0] < vx[-1], "accelerates towards the top speed"
        speeds[action] = vx[-1]
        env.step(0)
        assert 0.0 < env.vx < vx[-1], "keeps sliding a little after letting go"
        for _ in range(15):
            env.step(0)
        assert env.vx == 0.0
    assert speeds[3] > 1.5 * speeds[1]


def test_walls_stop_the_player():
    env = fresh(1)
    no_enemies(env)
    put(env, 17 * TILE, GROUND_Y)  # the pipe at columns 20-21 is ahead
    for _ in range(60):
        env.step(3)
    assert env.x <= 20 * TILE - 6.0 + 0.5 and env.on_ground


# ------------------------------------------------------------------------------ rules
def test_progress_reward_only_for_a_new_best_x():
    env = fresh(1)
    no_enemies(env)
    x_start, best = env.x, env.x
    total_progress = 0.0
    for action in [1] * 20 + [6] * 25 + [1] * 40:
        _, reward, terminated, _, _ = env.step(action)
        assert not terminated
        progress = reward + TIME_PENALTY
        if env.x > best + 1e-9:
            assert progress > 0.0
            best = env.x
        else:
            assert progress == pytest.approx(0.0, abs=1e-12), "no reward without a new best x"
        total_progress += progress
    assert total_progress == pytest.approx(100.0 * (best - x_start) / (env.flag_x - x_start))


def test_reaching_the_flag_pays_the_bonus_and_terminates():
    env = fresh(1)
    no_enemies(env)
    put(env, env.flag_x - 30.0, GROUND_Y)
    before = env.current_info()["score"]
    for _ in range(30):
        obs, reward, terminated, truncated, info = env.step(1)
        if terminated:
            break
    assert terminated and not truncated and info["flag"] is True and info["death"] == ""
    assert reward > FLAG_REWARD - TIME_PENALTY
    assert info["score"] >= before + 100


def test_stomping_an_enemy_kills_it_and_bounces():
    env = fresh(1)
    only_enemy(env, 26 * TILE + 8.0)
    put(env, 26 * TILE + 8.0, GROUND_Y - 40.0, vy=50.0)
    for _ in range(20):
        _, reward, terminated, _, info = env.step(0)
        if info["stomps"]:
            break
    assert info["stomps"] == 1 and env.enemies[0][4] == SQUASHED
    assert env.vy < 0.0, "the player bounces"
    assert not terminated and reward > 0.5
    obs = env.observation()
    assert obs[I_ENEMIES + 2] == 0.0, "a stomped enemy is no longer observed"


def test_touching_an_enemy_from_the_side_kills():
    env = fresh(1)
    only_enemy(env, 26 * TILE + 8.0)
    put(env, 23 * TILE + 8.0, GROUND_Y)
    for _ in range(30):
        _, reward, terminated, truncated, info = env.step(1)
        if terminated:
            break
    assert terminated and not truncated and info["death"] == "enemy" and not info["flag"]
    assert reward < DEATH_PENALTY + 1.0


def test_falling_into_a_pit_kills():
    env = fresh(1)
    no_enemies(env)
    put(env, 36 * TILE + 16.0, 9 * TILE)  # above the pit at columns 36-37
    for _ in range(60):
        _, reward, terminated, _, info = env.step(0)
        if terminated:
            break
    assert terminated and info["death"] == "pit"
    assert reward == pytest.approx(DEATH_PENALTY - TIME_PENALTY)


def test_spikes_kill():
    env = fresh(3)
    no_enemies(env)
    r, c = env.level.spikes[0]
    put(env, c * TILE + 8.0, (r - 2) * TILE)
    for _ in range(30):
        _, _, terminated, _, info = env.step(0)
        if terminated:
            break
    assert terminated and info["death"] == "spikes"


def test_coins_are_collected_once():
    env = fresh(1)
    no_enemies(env)
    put(env, 33 * TILE + 8.0, 10 * TILE + 8.0)  # the coin at row 10, column 33
    assert env.tile_code(10, 33) == 0.5
    _, reward, _, _, info = env.step(0)
    assert info["coins"] == 1 and reward == pytest.approx(COIN_REWARD - TIME_PENALTY)
    assert env.tile_code(10, 33) == 0.0, "the tile window no longer shows the coin"
    put(env, 33 * TILE + 8.0, 10 * TILE + 8.0)
    _, reward, _, _, info = env.step(0)
    assert info["coins"] == 1 and reward == pytest.approx(-TIME_PENALTY)
    env.reset(seed=0)
    assert env.tile_code(10, 33) == 0.5 and env.current_info()["coins"] == 0


def test_bumping_a_question_block_gives_one_coin():
    env = fresh(1)
    no_enemies(env)
    assert (9, 12) in env.level.blocks
    put(env, 12 * TILE + 8.0, GROUND_Y)
    coins = []
    for t in range(60):
        _, _, _, _, info = env.step(5 if t % 30 < 15 else 0)  # jump twice
        coins.append(info["coins"])
    assert coins[-1] == 1 and coins[0] == 0


def test_time_out_truncates_without_a_penalty():
    env = fresh(1)
    no_enemies(env)
    env.steps = env.level.time_limit - 1
    _, reward, terminated, truncated, info = env.step(0)
    assert truncated and not terminated and info["time_left"] == 0
    assert reward == pytest.approx(-TIME_PENALTY)


def test_info_reports_position_coins_flag_level_time_and_score():
    env = PlatformerEnv(level=2)
    _, info = env.reset(seed=3)
    assert set(info) >= {"x", "coins", "flag", "level", "time_left", "score"}
    assert info["level"] == 2 and info["time_left"] == load_level(2).time_limit and info["score"] == 0
    _, _, _, _, info = env.step(3)
    assert info["time_left"] == load_level(2).time_limit - 1 and info["x"] > 3.0


# ------------------------------------------------------------------------------ observation
def test_observation_window_shows_ground_walls_pits_and_enemies():
    env = fresh(1)
    no_enemies(env)
    obs = env.observation()
    names = env.observation_names
    assert names[5] == "tile_r-3_c-1" and names[39] == "tile_r+1_c+5" and len(names) == 46
    assert all(tile_at(obs, 1, dc) == 1.0 for dc in range(-1, 6)), "ground below"
    assert all(tile_at(obs, dr, dc) == 0.0 for dr in (-1, 0) for dc in range(0, 6))
    put(env, 35 * TILE + 8.0, GROUND_Y)  # the pit is at columns 36-37
    obs = env.observation()
    assert [tile_at(obs, 1, dc) for dc in (0, 1, 2, 3)] == [1.0, -1.0, -1.0, 1.0]
    assert tile_at(obs, 0, 1) == -1.0, "empty cells over a pit read -1"
    put(env, 18 * TILE + 8.0, GROUND_Y)  # the pipe at columns 20-21, two tiles high
    obs = env.observation()
    assert tile_at(obs, 0, 2) == 1.0 and tile_at(obs, -1, 2) == 1.0 and tile_at(obs, -2, 2) == 0.0
    only_enemy(env, 18 * TILE + 8.0 + 48.0)
    obs = env.observation()
    assert obs[I_ENEMIES : I_ENEMIES + 3] == pytest.approx([48.0 / 160.0, 0.0, 1.0])
    assert obs[I_ENEMIES + 5] == 0.0


def test_seeds_vary_start_and_enemies():
    a, b = fresh(1, seed=1), fresh(1, seed=2)
    assert a.x != b.x
    assert [e[2:4] for e in a.enemies] != [e[2:4] for e in b.enemies]
    c = fresh(1, seed=1)
    assert a.enemies == c.enemies and a.x == c.x


def test_reset_does_not_depend_on_earlier_episodes():
    played, fresh_env = PlatformerEnv(level=1), PlatformerEnv(level=1)
    rng = np.random.default_rng(1)
    played.reset(seed=0)
    for _ in range(1500):
        _, _, terminated, truncated, _ = played.step(int(rng.integers(7)))
        if terminated or truncated:
            played.reset()
    actions = np.random.default_rng(2).integers(0, 7, 300).tolist()
    a, b = played.reset(seed=5)[0], fresh_env.reset(seed=5)[0]
    np.testing.assert_array_equal(a, b)
    for action in actions:
        sa, sb = played.step(action), fresh_env.step(action)
        np.testing.assert_array_equal(sa[0], sb[0])
        assert sa[1:4] == sb[1:4]
        if sa[2] or sa[3]:
            break


@pytest.mark.parametrize("version", [0, 1])
@pytest.mark.parametrize("level", [1, 2, 3])
def test_episodes_after_the_first_play_as_in_a_new_env(level, version):
    """Each reset puts a new player into the level's space; every episode plays bit for bit as in a new env."""
    make = PlatformerEnv if version == 0 else PlatformerV1Env
    played = make(level=level)
    rng = np.random.default_rng(level)
    for episode in range(12):
        actions = rng.choice(7, size=600, p=rng.dirichlet(np.full(7, 0.5))).tolist()  # each episode its own habits
        new = make(level=level)
        a, b = played.reset(seed=episode)[0], new.reset(seed=episode)[0]
        np.testing.assert_array_equal(a, b)
        for action in actions:
            sa, sb = played.step(action), new.step(action)
            assert sa[0].tobytes() == sb[0].tobytes() and sa[1:4] == sb[1:4]
            assert (played.x, played.y, played.vx, played.vy) == (new.x, new.y, new.vx, new.vy)
            if sa[2] or sa[3]:
                break
    assert len(played.space.bodies) == 1 and len(played.space.shapes) == len(new.space.shapes)  # one player, not one per episode


def test_copies_own_a_consistent_space():
    env = fresh(1)
    for _ in range(10):
        env.step(3)
    for how in (copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e))):
        clone = how(env)
        assert clone.player_body in clone.space.bodies and clone.player_shape in clone.space.shapes
        assert clone.player_body is not env.player_body
        assert clone.step(4)[0].tolist() == env.step(4)[0].tolist()
        env = clone


@pytest.mark.parametrize("version", ["7.3.2", "8.0.0"])
def test_the_chipmunk_fast_path_refuses_a_pymunk_it_was_not_written_for(version):
    code = f"import pymunk\npymunk.version = {version!r}\nimport ggp_envs.platformer.chipmunk\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode != 0 and "ImportError" in out.stderr
    assert f"pymunk {version} is installed" in out.stderr and "pymunk>=7.4,<8" in out.stderr


# --------------------------------------------------------------------------- scripted players
def play(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += reward
        if terminated or truncated:
            return total, info


def test_heuristic_reaches_the_flag_of_level_1():
    env = gym.make("ggp/Platformer-v0", level=1)
    results = [play(env, heuristic, seed) for seed in range(4)]
    assert sum(info["flag"] for _, info in results) >= 3
    assert max(total for total, _ in results) > 130.0  # the registered reward_threshold


def test_random_player_makes_little_progress():
    env = gym.make("ggp/Platformer-v0", level=1)
    rng = np.random.default_rng(0)
    results = [play(env, lambda obs: int(rng.integers(7)), seed) for seed in range(4)]
    assert not any(info["flag"] for _, info in results)
    flag_tiles = env.unwrapped.flag_x / TILE
    assert np.mean([info["x"] for _, info in results]) < 0.5 * flag_tiles
    assert np.mean([total for total, _ in results]) < 40.0
