"""What every evaluation backend shares: the task it evaluates, its result, its errors.

An :class:`EnvTask` is everything a backend (or a worker process) needs to build its env:
the resolved env (:class:`~ggp_agents.envs.EnvRef`), the fitness key and the output
activation the networks were compiled with. Plain, picklable data.

**A time budget** (:func:`time_budget`): the trainer evaluates a generation inside
``with time_budget(deadline):``; the loops that step envs in this process (the lockstep core, the
batched backend's vector and slot phases) call :func:`check_time` once per step, and the process
and Ray backends wait for their workers no longer than :func:`time_left`. Past the deadline they
raise :class:`OutOfTime`, a ``BaseException`` like ``KeyboardInterrupt``, so no retry catches it;
busy workers are stopped. Outside a budget (workers, ``ggp eval``, the held-out run) nothing is cut.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from ggp_agents.envs import EnvRef, make_env, resolve
from ggp_agents.spaces import SpaceAdapter

__all__ = [
    "EnvTask", "EvalResult", "EvaluationError", "FitnessKeyError", "OutOfTime", "check_time", "episode_fitness", "missing_fitness_key",
    "time_budget", "time_left",
]


class EvaluationError(RuntimeError):
    """An evaluation failed in a way a retry did not fix; names the env and the candidate."""


class FitnessKeyError(ValueError):
    """The chosen ``fitness_key`` is not in the env's final ``info`` (a setting error, not retried)."""


class OutOfTime(BaseException):
    """The deadline of the :func:`time_budget` an evaluation runs in has passed: the evaluation is
    abandoned (not an error of the env: a ``BaseException``, so no retry catches it)."""


#: The budget evaluations in this thread run in: ``(deadline, clock)``, or None (no limit).
_BUDGET: ContextVar[tuple[float, Callable[[], float]] | None] = ContextVar("ggp_time_budget", default=None)


@contextlib.contextmanager
def time_budget(deadline: float | None, clock: Callable[[], float] = time.perf_counter) -> Iterator[None]:
    """Evaluations inside raise :class:`OutOfTime` once ``clock()`` reaches ``deadline`` (None: no limit).

    ``clock`` is the clock ``deadline`` is read on (a test may pass a counter, for a cut at a
    chosen step); see the module docstring for where the budget is checked.
    """
    token = _BUDGET.set(None if deadline is None else (float(deadline), clock))
    try:
        yield
    finally:
        _BUDGET.reset(token)


def check_time() -> None:
    """Raise :class:`OutOfTime` if the current :func:`time_budget` has run out (else nothing)."""
    budget = _BUDGET.get()
    if budget is not None and budget[1]() >= budget[0]:
        raise OutOfTime


def time_left() -> float | None:
    """Seconds left in the current :func:`time_budget`, None outside one; raises :class:`OutOfTime`
    when none are left."""
    budget = _BUDGET.get()
    if budget is None:
        return None
    left = budget[0] - budget[1]()
    if left <= 0:
        raise OutOfTime
    return left


def episode_fitness(total: float, info: dict, fitness_key: str | None, where: str) -> float:
    """An episode's fitness: its return ``total``, or ``info[fitness_key]`` at its end.

    A missing key is a :class:`FitnessKeyError` naming the env (``where``) and the keys it has.
    """
    if fitness_key is None:
        return total
    if fitness_key not in info:
        raise missing_fitness_key(fitness_key, info, where)
    return float(info[fitness_key])


def missing_fitness_key(fitness_key: str, keys, where: str) -> FitnessKeyError:
    """The error for a ``fitness_key`` that is not among an episode's final ``info`` ``keys``
    (a vector env's ``_key`` masks are not keys)."""
    keys = sorted(k for k in keys if not k.startswith("_"))
    return FitnessKeyError(f"fitness_key={fitness_key!r} is not in the final info of {where}: it has {keys or 'no keys'}")


@dataclass(frozen=True)
class EnvTask:
    """What it takes to evaluate networks on an env: plain data a worker can rebuild the env from.

    ``env_id`` is an id (resolved here, once) or an :class:`~ggp_agents.envs.EnvRef` already
    resolved; ``env`` is the resolved value and ``env_id``/``env_kwargs`` are read from it.
    """

    env_id: str | EnvRef
    env_kwargs: dict = field(default_factory=dict)
    fitness_key: str | None = None
    output_activation: str = "neat_sigmoid"
    env: EnvRef = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        ref = self.env_id if isinstance(self.env_id, EnvRef) else resolve(self.env_id, self.env_kwargs)
        object.__setattr__(self, "env", ref)
        object.__setattr__(self, "env_id", ref.env_id)
        object.__setattr__(self, "env_kwargs", dict(ref.env_kwargs))

    def make(self) -> tuple[gym.Env, SpaceAdapter]:
        """A fresh env of the task and the adapter of its spaces."""
        env = make_env(self.env)
        return env, SpaceAdapter(env.observation_space, env.action_space, self.output_activation)


@dataclass
class EvalResult:
    """One generation's evaluation: a fitness per network and the env steps spent."""

    fitnesses: np.ndarray
    steps: int
