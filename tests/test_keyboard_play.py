"""Keyboard play works on every game: Gymnasium's ``play`` with the games' own key mappings, our
window loop (``ggp_envs.keyboard.play``) and ``ggp play ENV_ID``, each driven headless by synthetic
pygame key events (the dummy video driver, set in conftest.py).

The events are posted between steps, so each test knows which step a key was held on, and checks
what the key does to the game's state: the mapping's action, not just that something ran.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pettingzoo
import pygame
import pytest
from gymnasium.utils.play import play as gymnasium_play

import ggp_envs
from ggp_agents import champions, cli
from ggp_agents import keyboard as agents_keyboard
from ggp_agents.champions import find_champion
from ggp_agents.envs import agent_spaces, resolve
from ggp_agents.spaces import SpaceAdapter
from ggp_envs import keyboard
from ggp_envs.keyboard import make_for_keyboard, playable_ids

GAMES = list(ggp_envs.ENVS)


def key(kind: str, code: int) -> pygame.event.Event:
    return pygame.event.Event(pygame.KEYDOWN if kind == "down" else pygame.KEYUP, key=code)


def held(combo, kind="down"):
    return [key(kind, k) for k in combo]


def script(frames: dict[int, list]):
    """An ``events`` source: the events of frame ``i`` (from 0) are ``frames.get(i, [])``."""
    count = [0]

    def events():
        i = count[0]
        count[0] += 1
        return frames.get(i, [])

    return events


def same(a, b) -> bool:
    return bool(np.array_equal(np.asarray(a), np.asarray(b)))


def non_noop_binding(env):
    """One key combination of the env's mapping whose action is not the no-key action."""
    mapping, noop = env.get_wrapper_attr("get_keys_to_action")(), env.get_wrapper_attr("keyboard_noop")
    return next((combo, action) for combo, action in mapping.items() if not same(action, noop))


# ------------------------------------------------------------------ the mappings themselves
@pytest.mark.parametrize("env_id", GAMES)
def test_every_game_maps_sorted_key_tuples_to_valid_actions(env_id):
    env = gym.make(env_id)
    mapping = env.get_wrapper_attr("get_keys_to_action")()  # found through gym.make's wrappers
    assert isinstance(mapping, dict) and len(mapping) >= 2
    for combo, action in mapping.items():
        assert isinstance(combo, tuple) and combo and list(combo) == sorted(combo)
        assert all(isinstance(k, int) for k in combo)
        assert action in env.action_space, (combo, action)
    noop = env.get_wrapper_attr("keyboard_noop")
    assert noop in env.action_space
    assert not all(same(a, noop) for a in mapping.values())
    assert env.get_wrapper_attr("keyboard_help")


def test_key_bindings_refuse_unknown_names_and_conflicts():
    from ggp_envs.keys import key_bindings

    with pytest.raises(ValueError, match="unknown key name"):
        key_bindings((0, ["NOSUCHKEY"]))
    with pytest.raises(ValueError, match="bound to two actions"):
        key_bindings((0, ["UP"]), (1, ["UP"]))


# ------------------------------------------------------------------------- gymnasium's play
@pytest.mark.parametrize("own_mapping", [True, False], ids=["env's own mapping", "keys_to_action="])
@pytest.mark.parametrize("env_id", GAMES)
def test_gymnasium_play_steps_the_mapped_action_while_a_key_is_held(env_id, own_mapping):
    env = gym.make(env_id, render_mode="rgb_array")
    combo, action = non_noop_binding(env)
    noop = env.get_wrapper_attr("keyboard_noop")
    # posted after step n, a key is seen from step n + 1: held on steps 3-5, then the window closes
    posts = {2: held(combo), 5: held(combo, "up"), 8: [pygame.event.Event(pygame.QUIT)]}
    actions = []

    def callback(obs_t, obs_tp1, a, rew, terminated, truncated, info):
        actions.append(a)
        for event in posts.get(len(actions), []):
            pygame.event.post(event)

    mapping = None if own_mapping else env.unwrapped.get_keys_to_action()
    gymnasium_play(env, keys_to_action=mapping, noop=noop, fps=1000, callback=callback, seed=0)
    assert len(actions) == 8
    expected = [noop, noop, action, action, action, noop, noop, noop]
    assert all(same(a, e) for a, e in zip(actions, expected)), (actions, expected)


