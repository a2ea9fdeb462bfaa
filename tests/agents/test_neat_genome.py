"""NEAT genomes: crossover alignment, distance, historical markings, acyclicity, compiling."""

import numpy as np
import pytest

from ggp_agents.neat import NEAT, NEATConfig
from ggp_agents.neat.genome import (
    Genome,
    add_connection,
    add_node,
    compile_genome,
    crossover,
    distance,
    initial_genome,
    mutate,
    mutate_values,
)
from ggp_agents.neat.innovation import InnovationTracker
from ggp_agents.network import Network, stack
from ggp_agents.problems.xor import xor_fitness

# The paper's figure 4, renumbered: inputs 1, 2, 3 -> 0, 1, 2; output 4 -> 3; hidden 5, 6 -> 4, 5.
# Weights tell the parents apart: parent A's gene k weighs k + 0.1, parent B's k + 0.2.
A_GENES = {1: (0, 3, True), 2: (1, 3, True), 3: (2, 3, False), 4: (1, 4, True), 5: (4, 3, True), 8: (0, 4, True)}
B_GENES = {
    1: (0, 3, True), 2: (1, 3, True), 3: (2, 3, False), 4: (1, 4, True), 5: (4, 3, False),
    6: (4, 5, True), 7: (5, 3, True), 9: (2, 4, True), 10: (0, 5, True),
}


def paper_parents():
    a = Genome({3: 0.5, 4: -0.5}, {k: (i, o, k + 0.1, e) for k, (i, o, e) in A_GENES.items()})
    b = Genome({3: 0.0, 4: -0.5, 5: 1.0}, {k: (i, o, k + 0.2, e) for k, (i, o, e) in B_GENES.items()})
    return a, b


def is_acyclic(genome: Genome) -> bool:
    """Kahn's algorithm over every connection gene, enabled or not."""
    succ, indeg = {}, {}
    nodes = {n for c in genome.conns.values() for n in c[:2]}
    for i, o, _, _ in genome.conns.values():
        succ.setdefault(i, []).append(o)
        indeg[o] = indeg.get(o, 0) + 1
    ready = [n for n in nodes if indeg.get(n, 0) == 0]
    seen = 0
    while ready:
        n = ready.pop()
        seen += 1
        for m in succ.get(n, ()):
            indeg[m] -= 1
            if indeg[m] == 0:
                ready.append(m)
    return seen == len(nodes)


# ------------------------------------------------------------------------------ crossover
@pytest.mark.parametrize(
    "fa, fb, expected",
    [
        (2.0, 1.0, set(A_GENES)),  # disjoint and excess genes of the fitter parent A only
        (1.0, 2.0, set(B_GENES)),  # ... of the fitter parent B only
        (1.0, 1.0, set(A_GENES) | set(B_GENES)),  # equal fitness: of both
    ],
)
def test_crossover_aligns_matching_disjoint_and_excess_genes(fa, fb, expected):
    a, b = paper_parents()
    rng = np.random.default_rng(0)
    from_a = 0
    for _ in range(200):
        child = crossover(a, fa, b, fb, NEATConfig(), rng)
        assert set(child.conns) == expected
        for k, (i, o, w, _) in child.conns.items():
            # every gene keeps its connection and takes its weight from a parent that has it
            assert (i, o) == (A_GENES.get(k) or B_GENES[k])[:2]
            assert w in {g.conns[k][2] for g in (a, b) if k in g.conns}
        from_a += sum(child.conns[k][2] == a.conns[k][2] for k in range(1, 6))
        assert set(child.nodes) == {3} | {n for c in child.conns.values() for n in c[:2] if n >= 4}
    # matching genes 1..5 come from a random parent each
    assert 0.45 < from_a / (200 * 5) < 0.55


def test_disabled_gene_stays_disabled_at_the_paper_rate():
    a, b = paper_parents()
    rng = np.random.default_rng(1)
    n = 4000
    disabled = {1: 0, 3: 0, 5: 0}
    for _ in range(n):
        child = crossover(a, 2.0, b, 1.0, NEATConfig(), rng)
        for k in disabled:
            disabled[k] += not child.conns[k][3]
    assert disabled[1] == 0  # enabled in both parents: always enabled
    assert abs(disabled[3] / n - 0.75) < 0.025  # disabled in both
    assert abs(disabled[5] / n - 0.75) < 0.025  # disabled in one parent


