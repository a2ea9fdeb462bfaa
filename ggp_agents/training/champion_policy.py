"""Which candidate is the run's champion, and whether it has met the fitness threshold.

**Choosing** (``validation_top`` > 0 and ``validation_episodes`` > 0, the default). A training
fitness is the best of a population on K episodes, so it overstates the candidate: under noisy
returns, by a lot. Each generation, the top ``validation_top`` candidates by training fitness
(first of ties first) whose training fitness reaches the champion's validation mean are played on
the ``validation_episodes`` validation seeds (:func:`~ggp_agents.training.seeds.validation_seeds`,
the same every generation, so scores compare); the champion is the candidate with the best
validation mean so far (the earlier on a tie). A candidate whose overstated training figure does
not even reach the champion's validated one is unlikely to beat it and is not worth the episodes;
nor is the champion's own copy (an elite), whose score is known. The first generation validates
its top ``validation_top``. Cost: at most ``validation_top * validation_episodes`` episodes a
generation (60 by default, against ``pop_size * episodes`` = 450 for training; far fewer in
practice, since few candidates reach the champion's mean), counted in the env steps. The same seeds
every generation make the best validation mean over a run a maximum over every candidate validated,
so a few seeds overstate it: with 5, the champion of a level-2 platformer run scored 114.8 there and
reached the flag in 0 of 20 held-out episodes, while candidates of its population reached it in 9
(benchmarks/RESULTS.md); hence 20 by default.

``validation_top`` = 0 keeps the earlier rule: the best by training fitness, a later candidate
tied with it (a ceiling, such as CartPole's 500 on every episode) replacing it when it does better
on the validation seeds; ``validation_episodes`` = 0: the first to reach the best training fitness.

**Confirming.** The champion was chosen on the validation seeds, so its validation mean overstates
it too (less). When that mean (its training fitness, without validation) reaches the threshold,
the champion plays ``confirmation_episodes`` fresh confirmation seeds
(:func:`~ggp_agents.training.seeds.confirmation_seeds`, a new set for each attempt), which chose
nothing; the run may stop on the threshold only if their mean reaches it (:meth:`confirmed`). A
champion is tested once; only a new champion is tested again.

Self-play keeps the earlier rules (the strategy's best; a stop on a generation's best training
fitness): its fitness is against a changing hall of fame, so scores taken in different generations
do not compare, and there are no fixed opponents to validate or confirm on.

The champion is plain data, ``{"candidate": data, "fitness": float, "validation": float | None,
"confirmation": float | None}``, saved in every checkpoint with :meth:`state`.
"""

from __future__ import annotations

import numpy as np

from ggp_agents.training.seeds import SeedStreams

__all__ = ["ChampionPolicy", "top_candidates"]


def top_candidates(strategy, candidates: list, fitnesses, n: int) -> list[tuple]:
    """``(index, fitness, data)`` of the generation's ``n`` best finite fitnesses, best first (the
    first of ties first).

    Read before ``tell``: a strategy may reuse its candidates' storage for the next generation.
    """
    f = np.asarray(fitnesses, dtype=np.float64)
    order = np.argsort(-np.where(np.isfinite(f), f, -np.inf), kind="stable")
    return [(int(i), float(f[i]), strategy.candidate_to_data(candidates[i])) for i in order[:n] if np.isfinite(f[i])]