# -------------------------------------------------------------------------------- our loop
def run(env_id, frames, **kwargs):
    """Play ``env_id`` for the scripted frames; the result, each step's (episode, action, info), the env."""
    env = make_for_keyboard(env_id, kwargs.pop("env_kwargs", None))
    steps = []
    result = keyboard.play(env, events=script(frames), fps=0, seed=0, callback=lambda *s: steps.append(s), **kwargs)
    return result, steps, env


@pytest.mark.parametrize("env_id", [*GAMES, "ggp/pong_v0"])
def test_every_game_plays_in_the_window_loop_and_q_quits(env_id):
    result, steps, _ = run(env_id, {5: [key("down", pygame.K_q)]}, max_frames=50)
    assert (result.ended_by, result.frames, result.steps, result.episodes) == ("quit key", 5, 5, 1)


def test_pong_up_and_down_move_the_paddle_as_the_mapping_says():
    env = make_for_keyboard("ggp/Pong-v0")
    ys = []
    events = script({0: [key("down", pygame.K_UP)], 10: [key("up", pygame.K_UP)], 20: [key("down", pygame.K_s)], 30: [key("up", pygame.K_s)]})
    result = keyboard.play(env, events=events, fps=0, seed=0, max_frames=40, callback=lambda e, a, i: ys.append((a, env.unwrapped.rules.ly)))
    assert result.steps == 40
    actions = [a for a, _ in ys]
    assert actions == [0] * 10 + [1] * 10 + [2] * 10 + [1] * 10  # Up, nothing, S (down), nothing
    y = [y for _, y in ys]
    assert y[9] < y[0] and y[19] == y[10] and y[29] > y[20] and y[39] == y[30]


def test_flappy_space_flaps_and_the_bird_rises():
    env = make_for_keyboard("ggp/FlappyBird-v0")
    heights = []
    keyboard.play(env, events=script({0: [key("down", pygame.K_SPACE), key("up", pygame.K_SPACE)]}), fps=0, seed=0, max_frames=3,
                  callback=lambda e, a, i: heights.append((a, env.unwrapped.bird_y)))
    # a tap let go before the step still flaps once; then gravity
    assert [a for a, _ in heights] == [1, 0, 0]
    assert heights[0][1] < 200.0  # from the start height 200, upwards


def test_snake_turns_once_per_press_however_long_the_key_is_held():
    env = make_for_keyboard("ggp/Snake-v0")
    log = []
    keyboard.play(env, events=script({1: [key("down", pygame.K_LEFT)], 5: [key("up", pygame.K_LEFT)]}), fps=0, seed=0, max_frames=6,
                  callback=lambda e, a, i: log.append((a, env.unwrapped.heading)))
    assert [a for a, _ in log] == [1, 0, 1, 1, 1, 1]
    headings = [h for _, h in log]
    assert headings[1] == (headings[0] - 1) % 4 and len(set(headings[1:])) == 1


def test_platformer_right_walks_right_and_shift_runs():
    walk, _, _ = run("ggp/Platformer-v0", {0: [key("down", pygame.K_RIGHT)]}, max_frames=30)
    _, walked, _ = run("ggp/Platformer-v0", {0: [key("down", pygame.K_RIGHT)]}, max_frames=30)
    _, ran, _ = run("ggp/Platformer-v0", {0: [key("down", pygame.K_RIGHT), key("down", pygame.K_LSHIFT)]}, max_frames=30)
    _, idle, _ = run("ggp/Platformer-v0", {}, max_frames=30)
    assert {s[1] for s in walked} == {1} and {s[1] for s in ran} == {3} and {s[1] for s in idle} == {0}
    assert ran[-1][2]["x"] > walked[-1][2]["x"] > idle[-1][2]["x"]


