"""Every NEAT setting in one validated dataclass, with the paper's XOR values as defaults.

Sources of the defaults: the seed report's tables 6.1 (mutation rates) and 6.2 (speciation),
and Stanley & Miikkulainen (2002), section 4.1, for what the tables leave out (population 150,
15 generations of stagnation, champions of species with more than five members copied,
75 % disabled-gene inheritance, interspecies mating 0.001, the 4.9-slope sigmoid).
Where a default differs from those sources, the field's doc says so and why. The changes are
``weights_per_mutation`` (below) and ``add_connection_rate`` (0.3, the paper's large-population rate, instead of table 6.1's 0.05):
on XOR, seeds 0-29, 0.05 solved 30/30 in 5,285 evaluations on average, above the paper's 4,755;
0.1 in 4,000, 0.2 in 3,510, 0.3 in 3,450 (and 100/100 seeds in about 3,000).

Speciation: the paper's fixed compatibility threshold (3.0) lumps a game's population into one
species once genomes hold more than a few dozen genes (the distance's disjoint and excess terms
are divided by the genome size N), and with one species NEAT's protection of new structure is
off: on Flappy Bird, seeds 0-9, 93 % of all generations had a single species. So with
feed-forward networks the threshold is steered toward 8 species by default (``threshold_step``
0.2, relative; :func:`~ggp_agents.neat.species.steer_threshold`), chosen with
``benchmarks/speciation.py`` against the fixed threshold and a target of 4 (evaluations to solve,
mean over solved runs; benchmarks/RESULTS.md has the tables): XOR, 50 seeds, 3,039 (fixed 3,210,
target 4 2,784); double pole with velocities, 10 seeds, 3,840 and worst 5,400 (fixed 4,305 and
8,700, target 4 4,890); Flappy Bird, 10 seeds, median 8,775 (fixed 13,050, target 4 10,950) with
7.9 species on average (fixed 1.2); Snake and Pong about the same. With recurrent networks the
fixed threshold did better on both memory tasks measured (double pole without velocities,
population 1,000, 10 seeds: 32,000 evaluations against 35,100 steered; recalling the last bit, 8
seeds: 42 generations on average against more than 60), so there it stays the default.

Weight mutation: the paper perturbs or replaces every weight of a genome chosen for it, which on its
networks of a few dozen connections touches a few dozen weights. The platformer's first genomes hold 441 connections (63 inputs x 7 actions), and
there the rule rewrites a whole policy at once, about 44 weights of it replaced by new random values: its
populations stalled (on level 2, the best of generation 355's 150 genomes reached the flag in 3 of 20
fresh episodes). So a mutation changes each of a genome's n weights with chance
min(1, ``weights_per_mutation`` / n), about 50 in a large genome, every one in a genome of at most 50
connections (XOR, CartPole, Flappy Bird, Pong: the paper's rule and its random draws unchanged). With it
(and 20 validation episodes) a level-2 run of the same 15 minutes ended with genomes reaching the flag in
10 of 20 fresh episodes and a champion reaching it in 14 of 20 held-out ones (benchmarks/RESULTS.md).

Mutations of one offspring are drawn independently of each other (the paper gives no order or
exclusion; its reference code skips weight mutation after a structural one).
"""

from __future__ import annotations

from dataclasses import dataclass

from ggp_agents.config import Config, option
from ggp_agents.network import ACTIVATIONS

__all__ = ["NEATConfig"]

_ACTS = tuple(sorted(ACTIVATIONS))


