"""NEAT as an ask/tell strategy: one generation of speciated reproduction per :meth:`NEAT.tell`.

>>> from ggp_agents.neat import NEAT
>>> from ggp_agents.problems.xor import solve_xor
>>> solved, generations, evaluations = solve_xor(NEAT(n_inputs=2, n_outputs=1, seed=0), 150)
>>> solved
True

One generation, as in section 3 of Stanley & Miikkulainen (2002):

1. species records are updated with the told fitnesses; stagnant species stop reproducing;
2. offspring are allotted by explicit fitness sharing (:mod:`ggp_agents.neat.species`);
3. each species copies its champion unchanged when it has more than ``elite_species_size``
   members, then breeds the rest from its best members (``survival_threshold``): crossover
   (``crossover_rate``; the second parent from another species with ``interspecies_rate``)
   then mutation, or mutation alone;
4. each surviving species takes a random member of the old generation as representative and the
   new generation is speciated against them, with the threshold steered from this
   generation's number of species unless ``species_target`` is 0
   (:func:`~ggp_agents.neat.species.steer_threshold`).

The number of parents of a species of ``n`` members is ``floor(survival_threshold * n) + 1``
(at most ``n``): the paper does not give the rule; this is its reference implementation's.
"""

from __future__ import annotations

import math

import numpy as np

from ggp_agents.neat.config import NEATConfig
from ggp_agents.neat.genome import Genome, compile_genome, crossover, initial_genome, mutate, mutate_values
from ggp_agents.neat.innovation import InnovationTracker
from ggp_agents.neat.species import Species, allot_offspring, speciate, steer_threshold, update_stagnation
from ggp_agents.network import Network
from ggp_agents.strategy import Strategy

__all__ = ["NEAT"]