def test_double_pole_arrows_push_the_cart():
    _, right, env = run("ggp/DoublePole-v0", {0: [key("down", pygame.K_RIGHT)]}, max_frames=10)
    assert all(same(s[1], [1.0]) for s in right)
    assert env.unwrapped.state[1] > 0.0  # the cart moves right
    _, left, env = run("ggp/DoublePole-v0", {0: [key("down", pygame.K_a)]}, max_frames=10)
    assert all(same(s[1], [-1.0]) for s in left) and env.unwrapped.state[1] < 0.0


def test_r_restarts_with_the_next_seed_and_p_pauses():
    env = make_for_keyboard("ggp/FlappyBird-v0")
    frames = {3: [key("down", pygame.K_p)], 6: [key("down", pygame.K_p)], 10: [key("down", pygame.K_r)]}
    steps = []
    result = keyboard.play(env, events=script(frames), fps=0, seed=7, max_frames=14,
                           callback=lambda e, a, i: steps.append((e, env.unwrapped.frame)))
    # frames 0-2 step, 3-5 paused, 6-9 step, 10 restarts (no step), 11-13 step in episode 2
    assert result.episodes == 2 and result.steps == 3 + 4 + 3 and result.frames == 14
    assert steps == [(1, 1), (1, 2), (1, 3), (1, 4), (1, 5), (1, 6), (1, 7), (2, 1), (2, 2), (2, 3)]
    fresh = gym.make("ggp/FlappyBird-v0").unwrapped
    fresh.reset(seed=8)  # restart n uses seed + n
    assert env.unwrapped.gap_tops[: 2] == fresh.gap_tops[: 2]


def test_a_finished_episode_holds_until_r():
    # no flap: the bird falls to the ground within 40 frames, then nothing steps until R
    result, steps, _ = run("ggp/FlappyBird-v0", {60: [key("down", pygame.K_r)]}, max_frames=62)
    first = [s for s in steps if s[0] == 1]
    assert len(first) < 40 and result.steps == len(first) + 1 and result.episodes == 2


def test_window_close_and_escape_end_the_session():
    assert run("ggp/Snake-v0", {2: [pygame.event.Event(pygame.QUIT)]})[0].ended_by == "window"
    assert run("ggp/Snake-v0", {2: [key("down", pygame.K_ESCAPE)]})[0].ended_by == "quit key"


def test_two_people_move_their_own_paddles_at_once():
    frames = {0: [key("down", pygame.K_w), key("down", pygame.K_DOWN)]}
    result, steps, env = run("ggp/pong_v0", frames, max_frames=10)
    assert all(s[1] == {"paddle_0": 0, "paddle_1": 2} for s in steps)
    assert env.rules.ly < env.rules.ry  # left went up, right went down
    assert result.scores == ["paddle_0 0 : 0 paddle_1"]


def test_a_policy_plays_its_side_with_a_fresh_player_each_episode():
    made, seen = [], []

    def new_player():
        made.append(1)
        return lambda obs: (seen.append(obs), 2)[1]

    frames = {0: [key("down", pygame.K_UP)], 5: [key("down", pygame.K_r)]}
    _, steps, env = run("ggp/pong_v0", frames, max_frames=8, policies={"paddle_1": new_player})
    # alone at the keyboard, the person has both agents' keys: Up moves the left paddle
    assert all(s[1] == {"paddle_0": 0, "paddle_1": 2} for s in steps)
    assert len(made) == 2 and len(seen) == len(steps) == 7