def test_crossover_with_equal_fitness_never_duplicates_or_closes_a_cycle():
    a = Genome({2: 0.0, 3: 0.0, 4: 0.0}, {0: (0, 2, 1.0, True), 5: (0, 3, 1.0, True), 6: (3, 4, 1.0, True), 7: (4, 2, 1.0, True)})
    b = Genome({2: 0.0, 3: 0.0, 4: 0.0}, {0: (0, 2, 1.0, True), 8: (0, 4, 1.0, True), 9: (4, 3, 1.0, True), 10: (3, 2, 1.0, True)})
    child = crossover(a, 1.0, b, 1.0, NEATConfig(), np.random.default_rng(0))
    assert is_acyclic(child)
    assert 9 not in child.conns  # 4 -> 3 would close 3 -> 4 -> 3
    pairs = [c[:2] for c in child.conns.values()]
    assert len(pairs) == len(set(pairs))


# ------------------------------------------------------------------------------ distance
def test_distance_matches_a_hand_computation():
    a, b = paper_parents()
    # matching 1..5 (weights differ by 0.1), disjoint 8 | 6, 7, excess 9, 10; both < 20 genes: N = 1
    cfg = NEATConfig(distance_includes_bias=False)
    assert distance(a, b, cfg) == pytest.approx(1 * 2 + 2 * 3 + 0.4 * 0.1)
    assert distance(b, a, cfg) == pytest.approx(distance(a, b, cfg))
    # biases of shared nodes 3 (|0.5 - 0|) and 4 (0) join W: (5 * 0.1 + 0.5 + 0) / 7
    assert distance(a, b, NEATConfig()) == pytest.approx(8 + 0.4 * 1.0 / 7)
    # normalized by the larger genome (9 genes) once it is not small
    cfg = NEATConfig(c1=1.5, c2=0.5, c3=2.0, normalize_min_genes=5, distance_includes_bias=False)
    assert distance(a, b, cfg) == pytest.approx((1.5 * 2 + 0.5 * 3) / 9 + 2.0 * 0.1)
    assert distance(a, a, NEATConfig()) == 0.0


# ------------------------------------------------------------------------------ historical markings
def test_same_split_and_same_new_connection_in_one_generation_share_numbers():
    cfg = NEATConfig()
    rng = np.random.default_rng(0)
    tracker = InnovationTracker(next_innovation=2, next_node=3)
    # two genomes, 2 inputs -> 1 output; only 0 -> 2 enabled, so both split it
    g1 = Genome({2: 0.1}, {0: (0, 2, 0.5, True), 1: (1, 2, 0.4, False)})
    g2 = Genome({2: -0.3}, {0: (0, 2, -1.5, True), 1: (1, 2, 2.0, False)})
    assert add_node(g1, rng, tracker) and add_node(g2, rng, tracker)
    assert set(g1.nodes) == set(g2.nodes) == {2, 3}
    assert set(g1.conns) == set(g2.conns) == {0, 1, 2, 3}
    assert g1.conns[2][:3] == g2.conns[2][:3] == (0, 3, 1.0) and g1.conns[3][:2] == (3, 2)
    # the only new connection possible now is 1 -> 3: same innovation in both
    assert add_connection(g1, cfg, rng, tracker, 2, 1) and add_connection(g2, cfg, rng, tracker, 2, 1)
    assert set(g1.conns) == set(g2.conns) == {0, 1, 2, 3, 4}
    assert g1.conns[4][:2] == g2.conns[4][:2] == (1, 3)
    # next generation: the same mutations get new numbers
    tracker.new_generation()
    g3 = Genome({2: 0.1}, {0: (0, 2, 0.5, True), 1: (1, 2, 0.4, False)})
    add_node(g3, rng, tracker)
    assert set(g3.nodes) == {2, 4}  # a new node id, not 3
    assert set(g3.conns) - {0, 1} == {5, 6}
    add_connection(g3, cfg, rng, tracker, 2, 1)
    assert set(g3.conns) - {0, 1} == {5, 6, 7}


