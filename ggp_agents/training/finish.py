"""The end of a training run: its champion written, played on held-out seeds, and the run's result.

:func:`finish_run` is the last step of the trainer's loop (:mod:`~ggp_agents.training.trainer`), after
the last generation's checkpoint. The champion is saved to ``champion.json`` before its held-out
episodes (if they fail, it is not lost), then again with their mean and spread; ``summary.json``
holds the :class:`~ggp_agents.training.result.TrainResult`. The run is *solved* only if the held-out
mean reaches the threshold, whatever stopped it. On an env that plays a set of levels the held-out
episodes play the held-out levels (:mod:`~ggp_agents.training.levels`).
"""

from __future__ import annotations

import numpy as np

from ggp_agents.champion import save_champion
from ggp_agents.config import atomic_write_text, strict_dumps
from ggp_agents.training.heldout import play_heldout
from ggp_agents.training.result import NoChampionError, TrainResult

__all__ = ["champion_fields", "finish_run"]


def finish_run(run, stopped_by: str) -> TrainResult:
    """The champion of ``run`` (the trainer's run state, after its last generation) saved, judged on held-out
    seeds and summed up; a :class:`NoChampionError` if no generation gave one."""
    strategy, cfg = run.strategy, run.cfg
    champion, fitness = run.champions.final()
    if champion is None and stopped_by == "time_limit":
        raise NoChampionError(
            f"the time limit ({cfg.time_limit:g} s) passed before the first generation on {run.env_id} finished, so there "
            f"is no champion yet; {run.run_dir} holds the run's settings and its generation-0 checkpoint: continue with "
            f"`ggp resume {run.run_dir} --time-limit SECONDS` and a longer limit"
        )
    if champion is None:
        raise NoChampionError(
            f"no candidate had a finite fitness on {run.env_id} in {strategy.generation} generation(s), so there is no champion"
        )
    network = strategy.network(champion)
    genome = strategy.candidate_to_data(champion)
    # saved before the held-out episodes: if they fail, the champion is not lost
    _save(run, network, genome, fitness, {"episodes": cfg.heldout_episodes, "mean": None, "std": None, "fitness_key": cfg.fitness_key})
    heldout, retries = [], 0
    if cfg.heldout_episodes:  # on a level set: the held-out levels
        heldout, retries = play_heldout(run.levels.heldout_task, network, run.streams.heldout(cfg.heldout_episodes), run.env_id,
                                        cfg.fitness_key)
    mean = float(np.mean(heldout)) if heldout else float("nan")
    std = float(np.std(heldout)) if heldout else float("nan")
    solved = None if run.threshold is None or not heldout else bool(mean >= run.threshold)
    figures = run.champions.figures(run.threshold)
    result = TrainResult(
        champion=champion,
        network=network,
        fitness=fitness,
        heldout_mean=mean,
        heldout_std=std,
        generations=strategy.generation,
        evaluations=run.evaluations,
        env_steps=run.env_steps,
        elapsed=run.elapsed,
        stopped_by=stopped_by,
        run_dir=run.run_dir,
        threshold=run.threshold,
        validation=figures["champion_validation"],
        confirmation=figures["champion_confirmation"],
        solved=solved,
        heldout_retries=retries,
        levels=run.level_record,
        retries=run.retries,
    )
    _save(run, network, genome, fitness, {"episodes": cfg.heldout_episodes, "mean": mean, "std": std, "fitness_key": cfg.fitness_key,
                                          "retries": retries})
    atomic_write_text(run.run_dir / "summary.json", strict_dumps(result.summary(), indent=2) + "\n")
    return result


def _save(run, network, genome, fitness: float, heldout: dict) -> None:
    """``champion.json`` of ``run``, with its held-out figures so far."""
    save_champion(run.run_dir / "champion.json", **champion_fields(run, network, genome, fitness, heldout))


def champion_fields(run, network, genome, fitness: float, heldout: dict | None) -> dict:
    """The fields of ``run``'s champion file (:func:`ggp_agents.champion.champion_data`) for ``network``."""
    return dict(
        algorithm=run.cfg.algorithm,
        env_id=run.env_id,
        env_kwargs=run.env_kwargs,
        adapter=run.adapter,
        network=network,
        genome=genome,
        fitness=fitness,
        heldout=heldout,
        seed=run.cfg.seed,
        generation=run.strategy.generation,
        run_id=run.files.run_id,
        config_hash=run.files.hash,
        max_episode_steps=run.task.env.step_cap,
        levels=run.level_record,
    )