@pytest.mark.parametrize(
    ("make", "kwargs", "fragment"),
    [
        (lambda: gym.make("ggp/Snake-v0"), {}, "render_mode='rgb_array'"),
        (lambda: make_for_keyboard("ggp/Snake-v0"), {"policies": {"paddle_1": lambda: None}}, "policies are for two-player games"),
        (lambda: make_for_keyboard("ggp/pong_v0"), {"policies": {"paddle_9": lambda: None}}, "unknown agent(s) paddle_9"),
        (lambda: make_for_keyboard("ggp/Snake-v0"), {"fps": -1}, "invalid fps=-1"),
        (lambda: make_for_keyboard("ggp/Snake-v0"), {"zoom": 0}, "invalid zoom=0"),
        (lambda: make_for_keyboard("ggp/Snake-v0"), {"max_frames": 0}, "invalid max_frames=0"),
    ],
)
def test_bad_play_arguments_are_clear_errors(make, kwargs, fragment):
    env = make()
    with pytest.raises(ValueError) as e:
        keyboard.play(env, **kwargs)
    assert fragment in str(e.value)


def test_unknown_id_lists_the_playable_ids():
    with pytest.raises(ValueError, match="unknown env id 'ggp/Nope-v0': expected one of ggp/FlappyBird-v0") as e:
        make_for_keyboard("ggp/Nope-v0")
    assert "ggp/pong_v0" in str(e.value)
    assert isinstance(make_for_keyboard("ggp/pong_v0"), pettingzoo.ParallelEnv)


# ------------------------------------------------------------------------ ggp play ENV_ID
@pytest.fixture
def drive(monkeypatch):
    """``ggp play`` with the window loop driven by a script: ``drive(frames, max_frames)`` then ``cli.main``;
    ``sessions`` holds each session's env and steps."""
    real, sessions = keyboard.play, []

    def start(frames, max_frames):
        def scripted(env, **kwargs):
            steps = []
            sessions.append({"env": env, "steps": steps, "kwargs": kwargs})
            kwargs.update(events=script(frames), max_frames=max_frames, fps=0, callback=lambda *s: steps.append(s))
            return real(env, **kwargs)

        monkeypatch.setattr(keyboard, "play", scripted)
        return sessions

    return start


def test_ggp_play_env_id_holds_keys_restarts_and_quits(drive, capsys):
    sessions = drive({0: [key("down", pygame.K_DOWN)], 6: [key("down", pygame.K_r)], 9: [key("down", pygame.K_q)]}, 50)
    assert cli.main(["play", "ggp/Pong-v0", "--seed", "3"]) == 0
    [session] = sessions
    assert session["env"].spec.id == "ggp/Pong-v0" and session["kwargs"]["seed"] == 3
    assert [s[1] for s in session["steps"]] == [2] * 8  # Down held: 6 steps, R (no step), 2 more, Q
    assert [s[0] for s in session["steps"]] == [1] * 6 + [2] * 2
    out = capsys.readouterr().out
    assert "ggp/Pong-v0: 2 episodes, 8 steps, 9 frames, ended by quit key" in out


def test_ggp_play_quits_on_a_q_posted_to_the_real_event_queue(capsys):
    pygame.display.init()
    pygame.event.clear()
    pygame.event.post(key("down", pygame.K_q))
    assert cli.main(["play", "ggp/Snake-v0"]) == 0
    assert "ended by quit key" in capsys.readouterr().out


def test_ggp_play_two_player_pong_versus_computer_is_the_versus_computer_game(drive):
    sessions = drive({0: [key("down", pygame.K_w)]}, 5)
    assert cli.main(["play", "ggp/pong_v0", "--versus", "computer"]) == 0
    env = sessions[0]["env"]
    assert env.spec.id == resolve("ggp/pong_v0").make_id == "ggp/Pong-v0"
    assert [s[1] for s in sessions[0]["steps"]] == [0] * 5  # W works for the one person too


