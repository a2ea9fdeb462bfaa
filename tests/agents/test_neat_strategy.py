"""NEAT as a strategy: speciation, stagnation, elitism, determinism, saving and resuming, bad input."""

import json

import numpy as np
import pytest

from ggp_agents.neat import NEAT, NEATConfig
from ggp_agents.neat.genome import Genome, distance, initial_genome
from ggp_agents.neat.species import Species, allot_offspring, sharing_fitness, speciate
from ggp_agents.problems.xor import xor_fitness

QUIET = dict(  # no mutation at all: species keep their members' structure
    weight_mutate_rate=0.0, bias_mutate_rate=0.0, add_node_rate=0.0, add_connection_rate=0.0,
    enable_rate=0.0, disable_rate=0.0, interspecies_rate=0.0,
)


def run(neat, generations, fitness=None):
    for _ in range(generations):
        candidates = neat.ask()
        neat.tell([(fitness or (lambda n, c: xor_fitness(n)))(neat.network(c), c) for c in candidates])


def grown(genome: Genome, n_hidden: int, first_id: int, first_innovation: int) -> Genome:
    """``genome`` plus a chain of hidden nodes input 0 -> h1 -> ... -> output (far from the original)."""
    g = genome.copy()
    prev, k = 0, first_innovation
    for n in range(first_id, first_id + n_hidden):
        g.nodes[n] = 0.0
        g.conns[k] = (prev, n, 1.0, True)
        prev, k = n, k + 1
    g.conns[k] = (prev, 2, 1.0, True)
    return g


# ------------------------------------------------------------------------------ speciation
def test_genomes_within_the_threshold_share_a_species_and_far_ones_do_not():
    cfg = NEATConfig()
    rng = np.random.default_rng(0)
    base = initial_genome(2, 1, cfg, rng)
    near = [base.copy() for _ in range(3)]
    near[1].conns[0] = (0, 2, base.conns[0][2] + 0.5, True)  # W = 0.5 / 3 -> distance 0.07
    far = [grown(base, 4, 3, 10) for _ in range(3)]  # 5 disjoint genes each -> distance 10
    genomes = [near[0], far[0], near[1], far[1], near[2], far[2]]
    species, next_key = speciate(genomes, [], cfg.compatibility_threshold, cfg, 0, 0)
    assert [s.members for s in species] == [[0, 2, 4], [1, 3, 5]]
    assert next_key == 2 and species[1].representative is far[0]
    # against existing representatives: first fit in species order, empty species dropped
    lone = Species(7, grown(base, 8, 40, 100), 0)  # 9 excess genes from everyone
    species, _ = speciate(genomes, [lone, *species], cfg.compatibility_threshold, cfg, next_key, 1)
    assert [s.key for s in species] == [0, 1]


def test_bulk_speciation_equals_checking_each_genome_in_turn():
    neat = NEAT(NEATConfig(pop_size=80, add_node_rate=0.2, add_connection_rate=0.3), 2, 1, seed=5)
    run(neat, 12)
    genomes, reps = neat.population, [s.representative for s in neat.species]
    assert len(reps) > 3
    cfg = neat.config
    for threshold in (1.0, 3.0):
        expected, rep_list = [], list(reps)
        for i, g in enumerate(genomes):  # the paper's loop
            for r, rep in enumerate(rep_list):
                if distance(g, rep, cfg) < threshold:
                    expected.append(r)
                    break
            else:
                rep_list.append(g)
                expected.append(len(rep_list) - 1)
        species = [Species(k, rep, 0) for k, rep in enumerate(reps)]
        got, _ = speciate(genomes, species, threshold, cfg, len(reps), 0)
        assignment = {i: s.key for s in got for i in s.members}
        assert [assignment[i] for i in range(len(genomes))] == expected


