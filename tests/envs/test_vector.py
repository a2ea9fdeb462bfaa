"""The batched games (ggp_envs.vector): exactly the single envs, with Gymnasium's vector API."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import ggp_envs  # noqa: F401  (registers the ids)
from ggp_envs import ENVS
from ggp_envs.flappy_bird import heuristic as flappy_heuristic
from ggp_envs.pong import heuristic as pong_heuristic
from ggp_envs.snake import heuristic as snake_heuristic
from ggp_envs.vector import FlappyBirdVectorEnv, PongVectorEnv, SnakeVectorEnv

CLASSES = {"ggp/FlappyBird-v0": FlappyBirdVectorEnv, "ggp/Pong-v0": PongVectorEnv, "ggp/Snake-v0": SnakeVectorEnv}
IDS = list(CLASSES)
# Game arguments that make episodes short enough for many autoresets in a few hundred steps.
SHORT = {"ggp/FlappyBird-v0": {}, "ggp/Pong-v0": {"target_score": 2}, "ggp/Snake-v0": {"grid_size": 8}}
N_ACTIONS = {"ggp/FlappyBird-v0": 2, "ggp/Pong-v0": 3, "ggp/Snake-v0": 3}


VECTOR_ENTRY_POINTS = {i: ENVS[i]["vector_entry_point"] for i in ENVS if "vector_entry_point" in ENVS[i]}


@pytest.fixture
def vector_entry_points():
    """The registered vector entry points (kept as a fixture name the tests ask for)."""
    assert {i: gym.registry[i].vector_entry_point for i in VECTOR_ENTRY_POINTS} == VECTOR_ENTRY_POINTS


def test_every_batched_game_is_registered_with_its_vector_entry_point():
    assert set(VECTOR_ENTRY_POINTS) == set(CLASSES)


def random_policy(env_id, seed):
    """Uniformly random actions for a batch of observations."""
    rng = np.random.default_rng(seed)
    return lambda obs: rng.integers(N_ACTIONS[env_id], size=len(obs))


def scripted(heuristic):
    return lambda obs: np.array([heuristic(o) for o in obs])


def pong_tracker(obs):
    """Follow the ball's height every frame: long rallies (past the rally limit)."""
    own, ball = obs[:, 0], obs[:, 4]
    return np.where(ball < own - 0.02, 0, np.where(ball > own + 0.02, 2, 1))


def assert_matches_single_envs(env_id, policy, steps, num_envs=5, seed=11, max_episode_steps=None, seeds=None, vec=None, **kwargs):
    """Step one vector env and ``num_envs`` single ``gym.make`` envs (seeded ``seed + i`` and
    autoreset on the next step, as SyncVectorEnv does) with the same actions; every output must be
    identical. Returns counts of what happened, so callers can check the events were exercised."""
    limit = {} if max_episode_steps is None else {"max_episode_steps": max_episode_steps}
    envs = [gym.make(env_id, **kwargs, **limit) for _ in range(num_envs)]
    vec = vec if vec is not None else CLASSES[env_id](num_envs=num_envs, **kwargs, **limit)
    seeds = [seed + i for i in range(num_envs)] if seeds is None else seeds
    obs, info = vec.reset(seed=list(seeds))
    singles = [env.reset(seed=s) for s, env in zip(seeds, envs)]
    assert obs.tobytes() == np.stack([o for o, _ in singles]).tobytes()
    for key in vec.info_keys:
        assert info[key].tolist() == [i[key] for _, i in singles]
    ended = np.zeros(num_envs, dtype=bool)
    counts = {"terminated": 0, "truncated": 0, "positive": 0, "negative": 0}
    for t in range(steps):
        actions = policy(obs)
        obs, reward, terminated, truncated, info = vec.step(actions)
        for i, env in enumerate(envs):
            if ended[i]:
                o, inf = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, inf = env.step(int(actions[i]))
            assert obs[i].tobytes() == o.tobytes(), (t, i, obs[i], o)
            assert (reward[i], terminated[i], truncated[i]) == (r, te, tr), (t, i)
            for key in vec.info_keys:
                assert info[key][i] == inf[key], (t, i, key)
            ended[i] = te or tr
        counts["terminated"] += int(terminated.sum())
        counts["truncated"] += int(truncated.sum())
        counts["positive"] += int((reward > 0).sum())
        counts["negative"] += int((reward < 0).sum())
    return counts, vec