def test_innovation_numbers_name_one_connection_population_wide():
    neat = NEAT(NEATConfig(pop_size=60, add_node_rate=0.2, add_connection_rate=0.3), 2, 1, seed=4)
    meaning: dict[int, tuple] = {}
    first_seen: dict[int, int] = {}
    for generation in range(25):
        start = neat.innovations.next_innovation
        candidates = neat.ask()
        created_now: dict[tuple, set] = {}
        for g in candidates:
            for k, (i, o, _, _) in g.conns.items():
                assert meaning.setdefault(k, (i, o)) == (i, o)
                first_seen.setdefault(k, generation)
        neat.tell([xor_fitness(neat.network(c)) for c in candidates])
        for g in neat.population:
            for k, (i, o, _, _) in g.conns.items():
                if k >= start:
                    created_now.setdefault((i, o), set()).add(k)
        # a connection created in this generation has one innovation number, whichever genome made it
        assert all(len(ks) == 1 for ks in created_now.values())
    assert neat.innovations.next_innovation > 2 + 10


def test_innovation_reuse_through_the_tracker_only_within_a_generation():
    tracker = InnovationTracker(10, 5)
    assert tracker.connection(1, 2) == tracker.connection(1, 2) == 10
    assert tracker.split(3, 0, 2) == tracker.split(3, 0, 2) == (5, 11, 12)
    tracker.new_generation()
    assert tracker.connection(1, 2) == 13
    assert tracker.split(3, 0, 2) == (6, 14, 15)


# ------------------------------------------------------------------------------ acyclicity
def test_no_cycle_is_ever_created_in_a_feed_forward_genome():
    cfg = NEATConfig(add_node_rate=0.5, add_connection_rate=0.9, enable_rate=0.5, disable_rate=0.3)
    rng = np.random.default_rng(7)
    tracker = InnovationTracker(3 * 2, 3 + 2)
    genomes = [initial_genome(3, 2, cfg, rng) for _ in range(4)]
    for step in range(400):
        g = genomes[step % 4]
        mutate(g, cfg, rng, tracker, 3, 2)
        if step % 50 == 0:
            tracker.new_generation()
        assert is_acyclic(g)
        for i, o, _, _ in g.conns.values():
            assert o >= 3, "a connection into an input"
            assert not (3 <= i < 5), "a connection out of an output"
    # equal-fitness crossovers merge both parents' structure, still acyclic
    for _ in range(50):
        x, y = rng.choice(4, size=2, replace=False)
        assert is_acyclic(crossover(genomes[x], 0.0, genomes[y], 0.0, cfg, rng))
    assert min(g.n_hidden(3, 2) for g in genomes) >= 10  # the test did grow big genomes


# ------------------------------------------------------------------------------ compiling
def hand_genome() -> Genome:
    # inputs 0, 1; output 2; hidden 3 (from both inputs) and 4 (from 3); 5 is dangling (leads nowhere)
    return Genome(
        {2: 0.5, 3: -1.0, 4: 0.25, 5: 2.0},
        {
            0: (0, 2, 0.3, True),
            1: (1, 2, 0.9, False),  # disabled: ignored
            2: (0, 3, 1.5, True),
            3: (1, 3, -2.0, True),
            4: (3, 2, 0.7, True),
            5: (3, 4, -1.2, True),
            6: (4, 2, 0.4, True),
            7: (1, 5, 1.0, True),
        },
    )


def test_compiled_network_equals_a_hand_computed_forward_pass():
    net = compile_genome(hand_genome(), 2, 1, "tanh", "identity")
    assert net.node_keys == (3, 4, 2)  # layer 1: node 3, layer 2: node 4, then the output
    assert len(net.weights) == 3
    for x0, x1 in [(0.0, 0.0), (1.0, -0.5), (-2.0, 3.0), (0.3, 0.7)]:
        h3 = np.tanh(1.5 * x0 - 2.0 * x1 - 1.0)
        h4 = np.tanh(-1.2 * h3 + 0.25)
        y = 0.3 * x0 + 0.7 * h3 + 0.4 * h4 + 0.5
        assert net.activate([x0, x1])[0] == pytest.approx(y, abs=1e-12)
    # the default activation is the paper's steepened sigmoid
    net = compile_genome(Genome({1: 0.2}, {0: (0, 1, -0.8, True)}), 1, 1, "neat_sigmoid", "neat_sigmoid")
    assert net.activate([0.5])[0] == pytest.approx(1 / (1 + np.exp(-4.9 * (-0.4 + 0.2))))


def test_hidden_node_without_inputs_is_a_constant_and_kept():
    g = Genome({1: 0.0, 2: 0.5}, {0: (0, 1, 1.0, False), 1: (0, 2, 1.0, False), 2: (2, 1, 2.0, True)})
    net = compile_genome(g, 1, 1, "tanh", "identity")
    assert net.node_keys == (2, 1)
    assert net.activate([5.0])[0] == pytest.approx(2.0 * np.tanh(0.5))


