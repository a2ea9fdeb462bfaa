"""The batched backend gives the serial backend's fitnesses and steps, bit for bit.

The invariant rests on two others, tested first: the batched forward pass of a padded
generation equals each network's own ``activate`` bitwise (whatever the topologies), and
``np.tanh`` gives the same bits on arrays of any shape on this machine. Populations come from a
few generations of real evolution, so their topologies (NEAT) and weights differ.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from ggp_agents import train, training
from ggp_agents.cne import CNE, CNEConfig
from ggp_agents.envs import exact_vector_class
from ggp_agents.evaluation import EnvTask, FitnessKeyError, SerialBackend
from ggp_agents.evaluation.backends import make_backend
from ggp_agents.evaluation.batched import SLOTS, TAIL, BatchedBackend
from ggp_agents.neat import NEAT, NEATConfig
from ggp_agents.network import ACTIVATIONS, Network, stack
from ggp_agents.training import generation_seeds

TIMING = ("evals_per_s", "steps_per_s", "seconds", "elapsed")


def evolved_populations(algorithm: str, n_inputs: int, n_outputs: int, generations: int, pop_size: int, seed: int = 0, fitness=None):
    """The network lists of ``generations`` successive generations of ``algorithm``.

    ``fitness(networks) -> array`` drives the evolution (default: random draws favouring larger
    networks, so NEAT topologies grow and differ).
    """
    rng = np.random.default_rng(seed)
    if algorithm == "neat":
        strategy = NEAT(NEATConfig(pop_size=pop_size), n_inputs, n_outputs, seed=seed)
    else:
        strategy = CNE(CNEConfig(pop_size=pop_size, hidden_sizes=(5, 3)), n_inputs, n_outputs, seed=seed)
    for _ in range(generations):
        networks = [strategy.network(c) for c in strategy.ask()]
        yield networks
        f = fitness(networks) if fitness is not None else rng.normal(size=len(networks)) + [n.n_connections for n in networks]
        strategy.tell(f)


# --------------------------------------------------------------- forward passes
@pytest.mark.parametrize("algorithm", ["neat", "cne"])
def test_batched_forward_pass_equals_each_networks_activate_bitwise(algorithm, kernels):
    rng = np.random.default_rng(1)
    *_, networks = evolved_populations(algorithm, 6, 3, generations=12, pop_size=40)
    if algorithm == "neat":  # padding differs from network to network
        assert len({tuple(w.shape for w in n.weights) for n in networks}) >= 3
    X = rng.normal(size=(len(networks), 9, 6)) * 4
    batch = stack(networks)
    out = batch.activate(X)
    for p, net in enumerate(networks):
        one_at_a_time = np.stack([net.activate(x) for x in X[p]])
        np.testing.assert_array_equal(out[p], one_at_a_time)
        np.testing.assert_array_equal(net.activate_batch(X[p]), one_at_a_time)
    # a selection of networks (with repeats), one input each, as the batched backend uses it
    index = rng.integers(len(networks), size=25)
    picked = batch.select(index).activate(X[index, :1])
    for r, p in enumerate(index):
        np.testing.assert_array_equal(picked[r, 0], networks[p].activate(X[p, 0]))


def random_layered_networks(n: int, n_in: int, n_out: int, hidden: str, output: str, seed: int) -> list[Network]:
    """Random layered networks: skip connections, layers of one node, zero columns, weights of any scale."""
    rng = np.random.default_rng(seed)
    networks = []
    for _ in range(n):
        sizes, weights, biases = [int(k) for k in rng.integers(1, 4, size=rng.integers(0, 5))] + [n_out], [], []
        cols = n_in
        for size in sizes:
            w = rng.normal(size=(cols, size)) * rng.choice([0.5, 3.0, 20.0])
            w[rng.random(w.shape) < 0.4] = 0.0
            weights.append(w)
            biases.append(rng.normal(size=size))
            cols += size
        networks.append(Network(n_in, n_out, tuple(weights), tuple(biases), hidden, output))
    return networks


@pytest.mark.parametrize("activation", sorted(ACTIVATIONS))
def test_every_activation_on_deep_layered_networks_gives_each_networks_own_bits(activation, kernels):
    # Large inputs that saturate the sigmoids, many seeds: the batched pass (compiled or numpy) gives
    # Network.activate's bits.
    for seed in range(12):
        rng = np.random.default_rng(100 + seed)
        networks = random_layered_networks(7, 5, 3, activation, activation, seed)
        X = rng.normal(size=(len(networks), 6, 5)) * rng.choice([1.0, 10.0])
        out = stack(networks).activate(X)
        for p, net in enumerate(networks):
            assert out[p].tobytes() == np.stack([net.activate(x) for x in X[p]]).tobytes(), (seed, p)


def test_forward_passes_agree_on_zero_weights_and_negative_zero_biases(kernels):
    # -0.0 biases, zero weights and identity activations: where a sum's sign of zero could differ
    w0 = np.array([[0.0, 1.5], [0.0, -2.0]])
    w1 = np.array([[0.0], [0.0], [0.0], [-0.0]])
    net = Network(2, 1, (w0, w1), (np.array([-0.0, -0.0]), np.array([-0.0])), "identity", "identity")
    other = Network(2, 1, (np.array([[3.0], [1.0]]),), (np.array([0.25]),), "identity", "identity")
    X = np.array([[0.0, 0.0], [-1.0, 2.0], [4.0, 3.0]])
    single = np.stack([net.activate(x) for x in X])
    assert not np.signbit(single).any()  # the sum starts at +0.0 and stays there
    batched = stack([other, net]).activate(np.stack([X, X]))
    assert batched[1].tobytes() == single.tobytes() == net.activate_batch(X).tobytes()


def test_np_tanh_gives_the_same_bits_on_arrays_of_any_shape():
    # The forward passes apply activations to arrays of different shapes; np.tanh must not
    # depend on the shape (its SIMD loops do not), although it is not math.tanh.
    x = np.random.default_rng(0).normal(size=4096) * 3
    whole = np.tanh(x)
    np.testing.assert_array_equal(np.concatenate([np.tanh(x[i : i + 3]) for i in range(0, x.size, 3)]), whole)
    np.testing.assert_array_equal(np.array([np.tanh(x[i : i + 1])[0] for i in range(x.size)]), whole)
    np.testing.assert_array_equal(np.tanh(x.reshape(64, 16, 4).transpose(2, 0, 1)).transpose(1, 2, 0).ravel(), whole)


def test_select_rejects_indices_out_of_range():
    batch = stack([Network(1, 1, (np.ones((1, 1)),), (np.zeros(1),))])
    with pytest.raises(ValueError, match="indices must be in 0..0"):
        batch.select([1])


# --------------------------------------------------------------- whole generations
ENVS = {
    "ggp/FlappyBird-v0": {},
    "ggp/Pong-v0": {"target_score": 1},
    "ggp/Snake-v0": {"grid_size": 8},
    "CartPole-v1": {"max_episode_steps": 200},
}


def assert_same_evaluations(task: EnvTask, algorithm: str, generations: int = 4, pop_size: int = 30, episodes: int = 2, **backend):
    serial, batched = SerialBackend(task), BatchedBackend(task, **backend)
    a = serial.adapter
    try:
        results = {}
        for g, networks in enumerate(evolved_populations(algorithm, a.n_inputs, a.n_outputs, generations, pop_size,
                                                         fitness=lambda nets: results["serial"].fitnesses)):  # noqa: B023 (the latest)
            seeds = generation_seeds(7, g, episodes)
            results = {"serial": serial.evaluate(networks, seeds), "batched": batched.evaluate(networks, seeds)}
            expected, got = results["serial"], results["batched"]
            assert got.fitnesses.tobytes() == expected.fitnesses.tobytes(), f"generation {g}"
            assert got.steps == expected.steps, f"generation {g}"
    finally:
        serial.close()
        batched.close()
    return batched


@pytest.mark.parametrize("algorithm", ["neat", "cne"])
@pytest.mark.parametrize("env_id", list(ENVS))
def test_batched_and_serial_backends_give_identical_fitnesses_and_steps(env_id, algorithm, kernels):
    backend = assert_same_evaluations(EnvTask(env_id, ENVS[env_id]), algorithm)
    assert backend.vectorized == env_id.startswith("ggp/")


@pytest.mark.parametrize("tail", [0, 5, 10**6], ids=["vector-only", "short-tail", "single-envs-only"])
@pytest.mark.parametrize("env_id", ["ggp/FlappyBird-v0", "ggp/Pong-v0"])
def test_every_tail_gives_the_serial_fitnesses(tail, env_id, kernels):
    # A short time limit: episodes are cut on the vector env, after the hand-off and on single envs.
    task = EnvTask(env_id, {"max_episode_steps": 70, **ENVS[env_id]})
    assert_same_evaluations(task, "neat", generations=4, tail=tail)


def always_misguessed_network() -> Network:
    """A Flappy Bird network whose two outputs tie exactly under numpy's np.tanh (so it never flaps) but
    not under libm's math.tanh, which the guessed rounds guess with: every guess of it is wrong."""
    import math

    x = next(x for x in np.random.default_rng(0).normal(size=10_000) if math.tanh(x) < np.tanh(np.array([x]))[0])
    c = float(np.tanh(np.array([x]))[0])
    w1 = np.zeros((9, 2))
    w1[8, 0] = 1.0  # output 0 = -c + hidden, output 1 = 0.0
    return Network(8, 2, (np.zeros((8, 1)), w1), (np.array([x]), np.array([-c, 0.0])), "tanh", "identity")


