"""NEAT as a strategy: speciation, stagnation, elitism, its metrics, bad input; the shared ask/tell
contract is in test_strategy_contract.py."""

import numpy as np
import pytest

from ggp_agents.neat import NEAT, NEATConfig
from ggp_agents.neat.genome import Genome, distance, initial_genome
from ggp_agents.neat.species import Species, allot_offspring, sharing_fitness, speciate, steer_threshold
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
        for g in genomes:  # the paper's loop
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


def test_steered_threshold_moves_by_the_relative_step_toward_the_target_number_of_species():
    cfg = NEATConfig(pop_size=60, target_species=4, threshold_step=0.5, min_threshold=0.5)
    neat = NEAT(cfg, 2, 1, seed=1)
    counts, moved = [], {-1: 0, 1: 0}
    for _ in range(30):
        before, told = neat.threshold, len(neat.species)
        run(neat, 1)
        counts.append(told)
        if told == 4:
            assert neat.threshold == before
        elif told > 4:
            assert neat.threshold == before * 1.5
            moved[1] += 1
        else:
            assert neat.threshold == max(0.5, before / 1.5)
            moved[-1] += 1
    assert moved[1] and moved[-1]  # both directions were taken
    assert 3 <= np.mean(counts[-15:]) <= 6
    assert steer_threshold(0.6, 1, cfg) == 0.5  # never below min_threshold
    fixed = NEAT(NEATConfig(pop_size=60, target_species=0), 2, 1, seed=1)
    run(fixed, 10)
    assert fixed.threshold == 3.0


def test_with_the_defaults_several_species_hold_where_the_fixed_threshold_keeps_one():
    # 20 inputs: 20 connection genes from the start, so the distance is normalized by N >= 20 and
    # the paper's fixed threshold 3.0 lumps everything together (Flappy Bird and the platformer
    # start above 20 genes too); the fitness favours one lineage (the largest first weight).
    def species_counts(cfg, seed):
        neat = NEAT(cfg, 20, 1, seed=seed)
        counts = []
        for _ in range(40):
            counts.append(neat.tell([g.conns[0][2] for g in neat.ask()])["species"])
        return counts

    for seed in (0, 1):
        assert set(species_counts(NEATConfig(target_species=0), seed)) == {1}
        counts = species_counts(NEATConfig(), seed)
        assert min(counts[15:]) >= 3, counts
        assert 6 <= np.mean(counts[15:]) <= 10, counts  # around the default target, 8


def test_compatibility_threshold_metric_is_the_one_the_told_genomes_were_speciated_with():
    neat = NEAT(NEATConfig(), 2, 1, seed=2)
    thresholds = []
    for _ in range(12):
        candidates = neat.ask()
        species = [(s.representative, list(s.members)) for s in neat.species]
        metrics = neat.tell([xor_fitness(neat.network(c)) for c in candidates])
        t = metrics["compatibility_threshold"]
        thresholds.append(t)
        # first fit: each genome is closer than t to its species' representative and not closer
        # to the representative of any species before it
        for k, (rep, members) in enumerate(species):
            for i in members:
                assert distance(candidates[i], rep, neat.config) < t
                assert all(distance(candidates[i], r, neat.config) >= t for r, _ in species[:k])
    assert thresholds[0] == NEATConfig().compatibility_threshold
    assert len(set(thresholds)) >= 8  # steered every generation, so a lagging value would be caught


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


# ------------------------------------------------------------------------------ metrics
def test_tell_reports_the_species_the_told_genomes_were_in_not_the_next_ones():
    neat = NEAT(NEATConfig(pop_size=60, target_species=4, threshold_step=0.5, min_threshold=0.5), 2, 1, seed=1)
    differed = 0
    for _ in range(15):
        candidates = neat.ask()
        told = {str(s.key): len(s.members) for s in neat.species}  # what the trainer reads before tell
        threshold = neat.threshold
        metrics = neat.tell([xor_fitness(neat.network(c)) for c in candidates])
        assert metrics == {"species": len(told), "species_sizes": told, "compatibility_threshold": threshold}
        differed += told != {str(s.key): len(s.members) for s in neat.species}
    assert differed >= 5  # the next generation's species are other ones, so the test tells them apart


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"pop_size": 1}, r"NEATConfig.pop_size=1.*\[2, 100,000\]"),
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


def test_network_of_a_non_genome_is_a_type_error():
    with pytest.raises(TypeError, match="takes a Genome"):
        NEAT(None, 2, 1).network([1, 2])