class NEAT(Strategy):
    """NeuroEvolution of Augmenting Topologies; candidates are :class:`~ggp_agents.neat.genome.Genome` objects.

    :meth:`tell` returns the :class:`~ggp_agents.strategy.Strategy` metrics, with ``"species"``
    and ``"species_sizes"`` those of the species the told genomes were in (before the next
    generation is speciated), and one of its own: ``"compatibility_threshold"``, the threshold
    those species were made with (steered toward ``species_target`` from one generation to the
    next; the threshold the next generation gets is :attr:`threshold` after the tell).
    """

    name = "neat"
    config_class = NEATConfig

    def __init__(
        self, config: NEATConfig | None = None, n_inputs: int | None = None, n_outputs: int | None = None, seed: int = 0
    ):
        super().__init__(config, n_inputs, n_outputs, seed)
        cfg = self.config
        self.innovations = InnovationTracker(self.n_inputs * self.n_outputs, self.n_inputs + self.n_outputs)
        self.population = [initial_genome(self.n_inputs, self.n_outputs, cfg, self.rng) for _ in range(cfg.pop_size)]
        self.threshold = cfg.compatibility_threshold  # the one the current species were made with
        self.species, self.next_species = speciate(self.population, [], self.threshold, cfg, 0, 0)
        self._defer: tuple[list, list] | None = None  # during _tell: genomes awaiting weight / bias mutation

    # ------------------------------------------------------------- the contract
    def network(self, candidate: Genome) -> Network:
        if not isinstance(candidate, Genome):
            raise TypeError(f"NEAT.network takes a Genome, got {type(candidate).__name__}")
        cfg = self.config
        return compile_genome(candidate, self.n_inputs, self.n_outputs, cfg.hidden_activation, cfg.output_activation)

    def _ask(self) -> list:
        return self.population

    def _tell(self, candidates: list, fitnesses: np.ndarray) -> dict:
        cfg, rng = self.config, self.rng
        pop, f = candidates, fitnesses
        generation = self.generation
        self.innovations.new_generation()
        species = self.species
        metrics = {
            "species": len(species),
            "species_sizes": {str(s.key): len(s.members) for s in species},
            "compatibility_threshold": self.threshold,
        }
        update_stagnation(species, f, generation)
        best_index = int(np.argmax(f))
        reproduce = [
            best_index in s.members or generation - s.last_improved < cfg.max_stagnation for s in species
        ]
        counts = allot_offspring(species, f, reproduce, cfg.pop_size)
        best_species = next(k for k, s in enumerate(species) if best_index in s.members)
        if counts[best_species] == 0:  # rounding starved the best species: give it one offspring
            counts[int(np.argmax(counts))] -= 1
            counts[best_species] = 1
        champions = [max(s.members, key=lambda i: f[i]) for s in species]
        new_pop: list[Genome] = []
        survivors: list[Species] = []
        self._defer = ([], [])  # weight and bias mutations of the whole generation, done in one draw below
        for k, (s, n) in enumerate(zip(species, counts)):
            if n == 0:
                continue
            order = sorted(s.members, key=lambda i: -f[i])  # stable: ties keep member order
            n_elite = min(cfg.elitism, n, len(order)) if len(order) > cfg.elite_species_size else 0
            new_pop.extend(pop[i].copy() for i in order[:n_elite])
            parents = order[: min(len(order), math.floor(cfg.survival_threshold * len(order)) + 1)]
            for _ in range(n - n_elite):
                new_pop.append(self._offspring(pop, f, parents, k, champions))
            s.representative = pop[s.members[int(rng.integers(len(s.members)))]]
            survivors.append(s)
        mutate_values(*self._defer, cfg, rng)
        self._defer = None
        self.population = new_pop
        self.threshold = steer_threshold(self.threshold, len(species), cfg)
        self.species, self.next_species = speciate(new_pop, survivors, self.threshold, cfg, self.next_species, generation + 1)
        return metrics

    def _offspring(self, pop, f, parents: list[int], k: int, champions: list[int]) -> Genome:
        cfg, rng = self.config, self.rng
        a = int(rng.integers(len(parents)))
        p1 = parents[a]
        if rng.random() < cfg.crossover_rate:
            p2 = None
            if len(champions) > 1 and rng.random() < cfg.interspecies_rate:
                other = int(rng.integers(len(champions) - 1))
                p2 = champions[other + (other >= k)]
            elif len(parents) > 1:
                b = int(rng.integers(len(parents) - 1))
                p2 = parents[b + (b >= a)]
            if p2 is not None:
                child = crossover(pop[p1], f[p1], pop[p2], f[p2], cfg, rng)
                if rng.random() < cfg.mutate_crossover_rate:
                    mutate(child, cfg, rng, self.innovations, self.n_inputs, self.n_outputs, self._defer)
                return child
        child = pop[p1].copy()
        mutate(child, cfg, rng, self.innovations, self.n_inputs, self.n_outputs, self._defer)
        return child

    # --------------------------------------------------------------- plain data
    def candidate_to_data(self, candidate: Genome) -> dict:
        return candidate.to_data()

    def candidate_from_data(self, data) -> Genome:
        return Genome.from_data(data)

    def _state(self) -> dict:
        return {
            "config": self.config.to_dict(),
            "population": [g.to_data() for g in self.population],
            "species": [s.to_data() for s in self.species],
            "threshold": self.threshold,
            "next_species": self.next_species,
            "innovations": self.innovations.state(),
        }

    def _start_afresh(self) -> None:
        if len(self.population) != self.config.pop_size:
            raise ValueError(f"the state holds {len(self.population)} genomes, this config has pop_size={self.config.pop_size}")
        for s in self.species:  # the species stay; their bests were another env's fitness
            s.best_fitness, s.last_improved, s.created = -np.inf, 0, 0

    def _load_state(self, state: dict) -> None:
        self.population = [Genome.from_data(g) for g in state["population"]]
        self.species = [Species.from_data(s) for s in state["species"]]
        self.threshold = float(state["threshold"])
        self.next_species = int(state["next_species"])
        self.innovations = InnovationTracker.from_state(state["innovations"])
