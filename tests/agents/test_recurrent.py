"""Recurrent networks: the update rule, the state's reset at each episode start, every evaluator bit-equal, memory learned."""

import json

import numpy as np
import pytest

from ggp_agents import load_champion, train
from ggp_agents.champion import save_champion
from ggp_agents.evaluation import EnvTask, SerialBackend, run_episode
from ggp_agents.evaluation.backends import make_backend
from ggp_agents.evaluation.rollout import activate_rows
from ggp_agents.neat import NEAT, NEATConfig
from ggp_agents.neat.genome import Genome, compile_genome, split_recurrent
from ggp_agents.network import Network, stack
from ggp_agents.reports.drawing import compiled_graph, genome_graph, to_dot
from ggp_agents.training import generation_seeds

# inputs 0, 1; output 2; hidden 3 with a self-loop, and an edge from the output back into 3
LOOPED = Genome(
    {2: 0.1, 3: -0.2},
    {0: (0, 3, 0.5, True), 1: (3, 2, 1.5, True), 2: (3, 3, 0.7, True), 3: (2, 3, -0.4, True), 4: (1, 2, 0.3, True)},
)


def by_hand(inputs):
    """The module docstring's rule, step by step: h(t) = tanh(-0.2 + 0.5 x0 + 0.7 h(t-1) - 0.4 o(t-1)), o(t) = 0.1 + 0.3 x1 + 1.5 h(t)."""
    h = o = 0.0
    outs = []
    for x0, x1 in inputs:
        h = float(np.tanh(np.array(-0.2 + x0 * 0.5 + h * 0.7 + o * -0.4)))
        o = 0.1 + x1 * 0.3 + h * 1.5
        outs.append(o)
    return outs


def recurrent_population(n_inputs, n_outputs, generations=4, pop_size=24, seed=5):
    neat = NEAT(NEATConfig(pop_size=pop_size, network="recurrent", add_connection_rate=0.7, add_node_rate=0.2), n_inputs, n_outputs, seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(generations):
        neat.ask()
        neat.tell(rng.random(pop_size).tolist())
    return [neat.network(g) for g in neat.ask()]


def test_self_loops_and_edges_back_from_outputs_read_the_previous_step():
    forward, recurrent = split_recurrent(LOOPED, 2, 1)
    assert sorted(forward) == [(0, 3, 0.5), (1, 2, 0.3), (3, 2, 1.5)] and sorted(recurrent) == [(2, 3, -0.4), (3, 3, 0.7)]
    net = compile_genome(LOOPED, 2, 1, "tanh", "identity")
    assert net.is_recurrent and net.node_keys == (3, 2)
    inputs = [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, -1.0), (-1.0, 0.25)]
    expected = by_hand(inputs)
    state = net.initial_state()
    assert [float(net.activate(np.array(x), state)[0]) for x in inputs] == expected
    # activate without a state is an episode's first step; a fresh state starts over
    assert float(net.activate(np.array(inputs[0]))[0]) == expected[0]
    batch_state = np.zeros((1, net.n_nodes))
    assert [float(net.activate_batch(np.array([x]), batch_state)[0, 0]) for x in inputs] == expected


def test_a_cycle_is_broken_at_its_newest_connection():
    # 3 -> 4 is older than 4 -> 3: the older one is feed-forward, the one closing the cycle recurrent
    g = Genome({2: 0.0, 3: 0.0, 4: 0.0}, {0: (0, 3, 1.0, True), 5: (3, 4, 1.0, True), 6: (4, 2, 1.0, True), 9: (4, 3, 0.5, True)})
    forward, recurrent = split_recurrent(g, 2, 1)
    assert recurrent == [(4, 3, 0.5)] and (3, 4, 1.0) in forward
    assert not compile_genome(Genome({2: 0.0}, {0: (0, 2, 1.0, True)}), 2, 1, "tanh", "tanh").is_recurrent
    assert compile_genome(g, 2, 1, "tanh", "tanh").is_recurrent  # a cycle among hidden nodes only


def test_a_network_is_recurrent_exactly_when_its_genome_has_a_recurrent_connection():
    neat = NEAT(NEATConfig(pop_size=40, network="recurrent", add_connection_rate=0.7, add_node_rate=0.3), 3, 2, seed=11)
    rng = np.random.default_rng(11)
    kinds = set()
    for _ in range(6):
        for g in neat.ask():
            recurrent = bool(split_recurrent(g, 3, 2)[1])
            assert neat.network(g).is_recurrent == recurrent
            kinds.add(recurrent)
        neat.tell(rng.random(40).tolist())
    assert kinds == {True, False}  # both kinds were checked