@pytest.mark.parametrize("round_steps", [3, 128])
def test_guessed_rounds_give_the_serial_fitnesses_with_wrong_guesses_and_short_rounds(round_steps, monkeypatch):
    from ggp_agents.evaluation import guess
    from ggp_envs import compiled

    if not compiled.ENABLED:
        pytest.skip("guessed rounds need the compiled kernels (numba)")
    task = EnvTask("ggp/FlappyBird-v0", {"max_episode_steps": 300})
    networks = [always_misguessed_network(), *random_layered_networks(20, 8, 2, "tanh", "identity", seed=5), always_misguessed_network()]
    serial, batched = SerialBackend(task), BatchedBackend(task)
    monkeypatch.setattr(guess, "ROUND", round_steps)
    played = {"rounds": 0}
    rounds = guess.guessed_rounds

    def counted(*args):
        played["rounds"] += 1
        return rounds(*args)

    monkeypatch.setattr(guess, "guessed_rounds", counted)
    try:
        for g in range(2):
            seeds = generation_seeds(3, g, 2)
            expected, got = serial.evaluate(networks, seeds), batched.evaluate(networks, seeds)
            assert got.fitnesses.tobytes() == expected.fitnesses.tobytes()
            assert got.steps == expected.steps
    finally:
        serial.close()
        batched.close()
    assert played["rounds"] == 2  # every generation's tail went by guessed rounds


