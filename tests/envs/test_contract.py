"""The contract every registered ``ggp/`` environment keeps; the matrix comes from the registry."""

import copy
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

import ggp_envs  # noqa: F401  (registers the ids)

GGP_IDS = sorted(env_id for env_id in gym.registry if env_id.startswith("ggp/"))

#: Arguments that make an id's start depend on the seed, for the games whose default start is fixed.
SEEDED_START = {"ggp/DoublePole-v0": {"random_start": True}, "ggp/DoublePoleNoVel-v0": {"random_start": True}}

#: Actions every game must refuse with a ValueError naming its action space, by kind of space.
INVALID_ACTIONS = {
    spaces.Discrete: [-1, 99, 1.5, "left", None, np.array([0, 1])],
    spaces.Box: [float("nan"), float("inf"), "left", None, np.array([0.0, 1.0])],
}


def random_action(env, rng):
    """A random action drawn from ``rng``: an index of a Discrete space, a uniform point of a Box."""
    space = env.action_space
    if isinstance(space, spaces.Discrete):
        return int(rng.integers(space.n))
    return rng.uniform(space.low, space.high).astype(space.dtype)


def action_count(space) -> int:
    """How many actions (Discrete) or action entries (Box) a space has."""
    return int(space.n) if isinstance(space, spaces.Discrete) else int(np.prod(space.shape))


def test_registry_has_every_game():
    assert set(GGP_IDS) >= set(ggp_envs.ENVS)
    assert len(GGP_IDS) >= 4


def rollout(env, seed, steps, action_seed):
    """(obs, reward, terminated, truncated) for ``steps`` random steps, resetting as episodes end."""
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed)
    out = [(obs.copy(), 0.0, False, False)]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(random_action(env, rng))
        out.append((obs.copy(), float(reward), bool(terminated), bool(truncated)))
        if terminated or truncated:
            obs, _ = env.reset()
            out.append((obs.copy(), 0.0, False, False))
    return out


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_passes_gymnasium_check_env_without_warning(env_id):
    env = gym.make(env_id).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=False)
    env.close()


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_registration_sets_episode_limit(env_id):
    assert gym.spec(env_id).max_episode_steps is not None


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_random_play_stays_in_observation_space(env_id):
    env = gym.make(env_id)
    rng = np.random.default_rng(1)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    episodes = 0
    for _ in range(10_000):
        obs, reward, terminated, truncated, info = env.step(random_action(env, rng))
        assert env.observation_space.contains(obs), (obs, env.observation_space)
        assert np.isfinite(reward)
        if terminated or truncated:
            episodes += 1
            obs, _ = env.reset()
            assert env.observation_space.contains(obs)
    assert episodes >= 1
    env.close()


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_same_seed_same_trajectory(env_id):
    a = rollout(gym.make(env_id), seed=7, steps=500, action_seed=3)
    b = rollout(gym.make(env_id), seed=7, steps=500, action_seed=3)
    assert len(a) == len(b)
    for (oa, ra, ta, ua), (ob, rb, tb, ub) in zip(a, b):
        np.testing.assert_array_equal(oa, ob)
        assert (ra, ta, ua) == (rb, tb, ub)


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_different_seeds_differ(env_id):
    kwargs = SEEDED_START.get(env_id, {})
    a = rollout(gym.make(env_id, **kwargs), seed=1, steps=300, action_seed=3)
    b = rollout(gym.make(env_id, **kwargs), seed=2, steps=300, action_seed=3)
    assert any(not np.array_equal(x[0], y[0]) for x, y in zip(a, b))