def compiled(genome: Genome, n_inputs: int, n_outputs: int) -> Network:
    """``compile_genome``'s network, checked to pass ``Network``'s own validation too."""
    net = compile_genome(genome, n_inputs, n_outputs, "tanh", "identity")
    fields = ("n_inputs", "n_outputs", "weights", "biases", "hidden_activation", "output_activation", "node_keys", "recurrent")
    Network(**{f: getattr(net, f) for f in fields})  # raises if an array does not fit
    assert all(a.dtype == np.float64 and a.flags.c_contiguous for a in (*net.weights, *net.biases, *net.recurrent))
    return net


def assert_arrays(actual, expected):
    assert len(actual) == len(expected)
    for a, e in zip(actual, expected):
        e = np.asarray(e, dtype=np.float64)
        assert a.shape == e.shape and a.tobytes() == e.tobytes(), (a, e)  # bytes: -0.0 is not +0.0


def test_compile_ignores_disabled_genes_and_sums_duplicates_in_gene_order():
    # inputs 0, 1; outputs 2, 3. Three genes 0 -> 2, in a dict order unlike their innovation
    # order: 0.0 + 1.0 + 1e16 - 1e16 is 0.0 (the 1.0 is lost), in innovation order it would be 1.0.
    g = Genome(
        {2: 0.5, 3: -0.0},
        {7: (0, 2, 1.0, True), 3: (0, 2, 1e16, True), 5: (0, 2, -1e16, True), 1: (1, 2, 9.0, False), 2: (1, 3, -0.0, True), 4: (0, 3, 2.5, False)},
    )
    net = compiled(g, 2, 2)
    assert net.node_keys == (2, 3) and not net.is_recurrent
    assert_arrays(net.weights, [[[0.0, 0.0], [0.0, 0.0]]])  # a -0.0 weight is added to 0.0: +0.0
    assert_arrays(net.biases, [[0.5, -0.0]])  # biases as they are
    g.conns[4] = (0, 3, 2.5, True)  # enabling a gene brings its weight in
    assert_arrays(compiled(g, 2, 2).weights, [[[0.0, 2.5], [0.0, 0.0]]])


def test_compile_layers_hidden_nodes_by_depth_then_id_whatever_their_order():
    # inputs 0, 1; output 2; hidden nodes 9, 5, 7, 6 added in that odd order; 6 leads nowhere.
    g = Genome(
        {2: 0.1, 9: 0.9, 5: 0.5, 7: 0.7, 6: 0.6},
        {
            18: (7, 5, 0.5, True),
            10: (0, 9, 1.0, True),
            11: (9, 5, 2.0, True),
            12: (1, 7, 3.0, True),
            13: (5, 2, 4.0, True),
            14: (7, 2, 5.0, True),
            15: (0, 2, 6.0, True),  # skips every hidden layer
            16: (9, 2, 7.0, True),  # skips layer 2
            17: (1, 6, 8.0, True),  # into the pruned node
            19: (1, 2, 9.0, False),
        },
    )
    net = compiled(g, 2, 1)
    assert net.node_keys == (7, 9, 5, 2)  # layer 1: 7, 9 (id order); layer 2: 5; the output
    # rows: the columns before each layer (inputs 0, 1, then 7, 9, 5)
    assert_arrays(net.weights, [[[0.0, 1.0], [3.0, 0.0]], [[0.0], [0.0], [0.5], [2.0]], [[6.0], [0.0], [5.0], [7.0], [4.0]]])
    assert_arrays(net.biases, [[0.7, 0.9], [0.5], [0.1]])
    assert not net.is_recurrent
    # a hidden node fed by nothing sits in layer 1 and still feeds the output
    g.conns[10] = (0, 9, 1.0, False)
    assert compiled(g, 2, 1).node_keys == (7, 9, 5, 2)