# ----------------------------------------------------------------------------- parity
@pytest.mark.parametrize("env_id", IDS)
def test_random_play_matches_single_envs_exactly(env_id, kernels):
    counts, _ = assert_matches_single_envs(env_id, random_policy(env_id, 0), 600, **SHORT[env_id])
    assert counts["terminated"] >= 5  # several autoresets happened


def test_flappy_bird_scripted_play_with_pipes_passed_and_time_limit_matches_single_envs(kernels):
    counts, vec = assert_matches_single_envs(
        "ggp/FlappyBird-v0", scripted(flappy_heuristic), 900, num_envs=3, max_episode_steps=400
    )
    assert counts["positive"] >= 3 * 10 and counts["truncated"] >= 3


def test_flappy_bird_replay_steps_as_advance_and_stops_at_an_unexpected_observation():
    from ggp_envs import compiled

    if not compiled.ENABLED:
        pytest.skip("replay needs the compiled kernels (numba)")
    rng = np.random.default_rng(4)
    stepped, replayed = (FlappyBirdVectorEnv(num_envs=6, max_episode_steps=150) for _ in range(2))
    seeds = [3, 3, 4, 5, 6, 7]
    stepped.reset(seed=seeds)
    replayed.reset(seed=seeds)
    T = 200
    actions = (rng.random((6, T)) < 0.12).astype(np.int64)
    actions[0] = 0  # never flaps: an early death
    observations = np.zeros((6, T, 8), dtype=np.float32)
    returns, steps = np.zeros(6), np.full(6, T)
    obs = stepped.observation()
    for t in range(T):
        live = steps == T
        observations[live, t] = obs[live]
        reward, terminated, truncated = stepped.advance(actions[:, t])
        returns[live] += reward[live]
        steps[live & (terminated | truncated)] = t + 1
        obs = stepped.observation()
    got, done = np.zeros(6), np.zeros(6, dtype=np.int64)
    lengths = steps.copy()
    wrong = observations.copy()
    wrong[5, 7, 0] += 0.25  # sub-env 5 is shown an observation it never has at step 7
    while (done < lengths).any():  # replays stop after passes that need a refill: go on from there
        left = np.flatnonzero(done < lengths)
        at = [np.arange(done[i], lengths[i]) for i in left]
        width = max(a.size for a in at)
        A = np.zeros((left.size, width), dtype=np.int64)
        O = np.zeros((left.size, width, 8), dtype=np.float32)
        for k, (i, a) in enumerate(zip(left.tolist(), at)):
            A[k, : a.size], O[k, : a.size] = actions[i, a], wrong[i, a]
        r = got[left].copy()
        n, terminated, truncated = replayed.replay(left, A, O, np.array([a.size for a in at]), r)
        got[left] = r
        done[left] += n
        if 5 in left.tolist() and done[5] == 7:
            lengths[5] = 7  # stopped before the unexpected observation
    assert done[5] == 7
    for i in range(5):
        assert done[i] == steps[i] and got[i] == returns[i]
    assert steps[:5].min() < T and replayed.needs_reset[:5].tolist() == [bool(steps[i] < T) for i in range(5)]


def test_flappy_bird_other_physics_matches_single_envs(kernels):
    kwargs = dict(gap_size=150.0, pipe_spacing=100.0, scroll_speed=7.3, gravity=0.7, flap_strength=6.1)
    counts, _ = assert_matches_single_envs("ggp/FlappyBird-v0", random_policy("ggp/FlappyBird-v0", 1), 500, **kwargs)
    assert counts["terminated"] >= 5


def test_pong_long_rallies_and_wins_match_single_envs():
    # A perfect computer against a tracker: rallies go past the rally limit (20 returns) until
    # the steep returns beat a paddle; a one-point game then ends.
    kwargs = dict(target_score=1, computer_speed=8.0, computer_reaction=0, computer_error=0.0)
    counts, vec = assert_matches_single_envs("ggp/Pong-v0", pong_tracker, 3000, num_envs=4, **kwargs)
    assert counts["terminated"] >= 4


def test_pong_scripted_play_with_computer_lag_matches_single_envs():
    kwargs = dict(target_score=2, computer_reaction=9, computer_error=2.0, computer_speed=2.0)
    counts, _ = assert_matches_single_envs("ggp/Pong-v0", scripted(pong_heuristic), 1500, num_envs=3, **kwargs)
    assert counts["positive"] >= 3


