"""Evaluation in layers (after gymnax's rollout): one episode, one candidate over K seeds, a generation.

- :func:`run_episode`: one network plays one episode from ``reset(seed=s)``, greedily; the
  one-row case of the lockstep core (:func:`~ggp_agents.evaluation.rollout.lockstep`). Its
  fitness is the episode return or, with ``fitness_key``, ``info[fitness_key]`` at its end.
- :func:`evaluate_candidate`: the mean over the generation's K seeds (every candidate of a
  generation faces the same seeds), ``math.fsum`` of the episode fitnesses over K.
- :class:`SerialBackend`: a whole generation, one candidate after another, in this process.
  Every other backend reproduces its fitnesses bit for bit.
- :class:`RetryingEnv`: the retry rule (once more on a fresh env, then an error) that the serial
  backend, the held-out run and ``ggp eval`` share.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from ggp_agents.evaluation.core import EnvTask, EvalResult, EvaluationError, FitnessKeyError, episode_fitness
from ggp_agents.evaluation.rollout import lockstep
from ggp_agents.network import Network
from ggp_agents.spaces import SpaceAdapter

__all__ = ["RetryingEnv", "SerialBackend", "evaluate_candidate", "run_episode"]


def run_episode(env: gym.Env, adapter: SpaceAdapter, network: Network, seed: int, fitness_key: str | None = None) -> tuple[float, int]:
    """Play one episode greedily from ``reset(seed=seed)``: ``(fitness, steps)``."""
    obs, _ = env.reset(seed=int(seed))
    encode, decode, activate = adapter.encode, adapter.decode, network.activate
    where = env.spec.id if env.spec else str(env)
    ended = []

    def finish(row: int, total: float, steps: int, info: dict) -> None:
        ended.append((episode_fitness(total, info, fitness_key, where), steps))

    state = network.initial_state()  # a recurrent network's, from 0.0 at the episode's start; None otherwise
    lockstep([0], [env.step], [obs], lambda rows, obs: [decode(activate(encode(obs[0]), state))], finish)
    return ended[0]


def evaluate_candidate(env, adapter, network: Network, seeds, fitness_key=None) -> tuple[float, int]:
    """Mean fitness of ``network`` over one episode per seed, and the env steps it took."""
    fitnesses, steps = [], 0
    for s in seeds:
        f, n = run_episode(env, adapter, network, s, fitness_key)
        fitnesses.append(f)
        steps += n
    return (math.fsum(fitnesses) / len(fitnesses) if fitnesses else float("nan")), steps


class RetryingEnv:
    """An env that is made afresh after a failure: the one retry rule of ggp's evaluation in this process.

    ``run(what, play, *args)`` returns ``play(env, adapter, *args)``; if that raises, the env is
    closed (as far as it can be), made again with ``make()`` and ``play`` tried once more, then the
    failure is an :class:`~ggp_agents.evaluation.core.EvaluationError` ("``what`` failed twice:
    ..."). A missing
    ``fitness_key`` (:class:`~ggp_agents.evaluation.core.FitnessKeyError`) is a setting to fix
    and is raised at once; Ctrl-C is never caught. The serial backend's candidates, the trainer's
    held-out episodes and ``ggp eval``/``ggp play``'s episodes all go through it. ``retries``
    counts the plays tried again, ``last_error`` is the failure that caused the last one.
    """

    def __init__(self, make):
        self.make = make
        self.env, self.adapter = make()
        self.retries = 0
        self.last_error: Exception | None = None

    def run(self, what: str, play, *args):
        try:
            return play(self.env, self.adapter, *args)
        except FitnessKeyError:
            raise
        except Exception as e:  # once more on a fresh env, then report
            first = self.last_error = e
        self.retries += 1
        try:
            self.remake()
            return play(self.env, self.adapter, *args)
        except FitnessKeyError:
            raise
        except Exception as e:
            raise EvaluationError(f"{what} failed twice: {e!r} (first: {first!r})") from e

    def remake(self) -> None:
        try:
            self.env.close()
        except Exception:  # a broken env may not close; the error to report is the first one
            pass
        self.env, self.adapter = self.make()

    def close(self) -> None:
        self.env.close()


class SerialBackend:
    """Evaluate a generation one candidate after another in this process.

    A candidate whose evaluation raises is tried once more on a freshly made env
    (:class:`RetryingEnv`), then reported as :class:`~ggp_agents.evaluation.core.EvaluationError`
    naming the env and the candidate; a missing ``fitness_key`` is a setting to fix and is raised
    at once. ``retries``: the candidates tried again since the backend was made.
    """

    name = "serial"

    def __init__(self, task: EnvTask, workers: int | None = None):
        self.task = task
        self._env = RetryingEnv(task.make)

    @property
    def env(self) -> gym.Env:
        return self._env.env

    @property
    def adapter(self) -> SpaceAdapter:
        return self._env.adapter

    @property
    def retries(self) -> int:
        return self._env.retries

    def evaluate(self, networks: list[Network], seeds: list[int], start: int = 0) -> EvalResult:
        """Fitness of each network in order; ``start`` numbers the candidates in error messages
        (a worker evaluating a chunk of a generation passes its offset)."""
        fitnesses, steps = np.empty(len(networks)), 0
        key, env_id = self.task.fitness_key, self.task.env_id
        for i, net in enumerate(networks):
            fitnesses[i], n = self._env.run(f"evaluating candidate {start + i} on {env_id}", evaluate_candidate, net, seeds, key)
            steps += n
        return EvalResult(fitnesses, steps)

    def close(self) -> None:
        self._env.close()