def test_the_tail_hands_over_live_episodes_and_plays_them_unwrapped(monkeypatch):
    from gymnasium.wrappers import TimeLimit

    from ggp_envs import compiled
    from ggp_envs.flappy_bird import FlappyBirdEnv
    from ggp_envs.vector import FlappyBirdVectorEnv

    # the numpy code's tail (with the compiled kernels, feed-forward networks play it in guessed rounds)
    monkeypatch.setattr(compiled, "ENABLED", False)

    calls = {"export": 0, "step": 0, "wrapped": 0}
    export, step, wrapped = FlappyBirdVectorEnv.export, FlappyBirdEnv.step, TimeLimit.step

    def count(name, f):
        def counted(*args):
            calls[name] += 1
            return f(*args)
        return counted

    monkeypatch.setattr(FlappyBirdVectorEnv, "export", count("export", export))
    monkeypatch.setattr(FlappyBirdEnv, "step", count("step", step))
    monkeypatch.setattr(TimeLimit, "step", count("wrapped", wrapped))
    *_, networks = evolved_populations("neat", 8, 2, generations=3, pop_size=30)
    with BatchedBackend(EnvTask("ggp/FlappyBird-v0")) as backend:
        backend.evaluate(networks, [1, 2])
    assert 0 < calls["export"] <= TAIL and calls["step"] > 0 and calls["wrapped"] == 0


