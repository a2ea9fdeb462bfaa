"""What a run produces: :class:`TrainResult`, the log row of a generation (:func:`log_row`), and
:class:`NoChampionError` for a run that ends without a champion."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ggp_agents.evaluation.core import EvaluationError

__all__ = ["NoChampionError", "TrainResult", "log_row"]


class NoChampionError(EvaluationError):
    """A run ended without a champion: no candidate had a finite fitness, or the time limit passed
    before the first generation finished."""


@dataclass
class TrainResult:
    """What a run produced.

    ``fitness`` is the champion's training fitness, ``validation`` its mean on the validation
    seeds it was chosen on, ``confirmation`` its mean on the confirmation seeds (None when not
    measured); ``solved`` is True only when the held-out mean reaches ``threshold``, None when there
    is no threshold or no held-out figure. ``retries``: the evaluations the backend tried again after
    a failure over the whole run (resumes included); ``heldout_retries``: the held-out episodes'.
    """

    champion: Any
    network: Any
    fitness: float
    heldout_mean: float
    heldout_std: float
    generations: int
    evaluations: int
    env_steps: int
    elapsed: float
    stopped_by: str
    run_dir: Path
    threshold: float | None = None
    validation: float | None = None
    confirmation: float | None = None
    solved: bool | None = None
    heldout_retries: int = 0
    levels: dict | None = None  # the training, validation and held-out levels (RunLevels.record), None without a level set
    retries: int = 0

    def summary(self) -> dict:
        return {
            "fitness": self.fitness,
            "champion_validation": self.validation,
            "champion_confirmation": self.confirmation,
            "heldout_mean": self.heldout_mean,
            "heldout_std": self.heldout_std,
            "heldout_retries": self.heldout_retries,
            "retries": self.retries,
            "threshold": self.threshold,
            "solved": self.solved,
            "generations": self.generations,
            "evaluations": self.evaluations,
            "env_steps": self.env_steps,
            "elapsed": self.elapsed,
            "stopped_by": self.stopped_by,
            "levels": self.levels,
        }


def log_row(generation: int, networks, result, seconds: float, metrics: dict, totals: dict) -> dict:
    """A generation's line of ``log.jsonl``: its fitness figures, the champion's (training, validation,
    confirmation, and whether that confirms the threshold: None without confirmation), the
    strategy's metrics, network sizes, the run's totals and rates, and ``retries``: the evaluations
    the backend tried again in this generation (training, validation and confirmation)."""
    f = np.asarray(result.fitnesses, dtype=np.float64)
    finite = f[np.isfinite(f)]
    stat = (lambda fn: float(fn(finite))) if finite.size else (lambda fn: float("nan"))
    return {
        "generation": generation,
        "best": stat(np.max),
        "mean": stat(np.mean),
        "std": stat(np.std),
        "min": stat(np.min),
        "best_so_far": totals["best_so_far"],
        "champion_fitness": totals["champion_fitness"],
        "champion_validation": totals["champion_validation"],
        "champion_confirmation": totals["champion_confirmation"],
        "threshold_confirmed": totals["threshold_confirmed"],
        "species": metrics.get("species"),
        "species_sizes": metrics.get("species_sizes"),
        "compatibility_threshold": metrics.get("compatibility_threshold"),
        "hidden_nodes_mean": float(np.mean([n.n_nodes - n.n_outputs for n in networks])),
        "connections_mean": float(np.mean([n.n_connections for n in networks])),
        "evaluations": totals["evaluations"],
        "env_steps": totals["env_steps"],
        "retries": totals["retries"],
        "evals_per_s": len(networks) / seconds if seconds > 0 else None,
        "steps_per_s": result.steps / seconds if seconds > 0 else None,
        "seconds": seconds,
        "elapsed": totals["elapsed"],
    }