def test_snake_scripted_play_filling_a_small_grid_matches_single_envs():
    # On a 5 x 5 grid the snake grows past half the grid (food from the free-cell list) and can fill it.
    counts, vec = assert_matches_single_envs("ggp/Snake-v0", scripted(snake_heuristic), 1500, num_envs=4, grid_size=5)
    assert counts["positive"] >= 40 and counts["terminated"] >= 4


@pytest.mark.parametrize("max_episode_steps", [None, 10], ids=["starvation", "time-limit"])
def test_snake_truncations_match_single_envs(max_episode_steps):
    # Always turning right circles in a 2 x 2 loop: no death, rarely food, so the episode is cut
    # by starvation (18 steps) or by the time limit (10 steps).
    counts, _ = assert_matches_single_envs(
        "ggp/Snake-v0", lambda obs: np.full(len(obs), 2), 200, num_envs=3, grid_size=6, starvation_factor=0.5,
        max_episode_steps=max_episode_steps,
    )
    assert counts["truncated"] >= 3 * 5


@pytest.mark.parametrize("env_id", ["ggp/FlappyBird-v0", "ggp/Snake-v0"])
def test_like_seeded_sub_envs_match_single_envs_across_refills_and_reseeding(env_id, monkeypatch, kernels):
    # Sub-envs given the same seed share one drawn row (seeded once, copied); each must still go
    # on exactly as its own single env, through refills and a second reset with the same seeds.
    monkeypatch.setattr(CLASSES[env_id], "stream_size", 40 if env_id == "ggp/FlappyBird-v0" else 4)
    seeds = [7, 7, 9, 7, 9, 9]
    counts, vec = assert_matches_single_envs(env_id, random_policy(env_id, 3), 400, num_envs=6, seeds=seeds, **SHORT[env_id])
    assert vec.refills >= 10 and counts["terminated"] >= 20
    counts, _ = assert_matches_single_envs(env_id, random_policy(env_id, 4), 300, num_envs=6, seeds=seeds, vec=vec, **SHORT[env_id])
    assert counts["terminated"] >= 10


@pytest.mark.parametrize("env_id", ["ggp/FlappyBird-v0", "ggp/Snake-v0"])
def test_parity_holds_across_refills_of_the_drawn_ahead_numbers(env_id, monkeypatch, kernels):
    # A tiny look-ahead buffer makes the per-env streams refill every few episodes.
    monkeypatch.setattr(CLASSES[env_id], "stream_size", 40 if env_id == "ggp/FlappyBird-v0" else 4)
    counts, vec = assert_matches_single_envs(env_id, random_policy(env_id, 2), 500, **SHORT[env_id])
    assert vec.refills >= 10 and counts["terminated"] >= 20


@pytest.mark.parametrize("env_id", IDS)
def test_matches_gymnasium_sync_vector_env(env_id, vector_entry_points):
    n = 4
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", **SHORT[env_id])
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **SHORT[env_id])

    def same(a, b):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()

    (obs_a, info_a), (obs_b, info_b) = sync.reset(seed=5), vec.reset(seed=5)
    assert same(obs_a, obs_b) and info_a.keys() == info_b.keys()
    policy = random_policy(env_id, 3)
    ends = 0
    for t in range(300):
        actions = policy(obs_b)
        *out_a, info_a = sync.step(actions)
        *out_b, info_b = vec.step(actions)
        assert all(same(a, b) for a, b in zip(out_a, out_b)), t
        assert info_a.keys() == info_b.keys() and all(same(info_a[k], info_b[k]) for k in info_a), t
        obs_b = out_b[0]
        ends += int(out_b[2].sum())
    assert ends >= 3


# ---------------------------------------------------------------------- vector API
@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_builds_the_batched_class_with_the_registered_limit(env_id, vector_entry_points):
    vec = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(vec, CLASSES[env_id]) and vec.num_envs == 3
    assert vec.max_episode_steps == gym.spec(env_id).max_episode_steps
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert vec.spec.id == env_id


@pytest.mark.parametrize("env_id", IDS)
def test_spaces_are_the_single_env_spaces_batched(env_id):
    vec = CLASSES[env_id](num_envs=7)
    single = gym.make(env_id)
    assert vec.single_observation_space == single.observation_space
    assert vec.single_action_space == single.action_space
    assert vec.observation_space == gym.vector.utils.batch_space(single.observation_space, 7)
    assert vec.action_space == gym.vector.utils.batch_space(single.action_space, 7)


