"""``stall_steps``: an episode without a new best x for that many steps ends, charged the rest of its time."""

import gymnasium as gym
import pytest

import ggp_envs  # noqa: F401  (registers the ids)
from ggp_envs.platformer import PlatformerEnv
from ggp_envs.platformer.env import TIME_PENALTY


def run(env, actions):
    """Step ``actions`` (the last one repeated) until the episode ends; the steps, return, flags and info."""
    total, steps = 0.0, 0
    while True:
        _, reward, terminated, truncated, info = env.step(actions[min(steps, len(actions) - 1)])
        total += reward
        steps += 1
        if terminated or truncated:
            return steps, total, terminated, truncated, info


def test_standing_still_ends_after_stall_steps_with_the_time_out_return():
    env = PlatformerEnv(level=1, stall_steps=40)
    env.reset(seed=0)
    env.place_enemies([])
    steps, total, terminated, truncated, info = run(env, [0])
    assert steps == 40 and truncated and not terminated and info["stalled"] and info["death"] == ""
    # the same return as standing still for the whole level: the rest of the time is charged at the cut
    whole = PlatformerEnv(level=1)
    whole.reset(seed=0)
    whole.place_enemies([])
    whole_steps, whole_total, _, whole_truncated, whole_info = run(whole, [0])
    assert whole_truncated and whole_steps == whole.level.time_limit and "stalled" not in whole_info
    assert total == pytest.approx(whole_total) == pytest.approx(-TIME_PENALTY * whole.level.time_limit)


def test_progress_restarts_the_count():
    env = PlatformerEnv(level=1, stall_steps=30)
    env.reset(seed=0)
    env.place_enemies([])
    steps, _, _, truncated, info = run(env, [1] * 12 + [0])  # walk right 12 steps, then stand
    assert truncated and info["stalled"]
    assert 12 + 30 - 2 <= steps <= 12 + 30 + 10  # counted from the last new best x (the walk glides a few steps on)
    walking_back = PlatformerEnv(level=1, stall_steps=30)
    walking_back.reset(seed=0)
    walking_back.place_enemies([])
    back_steps, _, _, _, back_info = run(walking_back, [1] * 12 + [6])  # walking back is no progress either
    assert back_info["stalled"] and back_steps < steps + 5


def test_a_cut_never_reached_changes_nothing_but_the_stalled_key():
    cut, plain = PlatformerEnv(level=2, stall_steps=10_000), PlatformerEnv(level=2)
    for env in (cut, plain):
        env.reset(seed=4)
    actions = [3] * 25 + [4] * 8 + [3] * 200
    for a in actions:
        a_cut, a_plain = cut.step(a), plain.step(a)
        assert a_cut[1:4] == a_plain[1:4] and (a_cut[0] == a_plain[0]).all()
        assert a_cut[4].pop("stalled") is False and a_cut[4] == a_plain[4] and "stalled" not in a_plain[4]
        if a_plain[2] or a_plain[3]:
            break


@pytest.mark.parametrize("env_id", ["ggp/Platformer-v0", "ggp/Platformer-v1", "ggp/PlatformerGen-v0", "ggp/PlatformerGen-v1"])
def test_every_platformer_takes_stall_steps(env_id):
    env = gym.make(env_id, stall_steps=25)
    env.reset(seed=1)
    steps, _, _, truncated, info = run(env, [0])
    assert truncated and info["stalled"] and steps <= 25
    env.close()


@pytest.mark.parametrize("bad", [0, -3, 1.5, True, "90", 10**9])
def test_a_bad_stall_steps_is_a_clear_error(bad):
    with pytest.raises(ValueError, match=r"stall_steps=.*expected an integer in \[1, 100000\]"):
        PlatformerEnv(level=1, stall_steps=bad)