def test_the_state_resets_at_each_episode_start(tmp_path):
    env_task = EnvTask("ggp/FlappyBird-v0")
    env, adapter = env_task.make()
    net = next(n for n in recurrent_population(adapter.n_inputs, adapter.n_outputs) if n.is_recurrent)
    first = run_episode(env, adapter, net, 3)
    run_episode(env, adapter, net, 4)
    assert run_episode(env, adapter, net, 3) == first  # nothing carried over from the episodes before
    path = tmp_path / "champion.json"
    save_champion(path, algorithm="neat", env_id="ggp/FlappyBird-v0", env_kwargs={}, adapter=adapter, network=net, genome=None,
                  fitness=0.0, heldout={}, seed=0, generation=0)
    champion = load_champion(path)
    assert champion.data["format_version"] >= 2 and "recurrent" in champion.data["network"]
    assert [np.array_equal(a, b) for a, b in zip(champion.network.recurrent, net.recurrent)] == [True] * len(net.recurrent)
    assert champion.evaluate(episodes=1, seed=3, fitness_key=None) == [first[0]]
    env.close()


def test_stacked_recurrent_networks_give_each_networks_own_outputs_and_states(kernels):
    nets = recurrent_population(4, 3)
    assert 0 < sum(n.is_recurrent for n in nets) < len(nets) or all(n.is_recurrent for n in nets)
    batch, rng, B = stack(nets), np.random.default_rng(1), 2
    S = batch.initial_state(len(nets) * B)
    states = [[n.initial_state() or [] for _ in range(B)] for n in nets]
    plain = [n.initial_state() or [0.0] * n.n_nodes for n in nets]
    for _ in range(12):
        X = rng.normal(size=(len(nets), B, 4))
        Y = batch.activate(X, S)
        rows = activate_rows(nets, [x.tolist() for x in X[:, 0]], plain)
        for p, n in enumerate(nets):
            for b in range(B):
                assert np.array_equal(n.activate(X[p, b], states[p][b] if n.is_recurrent else None), Y[p, b])
            assert np.array_equal(rows[p], Y[p, 0])
            if n.is_recurrent:
                assert batch.row_state(S[:, p * B], p) == states[p][0] == plain[p]


@pytest.mark.parametrize("env_id", ["ggp/FlappyBird-v0", "CartPole-v1", "Pendulum-v1"])
@pytest.mark.parametrize("backend", ["batched", "process", "ray"])
def test_every_backend_gives_the_serial_fitnesses_for_recurrent_networks(env_id, backend):
    task = EnvTask(env_id)
    serial = SerialBackend(task)
    nets = recurrent_population(serial.adapter.n_inputs, serial.adapter.n_outputs)
    assert any(n.is_recurrent for n in nets)
    assert_matches_serial(serial, make_backend(backend, task, workers=None if backend == "batched" else 2), nets)


def assert_matches_serial(serial, other, nets) -> None:
    """``other`` gives ``serial``'s fitnesses (bit for bit) and steps on one generation's seeds; closes both."""
    try:
        seeds = generation_seeds(3, 1, 2)
        a, b = serial.evaluate(nets, seeds), other.evaluate(nets, seeds)
        assert a.fitnesses.tobytes() == b.fitnesses.tobytes() and a.steps == b.steps
    finally:
        other.close()
        serial.close()


SLOT_ENVS = {"ggp/FlappyBird-v0": {}, "ggp/Snake-v0": {"grid_size": 8}, "CartPole-v1": {},
             "ggp/Platformer-v0": {"max_episode_steps": 150}}


@pytest.mark.parametrize("env_id", list(SLOT_ENVS))
def test_a_slots_recurrent_state_starts_over_with_each_queued_episode(env_id):
    # 5 slots for 48 episodes (of a vector env, or single envs for an env without a vector
    # form): each slot's state must be reset when its next episode starts (a state carried
    # over from the slot's previous episode changes the fitnesses).
    task = EnvTask(env_id, SLOT_ENVS[env_id])
    serial = SerialBackend(task)
    nets = recurrent_population(serial.adapter.n_inputs, serial.adapter.n_outputs)
    assert sum(n.is_recurrent for n in nets) >= len(nets) // 2
    other = make_backend("batched", task)
    other.width, other.tail, other.slots = 5, 0, 5
    assert_matches_serial(serial, other, nets)


