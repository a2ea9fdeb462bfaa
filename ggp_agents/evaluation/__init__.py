"""Evaluation: from networks and seeds to fitnesses, on one of several backends.

- :mod:`~ggp_agents.evaluation.core`: the task (:class:`EnvTask`), the result, the errors;
- :mod:`~ggp_agents.evaluation.rollout`: the one lockstep rollout core every evaluator uses;
- :mod:`~ggp_agents.evaluation.serial`: one episode, one candidate, the serial backend;
- :mod:`~ggp_agents.evaluation.batched`: a whole generation in lockstep in this process;
- :mod:`~ggp_agents.evaluation.parallel`: a process pool; :mod:`~ggp_agents.evaluation.distributed`: Ray;
- :mod:`~ggp_agents.evaluation.backends`: the backend contract and :func:`make_backend`.
"""

from ggp_agents.evaluation.core import EnvTask, EvalResult, EvaluationError, FitnessKeyError
from ggp_agents.evaluation.serial import SerialBackend, evaluate_candidate, run_episode

__all__ = ["EnvTask", "EvalResult", "EvaluationError", "FitnessKeyError", "SerialBackend", "evaluate_candidate", "run_episode"]