@pytest.mark.parametrize("env_id", IDS)
def test_random_play_stays_in_the_batched_spaces(env_id):
    vec = CLASSES[env_id](num_envs=6, **SHORT[env_id])
    obs, info = vec.reset(seed=0)
    vec.action_space.seed(0)
    assert vec.observation_space.contains(obs)
    for _ in range(300):
        obs, reward, terminated, truncated, info = vec.step(vec.action_space.sample())
        assert vec.observation_space.contains(obs), obs
        assert reward.shape == terminated.shape == truncated.shape == (6,)
        assert reward.dtype == np.float64 and terminated.dtype == truncated.dtype == np.bool_
        for key in vec.info_keys:
            assert info[key].shape == (6,) and info["_" + key].all()


@pytest.mark.parametrize("env_id", IDS)
def test_next_step_autoreset_ignores_the_action_and_returns_a_new_episode_with_zero_reward(env_id):
    n = 4
    twins = [CLASSES[env_id](num_envs=n, **SHORT[env_id]) for _ in range(2)]
    for vec in twins:
        vec.reset(seed=3)
    policy = random_policy(env_id, 4)
    for _ in range(2000):
        actions = policy(np.zeros(n))
        results = [vec.step(actions) for vec in twins]
        terminated = results[0][2]
        if terminated.any():
            break
    assert terminated.any()
    i = int(np.flatnonzero(terminated)[0])
    last = N_ACTIONS[env_id] - 1
    # The step after the end resets sub-env i whatever its action: reward 0 and no flags.
    a = twins[0].step(np.zeros(n, dtype=np.int64))
    b = twins[1].step(np.full(n, last))
    assert a[0][i].tobytes() == b[0][i].tobytes()
    for _, reward, term, trunc, info in (a, b):
        assert reward[i] == 0.0 and not term[i] and not trunc[i] and info["score"][i] == 0
    # Its observation is a start state: the bird at mid-height, paddles and ball centred, a new snake.
    if env_id == "ggp/FlappyBird-v0":
        assert a[0][i, :3].tolist() == [0.5, 0.0, np.float32((288 - 60) / 288)]
    elif env_id == "ggp/Pong-v0":
        assert a[0][i, [0, 1, 2, 3, 4]].tolist() == [0.0, 0.0, 0.0, 0.0, 0.0]
    else:
        # A length-3 snake with its head on the centre of the 8 x 8 grid.
        assert a[4]["length"][i] == 3 and a[0][i, 16:18].tolist() == [np.float32(4 / 7)] * 2


@pytest.mark.parametrize("env_id", IDS)
def test_int_seed_gives_sub_env_i_seed_plus_i_and_a_list_gives_each_its_own(env_id):
    n = 3
    vec = CLASSES[env_id](num_envs=n)
    by_int, _ = vec.reset(seed=40)
    by_list, _ = vec.reset(seed=[40, 41, 42])
    assert by_int.tobytes() == by_list.tobytes()
    singles = []
    for s in (7, 40, 7):
        env = gym.make(env_id)
        singles.append(env.reset(seed=s)[0])
    mixed, _ = vec.reset(seed=[7, 40, 7])
    assert mixed.tobytes() == np.stack(singles).tobytes()
    # Same seed, same trajectory; reset(seed=None) continues each sub-env's generator.
    policy_a, policy_b = random_policy(env_id, 9), random_policy(env_id, 9)
    twin = CLASSES[env_id](num_envs=n)
    runs = []
    for env, policy in ((vec, policy_a), (twin, policy_b)):
        env.reset(seed=1)
        trace = [env.step(policy(np.zeros(n)))[0] for _ in range(50)]
        trace.append(env.reset()[0])
        trace += [env.step(policy(np.zeros(n)))[0] for _ in range(50)]
        runs.append(np.stack(trace))
    assert runs[0].tobytes() == runs[1].tobytes()


def test_reset_without_seed_continues_like_single_envs():
    vec = SnakeVectorEnv(num_envs=2)
    vec.reset(seed=[3, 4])
    singles = [gym.make("ggp/Snake-v0") for _ in range(2)]
    for s, env in zip((3, 4), singles):
        env.reset(seed=s)
    for _ in range(3):
        obs, _ = vec.reset()
        assert obs.tobytes() == np.stack([env.reset()[0] for env in singles]).tobytes()