def test_dynamic_threshold_steers_toward_the_target_number_of_species():
    cfg = NEATConfig(pop_size=60, target_species=4, threshold_step=0.5, min_threshold=0.5)
    neat = NEAT(cfg, 2, 1, seed=1)
    counts = []
    for _ in range(30):
        before = neat.threshold
        run(neat, 1)
        n = len(neat.species)
        counts.append(n)
        expected = before if n == 4 else (max(0.5, before - 0.5) if n < 4 else before + 0.5)
        assert neat.threshold == expected
    assert 3 <= np.mean(counts[-15:]) <= 6
    fixed = NEAT(NEATConfig(pop_size=60), 2, 1, seed=1)
    run(fixed, 10)
    assert fixed.threshold == 3.0


# ------------------------------------------------------------------------------ fitness sharing
def test_offspring_follow_summed_adjusted_fitness():
    a, b = Species(0, None, 0), Species(1, None, 0)
    a.members, b.members = [0, 1, 2, 3], [4, 5]
    f = np.array([3.0, 3.0, 3.0, 3.0, 1.0, 1.0])  # mean fitness 3 vs 1: shares 3/4 and 1/4
    assert allot_offspring([a, b], f, [True, True], 20) == [15, 5]
    assert allot_offspring([a, b], f, [False, True], 20) == [0, 20]
    # negative fitnesses are shifted so the worst counts 0; NaN (-inf) counts as the worst
    np.testing.assert_array_equal(sharing_fitness(np.array([-2.0, 0.0, -np.inf, np.inf])), [0.0, 2.0, 0.0, 2.0])
    assert sum(allot_offspring([a, b], f - 10, [True, True], 21)) == 21


# ------------------------------------------------------------------------------ stagnation
def test_stagnant_species_stops_reproducing_while_the_best_species_survives():
    cfg = NEATConfig(pop_size=20, max_stagnation=3, **QUIET)
    neat = NEAT(cfg, 2, 1, seed=0)
    base = neat.population[0]
    other = grown(base, 5, 3, 10)
    neat.population = [base.copy() for _ in range(10)] + [other.copy() for _ in range(10)]
    neat.innovations.next_innovation, neat.innovations.next_node = 20, 10
    neat.species, neat.next_species = speciate(neat.population, [], neat.threshold, cfg, 0, 0)
    assert [len(s.members) for s in neat.species] == [10, 10]
    best_key, stale_key = neat.species[0].key, neat.species[1].key

    def fitness(net, genome):  # the first species is always better; neither improves after gen 0
        return 2.0 if 3 not in genome.nodes else 1.0

    for generation in range(6):
        run(neat, 1, fitness)
        keys = {s.key for s in neat.species}
        assert best_key in keys
        # told at generations 0, 1, 2 the stale species still breeds; at 3 (3 without gain) it stops
        assert (stale_key in keys) == (generation < 3)
    assert len(neat.population) == 20 and all(3 not in g.nodes for g in neat.population)


def test_a_lone_stagnant_species_is_kept():
    neat = NEAT(NEATConfig(pop_size=10, max_stagnation=1, **QUIET), 2, 1, seed=0)
    run(neat, 5, lambda net, genome: 1.0)
    assert len(neat.species) == 1 and len(neat.ask()) == 10


# ------------------------------------------------------------------------------ elitism
def test_elitism_keeps_the_champion_unchanged():
    neat = NEAT(NEATConfig(), 2, 1, seed=3)
    checked = 0
    for _ in range(15):
        candidates = neat.ask()
        f = [xor_fitness(neat.network(c)) for c in candidates]
        best = int(np.argmax(f))
        big = any(best in s.members and len(s.members) > neat.config.elite_species_size for s in neat.species)
        champion = candidates[best].copy()
        neat.tell(f)
        if big:
            checked += 1
            assert any(g == champion for g in neat.ask())
    assert checked >= 10


def test_without_crossover_or_mutation_the_champion_is_copied_only_when_its_species_is_big():
    # elite_species_size = 5: a species of 6 keeps its champion (and the strategy's best is it)
    neat = NEAT(NEATConfig(pop_size=6, elitism=1, **QUIET), 2, 1, seed=0)
    first = list(neat.ask())
    neat.tell([0.0, 1.0, 5.0, 2.0, 3.0, 4.0])
    assert neat.ask()[0] == first[2] and neat.best == first[2] and neat.best_fitness == 5.0