@dataclass(frozen=True)
class NEATConfig(Config):
    # ------------------------------------------------------------------ population
    pop_size: int = option(150, "genomes per generation (paper: 150)", low=2, high=100_000)
    network: str = option(
        "feedforward",
        "'recurrent' lets new connections be self-loops, close cycles or leave outputs (read with a one-step delay; "
        "genome.py says which are recurrent); 'feedforward' never",
        choices=("feedforward", "recurrent"),
    )
    hidden_activation: str = option("neat_sigmoid", "activation of hidden nodes", choices=_ACTS)
    output_activation: str = option("neat_sigmoid", "activation of output nodes", choices=_ACTS)

    # ------------------------------------------------------------------ weights and biases
    weight_init_stdev: float = option(1.0, "standard deviation of new weights (normal, mean 0)", low=0.0)
    bias_init_stdev: float = option(1.0, "standard deviation of new biases (normal, mean 0)", low=0.0)
    weight_limit: float = option(8.0, "weights and biases are clipped to [-limit, limit]", low=0.0, low_open=True)
    perturbation: str = option("gaussian", "distribution of a weight perturbation", choices=("gaussian", "uniform"))
    perturb_power: float = option(
        0.5, "scale of a perturbation: the standard deviation (gaussian) or half-width (uniform)", low=0.0
    )

    # ------------------------------------------------------------------ mutation rates (table 6.1)
    weight_mutate_rate: float = option(0.8, "chance an offspring's weights are mutated (table 6.1)", low=0.0, high=1.0)
    weight_perturb_rate: float = option(
        0.9, "chance a mutated weight is perturbed rather than replaced by a new random value (table 6.1)", low=0.0, high=1.0
    )
    weights_per_mutation: int | None = option(
        50,
        "a weight mutation changes each of a genome's n connection weights with chance min(1, this / n), so about this "
        "many in a large genome; None: every weight, as table 6.1 and the paper (the same for genomes of at most this "
        "many connections; chosen on the platformer, whose 441-connection first genomes the paper's rule rewrites "
        "whole: see the module docstring)",
        low=1,
    )
    bias_mutate_rate: float = option(
        0.25, "chance an offspring's node biases are mutated, each like a weight (table 6.1)", low=0.0, high=1.0
    )
    add_node_rate: float = option(0.03, "chance of splitting a connection with a new node (table 6.1)", low=0.0, high=1.0)
    add_connection_rate: float = option(
        0.3,
        "chance of a new connection between two unconnected nodes (table 6.1: 0.05; 0.3 is the paper's "
        "large-population rate, chosen on XOR evidence, see the module docstring)",
        low=0.0,
        high=1.0,
    )
    enable_rate: float = option(0.2, "chance of re-enabling one disabled connection (table 6.1)", low=0.0, high=1.0)
    disable_rate: float = option(0.4, "chance of disabling one enabled connection (table 6.1)", low=0.0, high=1.0)

    # ------------------------------------------------------------------ reproduction
    crossover_rate: float = option(0.75, "chance an offspring comes from crossover, else from mutation alone (table 6.1)", low=0.0, high=1.0)
    mutate_crossover_rate: float = option(
        1.0, "chance a crossover child is also mutated (the paper does not say; neat-python always does)", low=0.0, high=1.0
    )
    disabled_inherit_rate: float = option(
        0.75, "chance a gene disabled in either parent is disabled in the child (paper: 0.75)", low=0.0, high=1.0
    )
    interspecies_rate: float = option(
        0.001, "chance a crossover takes its second parent from another species (paper: 0.001)", low=0.0, high=1.0
    )
    survival_threshold: float = option(
        0.2,
        "breeders per species: the best floor(threshold * size) + 1 (the paper gives no figure; 0.2 and the "
        "rule are its reference code's)",
        low=0.0,
        high=1.0,
        low_open=True,
    )
    elitism: int = option(1, "best genomes of a large enough species copied unchanged (paper: the champion)", low=0)
    elite_species_size: int = option(
        5, "a species' champions are copied only when it has more than this many members (paper: 5)", low=0
    )
    max_stagnation: int = option(
        15, "generations without a better species best after which a species stops reproducing (paper: 15)", low=1
    )

    # ------------------------------------------------------------------ speciation (table 6.2)
    c1: float = option(1.0, "compatibility weight of excess genes (table 6.2)", low=0.0)
    c2: float = option(2.0, "compatibility weight of disjoint genes (table 6.2; the paper's XOR run used 1.0)", low=0.0)
    c3: float = option(0.4, "compatibility weight of the mean weight difference of matching genes (table 6.2)", low=0.0)
    compatibility_threshold: float = option(3.0, "distance below which a genome joins a species (table 6.2)", low=0.0, low_open=True)
    normalize_min_genes: int = option(
        20, "N = 1 in the distance when both genomes have fewer connection genes than this (paper: 20)", low=0
    )
    distance_includes_bias: bool = option(
        True, "biases of matching nodes count in W (the paper's biases were weights from a bias input)"
    )
    target_species: int | None = option(
        None,
        "steer the threshold toward this many species, from compatibility_threshold on (0: a fixed threshold, as in "
        "the paper); None: 8 with feed-forward networks, 0 with recurrent ones (chosen on evidence: see the module "
        "docstring; species_target is the value in effect)",
        low=0,
    )
    threshold_step: float = option(
        0.2,
        "relative threshold change per generation when steering: times 1 + step after a generation with more species "
        "than target_species, divided by it after one with fewer (chosen with target_species)",
        low=0.0,
        low_open=True,
    )
    min_threshold: float = option(0.3, "the steered threshold never goes below this", low=0.0, low_open=True)

    @property
    def species_target(self) -> int:
        """The number of species the threshold is steered toward (0: not steered): ``target_species``,
        or when that is None, 8 with feed-forward networks and 0 with recurrent ones."""
        if self.target_species is not None:
            return self.target_species
        return 8 if self.network == "feedforward" else 0
