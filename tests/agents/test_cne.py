"""CNE's own operators, selection, elitism, layout and XOR; the shared ask/tell contract is in
test_strategy_contract.py."""

import numpy as np
import pytest

from ggp_agents.cne import CNE, CNEConfig
from ggp_agents.network import stack
from ggp_agents.problems.xor import XOR_INPUTS, solve_xor, xor_fitness, xor_solved


def make(seed=0, n_inputs=2, n_outputs=1, **kwargs):
    return CNE(CNEConfig(**kwargs), n_inputs, n_outputs, seed=seed)


# ------------------------------------------------------------------ operators
def test_unbiased_mutation_replaces_only_chosen_positions_with_fresh_values():
    cne = make(mutation_rate=0.2)
    parent = np.full(cne.n_params, 100.0)
    fresh = []
    for _ in range(200):
        child = cne.mutate_unbiased(parent)
        changed = child != 100.0
        assert 1 <= changed.sum() < cne.n_params
        fresh.extend(child[changed])
    assert np.array_equal(parent, np.full(cne.n_params, 100.0))  # the parent is untouched
    fresh = np.asarray(fresh)
    # New values come from the initial distribution (Laplace, mean |x| = 1), not from the parent.
    assert np.max(np.abs(fresh)) < 30.0
    assert abs(np.mean(fresh)) < 0.2
    assert np.mean(np.abs(fresh)) == pytest.approx(1.0, abs=0.15)


def test_biased_mutation_perturbs_around_current_values():
    cne = make(mutation_rate=0.2)
    parent = np.linspace(50.0, 150.0, cne.n_params)
    deltas = []
    for _ in range(200):
        child = cne.mutate_biased(parent)
        changed = child != parent
        assert 1 <= changed.sum() < cne.n_params
        deltas.extend(child[changed] - parent[changed])
    deltas = np.asarray(deltas)
    assert abs(np.mean(deltas)) < 0.2  # centred on the current value
    assert np.mean(np.abs(deltas)) == pytest.approx(1.0, abs=0.15)  # perturb_scale 1


def test_at_least_one_position_mutates_even_at_rate_zero():
    cne = make(mutation_rate=0.0)
    parent = np.zeros(cne.n_params)
    assert np.count_nonzero(cne.mutate_unbiased(parent)) == 1
    assert np.count_nonzero(cne.mutate_biased(parent)) == 1


def test_weight_crossover_takes_each_position_from_one_parent():
    cne = make()
    a = np.arange(cne.n_params, dtype=float)
    b = -np.arange(cne.n_params, dtype=float) - 1.0
    from_a = np.zeros(cne.n_params)
    for _ in range(100):
        child = cne.crossover_weights(a, b)
        assert np.all((child == a) | (child == b))
        from_a += child == a
    # Positions are chosen independently: every position comes from each parent sometimes,
    # and most children mix both parents within a single node.
    assert np.all(from_a > 20) and np.all(from_a < 80)
    node = cne.node_slices()[0][1]
    mixed = sum(len(set(np.sign(cne.crossover_weights(a, b)[node]))) == 2 for _ in range(50))
    assert mixed > 25


def test_node_crossover_keeps_each_nodes_weights_and_bias_together():
    cne = make(hidden_sizes=(3, 2), n_outputs=2)
    a = np.arange(cne.n_params, dtype=float)
    b = -np.arange(cne.n_params, dtype=float) - 1.0
    slices = cne.node_slices()
    assert [key for key, _ in slices] == [("h0", 0), ("h0", 1), ("h0", 2), ("h1", 0), ("h1", 1), ("out", 0), ("out", 1)]
    seen_a = np.zeros(len(slices))
    for _ in range(100):
        child = cne.crossover_nodes(a, b)
        for k, (_, s) in enumerate(slices):
            whole_a, whole_b = np.array_equal(child[s], a[s]), np.array_equal(child[s], b[s])
            assert whole_a or whole_b
            seen_a[k] += whole_a
    assert np.all(seen_a > 20) and np.all(seen_a < 80)


def test_node_slices_cover_the_chromosome_exactly_once():
    cne = make(hidden_sizes=(3, 4), n_inputs=5, n_outputs=2)
    covered = np.zeros(cne.n_params, dtype=int)
    for _, s in cne.node_slices():
        covered[s] += 1
    assert np.all(covered == 1)


# ---------------------------------------------------------------- selection
def test_selection_favours_fitter_parents():
    cne = make(seed=3)
    fitnesses = np.arange(50, dtype=float)
    picks = np.array([cne.select(fitnesses) for _ in range(5000)])
    # Tournament of 3 from 50: the top half wins 1 - 0.5**3 = 87.5 % of the time.
    assert np.mean(picks >= 25) > 0.8
    assert np.sum(picks == 49) > 5 * max(1, np.sum(picks == 0))
    assert np.mean(picks) > 30


def test_tournament_of_one_is_uniform_selection():
    cne = make(seed=3, tournament_size=1)
    picks = np.array([cne.select(np.arange(50, dtype=float)) for _ in range(5000)])
    assert np.mean(picks >= 25) == pytest.approx(0.5, abs=0.05)


def test_nan_fitness_ranks_below_every_number_for_elitism():
    cne = make(pop_size=4)
    numeric = cne.ask()[1].copy()
    cne.tell([float("nan"), -1e9, float("nan"), float("nan")])
    assert np.array_equal(cne.ask()[0], numeric)  # the elite is the one real number