class ChampionPolicy:
    """The run's champion (see the module docstring); ``validate`` is False for self-play."""

    def __init__(self, strategy, seed: int, validation_episodes: int, validation_top: int = 0, confirmation_episodes: int = 0,
                 validate: bool = True, streams: SeedStreams | None = None):
        self.strategy = strategy
        self.streams = streams or SeedStreams(seed)  # on a level set, spread over its levels
        self.seed, self.episodes, self.confirmation_episodes = int(seed), int(validation_episodes), int(confirmation_episodes)
        self.validate = validate and validation_episodes > 0
        self.top_n = int(validation_top) if self.validate else 0
        self.confirming = validate and confirmation_episodes > 0
        self.champion: dict | None = None
        self.attempts = 0  # confirmation attempts so far: the next one's seed stream

    @property
    def shortlist(self) -> int:
        """How many of a generation's best :meth:`update` takes (:func:`top_candidates`)."""
        return max(self.top_n, 1)

    def _network(self, data):
        return self.strategy.network(self.strategy.candidate_from_data(data))

    def validation(self, networks: list, backend) -> tuple[list[float], int]:
        """Each network's mean fitness on the validation seeds (one evaluation), and the env steps it took."""
        result = backend.evaluate(networks, self.streams.validation(self.episodes))
        return [float(x) for x in result.fitnesses], result.steps

    def update(self, top: list, networks: list, backend) -> int:
        """Consider a generation's ``top`` candidates (:func:`top_candidates`); the env steps spent on validation."""
        if not top:
            return 0
        if self.top_n == 0:
            return self._by_training(top[0], networks, backend)
        steps, champion = 0, self.champion
        if champion is not None and champion["validation"] is None:  # chosen by an earlier rule (an old checkpoint)
            [champion["validation"]], steps = self.validation([self._network(champion["candidate"])], backend)
        bar = champion["validation"] if champion is not None and np.isfinite(champion["validation"]) else -np.inf
        picks = []
        for i, fitness, data in top:
            if fitness >= bar and (champion is None or data != champion["candidate"]) and all(data != p[2] for p in picks):
                picks.append((i, fitness, data))
        if not picks:
            return steps
        scores, more = self.validation([networks[i] for i, _, _ in picks], backend)
        for (_, fitness, data), score in zip(picks, scores):
            if np.isfinite(score) and (self.champion is None or not score <= self.champion["validation"]):  # a NaN is beaten
                self.champion = {"candidate": data, "fitness": fitness, "validation": score, "confirmation": None}
        return steps + more

    def _by_training(self, top: tuple, networks: list, backend) -> int:
        """The earlier rule: the best by training fitness, a tie with it decided on the validation seeds."""
        i, fitness, data = top
        champion = self.champion
        if champion is None or fitness > champion["fitness"]:
            self.champion = {"candidate": data, "fitness": fitness, "validation": None, "confirmation": None}
            return 0
        if not self.validate or fitness < champion["fitness"]:
            return 0
        steps = 0  # a tie at the top: the validation seeds decide
        if champion["validation"] is None:
            [champion["validation"]], steps = self.validation([self._network(champion["candidate"])], backend)
        [score], more = self.validation([networks[i]], backend)
        if score > champion["validation"]:
            self.champion = {"candidate": data, "fitness": fitness, "validation": score, "confirmation": None}
        return steps + more

    def confirm(self, threshold: float | None, backend) -> int:
        """Test a champion not tested yet whose validation mean (training fitness, without validation)
        reaches ``threshold`` on fresh confirmation seeds; the env steps it took."""
        champion = self.champion
        if not self.confirming or threshold is None or champion is None or champion["confirmation"] is not None:
            return 0
        estimate = champion["fitness"] if champion["validation"] is None else champion["validation"]
        if not estimate >= threshold:
            return 0
        seeds = self.streams.confirmation(self.attempts, self.confirmation_episodes)
        result = backend.evaluate([self._network(champion["candidate"])], seeds)
        self.attempts += 1
        champion["confirmation"] = float(result.fitnesses[0])
        return result.steps

    def confirmed(self, threshold: float) -> bool:
        """Whether the champion's confirmation mean reaches ``threshold``."""
        confirmation = None if self.champion is None else self.champion["confirmation"]
        return confirmation is not None and confirmation >= threshold

    def figures(self, threshold: float | None) -> dict:
        """The champion's columns of a log row (and of the run's result)."""
        champion = self.champion or {}
        confirmed = self.confirmed(threshold) if self.confirming and threshold is not None else None
        return {"champion_fitness": champion.get("fitness"), "champion_validation": champion.get("validation"),
                "champion_confirmation": champion.get("confirmation"), "threshold_confirmed": confirmed}

    def state(self) -> dict:
        """What a checkpoint saves (plain data)."""
        return {"champion": self.champion, "confirmation_attempts": self.attempts}

    def restore(self, trainer_state: dict) -> None:
        """The state saved in a checkpoint's trainer state (after the strategy is restored). A checkpoint
        written before the validation tie-break has no champion (the strategy's best is the champion
        then); one written before confirmation has no attempts (none were made) nor confirmation."""
        best = self.strategy.best
        if "champion" in trainer_state:
            saved = trainer_state["champion"]
            self.champion = None if saved is None else {"confirmation": None, **saved}
        elif best is not None:
            self.champion = {"candidate": self.strategy.candidate_to_data(best), "fitness": self.strategy.best_fitness,
                             "validation": None, "confirmation": None}
        self.attempts = int(trainer_state.get("confirmation_attempts", 0))

    def final(self) -> tuple:
        """``(candidate, fitness)`` of the champion (the strategy's best if no fitness was finite yet)."""
        if self.champion is None:
            return self.strategy.best, self.strategy.best_fitness
        return self.strategy.candidate_from_data(self.champion["candidate"]), self.champion["fitness"]
