"""Speciation, explicit fitness sharing and stagnation (sections 3.3 and 4.1 of the paper).

* :func:`speciate` puts each genome in the first species whose representative is closer than
  the threshold, or founds a new species with it as representative. Representatives are
  random members of the species in the previous generation (chosen by the strategy).
* :func:`steer_threshold` moves the compatibility threshold toward a target number of species
  (when ``species_target`` is not 0): multiplied by ``1 + threshold_step`` after a generation with
  more species than the target, divided by it after one with fewer, never below
  ``min_threshold``. A relative step because distances differ in scale by a factor of ten and
  more between genomes of a few genes (N = 1: a disjoint gene adds ``c2``) and genomes of
  hundreds (N = their size: a gene adds ``c2 / N``).
* :func:`allot_offspring` shares fitness explicitly: a genome's adjusted fitness is its
  fitness divided by its species' size, and each species gets offspring in proportion to the
  sum of its members' adjusted fitnesses (its mean fitness). Fitness sharing needs
  non-negative fitnesses, so when the generation's lowest fitness is negative every fitness is
  shifted up by it (the worst genome then counts 0); non-negative fitnesses are used as they
  are, as in the paper. A failed evaluation (NaN, told as ``-inf``) counts as the lowest finite
  fitness; ``+inf`` as the highest finite one.
* :func:`update_stagnation` records when each species last raised its best fitness; a species
  that has not for ``max_stagnation`` generations gets no offspring, unless it holds the
  generation's best genome (so at least one species always survives).
"""

from __future__ import annotations

from itertools import chain
from operator import itemgetter

import numpy as np

from ggp_agents.neat.genome import Genome

__all__ = ["Species", "speciate", "steer_threshold", "update_stagnation", "allot_offspring", "sharing_fitness"]


class Species:
    """One niche: its representative, this generation's members (population indices) and history."""

    __slots__ = ("key", "representative", "members", "best_fitness", "last_improved", "created")

    def __init__(self, key: int, representative: Genome, generation: int):
        self.key = key
        self.representative = representative
        self.members: list[int] = []
        self.best_fitness = -np.inf
        self.last_improved = generation
        self.created = generation

    def __repr__(self) -> str:
        return f"Species(key={self.key}, {len(self.members)} members, best={self.best_fitness:.4g})"

    def to_data(self) -> dict:
        return {
            "key": self.key,
            "representative": self.representative.to_data(),
            "members": list(self.members),
            "best_fitness": None if self.best_fitness == -np.inf else self.best_fitness,
            "last_improved": self.last_improved,
            "created": self.created,
        }

    @classmethod
    def from_data(cls, d: dict) -> "Species":
        s = cls(int(d["key"]), Genome.from_data(d["representative"]), int(d["created"]))
        s.members = [int(i) for i in d["members"]]
        s.best_fitness = -np.inf if d["best_fitness"] is None else float(d["best_fitness"])
        s.last_improved = int(d["last_improved"])
        return s


def speciate(
    genomes: list[Genome], species: list[Species], threshold: float, cfg, next_key: int, generation: int
) -> tuple[list[Species], int]:
    """Assign every genome to a species (first fit, in species order); drop species left empty.

    Returns the species that have members and the next unused species key. The result is the
    one of checking each genome against each representative in turn with
    :func:`~ggp_agents.neat.genome.distance`; the distances are computed in bulk by
    :class:`_GeneTable`, one representative against every genome not yet placed.
    """
    for s in species:
        s.members = []
    species = list(species)
    table = _GeneTable(genomes + [s.representative for s in species], cfg)
    rest = np.arange(len(genomes))
    for r, s in enumerate(species):
        if not len(rest):
            break
        hit = table.distances(len(genomes) + r)[rest] < threshold
        s.members = rest[hit].tolist()
        rest = rest[~hit]
    while len(rest):
        founder = int(rest[0])
        s = Species(next_key, genomes[founder], generation)
        next_key += 1
        hit = table.distances(founder)[rest] < threshold
        hit[0] = True
        s.members = rest[hit].tolist()
        rest = rest[~hit]
        species.append(s)
    return [s for s in species if s.members], next_key


def steer_threshold(threshold: float, n_species: int, cfg) -> float:
    """The threshold for the next generation, given this one's and its number of species
    (unchanged when ``cfg.species_target`` is 0 or met)."""
    target = cfg.species_target
    if not target or n_species == target:
        return threshold
    factor = 1.0 + cfg.threshold_step
    return threshold * factor if n_species > target else max(cfg.min_threshold, threshold / factor)


