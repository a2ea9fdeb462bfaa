"""The evaluator of a self-play run and its task: matches against the computer and a hall of fame."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ggp_agents.envs import TWO_PLAYER, agent_spaces, make_env, versus_computer_kwargs
from ggp_agents.evaluation.core import EnvTask, EvalResult
from ggp_agents.network import Network, stack
from ggp_agents.selfplay.config import SelfPlayConfig
from ggp_agents.selfplay.hall_of_fame import HallOfFame
from ggp_agents.selfplay.matches import COMPUTER, Match, MatchResult, computer_skill, match_schedule, play_match, play_matches
from ggp_agents.spaces import SpaceAdapter

__all__ = ["SelfPlayBackend", "SelfPlayTask"]

#: where the fixed matches of the log come from (apart from every run's training seeds)
_LOG_SEEDS = np.random.SeedSequence(0x5E1F_9A7, spawn_key=(2,))


@dataclass(frozen=True)
class SelfPlayTask(EnvTask):
    """An :class:`EnvTask` for a two-player id: ``make()`` gives the game against the computer.

    What the trainer's held-out evaluation plays (training matches are :class:`SelfPlayBackend`'s).
    Its ``target_score`` is the training matches' unless the env arguments set one. ``selfplay``
    holds the run's :class:`SelfPlayConfig` fields (plain data, so the task stays picklable).
    """

    selfplay: dict = field(default_factory=dict)

    @property
    def config(self) -> "SelfPlayConfig":
        return SelfPlayConfig.from_dict(self.selfplay)

    def make(self):
        kwargs = {"target_score": self.config.target_score, **self.env_kwargs}
        env = make_env(dataclasses.replace(self.env, make_kwargs=versus_computer_kwargs(self.env_id, kwargs)))
        return env, SpaceAdapter(env.observation_space, env.action_space, self.output_activation)


class SelfPlayBackend:
    """The evaluator of a self-play run: matches against the computer and a hall of fame.

    Keeps the backend contract (``name``, ``evaluate(networks, seeds) -> EvalResult``,
    ``close()``) and the trainer's stateful-evaluator hooks (``after_generation``,
    ``state_dict``, ``load_state_dict``). Evaluation is serial; ``workers`` is accepted for the
    contract and must be None or 1. Matches are not retried (``retries`` stays 0).
    """

    name = "selfplay"
    retries = 0

    def __init__(self, task: EnvTask, workers: int | None = None, config: SelfPlayConfig | None = None):
        if workers not in (None, 1):
            raise ValueError(f"invalid workers={workers!r} for self-play: it evaluates serially (None or 1)")
        if task.fitness_key is not None:
            raise ValueError(
                f"fitness_key={task.fitness_key!r} does not apply to self-play: its fitness is the point difference of its matches"
            )
        if not task.env.two_player:
            raise ValueError(f"self-play trains on two-player ids ({', '.join(TWO_PLAYER)}); {task.env_id} is a one-player env")
        self.env_id = task.env_id
        if config is None:
            config = task.config if isinstance(task, SelfPlayTask) else SelfPlayConfig()
        self.config = config
        env_kwargs = task.env_kwargs
        self.target_score = int(env_kwargs.get("target_score", self.config.target_score))
        self.max_cycles = int(env_kwargs.get("max_cycles", self.config.max_cycles))
        self.task = task
        self.adapter = SpaceAdapter(*agent_spaces(task.env), task.output_activation)
        self.computer = computer_skill()
        self.hall_of_fame = HallOfFame(self.config.hall_of_fame_size, self.config.hall_of_fame_every)
        n = self.config.log_matches
        self.log_seeds = [int(s) for s in _LOG_SEEDS.generate_state(math.ceil(n / 2))]
        self._last_networks: list[Network] | None = None
        self._closed = False

    # ------------------------------------------------------------------ matches
    def play(self, candidate: Network, opponent: Network | str, seed: int, side: int) -> MatchResult:
        """One match of this run's length (see :func:`play_match`)."""
        return play_match(candidate, opponent, seed, side, self.adapter, self.target_score, self.max_cycles, self.computer)

    def schedule(self, seeds) -> list[Match]:
        return match_schedule(seeds, len(self.hall_of_fame), self.config.opponents)

    def fitnesses(self, networks, matches: list[Match]) -> tuple[np.ndarray, int]:
        """``(fitness per network, frames played)`` over ``matches`` (see the module docstring).

        Each match is played by all the networks at once (:func:`play_matches`).
        """
        batch = stack(list(networks))
        hof = self.hall_of_fame.networks()
        w, save = self.config.computer_weight, self.config.save_weight
        computer, others = np.zeros(batch.P), np.zeros(batch.P)
        n_computer = n_others = frames = 0
        for m in matches:
            opponent = COMPUTER if m.opponent == COMPUTER else hof[m.opponent]
            results = play_matches(batch, opponent, m.seed, m.side, self.adapter, self.target_score, self.max_cycles, self.computer)
            score = np.array([r.difference + save * r.save_rate for r in results])
            if m.opponent == COMPUTER:
                computer += score
                n_computer += 1
            else:
                others += score
                n_others += 1
            frames += sum(r.frames for r in results)
        f = computer / n_computer
        if n_others:
            f = w * f + (1.0 - w) * (others / n_others)
        return f, frames

    # ----------------------------------------------------------------- contract
    def evaluate(self, networks: list[Network], seeds: list[int]) -> EvalResult:
        if self._closed:
            raise RuntimeError("this SelfPlayBackend is closed")
        networks = list(networks)
        fitnesses, steps = self.fitnesses(networks, self.schedule(seeds))
        self._last_networks = networks
        return EvalResult(fitnesses, steps)

    def log_matches(self, network: Network, opponents: list[Network | str]) -> dict:
        """Win rate and mean point difference of ``network`` over the fixed log matches.

        Match ``i`` uses log seed ``i // 2``, side ``i % 2`` and opponent ``opponents[(i // 2) % len]``.
        """
        results = [
            self.play(network, opponents[(i // 2) % len(opponents)], self.log_seeds[i // 2], i % 2)
            for i in range(self.config.log_matches)
        ]
        n = len(results)
        return {"win_rate": math.fsum(r.win for r in results) / n, "point_difference": math.fsum(r.difference for r in results) / n}

    def after_generation(self, strategy, result: EvalResult) -> dict:
        """Log the generation best's win rates, then offer it to the hall of fame."""
        if self._last_networks is None:
            raise RuntimeError("after_generation() before evaluate(): there is no generation to take a champion from")
        f = np.asarray(result.fitnesses, dtype=np.float64)
        best = self._last_networks[int(np.argmax(np.where(np.isnan(f), -np.inf, f)))]
        vs_computer = self.log_matches(best, [COMPUTER])
        row = {"win_rate_computer": vs_computer["win_rate"], "point_difference_computer": vs_computer["point_difference"]}
        if len(self.hall_of_fame):
            vs_hof = self.log_matches(best, self.hall_of_fame.networks())
            row.update(win_rate_hall_of_fame=vs_hof["win_rate"], point_difference_hall_of_fame=vs_hof["point_difference"])
        else:
            row.update(win_rate_hall_of_fame=None, point_difference_hall_of_fame=None)
        row["hall_of_fame"] = len(self.hall_of_fame)  # its size while this generation was scored
        self.hall_of_fame.offer(strategy.generation - 1, best)
        self._last_networks = None
        return row

    def state_dict(self) -> dict:
        return {"hall_of_fame": self.hall_of_fame.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        """The state of :meth:`state_dict`, validated (a ValueError names the bad field; see
        :meth:`HallOfFame.load_state_dict`); its networks must fit this game's sizes."""
        if not isinstance(state, dict) or set(state) != {"hall_of_fame"}:
            found = f"the fields {sorted(state)}" if isinstance(state, dict) else type(state).__name__
            raise ValueError(f"a self-play state is an object with the one field 'hall_of_fame', found {found}")
        self.hall_of_fame.load_state_dict(state["hall_of_fame"], self.adapter.n_inputs, self.adapter.n_outputs)

    def close(self) -> None:
        self._closed = True