@pytest.mark.parametrize("env_id", IDS)
def test_reset_mask_resets_only_the_masked_sub_envs(env_id):
    vec = CLASSES[env_id](num_envs=3)
    vec.reset(seed=0)
    policy = random_policy(env_id, 5)
    for _ in range(5):
        obs, *_ = vec.step(policy(np.zeros(3)))
    mask = np.array([False, True, False])
    new, info = vec.reset(seed=[None, 9, None], options={"reset_mask": mask})
    assert new[[0, 2]].tobytes() == obs[[0, 2]].tobytes()
    assert new[1].tobytes() == gym.make(env_id).reset(seed=9)[0].tobytes()
    assert info["_score"].tolist() == mask.tolist()


@pytest.mark.parametrize("env_id", IDS)
def test_episode_is_truncated_at_max_episode_steps(env_id):
    # Action 1 (flap / stay / straight) survives 7 frames from the start in every game.
    vec = CLASSES[env_id](num_envs=2, max_episode_steps=7)
    vec.reset(seed=0)
    for t in range(1, 8):
        obs, reward, terminated, truncated, info = vec.step(np.ones(2, dtype=np.int64))
        assert not terminated.any(), t
        assert truncated.all() == (t == 7), t
    obs, reward, terminated, truncated, info = vec.step(np.ones(2, dtype=np.int64))
    assert not truncated.any() and (reward == 0).all() and (info["score"] == 0).all()


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize(
    "bad",
    [
        np.array([0, 1, 5]),
        np.array([0, -1, 1]),
        np.array([0.0, 1.0, 1.0]),
        np.array([0, 1]),
        np.array([[0, 1, 1]]),
        "up",
        None,
    ],
    ids=["too-large", "negative", "floats", "too-few", "wrong-shape", "string", "none"],
)
def test_invalid_actions_are_a_clear_error(env_id, bad):
    vec = CLASSES[env_id](num_envs=3)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"invalid actions .*shape \(3,\).*Discrete"):
        vec.step(bad)


@pytest.mark.parametrize("env_id", IDS)
def test_actions_of_any_integer_dtype_and_lists_are_accepted(env_id):
    results = []
    for actions in ([1, 0, 1], np.array([1, 0, 1], dtype=np.uint8), np.array([1, 0, 1], dtype=np.int32)):
        vec = CLASSES[env_id](num_envs=3)
        vec.reset(seed=0)
        results.append(vec.step(actions)[0])
    assert results[0].tobytes() == results[1].tobytes() == results[2].tobytes()


@pytest.mark.parametrize(
    "env_id, kwargs, name",
    [
        ("ggp/FlappyBird-v0", {"gap_size": 10}, "gap_size"),
        ("ggp/Pong-v0", {"target_score": 0}, "target_score"),
        ("ggp/Snake-v0", {"grid_size": 100}, "grid_size"),
        ("ggp/Snake-v0", {"num_envs": 0}, "num_envs"),
        ("ggp/Pong-v0", {"max_episode_steps": 0}, "max_episode_steps"),
        ("ggp/FlappyBird-v0", {"render_mode": "human"}, "render_mode"),
    ],
)
def test_bad_arguments_are_a_clear_error(env_id, kwargs, name):
    with pytest.raises(ValueError, match=rf"invalid {name}="):
        CLASSES[env_id](**kwargs)


@pytest.mark.parametrize("env_id", IDS)
def test_bad_seeds_and_step_before_reset_are_clear_errors(env_id):
    vec = CLASSES[env_id](num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros(2, dtype=np.int64))
    with pytest.raises(ValueError, match="invalid seed"):
        vec.reset(seed=[1, 2, 3])


@pytest.mark.parametrize("env_id", IDS)
def test_rgb_array_frames_are_the_single_env_frames(env_id):
    n = 2
    vec = CLASSES[env_id](num_envs=n, render_mode="rgb_array", **SHORT[env_id])
    singles = [gym.make(env_id, render_mode="rgb_array", **SHORT[env_id]) for _ in range(n)]
    vec.reset(seed=2)
    for i, env in enumerate(singles):
        env.reset(seed=2 + i)
    policy = random_policy(env_id, 6)
    for _ in range(12):
        actions = policy(np.zeros(n))
        _, _, terminated, truncated, _ = vec.step(actions)
        for i, env in enumerate(singles):
            env.step(int(actions[i]))
        if (terminated | truncated).any():
            break
    frames = vec.render()
    assert len(frames) == n
    for frame, env in zip(frames, singles):
        assert np.array_equal(frame, env.render())
    vec.close()