def test_ggp_play_two_player_pong_versus_a_shipped_champion_plays_its_policy(drive):
    sessions = drive({0: [key("down", pygame.K_UP)], 40: [key("up", pygame.K_UP)]}, 120)
    assert cli.main(["play", "ggp/pong_v0", "--versus", "pong"]) == 0
    steps = sessions[0]["steps"]
    assert len(steps) == 120
    # replay: the same seed, the person's recorded actions on the left, the champion on the right
    champion = find_champion("pong")
    ref = resolve("ggp/pong_v0")
    act = champion.policy(SpaceAdapter(*agent_spaces(ref), champion.network.output_activation))
    env = ggp_envs.pong_v0.parallel_env()
    obs, _ = env.reset(seed=0)
    expected = []
    for _, actions, _ in steps:
        right = act(obs["paddle_1"])
        expected.append(right)
        obs, *_ = env.step({"paddle_0": actions["paddle_0"], "paddle_1": right})
    assert [s[1]["paddle_1"] for s in steps] == expected
    assert len(set(expected)) > 1  # it moves
    assert [s[1]["paddle_0"] for s in steps] == [0] * 40 + [1] * 80


def test_ggp_play_two_people(drive):
    sessions = drive({0: [key("down", pygame.K_s), key("down", pygame.K_UP)]}, 3)
    assert cli.main(["play", "ggp/pong_v0"]) == 0
    assert [s[1] for s in sessions[0]["steps"]] == [{"paddle_0": 2, "paddle_1": 0}] * 3


@pytest.mark.parametrize(
    ("args", "code", "fragment"),
    [
        (["play", "nope"], 2, "neither a champion"),
        (["play", "CartPole-v1"], 2, "env ids: ggp/FlappyBird-v0"),
        (["play", "ggp/Pong-v0", "--versus", "pong"], 2, "--versus is for two-player ids"),
        (["play", "ggp/pong_v0", "--versus", "nobody"], 2, "no champion 'nobody'"),
        (["play", "ggp/pong_v0", "--versus", "snake"], 1, "cannot take a side"),
        (["play", "snake", "--versus", "computer"], 2, "--versus and --env-arg are for playing an env id"),
        (["play", "ggp/Snake-v0", "--env-arg", "grid_size=2"], 1, "grid_size"),
        (["eval", "nope"], 2, "shipped champions: flappy_bird (ggp/FlappyBird-v0)"),
        (["record", "nope", "--out", "x.gif"], 2, "shipped champions: flappy_bird"),
    ],
)
def test_bad_play_command_lines_are_one_line_errors(args, code, fragment, capsys):
    assert cli.main(args) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ggp: error: ") and fragment in err[0], err


def test_what_to_play_prefers_paths_then_names_then_env_ids(tmp_path):
    assert agents_keyboard.what_to_play("ggp/Snake-v0") == "ggp/Snake-v0"
    assert agents_keyboard.what_to_play("snake").path == champions.CHAMPIONS_DIR / "snake.json"
    run = tmp_path / "snake"
    run.mkdir()
    (run / "champion.json").write_text((champions.CHAMPIONS_DIR / "pong.json").read_text())
    assert agents_keyboard.what_to_play(str(run)).env_id == "ggp/Pong-v0"
    assert set(playable_ids()) == {*GAMES, "ggp/pong_v0"}


def test_readme_lists_every_games_keys_and_the_shipped_figures():
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Play it yourself", 1)[1].split("\n## ", 1)[0]
    for env_id in GAMES:
        assert f"`{env_id}`" in section and gym.make(env_id).get_wrapper_attr("keyboard_help") in section, env_id
    for words in ggp_envs.pong_v0.PongParallelEnv.keyboard_help.values():
        assert words in section
    for name, entry in champions.shipped().items():
        assert f"| `{name}` | `{entry['env_id']}`" in section and f"{entry['heldout']['mean']:.2f}" in section, name