class _GeneTable:
    """Genomes as one dense table for distances: a column per innovation number in use (sorted),
    then, when biases count in W, a column per node id in use.

    ``count_le[g, c]`` (how many connection genes of genome ``g`` lie in columns ``0..c``)
    counts excess genes without scanning.
    """

    def __init__(self, genomes: list[Genome], cfg):
        self.cfg = cfg
        present, value, keys = self._dense([g.conns for g in genomes], 2)
        self.n_conn_columns = len(keys)
        self.count_le = np.cumsum(present, axis=1)
        self.n_conns = self.count_le[:, -1] if len(keys) else np.zeros(len(genomes), dtype=np.int64)
        # column of each genome's largest innovation number (-1: no connection gene)
        last = present.shape[1] - 1 - np.argmax(present[:, ::-1], axis=1) if len(keys) else np.zeros(len(genomes), int)
        self.max_column = np.where(self.n_conns > 0, last, -1)
        if cfg.distance_includes_bias:
            node_present, node_value, _ = self._dense([g.nodes for g in genomes], None)
            present = np.concatenate([present, node_present], axis=1)
            value = np.concatenate([value, node_value], axis=1)
        self.present, self.value = present, value

    @staticmethod
    def _dense(dicts, field):
        """(present, value, key of each column) for a list of gene dicts; columns sorted by key."""
        lengths = np.fromiter(map(len, dicts), dtype=np.int64, count=len(dicts))
        total = int(lengths.sum())
        keys = np.fromiter(chain.from_iterable(dicts), dtype=np.int64, count=total)
        genes = chain.from_iterable(d.values() for d in dicts)
        values = np.fromiter(genes if field is None else map(itemgetter(field), genes), dtype=np.float64, count=total)
        columns, cols = np.unique(keys, return_inverse=True)
        rows = np.repeat(np.arange(len(dicts)), lengths)
        present = np.zeros((len(dicts), len(columns)), dtype=bool)
        value = np.zeros((len(dicts), len(columns)))
        present[rows, cols] = True
        value[rows, cols] = values
        return present, value, columns

    def distances(self, r: int) -> np.ndarray:
        """Distance of every genome to genome ``r`` (equation 1 of the paper)."""
        cfg = self.cfg
        mine = np.flatnonzero(self.present[r])
        both = self.present[:, mine]
        diff = np.abs(self.value[:, mine] - self.value[r, mine])
        diff *= both
        count = np.count_nonzero(both, axis=1)
        m = np.count_nonzero(both[:, : int(self.n_conns[r])], axis=1)  # connection columns come first
        w = np.divide(diff.sum(axis=1), count, out=np.zeros(len(count)), where=count > 0)
        # Excess genes all belong to the genome with the larger last innovation: its genes after
        # the other's last innovation (no matching gene lies there).
        n_a, n_b = self.n_conns, self.n_conns[r]
        max_a, max_b = self.max_column, self.max_column[r]
        if max_b >= 0:
            excess_a = n_a - self.count_le[:, max_b]
            excess_b = n_b - np.where(max_a >= 0, self.count_le[r, np.maximum(max_a, 0)], 0)
        else:
            excess_a, excess_b = n_a, np.zeros_like(n_a)
        excess = np.where(max_a > max_b, excess_a, excess_b)
        disjoint = n_a + n_b - 2 * m - excess
        n = np.maximum(n_a, n_b)
        n = np.where((n < cfg.normalize_min_genes) | (n == 0), 1, n)
        return (cfg.c1 * excess + cfg.c2 * disjoint) / n + cfg.c3 * w


def update_stagnation(species: list[Species], fitnesses: np.ndarray, generation: int) -> None:
    """Raise each species' best fitness from this generation's; note when it last rose."""
    for s in species:
        best = float(np.max(fitnesses[s.members]))
        if best > s.best_fitness:
            s.best_fitness = best
            s.last_improved = generation


def sharing_fitness(fitnesses: np.ndarray) -> np.ndarray:
    """Fitnesses made finite and non-negative for sharing (see the module docstring)."""
    f = np.asarray(fitnesses, dtype=np.float64)
    finite = np.isfinite(f)
    if not finite.any():
        return np.zeros_like(f)
    lo, hi = f[finite].min(), f[finite].max()
    f = np.where(np.isnan(f) | (f == -np.inf), lo, np.where(f == np.inf, hi, f))
    if lo < 0:
        f = f - lo
    return f


def allot_offspring(species: list[Species], fitnesses: np.ndarray, reproduce: list[bool], pop_size: int) -> list[int]:
    """Offspring per species, summing to ``pop_size``; 0 for species with ``reproduce`` False.

    Species share in proportion to their summed adjusted fitness (fitness / species size);
    a share's fractional parts go to the largest remainders. When every sum is 0, shares are
    in proportion to species size.
    """
    f = sharing_fitness(fitnesses)
    score = np.array([f[s.members].sum() / len(s.members) if r else 0.0 for s, r in zip(species, reproduce)])
    if score.sum() <= 0:
        score = np.array([float(len(s.members)) if r else 0.0 for s, r in zip(species, reproduce)])
    quota = pop_size * score / score.sum()
    counts = np.floor(quota).astype(int)
    left = pop_size - int(counts.sum())
    if left > 0:
        frac = np.where(np.asarray(reproduce) & (score > 0), quota - counts, -1.0)
        order = np.argsort(-frac, kind="stable")
        counts[order[:left]] += 1
    return counts.tolist()