# ----------------------------------------------------------------- elitism
def test_elitism_keeps_the_champion_unchanged():
    cne = make(seed=1, elitism=2)
    for _ in range(10):
        population = cne.ask()
        fitnesses = [xor_fitness(cne.network(c)) for c in population]
        order = np.argsort(fitnesses)[::-1]
        champion, runner_up = population[order[0]].copy(), population[order[1]].copy()
        cne.tell(fitnesses)
        nxt = cne.ask()
        assert np.array_equal(nxt[0], champion) and np.array_equal(nxt[1], runner_up)
        assert nxt[0] is not population[order[0]]  # a copy: changing the old list cannot reach it
    assert cne.best_fitness == pytest.approx(xor_fitness(cne.network(cne.ask()[0])))


# ------------------------------------------------------------------ network
def test_network_compile_matches_a_hand_computation():
    # 2 inputs -> 2 tanh hidden -> 1 identity output, chromosome laid out node by node:
    # h0_0: w(x0), w(x1), bias | h0_1: ... | out_0: w(h0_0), w(h0_1), bias
    cne = make(hidden_sizes=(2,), hidden_activation="tanh", output_activation="identity")
    c = np.array([0.5, -1.0, 0.25, 2.0, 1.0, -0.5, 1.5, -2.0, 0.1])
    x = np.array([0.3, -0.7])
    h0 = np.tanh(0.5 * x[0] - 1.0 * x[1] + 0.25)
    h1 = np.tanh(2.0 * x[0] + 1.0 * x[1] - 0.5)
    expected = 1.5 * h0 - 2.0 * h1 + 0.1
    net = cne.network(c)
    assert net.activate(x)[0] == pytest.approx(expected, abs=1e-12)
    assert net.node_keys == (("h0", 0), ("h0", 1), ("out", 0))
    # layered: the output layer reads only the hidden layer, not the inputs
    assert np.all(net.weights[1][:2] == 0.0)
    assert np.array_equal(c, [0.5, -1.0, 0.25, 2.0, 1.0, -0.5, 1.5, -2.0, 0.1])  # compiling is pure


@pytest.mark.parametrize("hidden_sizes", [(), (8,), (3, 5)])
def test_chromosome_length_equals_network_parameter_count(hidden_sizes):
    cne = make(hidden_sizes=hidden_sizes, n_inputs=4, n_outputs=3)
    net = cne.network(cne.ask()[0])
    sizes = [4, *hidden_sizes, 3]
    assert cne.n_params == sum((a + 1) * b for a, b in zip(sizes, sizes[1:]))
    assert cne.n_params == net.n_connections + sum(b.size for b in net.biases)
    assert len(net.weights) == len(hidden_sizes) + 1


def test_batched_forward_pass_equals_one_at_a_time():
    cne = make(seed=2, hidden_sizes=(5, 3), n_inputs=4, n_outputs=2, pop_size=12)
    networks = [cne.network(c) for c in cne.ask()]
    X = np.random.default_rng(0).normal(size=(len(networks), 6, 4))
    out = stack(networks).activate(X)
    for p, net in enumerate(networks):
        expected = np.stack([net.activate(x) for x in X[p]])
        np.testing.assert_allclose(out[p], expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["sigmoid", "relu", "identity"])
def test_activations_are_passed_to_the_network(name):
    net = make(hidden_activation=name, output_activation="tanh").network(np.zeros(make().n_params))
    assert (net.hidden_activation, net.output_activation) == (name, "tanh")


# ------------------------------------------------------------------ metrics
def test_tell_metrics_are_the_base_ones_with_no_species():
    cne = make()
    for _ in range(3):
        assert cne.tell([xor_fitness(cne.network(c)) for c in cne.ask()]) == {"species": None, "species_sizes": None}


# ---------------------------------------------------------------------- XOR
def test_cne_solves_xor_in_at_least_19_of_20_seeds():
    results = [solve_xor(make(seed=seed), 150) for seed in range(20)]
    assert sum(solved for solved, _, _ in results) >= 19
    winner = make(seed=0)
    solved, _, _ = solve_xor(winner, 150)
    assert solved and xor_solved(winner.network(winner.best))
    outputs = winner.network(winner.best).activate_batch(XOR_INPUTS)[:, 0]
    assert np.array_equal(outputs > 0.5, [False, True, True, False])


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"pop_size": 1}, r"CNEConfig.pop_size=1.*\[2, 100,000\]"),
        ({"mutation_prob": 1.5}, r"CNEConfig.mutation_prob=1.5.*\[0.0, 1.0\]"),
        ({"biased_mutation_prob": -0.1}, r"CNEConfig.biased_mutation_prob"),
        ({"init_scale": 0.0}, r"CNEConfig.init_scale=0.0.*\(0.0, inf\]"),
        ({"hidden_activation": "swish"}, r"CNEConfig.hidden_activation='swish'.*'tanh'"),
        ({"init_distribution": "uniform"}, r"CNEConfig.init_distribution='uniform'.*'laplace', 'normal'"),
        ({"hidden_sizes": (0,)}, r"CNEConfig.hidden_sizes"),
        ({"elitism": 50}, r"CNEConfig.elitism=50.*\[0, pop_size - 1 = 49\]"),
        ({"tournament_size": 51}, r"CNEConfig.tournament_size=51.*\[1, pop_size = 50\]"),
    ],
)
def test_config_field_out_of_range_is_a_clear_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CNEConfig(**kwargs)


def test_wrong_chromosome_length_is_a_clear_error():
    cne = make()
    with pytest.raises(ValueError, match=f"vector of {cne.n_params} floats"):
        cne.network(np.zeros(cne.n_params + 1))
    with pytest.raises(ValueError, match=f"vector of {cne.n_params} floats"):
        cne.load_state_dict({**cne.state_dict(), "best": [0.0] * 3, "best_fitness": 1.0})
