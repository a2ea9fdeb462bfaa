"""Conventional neuroevolution (CNE): a genetic algorithm on the weights of a fixed network.

After Montana & Davis (1989), "Training feedforward neural networks using genetic algorithms",
as the seed report (chapter 6.2) uses it. The network shape never changes: a layered
perceptron ``n_inputs -> hidden_sizes... -> n_outputs`` in which every layer reads only the
layer before it. A candidate (*chromosome*) is a flat float vector of all weights and biases,
laid out node by node::

    [ node ("h0", 0): its incoming weights from the previous layer, then its bias |
      node ("h0", 1): ... | ... | node ("out", n_outputs - 1): ... ]

so one node's incoming weights and bias are one contiguous slice (:meth:`CNE.node_slices`).

With ``recurrent=True`` every hidden layer is an Elman layer: each of its nodes also reads its
layer's values of the previous step (the *context*, 0.0 at an episode's start), with weights
placed between the node's incoming weights and its bias in the chromosome (so a node's slice
still holds everything it reads); the network is recurrent (:mod:`ggp_agents.network`).

One generation (:meth:`CNE.tell`): the ``elitism`` fittest chromosomes pass on unchanged; every
other place of the next population is filled by one offspring, made by exactly one operator:

* with probability ``mutation_prob`` a **mutation** of one selected parent, which is
  *biased* (add a perturbation to the current value) with probability ``biased_mutation_prob``
  and otherwise *unbiased* (replace with a fresh draw from the initial distribution); each
  position is touched with probability ``mutation_rate``, and at least one always is;
* otherwise a **crossover** of two selected parents, which is a *node crossover* (each node's
  incoming weights and bias come together from one parent) with probability
  ``node_crossover_prob`` and otherwise a *weight crossover* (each position from either parent).

Parents are chosen by tournament selection: ``tournament_size`` members drawn uniformly (with
replacement), the fittest of them wins; a larger tournament favours fitter parents more.
For crossover the second parent is drawn again until it differs from the first (when the
population holds more than one member).

>>> from ggp_agents.cne import CNE, CNEConfig
>>> cne = CNE(CNEConfig(pop_size=10), n_inputs=2, n_outputs=1, seed=0)
>>> population = cne.ask()
>>> len(population), population[0].shape == (cne.n_params,)
(10, True)
>>> cne.tell([float(c.sum()) for c in population])   # the generation's metrics: CNE has no species
{'species': None, 'species_sizes': None}
>>> cne.generation
1
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ggp_agents.config import Config, option
from ggp_agents.network import ACTIVATIONS, Network
from ggp_agents.strategy import Strategy

__all__ = ["CNE", "CNEConfig"]

_ACTIVATION_NAMES = tuple(sorted(ACTIVATIONS))


#: Hidden layers a CNE network may have (its other bounds: :mod:`ggp_agents.training.bounds`).
MAX_HIDDEN_LAYERS = 100


@dataclass(frozen=True)
class CNEConfig(Config):
    """Settings of conventional neuroevolution; defaults follow the seed report (6.2) where it gives them."""

    pop_size: int = option(50, "chromosomes per generation (seed report: 50)", low=2, high=100_000)
    hidden_sizes: tuple[int, ...] = option(
        (8,), f"nodes in each hidden layer, input side first; () for none (at most {MAX_HIDDEN_LAYERS} layers)", high=100_000,
    )
    recurrent: bool = option(False, "Elman hidden layers: each hidden node also reads its layer's values of the previous step")
    hidden_activation: str = option("tanh", "activation of the hidden nodes", choices=_ACTIVATION_NAMES)
    output_activation: str = option("sigmoid", "activation of the output nodes", choices=_ACTIVATION_NAMES)
    init_distribution: str = option(
        "laplace",
        "distribution of initial and unbiased-mutation values: 'laplace' is Montana & Davis' e^-|x|, or 'normal'",
        choices=("laplace", "normal"),
    )
    init_scale: float = option(1.0, "scale of that distribution (laplace: mean |x|; normal: stdev)", low=0.0, low_open=True)
    perturb_scale: float = option(1.0, "scale of the biased-mutation perturbation (same distribution)", low=0.0, low_open=True)
    mutation_prob: float = option(0.3, "probability an offspring is a mutant rather than a crossover (seed report: 0.3)", low=0.0, high=1.0)
    biased_mutation_prob: float = option(0.5, "probability a mutation is biased rather than unbiased (seed report: 0.5)", low=0.0, high=1.0)
    mutation_rate: float = option(0.1, "probability a mutation touches each position (at least one always)", low=0.0, high=1.0)
    node_crossover_prob: float = option(0.5, "probability a crossover swaps whole nodes rather than single weights", low=0.0, high=1.0)
    tournament_size: int = option(3, "members per selection tournament (1 = uniform, no preference for fitness)", low=1)
    elitism: int = option(1, "fittest chromosomes copied unchanged into the next generation", low=0)

    def __post_init__(self):
        super().__post_init__()
        if len(self.hidden_sizes) > MAX_HIDDEN_LAYERS:
            raise ValueError(f"invalid CNEConfig.hidden_sizes: {len(self.hidden_sizes):,} layers; expected at most {MAX_HIDDEN_LAYERS}")
        if self.elitism >= self.pop_size:
            raise ValueError(
                f"invalid CNEConfig.elitism={self.elitism!r}: expected a value in [0, pop_size - 1 = {self.pop_size - 1}]"
            )
        if self.tournament_size > self.pop_size:
            raise ValueError(
                f"invalid CNEConfig.tournament_size={self.tournament_size!r}: expected a value in [1, pop_size = {self.pop_size}]"
            )


class CNE(Strategy):
    """Conventional neuroevolution (see the module docstring); candidates are float arrays.

    :meth:`tell` returns the :class:`~ggp_agents.strategy.Strategy` metrics only, the species
    ones None.
    """

    name = "cne"
    config_class = CNEConfig

    def __init__(
        self, config: CNEConfig | None = None, n_inputs: int | None = None, n_outputs: int | None = None, seed: int = 0
    ):
        super().__init__(config, n_inputs, n_outputs, seed)
        cfg = self.config
        sizes = [*cfg.hidden_sizes, self.n_outputs]
        names = [f"h{i}" for i in range(len(cfg.hidden_sizes))] + ["out"]
        # One entry per layer: (its offset in the chromosome, its nodes, the width of the layer
        # it reads, the first column of that layer in the Network's value row, its name, the
        # context values each node reads: its own layer's size for an Elman layer, else 0).
        self._layers = []
        offset, prev, prev_start, start = 0, self.n_inputs, 0, self.n_inputs
        for k, (size, layer_name) in enumerate(zip(sizes, names)):
            context = size if cfg.recurrent and k < len(cfg.hidden_sizes) else 0
            self._layers.append((offset, size, prev, prev_start, layer_name, context))
            offset += size * (prev + context + 1)
            prev, prev_start, start = size, start, start + size
        self.n_params = offset
        self.n_nodes = sum(sizes)
        # Node index of every chromosome position, for node crossover.
        reads = [prev + context + 1 for _, size, prev, _, _, context in self._layers for _ in range(size)]
        self._node_of_param = np.repeat(np.arange(self.n_nodes), reads)
        self.population = [self._draw(self.n_params, cfg.init_scale) for _ in range(cfg.pop_size)]

    # ------------------------------------------------------------------ layout
    def node_slices(self) -> list[tuple[tuple[str, int], slice]]:
        """``(node key, slice)`` of every node's incoming weights plus bias, in chromosome order."""
        out = []
        for offset, size, prev, _, layer_name, context in self._layers:
            n = prev + context + 1
            for i in range(size):
                out.append(((layer_name, i), slice(offset + i * n, offset + (i + 1) * n)))
        return out

    def _check_chromosome(self, chromosome) -> np.ndarray:
        c = np.asarray(chromosome, dtype=np.float64)
        if c.shape != (self.n_params,):
            raise ValueError(f"a chromosome of this CNE is a vector of {self.n_params} floats, got shape {c.shape}")
        return c

    def network(self, chromosome) -> Network:
        """Compile ``chromosome`` to a :class:`Network` (pure: copies, never changes it)."""
        c = self._check_chromosome(chromosome)
        weights, biases, keys, recurrent = [], [], [], []
        start = self.n_inputs
        for offset, size, prev, prev_start, layer_name, context in self._layers:
            block = c[offset : offset + size * (prev + context + 1)].reshape(size, prev + context + 1)
            w = np.zeros((start, size))
            w[prev_start : prev_start + prev] = block[:, :prev].T
            weights.append(w)
            biases.append(block[:, -1].copy())
            keys.extend((layer_name, i) for i in range(size))
            if self.config.recurrent:  # the context: this layer's state values (its columns after the inputs)
                r = np.zeros((self.n_nodes, size))
                first = start - self.n_inputs
                r[first : first + context] = block[:, prev : prev + context].T
                recurrent.append(r)
            start += size
        return Network(
            n_inputs=self.n_inputs,
            n_outputs=self.n_outputs,
            weights=tuple(weights),
            biases=tuple(biases),
            hidden_activation=self.config.hidden_activation,
            output_activation=self.config.output_activation,
            node_keys=tuple(keys),
            recurrent=tuple(recurrent) if any(r.any() for r in recurrent) else (),
        )

    # --------------------------------------------------------------- operators
    def _draw(self, n: int, scale: float) -> np.ndarray:
        if self.config.init_distribution == "laplace":
            return self.rng.laplace(0.0, scale, size=n)
        return self.rng.normal(0.0, scale, size=n)

    def _mutation_mask(self) -> np.ndarray:
        mask = self.rng.random(self.n_params) < self.config.mutation_rate
        if not mask.any():
            mask[self.rng.integers(self.n_params)] = True
        return mask

    def mutate_unbiased(self, chromosome: np.ndarray) -> np.ndarray:
        """A copy with the chosen positions replaced by fresh draws from the initial distribution."""
        child = self._check_chromosome(chromosome).copy()
        mask = self._mutation_mask()
        child[mask] = self._draw(int(mask.sum()), self.config.init_scale)
        return child

    def mutate_biased(self, chromosome: np.ndarray) -> np.ndarray:
        """A copy with a perturbation (scale ``perturb_scale``) added to the chosen positions."""
        child = self._check_chromosome(chromosome).copy()
        mask = self._mutation_mask()
        child[mask] += self._draw(int(mask.sum()), self.config.perturb_scale)
        return child

    def crossover_weights(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Each position from either parent, with equal chance."""
        a, b = self._check_chromosome(a), self._check_chromosome(b)
        return np.where(self.rng.random(self.n_params) < 0.5, a, b)

    def crossover_nodes(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Each node's incoming weights and bias together from either parent, with equal chance."""
        a, b = self._check_chromosome(a), self._check_chromosome(b)
        from_a = (self.rng.random(self.n_nodes) < 0.5)[self._node_of_param]
        return np.where(from_a, a, b)

    def select(self, fitnesses: np.ndarray) -> int:
        """Index of a parent by tournament selection (a tie goes to the entrant drawn first)."""
        # floor(u * n) is uniform on 0 .. n-1 and much cheaper than Generator.integers here.
        entrants = (self.rng.random(self.config.tournament_size) * len(fitnesses)).astype(np.intp)
        return int(entrants[fitnesses[entrants].argmax()])

    def _offspring(self, population: list[np.ndarray], fitnesses: np.ndarray) -> np.ndarray:
        cfg = self.config
        first = self.select(fitnesses)
        if self.rng.random() < cfg.mutation_prob:
            if self.rng.random() < cfg.biased_mutation_prob:
                return self.mutate_biased(population[first])
            return self.mutate_unbiased(population[first])
        second = self.select(fitnesses)
        while second == first and len(population) > 1:
            second = self.select(fitnesses)
        if self.rng.random() < cfg.node_crossover_prob:
            return self.crossover_nodes(population[first], population[second])
        return self.crossover_weights(population[first], population[second])

    # -------------------------------------------------------------- ask / tell
    def _ask(self) -> list:
        return list(self.population)

    def _tell(self, candidates: list, fitnesses: np.ndarray) -> dict:
        # Stable sort, fittest first; NaN arrives as -inf and so ranks last.
        order = np.argsort(-fitnesses, kind="stable")
        elites = [candidates[i].copy() for i in order[: self.config.elitism]]
        children = [self._offspring(candidates, fitnesses) for _ in range(self.config.pop_size - len(elites))]
        self.population = elites + children
        return {}

    # -------------------------------------------------------------- plain data
    def _state(self) -> dict:
        return {"population": [self.candidate_to_data(c) for c in self.population]}

    def _load_state(self, state: dict) -> None:
        population = [self.candidate_from_data(c) for c in state["population"]]
        if len(population) != self.config.pop_size:
            raise ValueError(f"state holds {len(population)} chromosomes, this config has pop_size={self.config.pop_size}")
        self.population = population

    def candidate_to_data(self, candidate) -> list[float]:
        return [float(x) for x in self._check_chromosome(candidate)]

    def candidate_from_data(self, data) -> np.ndarray:
        try:
            return self._check_chromosome(np.array(data, dtype=np.float64))
        except TypeError as e:
            raise ValueError(f"not a chromosome: {e}") from e
