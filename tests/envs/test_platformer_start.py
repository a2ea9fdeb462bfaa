"""The platformer's ``start`` argument: episodes from the ``S`` tile (default) or from a standing spot drawn each reset."""

import gymnasium as gym
import numpy as np
import pytest

import ggp_envs  # noqa: F401  (registers the ids)
from ggp_envs.platformer import PlatformerEnv
from ggp_envs.platformer.env import PROGRESS_REWARD, TIME_PENALTY
from ggp_envs.platformer.generated import PlatformerGenEnv
from ggp_envs.platformer.level import LEVELS, ROWS, SOLID, TILE, load_level
from ggp_envs.platformer.physics import PLAYER_HH
from ggp_envs.platformer.v1 import PlatformerV1Env


@pytest.mark.parametrize("number", sorted(LEVELS))
def test_standing_spots_have_a_floor_head_room_and_no_spikes_or_enemy_near(number):
    level = load_level(number)
    spots = level.standing_spots
    assert level.start in spots and len(spots) > 50
    enemy_cols = [c for _, c in level.enemies]
    for row, col in spots:
        assert level.start[1] <= col < level.flag[1] - 2
        assert level.grid[row][col] not in SOLID and level.grid[row][col] != "^"
        assert level.grid[row + 1][col] in SOLID and level.grid[row - 1][col] not in SOLID
        assert (row, col) == level.start or all(abs(col - c) > 2 for c in enemy_cols)
    pits = [c for c in range(level.cols) if all(level.grid[r][c] not in SOLID for r in range(ROWS))]
    assert pits and not {c for _, c in spots} & set(pits)  # never over a pit


@pytest.mark.parametrize("cls", [PlatformerEnv, PlatformerV1Env])
def test_a_random_start_stands_on_a_spot_drawn_from_the_seed_and_the_rest_is_the_level_starts(cls):
    level = load_level(2)
    spots = {(r, c) for r, c in level.standing_spots}
    seen = set()
    for seed in range(40):
        env, plain = cls(level=2, start="random"), cls(level=2)
        env.reset(seed=seed)
        plain.reset(seed=seed)
        col, offset = divmod(env.x, TILE)
        row = round((env.y + PLAYER_HH) / TILE) - 1
        assert (row, int(col)) in spots and abs(offset - TILE / 2) <= 2.0 and env.on_ground
        assert env.x - int(col) * TILE == pytest.approx(plain.x - level.start[1] * TILE)  # the same -2..+2 px shift
        assert env.enemies == plain.enemies  # drawn before the spot, as the S start draws them
        seen.add(int(col))
        for _ in range(10):  # it stands there: nothing happens while it waits
            _, reward, terminated, truncated, info = env.step(0)
            assert not terminated and not truncated and reward == pytest.approx(-TIME_PENALTY)
        assert env.on_ground and info["death"] == ""
    assert len(seen) > 20  # spread over the level


def test_the_same_seed_gives_the_same_random_start_and_episode():
    def play(seed):
        env = PlatformerV1Env(level=3, start="random")
        obs, _ = env.reset(seed=seed)
        rng, out = np.random.default_rng(seed), [obs]
        for _ in range(200):
            obs, reward, terminated, truncated, info = env.step(int(rng.integers(7)))
            out.append((obs, reward, terminated, truncated))
            if terminated or truncated:
                break
        return env.x, out

    (xa, a), (xb, b), (xc, _) = play(3), play(3), play(4)
    assert xa == xb and xa != xc
    assert len(a) == len(b) and all(np.array_equal(p[0], q[0]) and p[1:] == q[1:] for p, q in zip(a[1:], b[1:]))


def test_the_default_start_plays_as_before():
    a, b = PlatformerV1Env(level=3), PlatformerV1Env(level=3, start="level")
    oa, ob = a.reset(seed=9)[0], b.reset(seed=9)[0]
    np.testing.assert_array_equal(oa, ob)
    for action in np.random.default_rng(0).integers(0, 7, 300).tolist():
        sa, sb = a.step(action), b.step(action)
        np.testing.assert_array_equal(sa[0], sb[0])
        assert sa[1:4] == sb[1:4]
        if sa[2] or sa[3]:
            break


def test_progress_from_a_random_spot_is_paid_on_the_whole_levels_scale():
    env = PlatformerEnv(level=1, start="random")
    for seed in range(100):  # a spot with flat ground ahead and no enemy about
        env.reset(seed=seed)
        env.place_enemies([])
        col = int(env.x // TILE)
        row = round((env.y + PLAYER_HH) / TILE)
        if col > 20 and all(env.level.grid[row][c] in SOLID and env.level.grid[row - 1][c] not in SOLID for c in range(col, col + 4)):
            break
    else:
        pytest.fail("no spot with flat ground ahead in 100 seeds")
    start_x, s_x = env.x, env.level.start[1] * TILE + TILE / 2
    total = 0.0
    for _ in range(15):
        _, reward, _, _, info = env.step(1)
        total += reward
    scale = (env.flag_x - (s_x + (start_x - (col * TILE + TILE / 2))))  # S's x with the episode's shift
    assert total == pytest.approx(PROGRESS_REWARD * (env.x - start_x) / scale - 15 * TIME_PENALTY)
    assert info["score"] == int((env.x - (start_x - col * TILE + s_x - TILE / 2)) / TILE)  # tiles from S


def test_start_is_checked_and_reaches_the_generated_levels_and_gym_make():
    with pytest.raises(ValueError, match=r"invalid start='middle': expected one of 'level', 'random'"):
        PlatformerEnv(level=1, start="middle")
    env = gym.make("ggp/Platformer-v1", level=2, start="random")
    xs = {env.reset(seed=s)[1]["x"] for s in range(5)}
    assert len(xs) == 5
    gen = PlatformerGenEnv(num_levels=3, start="random")
    gen.reset(seed=0)
    assert (round((gen.y + PLAYER_HH) / TILE) - 1, int(gen.x // TILE)) in gen.level.standing_spots
    with pytest.raises(ValueError, match="invalid start"):
        gym.make("ggp/PlatformerGen-v1", start=1)