def test_compile_splits_cycles_self_loops_and_connections_out_of_an_output_in_innovation_order():
    # input 0; output 1; hidden 2, 3. Innovation order: 0 -> 2, 2 -> 3, then 3 -> 2 closes the
    # cycle (recurrent); 1 -> 2 leaves the output and 2 -> 2 is a self-loop (both recurrent). The
    # dict order is scrambled: taken in it, 3 -> 2 would come first and be the feed-forward one.
    genes = {0: (0, 2, 1.0), 1: (2, 3, 2.0), 2: (3, 2, 3.0), 3: (3, 1, 4.0), 4: (1, 2, 5.0), 5: (2, 2, 6.0)}
    g = Genome({1: 0.1, 2: 0.2, 3: 0.3}, {k: (*genes[k], True) for k in (4, 2, 0, 5, 1, 3)})
    net = compiled(g, 1, 1)
    assert net.node_keys == (2, 3, 1)
    assert_arrays(net.weights, [[[1.0]], [[0.0], [2.0]], [[0.0], [0.0], [4.0]]])
    assert_arrays(net.biases, [[0.2], [0.3], [0.1]])
    # recurrent rows: the previous step's values of 2, 3, 1 (state order = column order)
    assert_arrays(net.recurrent, [[[6.0], [3.0], [5.0]], [[0.0], [0.0], [0.0]], [[0.0], [0.0], [0.0]]])
    # with the cycle's closing gene, the output's and the self-loop disabled, it is feed-forward
    for k in (2, 4, 5):
        g.conns[k] = (*genes[k], False)
    net = compiled(g, 1, 1)
    assert not net.is_recurrent and net.node_keys == (2, 3, 1)
    assert_arrays(net.weights, [[[1.0]], [[0.0], [2.0]], [[0.0], [0.0], [4.0]]])


def test_compile_keeps_a_hidden_node_fed_only_by_an_output():
    # input 0; output 1; hidden 2 reads the output's previous value (recurrent) and feeds it.
    g = Genome({1: -0.5, 2: 0.25}, {0: (0, 1, 1.0, True), 1: (1, 2, 2.0, True), 2: (2, 1, 3.0, True)})
    net = compiled(g, 1, 1)
    assert net.node_keys == (2, 1)
    assert_arrays(net.weights, [[[0.0]], [[1.0], [3.0]]])
    assert_arrays(net.recurrent, [[[0.0], [2.0]], [[0.0], [0.0]]])
    state = net.initial_state()
    first = net.activate([1.0], state)[0]
    assert first == pytest.approx(1.0 + 3.0 * np.tanh(0.25) - 0.5)
    assert net.activate([1.0], state)[0] == pytest.approx(1.0 + 3.0 * np.tanh(2.0 * first + 0.25) - 0.5)
    # a genome whose every connection leads into a pruned node: the outputs are constants
    dangling = Genome({1: 0.5, 2: 0.0}, {0: (0, 2, 1.0, True)})
    net = compiled(dangling, 1, 1)
    assert net.node_keys == (1,) and not net.is_recurrent
    assert_arrays(net.weights, [[[0.0]]])


def test_compile_of_a_connection_into_an_input_ignores_it_or_makes_it_recurrent():
    # Not a genome NEAT grows (nothing connects into an input), but one Genome(...) can hold:
    # inputs 0, 1; output 2; hidden 3. The connection 3 -> 1 leads nowhere that counts.
    g = Genome({2: 0.1, 3: 0.2}, {0: (0, 3, 1.0, True), 2: (3, 1, 0.5, True), 3: (1, 2, 3.0, True), 5: (3, 2, 4.0, True)})
    net = compiled(g, 2, 1)
    assert net.node_keys == (3, 2) and not net.is_recurrent
    assert_arrays(net.weights, [[[1.0], [0.0]], [[0.0], [3.0], [4.0]]])
    # 3 -> 0 then 0 -> 3 close a cycle through input 0: the later one, 0 -> 3, is recurrent
    g = Genome({2: 0.1, 3: 0.2}, {0: (3, 0, 1.0, True), 1: (0, 3, 2.0, True), 2: (1, 3, 0.5, True), 3: (3, 2, 3.0, True), 4: (1, 2, 4.0, True)})
    net = compiled(g, 2, 1)
    assert net.node_keys == (3, 2)
    assert_arrays(net.weights, [[[0.0], [0.5]], [[0.0], [4.0], [3.0]]])
    # an input has no state to read: the recurrent connection out of one weighs nothing (the code
    # before issue 14's rewrite wrapped its negative state index round to node 3's)
    assert_arrays(net.recurrent, [[[0.0], [0.0]], [[0.0], [0.0]]])


def test_compile_rejects_an_unknown_activation():
    with pytest.raises(ValueError, match="hidden_activation='nope'"):
        compile_genome(hand_genome(), 2, 1, "nope", "identity")
    with pytest.raises(ValueError, match="output_activation='relux'"):
        compile_genome(hand_genome(), 2, 1, "tanh", "relux")


