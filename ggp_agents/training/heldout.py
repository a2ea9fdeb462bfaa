"""The champion's held-out episodes: its judgement at the end of a run, never cut by the time limit.

Played as training plays: with the compiled kernels, an env with a vector form plays each episode on
the batched backend (the same fitness as the serial loop, bit for bit; a champion's long episodes go
by guessed rounds), any other env on the serial loop. Either way an episode that raises is played once
more on a fresh env (:class:`~ggp_agents.evaluation.serial.RetryingEnv`'s rule), then reported.
"""

from __future__ import annotations

from ggp_agents.evaluation.batched import BatchedBackend
from ggp_agents.evaluation.core import EnvTask, EvaluationError
from ggp_agents.evaluation.serial import RetryingEnv, evaluate_candidate
from ggp_agents.network import Network
from ggp_envs import compiled

__all__ = ["play_heldout"]


def play_heldout(task: EnvTask, network: Network, seeds: list[int], env_id: str, fitness_key: str | None) -> tuple[list[float], int]:
    """``network``'s fitness on ``task`` for each of ``seeds``, and how many episodes were retried.

    A failure is an :class:`EvaluationError` that says champion.json is saved without held-out
    figures (the trainer writes it before these episodes)."""
    if not seeds:
        return [], 0
    if compiled.ENABLED and task.env.vector and not task.env.two_player:
        batched = BatchedBackend(task)
        try:
            return [float(batched.evaluate([network], [s]).fitnesses[0]) for s in seeds], batched.retries
        except EvaluationError as e:
            raise EvaluationError(f"the champion's held-out episodes on {env_id}: {e}; champion.json is saved, without held-out "
                                  "figures") from e
        finally:
            batched.close()
    runner = RetryingEnv(task.make)
    try:
        fitnesses = [runner.run(f"the champion's held-out episode on {env_id} (seed {s})", evaluate_candidate, network, [s],
                                fitness_key)[0] for s in seeds]
    except EvaluationError as e:
        raise EvaluationError(f"{e}; champion.json is saved, without held-out figures") from e
    finally:
        runner.close()
    return fitnesses, runner.retries