def test_render_without_a_mode_warns_and_returns_none():
    vec = PongVectorEnv(num_envs=2)
    vec.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert vec.render() is None


VECTOR_MODULES = ["ggp_envs.vector", *sorted({p.split(":")[0] for p in VECTOR_ENTRY_POINTS.values()})]


@pytest.mark.parametrize("module", VECTOR_MODULES)
def test_docstring_examples_run(module, vector_entry_points):
    import doctest
    import importlib

    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = [t for t in finder.find(importlib.import_module(module)) if t.examples]
    assert tests
    for t in tests:
        runner.run(t)
    assert runner.failures == 0


# ----------------------------------------------------------------------------- hand-off
EXPORT_POLICIES = {
    "ggp/FlappyBird-v0": scripted(flappy_heuristic),
    "ggp/Pong-v0": pong_tracker,
    "ggp/Snake-v0": scripted(snake_heuristic),
}
# Snake starves after 9 steps, so some hand-offs end by starvation (checks the hunger counter).
EXPORT_KWARGS = {
    "ggp/FlappyBird-v0": {},
    "ggp/Pong-v0": {"target_score": 3, "computer_error": 2.0},
    "ggp/Snake-v0": {"grid_size": 6, "starvation_factor": 0.25},
}


@pytest.mark.parametrize("env_id", IDS)
def test_export_hands_a_sub_env_to_a_single_env_that_goes_on_exactly(env_id, monkeypatch):
    # Sub-envs (two seeded alike, small look-ahead buffers so they refill) are handed over at
    # several times; each single env, stepped with the sub-env's actions, must give the same
    # observations, rewards, flags and info until that episode ends, and the returned step count
    # plus its own steps must be where the time limit cuts the sub-env.
    if hasattr(CLASSES[env_id], "stream_size"):
        monkeypatch.setattr(CLASSES[env_id], "stream_size", 16 if env_id == "ggp/FlappyBird-v0" else 4)
    kwargs, limit = EXPORT_KWARGS[env_id], 700
    policy = EXPORT_POLICIES[env_id]
    vec = CLASSES[env_id](num_envs=4, max_episode_steps=limit, **kwargs)
    obs, _ = vec.reset(seed=[3, 3, 8, 5])
    handed = {"rewarded": 0, "ended": 0, "truncated": 0}
    for t in range(900):
        actions = policy(obs)
        if t in (0, 37, 160, 420):
            singles = {}
            for i in range(4):
                if vec.needs_reset[i]:
                    continue
                env = gym.make(env_id, **kwargs).unwrapped
                env.reset(seed=99)  # whatever it was doing is replaced
                singles[i] = [env, vec.export(i, env)]  # [the env, the sub-env's steps at the hand-off]
        obs, reward, terminated, truncated, info = vec.step(actions)
        for i, entry in list(singles.items()):
            env = entry[0]
            o, r, te, tr, inf = env.step(int(actions[i]))
            entry[1] += 1
            tr = tr or entry[1] >= limit
            assert obs[i].tobytes() == o.tobytes(), (t, i)
            assert (reward[i], terminated[i], truncated[i]) == (r, te, tr), (t, i)
            assert all(info[k][i] == inf[k] for k in vec.info_keys)
            handed["rewarded"] += r > 0
            if te or tr:
                handed["ended"] += 1
                handed["truncated"] += tr
                del singles[i]
    assert handed["rewarded"] >= 5 and handed["ended"] >= 4
    if hasattr(vec, "refills"):
        assert vec.refills >= 2


def test_export_rejects_a_foreign_env_an_ended_sub_env_and_other_arguments():
    vec = FlappyBirdVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match="no episode"):
        vec.export(0, gym.make("ggp/FlappyBird-v0").unwrapped)
    vec.reset(seed=0)
    with pytest.raises(TypeError, match="unwrapped FlappyBirdEnv"):
        vec.export(0, gym.make("ggp/FlappyBird-v0"))
    with pytest.raises(ValueError, match="gap_size"):
        vec.export(0, gym.make("ggp/FlappyBird-v0", gap_size=120.0).unwrapped)
    with pytest.raises(ValueError, match="invalid i=2"):
        vec.export(2, gym.make("ggp/FlappyBird-v0").unwrapped)
    for _ in range(200):
        _, _, terminated, _, _ = vec.step(np.zeros(2, dtype=np.int64))
        if terminated[0]:
            break
    with pytest.raises(ValueError, match="ended on the last step"):
        vec.export(0, gym.make("ggp/FlappyBird-v0").unwrapped)