@pytest.mark.parametrize("algorithm", ["neat", "cne"])
@pytest.mark.parametrize("env_id", list(ENVS))
def test_full_occupancy_slots_give_the_serial_fitnesses_and_steps(env_id, algorithm):
    # 60 episodes on 7 slots: every slot plays episode after episode of any candidate, from a
    # queue; the fitnesses must not depend on the slot (CartPole: the single envs, no slots).
    backend = assert_same_evaluations(EnvTask(env_id, ENVS[env_id]), algorithm, width=7)
    assert backend.width == 7


@pytest.mark.parametrize("slots", [1, 7, SLOTS])
@pytest.mark.parametrize("env_id", ["ggp/Platformer-v0", "CartPole-v1"])
def test_envs_without_a_vector_form_queue_their_episodes_on_slots_and_give_the_serial_fitnesses(env_id, slots):
    # A short time limit: episodes end mid-queue, by the limit and by the game, and the last
    # PER_ROW go on with plain-Python passes.
    task = EnvTask(env_id, {"max_episode_steps": 120})
    serial, batched = SerialBackend(task), BatchedBackend(task)
    batched.slots = slots
    a = serial.adapter
    try:
        for g, networks in enumerate(evolved_populations("neat", a.n_inputs, a.n_outputs, generations=2, pop_size=25)):
            seeds = generation_seeds(5, g, 2)
            expected, got = serial.evaluate(networks, seeds), batched.evaluate(networks, seeds)
            assert got.fitnesses.tobytes() == expected.fitnesses.tobytes() and got.steps == expected.steps
    finally:
        serial.close()
        batched.close()


@pytest.mark.parametrize("tail", [0, TAIL])
@pytest.mark.parametrize("env_id", ["ggp/FlappyBird-v0", "ggp/Pong-v0", "ggp/Snake-v0"])
def test_time_limits_hit_mid_queue_give_the_serial_fitnesses(env_id, tail, monkeypatch, kernels):
    # A short time limit cuts episodes in slots that then start the next queued episode; a
    # restarted slot's step count and return start again from 0.
    from ggp_envs.vector import GameVectorEnv

    limit = {"ggp/FlappyBird-v0": 30, "ggp/Pong-v0": 40, "ggp/Snake-v0": 12}[env_id]
    task = EnvTask(env_id, {"max_episode_steps": limit, **ENVS[env_id]})
    cut = {"mid-queue": 0}
    advance = GameVectorEnv.advance

    def counted(self, actions):
        reward, terminated, truncated = advance(self, actions)
        cut["mid-queue"] += int((truncated & ~terminated).sum())
        return reward, terminated, truncated

    monkeypatch.setattr(GameVectorEnv, "advance", counted)
    assert_same_evaluations(task, "neat", generations=3, width=9, tail=tail)
    assert cut["mid-queue"] >= 3


def test_network_rows_compute_each_rows_network_bitwise_and_follow_assign(kernels):
    from ggp_agents.network import NetworkRows

    rng = np.random.default_rng(3)
    *_, networks = evolved_populations("neat", 6, 3, generations=10, pop_size=30)
    batch = stack(networks)
    index = rng.integers(len(networks), size=11)
    rows = NetworkRows(batch, index)
    for _ in range(4):
        X = rng.normal(size=(11, 6)) * 3
        out = rows.activate_columns(X.T.copy())
        for j, p in enumerate(index.tolist()):
            assert out[:, j].tobytes() == networks[p].activate(X[j]).tobytes()
        changed = rng.choice(11, size=4, replace=False)
        index[changed] = rng.integers(len(networks), size=4)
        rows.assign(changed, index[changed])
    assert rows.index.tolist() == index.tolist()


def test_plain_time_limit_reads_gym_makes_wrappers_and_refuses_others():
    import gymnasium as gym

    from ggp_agents.envs import plain_time_limit

    assert plain_time_limit(gym.make("CartPole-v1")) == (True, 500)
    assert plain_time_limit(gym.make("CartPole-v1", max_episode_steps=None).unwrapped) == (True, None)
    assert plain_time_limit(gym.wrappers.RecordEpisodeStatistics(gym.make("CartPole-v1"))) == (False, None)