@pytest.mark.parametrize("env_id", GGP_IDS)
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_copy_continues_identically(env_id, how):
    env = gym.make(env_id, render_mode="rgb_array").unwrapped
    env.reset(seed=5)
    env.render()  # a live pygame surface must not break the copy
    for _ in range(20):
        _, _, terminated, truncated, _ = env.step(0)
        if terminated or truncated:
            env.reset()
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    rng = np.random.default_rng(0)
    for _ in range(200):
        action = random_action(env, rng)
        sa, sb = env.step(action), clone.step(action)
        np.testing.assert_array_equal(sa[0], sb[0])
        assert sa[1:4] == sb[1:4]
        if sa[2] or sa[3]:
            np.testing.assert_array_equal(env.reset(seed=9)[0], clone.reset(seed=9)[0])
    assert clone.render().shape == env.render().shape


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_rgb_array_frames_have_native_shape_and_are_not_blank(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    frames = [env.render()]
    for _ in range(30):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        frames.append(env.render())
        if terminated or truncated:
            env.reset()
    u = env.unwrapped
    for f in frames:
        assert f.shape == (u.height, u.width, 3) and f.dtype == np.uint8
        packed = f.reshape(-1, 3).astype(np.int32) @ np.array([65536, 256, 1], dtype=np.int32)
        assert len(np.unique(packed)) > 3, "frame is (nearly) one colour"
    assert any(not np.array_equal(frames[0], f) for f in frames[1:]), "frames never change"
    env.close()


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_human_render_opens_a_window_headless(env_id):
    env = gym.make(env_id, render_mode="human")
    env.reset(seed=0)
    env.step(0)
    assert env.unwrapped.canvas.window is not None
    env.close()


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_invalid_action_is_a_clear_error(env_id):
    env = gym.make(env_id, disable_env_checker=True)
    env.reset(seed=0)
    kind = type(env.action_space)
    for bad in INVALID_ACTIONS[kind]:
        with pytest.raises(ValueError, match=f"invalid action.*{kind.__name__}"):
            env.step(bad)


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_invalid_render_mode_is_a_clear_error(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium's own make() warns before our error
        with pytest.raises(ValueError, match="render_mode.*rgb_array"):
            gym.make(env_id, render_mode="ascii")


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_numpy_integer_actions_are_accepted(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    a = env.step(np.int64(0))
    env.reset(seed=0)
    b = env.step(0)
    np.testing.assert_array_equal(a[0], b[0])


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_step_after_episode_end_warns_and_changes_nothing(env_id):
    env = gym.make(env_id, disable_env_checker=True).unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(100_000):
        obs, _, terminated, truncated, info = env.step(random_action(env, rng))
        if terminated or truncated:
            break
    else:
        pytest.fail("random play never ended an episode")
    with pytest.warns(UserWarning, match="already returned terminated"):
        again = env.step(0)
    np.testing.assert_array_equal(again[0], obs)
    assert again[1] == 0.0 and again[2:4] == (terminated, truncated)


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_names_document_every_observation_and_action(env_id):
    env = gym.make(env_id).unwrapped
    assert len(env.observation_names) == env.observation_space.shape[0]
    assert len(set(env.observation_names)) == len(env.observation_names)
    assert len(env.action_names) == action_count(env.action_space)
    for section in ("Action Space", "Observation Space", "Rewards", "Episode End", "Arguments"):
        assert section in type(env).__doc__, section


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_info_has_score(env_id):
    env = gym.make(env_id)
    _, info = env.reset(seed=0)
    assert "score" in info
    _, _, _, _, info = env.step(0)
    assert "score" in info


def test_make_by_module_prefix_without_prior_import():
    code = (
        "import gymnasium as gym, sys\n"
        "assert 'ggp_envs' not in sys.modules\n"
        "for name in ['FlappyBird', 'Pong', 'Snake', 'Platformer', 'PlatformerGen', 'DoublePole', 'DoublePoleNoVel']:\n"
        "    env = gym.make(f'ggp_envs:ggp/{name}-v0'); env.reset(seed=0); env.step(0)\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_rgb_array_frame_equals_the_canvas_pixels(env_id):
    import pygame

    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(0)
    frame = env.render()
    canvas = env.unwrapped.canvas.surface
    np.testing.assert_array_equal(frame, np.transpose(pygame.surfarray.array3d(canvas), (1, 0, 2)))


@pytest.mark.parametrize("env_id", ["ggp/FlappyBird-v0", "ggp/Snake-v0"])
def test_an_unwrapped_game_stepped_before_reset_says_so(env_id):
    env = gym.make(env_id).unwrapped  # without gym.make's order check
    with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\) before step\(\)"):
        env.step(0)
    env.reset(seed=0)
    env.step(0)  # and plays once reset
    env.close()
