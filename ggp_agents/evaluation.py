"""Evaluation in layers: one episode, one candidate over K seeds, a whole generation on a backend.

The layers (after gymnax's rollout):

- :func:`run_episode`: one network plays one episode from ``reset(seed=s)``; its fitness is the
  episode return or, with ``fitness_key``, ``info[fitness_key]`` at the episode's end.
- :func:`evaluate_candidate`: the mean over the generation's K seeds (every candidate of a
  generation faces the same seeds).
- a backend's ``evaluate(networks, seeds)``: the whole generation. :class:`SerialBackend` runs
  here; ``ggp_agents.backends`` has the process-pool and Ray backends. Every backend evaluates a
  candidate with the same :func:`evaluate_candidate` on an env of its own, so the fitnesses are
  identical whichever backend and however many workers.

An :class:`EnvTask` is everything a worker needs to build its env: plain, picklable data.
"""

from __future__ import annotations

import difflib
import importlib
import math
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from ggp_agents.network import Network
from ggp_agents.spaces import SpaceAdapter

__all__ = [
    "EnvTask",
    "EvaluationError",
    "FitnessKeyError",
    "SerialBackend",
    "evaluate_candidate",
    "make_env",
    "resolve_env_id",
    "run_episode",
]


class EvaluationError(RuntimeError):
    """An evaluation failed in a way a retry did not fix; names the env and the candidate."""


class FitnessKeyError(ValueError):
    """The chosen ``fitness_key`` is not in the env's final ``info`` (a setting error, not retried)."""


def resolve_env_id(env_id: str) -> gym.envs.registration.EnvSpec:
    """The registry spec of ``env_id`` (``"module:Id"`` imports ``module`` first).

    An unknown id is a ValueError that suggests the nearest registered ids.
    """
    if not isinstance(env_id, str) or not env_id:
        raise ValueError(f"invalid env id {env_id!r}: expected a registered Gymnasium id such as 'CartPole-v1'")
    name = env_id
    if ":" in env_id:
        module, name = env_id.split(":", 1)
        try:
            importlib.import_module(module)
        except ImportError as e:
            raise ValueError(f"cannot import module {module!r} for env id {env_id!r}: {e}") from None
    else:
        try:  # our games are always known by id
            importlib.import_module("ggp_envs")
        except ImportError:  # pragma: no cover
            pass
    if name not in gym.registry:
        close = difflib.get_close_matches(name, list(gym.registry), n=5, cutoff=0.5)
        hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        raise ValueError(f"unknown env id {name!r}{hint} (`ggp envs` lists the registered ids)")
    return gym.spec(name)


def make_env(env_id: str, env_kwargs: dict | None = None, render_mode: str | None = None) -> gym.Env:
    """``gym.make`` with our errors: unknown ids get suggestions, bad kwargs name the env.

    A two-player id (``ggp/pong_v0``) gives the game against the built-in computer paddle.
    """
    from ggp_agents.selfplay import is_two_player, make_versus_computer

    if is_two_player(env_id):
        return make_versus_computer(env_id, env_kwargs, render_mode)
    spec = resolve_env_id(env_id)
    kwargs = dict(env_kwargs or {})
    if render_mode is not None:
        kwargs["render_mode"] = render_mode
    try:
        return gym.make(spec.id, disable_env_checker=True, **kwargs)
    except (TypeError, ValueError) as e:
        raise ValueError(f"cannot make {spec.id} with arguments {env_kwargs!r}: {e}") from None


@dataclass(frozen=True)
class EnvTask:
    """What it takes to evaluate networks on an env: plain data a worker can rebuild the env from."""

    env_id: str
    env_kwargs: dict = field(default_factory=dict)
    fitness_key: str | None = None
    output_activation: str = "neat_sigmoid"

    def make(self) -> tuple[gym.Env, SpaceAdapter]:
        env = make_env(self.env_id, self.env_kwargs)
        return env, SpaceAdapter(env.observation_space, env.action_space, self.output_activation)


def run_episode(env: gym.Env, adapter: SpaceAdapter, network: Network, seed: int, fitness_key: str | None = None) -> tuple[float, int]:
    """Play one episode greedily from ``reset(seed=seed)``: ``(fitness, steps)``."""
    obs, info = env.reset(seed=int(seed))
    encode, decode, activate, step = adapter.encode, adapter.decode, network.activate, env.step
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = step(decode(activate(encode(obs))))
        total += float(reward)
        steps += 1
        if terminated or truncated:
            break
    if fitness_key is None:
        return total, steps
    if fitness_key not in info:
        raise FitnessKeyError(
            f"fitness_key={fitness_key!r} is not in the final info of {env.spec.id if env.spec else env}: "
            f"it has {sorted(info) or 'no keys'}"
        )
    return float(info[fitness_key]), steps


def evaluate_candidate(env, adapter, network: Network, seeds, fitness_key=None) -> tuple[float, int]:
    """Mean fitness of ``network`` over one episode per seed, and the env steps it took."""
    fitnesses, steps = [], 0
    for s in seeds:
        f, n = run_episode(env, adapter, network, s, fitness_key)
        fitnesses.append(f)
        steps += n
    return (math.fsum(fitnesses) / len(fitnesses) if fitnesses else float("nan")), steps


@dataclass
class EvalResult:
    """One generation's evaluation: a fitness per network and the env steps spent."""

    fitnesses: np.ndarray
    steps: int


class SerialBackend:
    """Evaluate a generation one candidate after another in this process."""

    name = "serial"

    def __init__(self, task: EnvTask, workers: int | None = None):
        self.task = task
        self.env, self.adapter = task.make()

    def evaluate(self, networks: list[Network], seeds: list[int], start: int = 0) -> EvalResult:
        """Fitness of each network in order; ``start`` numbers the candidates in error messages
        (a worker evaluating a chunk of a generation passes its offset)."""
        fitnesses, steps = np.empty(len(networks)), 0
        for i, net in enumerate(networks):
            try:
                fitnesses[i], n = evaluate_candidate(self.env, self.adapter, net, seeds, self.task.fitness_key)
            except FitnessKeyError:
                raise
            except Exception as first:  # one retry on a fresh env, then report
                try:
                    self._remake()
                    fitnesses[i], n = evaluate_candidate(self.env, self.adapter, net, seeds, self.task.fitness_key)
                except Exception as e:
                    raise EvaluationError(
                        f"evaluating candidate {start + i} on {self.task.env_id} failed twice: {e!r} (first: {first!r})"
                    ) from e
            steps += n
        return EvalResult(fitnesses, steps)

    def _remake(self) -> None:
        try:
            self.env.close()
        except Exception:  # a broken env may not close; the error to report is the first one
            pass
        self.env, self.adapter = self.task.make()

    def close(self) -> None:
        self.env.close()