def test_argmaxes_are_numpys_argmax_with_ties_and_nans(kernels):
    from ggp_agents.evaluation.rollout import argmax0, argmax_list

    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 5, 9, 12):
        out = rng.integers(0, 3, size=(n, 500)).astype(np.float64)  # many ties
        out[rng.random(out.shape) < 0.02] = np.nan
        np.testing.assert_array_equal(argmax0(out), out.argmax(axis=0))
        assert [argmax_list(column) for column in out.T.tolist()] == out.argmax(axis=0).tolist()
        clean = np.nan_to_num(out)
        np.testing.assert_array_equal(argmax0(clean), clean.argmax(axis=0))
        assert [argmax_list(column) for column in clean.T.tolist()] == clean.argmax(axis=0).tolist()


def test_activate_columns_is_activate_feature_major(kernels):
    rng = np.random.default_rng(2)
    *_, networks = evolved_populations("neat", 5, 2, generations=10, pop_size=30)
    batch = stack(networks)
    X = rng.normal(size=(len(networks), 3, 5))
    V = X.reshape(-1, 5).T.astype(np.float32)  # as the batched backend passes a vector env's observations
    expected = batch.activate(V.T.reshape(X.shape).astype(np.float64))
    assert batch.activate_columns(V, 3).T.reshape(expected.shape).tobytes() == expected.tobytes()
    one = batch.select([4])  # a single row: the one-value path of each layer
    assert one.activate_columns(V[:, 12:13], 1)[:, 0].tobytes() == networks[4].activate(V[:, 12]).tobytes()
    with pytest.raises(ValueError, match=r"inputs of shape \(5, 90\)"):
        batch.activate_columns(V[:, :10], 3)


def test_numpy_adds_in_order_along_an_axis_that_is_not_the_fast_one():
    # NetworkBatch sums a layer with one np.add.reduce over the first axis: that must be
    # ((t0 + t1) + t2) + ... exactly (numpy sums pairwise only along the fast axis).
    rng = np.random.default_rng(5)
    for _ in range(300):
        n, size, R = int(rng.integers(2, 40)), int(rng.integers(1, 4)), int(rng.choice([1, 2, 3, 7, 450]))
        if size * R == 1:
            continue
        terms = rng.normal(size=(n, size, R)) * 10.0 ** rng.integers(-8, 8, size=(n, size, R))
        total = terms[0].copy()
        for t in terms[1:]:
            total += t
        assert np.add.reduce(terms, axis=0).tobytes() == total.tobytes()


def test_fitness_key_on_a_vector_env_gives_the_serial_fitnesses():
    assert_same_evaluations(EnvTask("ggp/Snake-v0", {"grid_size": 8}, fitness_key="score"), "neat")


@pytest.mark.parametrize("env_id", ["ggp/FlappyBird-v0", "CartPole-v1"])
def test_a_missing_fitness_key_is_the_serial_backends_error(env_id):
    task = EnvTask(env_id, fitness_key="nope")
    networks = next(evolved_populations("neat", *_sizes(task), generations=1, pop_size=20))
    errors = []
    for backend in (SerialBackend(task), BatchedBackend(task)):
        with pytest.raises(FitnessKeyError) as info:
            backend.evaluate(networks, [1, 2])
        errors.append(str(info.value))
        backend.close()
    assert errors[0] == errors[1]
    assert "fitness_key='nope'" in errors[1]


def _sizes(task: EnvTask) -> tuple[int, int]:
    env, adapter = task.make()
    env.close()
    return adapter.n_inputs, adapter.n_outputs


def test_empty_generations_and_empty_seed_lists_are_the_serial_results():
    task = EnvTask("ggp/FlappyBird-v0")
    networks = next(evolved_populations("neat", *_sizes(task), generations=1, pop_size=20))
    with BatchedBackend(task) as backend:
        assert backend.evaluate([], [1, 2]).fitnesses.shape == (0,)
        result = backend.evaluate(networks, [])
        assert np.isnan(result.fitnesses).all() and result.fitnesses.shape == (20,) and result.steps == 0