def test_recurrent_runs_train_resume_and_write_champions_every_tool_reads(tmp_path):
    cfg = {"network": "recurrent", "pop_size": 20, "add_connection_rate": 0.6}
    result = train("ggp/pong_v0", "neat", config=cfg, generations=3, episodes=1, heldout_episodes=2, out=tmp_path / "pong")
    champion = load_champion(tmp_path / "pong")
    assert champion.data["format_version"] >= 2  # 2 added recurrent networks
    assert champion.evaluate(episodes=2, seed=7) == champion.evaluate(episodes=2, seed=7)
    assert result.generations == 3
    graph = genome_graph(Genome.from_data(champion.data["genome"]), champion.network.n_inputs, champion.network.n_outputs)
    compiled = compiled_graph(champion.network)
    assert {e.recurrent for e in compiled.edges} == ({True, False} if champion.network.is_recurrent else {False})
    assert sum(e.recurrent for e in graph.edges) == sum(e.recurrent for e in compiled.edges)
    if champion.network.is_recurrent:
        assert "style=dashed" in to_dot(graph)


def test_a_feed_forward_champion_of_format_1_loads_and_plays_identically(tmp_path):
    env, adapter = EnvTask("CartPole-v1").make()
    net = Network(4, 2, (np.array([[0.5, -0.5], [1.0, 0.2], [-0.3, 0.8], [0.1, 0.1]]),), (np.array([0.0, 0.1]),))
    path = tmp_path / "old.json"
    save_champion(path, algorithm="neat", env_id="CartPole-v1", env_kwargs={}, adapter=adapter, network=net, genome=None,
                  fitness=0.0, heldout={}, seed=0, generation=0)
    data = json.loads(path.read_text())
    assert "recurrent" not in data["network"]  # a feed-forward network is written as version 1 wrote it
    data["format_version"] = 1
    path.write_text(json.dumps(data))
    old = load_champion(path)
    assert not old.network.is_recurrent
    assert old.evaluate(episodes=3, seed=2, fitness_key=None) == [run_episode(env, adapter, net, s)[0] for s in (2, 3, 4)]
    env.close()


# ------------------------------------------------------------------------------ memory
BITS = np.random.default_rng(0).integers(0, 2, size=(6, 24)).astype(float)


def delayed_bit_fitness(networks):
    """Each network sees a bit (and a constant 1) per step and should output the bit of the step before."""
    batch = stack(networks)
    state = batch.initial_state(len(networks) * len(BITS))
    score, right = np.zeros(len(networks)), np.ones(len(networks), dtype=bool)
    for t in range(BITS.shape[1]):
        x = np.stack([BITS[:, t], np.ones(len(BITS))], axis=1)
        y = batch.activate(np.broadcast_to(x, (len(networks), *x.shape)), state)[:, :, 0]
        if t:
            target = BITS[:, t - 1]
            score += 1.0 - ((y - target) ** 2).mean(axis=1)
            right &= np.all((y > 0.5) == (target > 0.5), axis=1)
    return (score / (BITS.shape[1] - 1)).tolist(), right.tolist()


def generations_to_learn(network: str, budget: int) -> int | None:
    neat = NEAT(NEATConfig(network=network), 2, 1, seed=2)
    for g in range(budget):
        fitnesses, right = delayed_bit_fitness([neat.network(c) for c in neat.ask()])
        if any(right):
            return g
        neat.tell(fitnesses)
    return None


def test_recurrent_neat_learns_to_recall_the_last_bit_and_feed_forward_neat_cannot():
    assert generations_to_learn("recurrent", 60) is not None
    assert generations_to_learn("feedforward", 60) is None  # its output sees only the current bit


def test_cne_elman_layers_read_their_previous_values_and_learn_the_task_a_plain_layer_cannot():
    from ggp_agents.cne import CNE, CNEConfig

    cne = CNE(CNEConfig(recurrent=True, hidden_sizes=(3, 2)), 2, 1, seed=0)
    chromosome = cne.ask()[0]
    net = cne.network(chromosome)
    assert net.is_recurrent and cne.n_params == 3 * (2 + 3 + 1) + 2 * (3 + 2 + 1) + 1 * (2 + 1)
    state = net.initial_state()
    net.activate(np.array([0.3, -0.7]), state)
    previous = list(state[:3])
    net.activate(np.array([1.0, 0.5]), state)
    block = chromosome[cne.node_slices()[0][1]]  # node h0.0: 2 input weights, 3 context weights, bias
    pre = block[-1] + 0.0 + 1.0 * block[0] + 0.5 * block[1]
    for j in range(3):
        pre += previous[j] * block[2 + j]
    assert state[0] == float(np.tanh(np.array([pre]))[0])

    def learns(recurrent: bool) -> bool:
        cne = CNE(CNEConfig(recurrent=recurrent, hidden_sizes=(4,), pop_size=100), 2, 1, seed=1)
        for _ in range(40):
            fitnesses, right = delayed_bit_fitness([cne.network(c) for c in cne.ask()])
            if any(right):
                return True
            cne.tell(fitnesses)
        return False

    assert learns(True) and not learns(False)