def test_compile_is_pure():
    g = hand_genome()
    before = g.to_data()
    compile_genome(g, 2, 1, "tanh", "identity")
    neat = NEAT(None, 2, 1, seed=0)
    neat.network(g)
    assert g.to_data() == before
    assert g == Genome.from_data(before)


def test_batched_forward_pass_of_a_neat_population_equals_one_at_a_time():
    neat = NEAT(NEATConfig(pop_size=40, add_node_rate=0.3, add_connection_rate=0.3), 2, 1, seed=2)
    for _ in range(8):
        candidates = neat.ask()
        neat.tell([xor_fitness(neat.network(c)) for c in candidates])
    nets = [neat.network(c) for c in neat.ask()]
    assert len({len(n.weights) for n in nets}) > 1, "the test needs differing topologies"
    X = np.random.default_rng(0).normal(size=(len(nets), 6, 2))
    out = stack(nets).activate(X)
    for p, net in enumerate(nets):
        one_at_a_time = np.stack([net.activate(x) for x in X[p]])
        np.testing.assert_allclose(out[p], one_at_a_time, rtol=0, atol=1e-12)
        np.testing.assert_allclose(net.activate_batch(X[p]), one_at_a_time, rtol=0, atol=1e-12)


def test_genome_data_round_trip_and_bad_data():
    g = hand_genome()
    assert Genome.from_data(g.to_data()) == g
    with pytest.raises(ValueError, match="not a valid NEAT genome"):
        Genome.from_data({"nodes": [[2, 0.0]]})
    with pytest.raises(ValueError, match="node 9, which has no gene"):
        Genome.from_data({"nodes": [[2, 0.0]], "connections": [[0, 0, 9, 1.0, True]]})


# ------------------------------------------------------------------------------ weights per mutation
def _genomes(shapes, seed=0):
    cfg = NEATConfig()
    rng = np.random.default_rng(seed)
    return [initial_genome(n_in, n_out, cfg, rng) for n_in, n_out in shapes]


def _weights(genome):
    return np.array([c[2] for c in genome.conns.values()])


def test_small_genomes_mutate_every_weight_and_draw_as_the_papers_rule():
    # 4 x 2 and 8 x 2 genomes (8 and 16 connections) are below weights_per_mutation = 50: the same values and the
    # generator left in the same state as with None (every weight), so small networks' runs are unchanged
    outcomes = []
    for k in (None, 50, 16):
        genomes = _genomes([(4, 2), (8, 2)])
        rng = np.random.default_rng(7)
        mutate_values(genomes, genomes[:1], NEATConfig(weights_per_mutation=k), rng)
        outcomes.append(([_weights(g).tolist() for g in genomes], [list(g.nodes.values()) for g in genomes], rng.random()))
    assert outcomes[0] == outcomes[1] == outcomes[2]
    before = _genomes([(4, 2), (8, 2)])
    changed = [(_weights(a) != np.array(w)).mean() for a, w in zip(before, outcomes[0][0])]
    assert changed == [1.0, 1.0]  # every weight moved (a perturbation or a new value)


def test_a_large_genome_mutates_about_weights_per_mutation_weights_and_keeps_the_rest_exactly():
    before = _genomes([(63, 7), (4, 2)])  # 441 and 8 connections, as the platformer's and CartPole's first genomes
    after = _genomes([(63, 7), (4, 2)])
    mutate_values(after, [], NEATConfig(weights_per_mutation=50), np.random.default_rng(3))
    big_old, big_new = _weights(before[0]), _weights(after[0])
    moved = big_old != big_new
    assert 30 <= moved.sum() <= 75  # binomial(441, 50/441): mean 50, sd 6.7
    assert np.array_equal(big_old[~moved], big_new[~moved])  # the others bit for bit
    assert (_weights(before[1]) != _weights(after[1])).all()  # the small genome of the same draw: every weight
    assert np.abs(big_new).max() <= NEATConfig().weight_limit
    # None: the paper's rule rewrites all 441
    paper = _genomes([(63, 7)])
    mutate_values(paper, [], NEATConfig(weights_per_mutation=None), np.random.default_rng(3))
    assert (_weights(paper[0]) != big_old).all()


def test_weights_per_mutation_is_validated():
    assert NEATConfig(weights_per_mutation=None).weights_per_mutation is None
    for bad in (0, -5, 2.5, True, "50"):
        with pytest.raises((ValueError, TypeError), match="weights_per_mutation"):
            NEATConfig(weights_per_mutation=bad)