def test_networks_of_the_wrong_size_are_a_clear_error():
    task = EnvTask("ggp/FlappyBird-v0")
    net = Network(3, 2, (np.zeros((3, 2)),), (np.zeros(2),))
    with BatchedBackend(task) as backend, pytest.raises(Exception, match="3 inputs and 2 outputs; ggp/FlappyBird-v0 needs 8 and 2"):
        backend.evaluate([net], [1])


def test_only_exact_vector_forms_are_used():
    from ggp_envs.vector import FlappyBirdVectorEnv

    assert exact_vector_class("ggp/FlappyBird-v0") is FlappyBirdVectorEnv
    # CartPoleVectorEnv seeds all sub-envs from one seed, so it cannot replay gym.make's episodes
    assert exact_vector_class("CartPole-v1") is None
    assert exact_vector_class("ggp/Platformer-v0") is None


def test_make_backend_builds_the_batched_backend():
    backend = make_backend("batched", EnvTask("CartPole-v1"))
    assert isinstance(backend, BatchedBackend) and backend.name == "batched" and backend.tail == 0
    backend.close()
    backend = make_backend("batched", EnvTask("ggp/Snake-v0"))
    assert backend.tail == TAIL
    backend.close()
    with pytest.raises(ValueError, match="invalid tail=-1"):
        BatchedBackend(EnvTask("CartPole-v1"), tail=-1)


# --------------------------------------------------------------- training runs
def _run(tmp_path, name: str):
    out = tmp_path / name
    train("ggp/FlappyBird-v0", "neat", pop_size=20, generations=3, episodes=2, heldout_episodes=2, out=out, backend=name)
    rows = [json.loads(line) for line in (out / "log.jsonl").read_text(encoding="utf-8").splitlines()]
    champion = json.loads((out / "champion.json").read_text(encoding="utf-8"))
    return json.dumps([{k: v for k, v in row.items() if k not in TIMING} for row in rows]), champion


def test_training_on_the_batched_backend_writes_the_serial_log_and_champion(tmp_path):
    serial_log, serial_champion = _run(tmp_path, "serial")
    batched_log, batched_champion = _run(tmp_path, "batched")
    assert len(json.loads(batched_log)) == 3
    assert batched_log == serial_log
    assert batched_champion.pop("run_id") != serial_champion.pop("run_id")  # two runs, two ids; the rest is the same
    assert batched_champion == serial_champion


def test_auto_backend_is_batched_in_one_process_with_one_spare_cpu():
    from ggp_agents.evaluation import EnvTask

    # (the tests see one spare CPU, conftest.py; the process pool on more: test_backends.py)
    assert training.TrainConfig().backend == "auto"
    flappy, cartpole = make_backend("auto", EnvTask("ggp/FlappyBird-v0")), make_backend("auto", EnvTask("CartPole-v1"))
    assert isinstance(flappy, BatchedBackend) and isinstance(cartpole, BatchedBackend) and cartpole.tail == 0
    flappy.close()
    cartpole.close()


@pytest.mark.parametrize("env_id", ["ggp/FlappyBird-v0", "ggp/Snake-v0"])
def test_one_candidate_on_a_few_seeds_goes_straight_to_the_tail_and_gives_the_serial_fitness(env_id):
    # what the trainer's validation episodes ask: fewer episodes than the tail, from the first step
    *_, networks = evolved_populations("neat", 8 if "Flappy" in env_id else 19, 2 if "Flappy" in env_id else 3, generations=4, pop_size=20)
    task = EnvTask(env_id, ENVS[env_id])
    batched, serial = BatchedBackend(task), SerialBackend(task)
    try:
        for net in networks[:3]:
            seeds = [11, 12, 13, 14, 15]
            got, expected = batched.evaluate([net], seeds), serial.evaluate([net], seeds)
            assert got.fitnesses.tobytes() == expected.fitnesses.tobytes() and got.steps == expected.steps
        # and a full generation after it, on the kept vector env of the generation's size
        seeds = [1, 2]
        assert batched.evaluate(networks, seeds).fitnesses.tobytes() == serial.evaluate(networks, seeds).fitnesses.tobytes()
    finally:
        batched.close()
        serial.close()
