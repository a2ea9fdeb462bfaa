"""The run's seed streams, disjoint and derived from the run seed alone.

- training: every candidate of a generation faces the same K reset seeds, fresh each generation
  (``spawn_key=(0, generation)``), so any backend, and a resumed run, sees the same ones;
- held-out (``(1,)``): the final evaluation of the champion, which decides nothing;
- validation (``(2,)``): the seeds the champion is *chosen* on, the same every generation so that
  scores compare;
- confirmation (``(3, attempt)``): the seeds a champion must meet ``fitness_threshold`` on to stop
  the run, fresh for every attempt: no candidate was chosen on them, and no earlier attempt used them.

**Level sets.** On an env that plays a set of N levels and says which level a seed plays
(:class:`~ggp_agents.envs.LevelSet`), :class:`SeedStreams` takes from each stream, in order, the
seeds whose levels are new to the current round, a round ending when all N levels have been
played (:func:`spread_over_levels`): K episodes play min(K, N) distinct levels, and K > N
episodes play each level K // N or K // N + 1 times. Without a level set (or with N = 1 or
unlimited levels) the streams are the seeds above, unchanged.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["SeedStreams", "confirmation_seeds", "generation_seeds", "heldout_seeds", "spread_over_levels", "validation_seeds"]

#: A seed whose level was played this round is passed over at most this many times the set's size
#: in a row before it is taken anyway (with uniform draws, a level missing after that is a chance of e**-64).
MAX_PASSES = 64


def generation_seeds(seed: int, generation: int, k: int) -> list[int]:
    """The K reset seeds every candidate of ``generation`` faces (from the run seed only)."""
    return [int(s) for s in np.random.SeedSequence(seed, spawn_key=(0, generation)).generate_state(k)]


def heldout_seeds(seed: int, k: int) -> list[int]:
    """Seeds for the final evaluation of the champion, apart from every training seed."""
    return [int(s) for s in np.random.SeedSequence(seed, spawn_key=(1,)).generate_state(k)]


def validation_seeds(seed: int, k: int) -> list[int]:
    """Seeds the champion is chosen on, apart from the training, held-out and confirmation seeds."""
    return [int(s) for s in np.random.SeedSequence(seed, spawn_key=(2,)).generate_state(k)]


def confirmation_seeds(seed: int, attempt: int, k: int) -> list[int]:
    """Seeds of the ``attempt``-th test (0-based) of a champion against the fitness threshold,
    apart from every other stream and from every other attempt's."""
    return [int(s) for s in np.random.SeedSequence(seed, spawn_key=(3, attempt)).generate_state(k)]


def spread_over_levels(stream: Callable[[int], list[int]], k: int, levels) -> list[int]:
    """``k`` seeds from ``stream`` (``stream(m)``: its first ``m`` seeds; a longer call extends a
    shorter one), in order, passing over a seed whose level (``levels.seed_level``) was played in
    the current round; a round ends when all ``levels.count`` levels are played. ``levels`` None,
    or a set of one level or unlimited ones: ``stream(k)``."""
    count = None if levels is None else levels.count
    if count is None or count < 2 or k == 0:
        return stream(k)
    seeds, played, passed, pool, i = [], set(), 0, stream(2 * k), 0
    while len(seeds) < k:
        if i == len(pool):
            pool = stream(2 * len(pool))
        s = pool[i]
        i += 1
        level = levels.seed_level(s)
        if level in played and passed < MAX_PASSES * count:
            passed += 1
            continue
        seeds.append(s)
        played.add(level)
        passed = 0
        if len(played) >= count:
            played = set()
    return seeds


class SeedStreams:
    """The run's four streams (the functions above), spread over the training env's level set
    (``levels``: training, validation, confirmation) and the held-out env's (``heldout_levels``);
    None: the plain streams."""

    def __init__(self, seed: int, levels=None, heldout_levels=None):
        self.seed, self.levels, self.heldout_levels = int(seed), levels, heldout_levels

    def generation(self, generation: int, k: int) -> list[int]:
        return spread_over_levels(lambda m: generation_seeds(self.seed, generation, m), k, self.levels)

    def validation(self, k: int) -> list[int]:
        return spread_over_levels(lambda m: validation_seeds(self.seed, m), k, self.levels)

    def confirmation(self, attempt: int, k: int) -> list[int]:
        return spread_over_levels(lambda m: confirmation_seeds(self.seed, attempt, m), k, self.levels)

    def heldout(self, k: int) -> list[int]:
        return spread_over_levels(lambda m: heldout_seeds(self.seed, m), k, self.heldout_levels)