# ------------------------------------------------------------------------------ determinism and saving
def test_same_seed_gives_identical_populations_after_20_generations():
    populations = []
    for seed in (11, 11, 12):
        neat = NEAT(NEATConfig(pop_size=50), 2, 1, seed=seed)
        run(neat, 20)
        populations.append([g.to_data() for g in neat.ask()])
    assert populations[0] == populations[1]
    assert populations[0] != populations[2]


@pytest.mark.parametrize("pending", [False, True])
def test_state_dict_json_round_trip_then_continuing_equals_not_saving(pending):
    cfg = NEATConfig(pop_size=50, add_node_rate=0.1, add_connection_rate=0.2)
    straight = NEAT(cfg, 2, 1, seed=8)
    run(straight, 10)
    if pending:
        straight.ask()
    state = json.loads(json.dumps(straight.state_dict(), allow_nan=False))
    resumed = NEAT(cfg, 2, 1, seed=99)
    resumed.load_state_dict(state)
    assert resumed.state_dict() == json.loads(json.dumps(straight.state_dict()))
    run(straight, 10)
    run(resumed, 10)
    assert json.dumps(resumed.state_dict()) == json.dumps(straight.state_dict())
    assert resumed.best == straight.best and resumed.generation == 20


def test_state_of_another_algorithm_or_size_is_refused():
    state = NEAT(None, 2, 1, seed=0).state_dict()
    with pytest.raises(ValueError, match="2 inputs and 1 outputs"):
        NEAT(None, 3, 1, seed=0).load_state_dict(state)
    with pytest.raises(ValueError, match="algorithm 'cne'"):
        NEAT(None, 2, 1, seed=0).load_state_dict({**state, "algorithm": "cne"})


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"pop_size": 1}, r"NEATConfig.pop_size=1.*\[2, inf\]"),
        ({"add_node_rate": 1.5}, r"NEATConfig.add_node_rate=1.5.*\[0.0, 1.0\]"),
        ({"compatibility_threshold": 0.0}, r"NEATConfig.compatibility_threshold=0.0"),
        ({"hidden_activation": "swish"}, r"NEATConfig.hidden_activation='swish'.*'neat_sigmoid'"),
        ({"perturbation": "cauchy"}, r"NEATConfig.perturbation='cauchy'.*'gaussian', 'uniform'"),
        ({"max_stagnation": 2.5}, r"NEATConfig.max_stagnation=2.5.*int"),
    ],
)
def test_config_field_out_of_range_names_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        NEATConfig(**kwargs)


def test_config_save_load_round_trip(tmp_path):
    cfg = NEATConfig(pop_size=30, c2=1.0, output_activation="tanh")
    cfg.save(tmp_path / "neat.toml")
    assert NEATConfig.load(tmp_path / "neat.toml") == cfg


def test_bad_fitnesses_are_clear_errors():
    neat = NEAT(NEATConfig(pop_size=10), 2, 1, seed=0)
    with pytest.raises(RuntimeError, match="before ask"):
        neat.tell([0.0] * 10)
    neat.ask()
    with pytest.raises(ValueError, match="got 9 fitnesses for 10 candidates"):
        neat.tell([0.0] * 9)
    with pytest.raises(TypeError, match="fitness 3 is 'x'"):
        neat.tell([0.0, 0.0, 0.0, "x"] + [0.0] * 6)
    with pytest.raises(TypeError, match="sequence of 10 numbers"):
        neat.tell(3.0)
    # a NaN fitness is a failed evaluation: allowed, never the best
    neat.tell([np.nan] + [1.0] * 9)
    assert neat.best_fitness == 1.0 and neat.generation == 1


def test_bad_constructor_arguments_are_clear_errors():
    with pytest.raises(TypeError, match="NEATConfig"):
        NEAT({"pop_size": 10}, 2, 1)
    with pytest.raises(ValueError, match="n_inputs=0"):
        NEAT(None, 0, 1)
    with pytest.raises(TypeError, match="takes a Genome"):
        NEAT(None, 2, 1).network([1, 2])