@pytest.mark.parametrize("env_id", IDS)
def test_unchecked_step_without_autoreset_leaves_ended_sub_envs_and_plays_the_others_alike(env_id):
    # The batched backend's step_unchecked(a, autoreset=False): the sub-envs still playing give what
    # step() gives; the ended ones are not reset (their episode count does not restart).
    a, b = CLASSES[env_id](num_envs=6, **SHORT[env_id]), CLASSES[env_id](num_envs=6, **SHORT[env_id])
    a.reset(seed=4)
    b.reset(seed=4)
    policy = random_policy(env_id, 5)
    ended = np.zeros(6, dtype=bool)
    for t in range(300):
        actions = policy(np.zeros((6, 1)))
        o1, r1, te1, tr1, _ = a.step(actions)
        o2, r2, te2, tr2 = b.step_unchecked(actions.astype(np.int64), autoreset=False)
        playing = ~ended
        assert o1[playing].tobytes() == o2[playing].tobytes(), t
        assert (r1[playing] == r2[playing]).all() and (te1[playing] == te2[playing]).all() and (tr1[playing] == tr2[playing]).all()
        ended |= te1 | tr1
        if ended.all():
            break
    assert ended.all() and (b.episode_steps == t + 1).all()  # none of b's sub-envs restarted


@pytest.mark.parametrize("bank_rows", [32, 2], ids=["banked", "bank-full"])
@pytest.mark.parametrize("env_id", IDS)
def test_restarted_sub_envs_play_as_single_envs_reset_with_their_seeds(env_id, bank_rows, monkeypatch):
    # A queue of episodes in a few sub-envs (as the batched backend's full occupancy runs them):
    # each ended sub-env restarts from the next seed of the queue; every episode must be the
    # single env's from reset(seed=...), whichever sub-env plays it, through the seed bank (or,
    # with more seeds in use than bank rows, each drawn into its own row) and time limits.
    from ggp_envs.vector import UniformStreams

    monkeypatch.setattr(UniformStreams, "bank_rows", bank_rows)
    limit = {"ggp/FlappyBird-v0": 22, "ggp/Pong-v0": 60, "ggp/Snake-v0": 12}[env_id]  # some episodes run to it
    queue = [3, 5, 3, 8, 5, 3, 11, 12, 3, 5] * 3
    n = 4
    vec = CLASSES[env_id](num_envs=n, max_episode_steps=limit, **SHORT[env_id])
    singles = [gym.make(env_id, max_episode_steps=limit, **SHORT[env_id]) for _ in range(n)]
    obs, _ = vec.reset(seed=queue[:n])
    expected = [env.reset(seed=s)[0] for env, s in zip(singles, queue[:n])]
    policy = random_policy(env_id, 6)
    nxt, done, truncations = n, 0, 0
    playing = np.ones(n, dtype=bool)
    while playing.any():
        actions = policy(obs).astype(np.int64)
        reward, terminated, truncated = vec.advance(actions)
        info = vec.current_info()
        ended = []
        for i in np.flatnonzero(playing).tolist():
            expected[i], r, te, tr, inf = singles[i].step(int(actions[i]))
            assert (reward[i], terminated[i], truncated[i]) == (r, te, tr), (i, done)
            assert all(info[k][i] == inf[k] for k in vec.info_keys)
            if te or tr:
                ended.append(i)
                done += 1
                truncations += tr
        restart = ended[: len(queue) - nxt]
        for i in ended[len(restart):]:
            playing[i] = False
        if restart:
            seeds = queue[nxt : nxt + len(restart)]
            nxt += len(restart)
            vec.restart(np.array(restart), seeds)
            for i, s in zip(restart, seeds):
                expected[i] = singles[i].reset(seed=s)[0]
        obs = vec.observation()
        for i in np.flatnonzero(playing).tolist():
            assert obs[i].tobytes() == expected[i].tobytes(), (i, done)
    assert done == len(queue) and truncations >= 1
