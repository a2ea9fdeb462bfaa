"""How to train: :class:`TrainConfig`, and the algorithms a run can use with their configs."""

from __future__ import annotations

from dataclasses import dataclass

from ggp_agents.cne import CNE, CNEConfig
from ggp_agents.config import Config, option
from ggp_agents.evaluation.backends import CHOICES
from ggp_agents.neat import NEAT, NEATConfig

__all__ = ["ALGORITHMS", "EARLIER_ALGORITHM_SETTINGS", "EARLIER_TRAIN_SETTINGS", "TrainConfig", "algorithm_config", "saved_algorithm_config"]

#: Algorithm names a run accepts, with each one's strategy class and config class.
ALGORITHMS = {"neat": (NEAT, NEATConfig), "cne": (CNE, CNEConfig)}


@dataclass(frozen=True)
class TrainConfig(Config):
    """How to train; the algorithm's own settings are its config (``NEATConfig``, ``CNEConfig``).

    Counts have upper bounds far past any run measured here (a million generations, 10,000
    episodes a candidate, 100,000 held-out episodes, 1,024 workers), so that a typo such as an
    extra zero or two is refused at once, naming the field and the range, before anything is
    allocated; what a population needs in memory is estimated and bounded by ``memory_limit_gb``
    (:mod:`ggp_agents.training.bounds`).
    """

    algorithm: str = option("neat", "the algorithm", choices=tuple(ALGORITHMS))
    generations: int | None = option(100, "stop after this many generations (None: no limit)", low=1, high=1_000_000)
    episodes: int = option(
        5, "episodes per candidate per generation (K); fitness is their mean (5: with 3, the platformer's level 2 met its bar "
        "within 15 minutes on 1 of 3 seeds, with 5 on 2 of 3, and every other game's bar as fast or faster, benchmarks/RESULTS.md)",
        low=1, high=10_000,
    )
    seed: int = option(0, "seed of the run: strategy, episode seeds, held-out seeds", low=0)
    fitness_threshold: float | None = option(
        None, "stop when the champion's mean on fresh confirmation seeds reaches this (see confirmation_episodes; "
        "None: the env's reward_threshold)"
    )
    fitness_key: str | None = option(None, "use info[key] at the end of an episode as its fitness instead of the return")
    time_limit: float | None = option(None, "stop after this many seconds of training (None: no limit)", low=0.0, low_open=True)
    backend: str = option(
        "auto", "where candidates are evaluated ('auto': batched where the env has an exact vector form, else process on "
        "the spare CPUs if there are two or more, else batched)", choices=CHOICES
    )
    workers: int | None = option(None, "worker processes or actors for process and ray (None: every CPU)", low=1, high=1024)
    address: str | None = option(None, "Ray cluster address for the ray backend ('auto', 'HOST:PORT'; None: a local instance)")
    worker_timeout: float | None = option(
        None, "seconds a process worker or Ray actor may spend on its share of a generation; past it the worker is "
        "replaced and its candidates retried alone, and one that times out again is an error naming the env and the "
        "candidate (None: no limit)", low=0.0, low_open=True,
    )
    max_episode_steps: int | None = option(
        10_000, "steps after which an episode of an env with no step limit of its own (no TimeLimit, as CliffWalking-v1) "
        "is truncated, on every backend and in the held-out run; an env with a limit keeps its own (None: no cap)", low=1,
        high=1_000_000_000,
    )
    heldout_episodes: int = option(20, "episodes on fresh seeds to evaluate the champion at the end", low=0, high=100_000)
    validation_episodes: int = option(
        20, "episodes on validation seeds the champion is chosen on (0: the best by training fitness, the first to reach it; "
        "20, as the held-out judgement: with 5, the best of hundreds of candidates on the same 5 seeds was often a lucky "
        "one, benchmarks/RESULTS.md)", low=0,
        high=10_000,
    )
    validation_top: int = option(
        3, "each generation, the top N by training fitness whose training fitness reaches the champion's validation "
        "mean are scored on the validation seeds; the best validation mean so far is the champion (0: the best by "
        "training fitness, a tie with it decided on the validation seeds)", low=0, high=10_000,
    )
    confirmation_episodes: int = option(
        20, "episodes on fresh confirmation seeds a champion whose validation mean reaches fitness_threshold plays; "
        "the run stops only if their mean reaches it too (0: stop when a generation's best training fitness reaches it)", low=0,
        high=10_000,
    )
    cover_levels: bool = option(
        True, "on an env that plays a set of N levels (the platformers), a stream's K episodes play min(K, N) distinct "
        "levels, seeds being passed over until a new level comes up (False: each seed's level as it falls)",
    )
    memory_limit_gb: float = option(
        8.0, "refuse a run whose population is estimated to need more memory than this, in GB (training/bounds.py)", low=0.0,
        low_open=True,
    )
    checkpoint_every: int = option(10, "generations between checkpoints", low=1, high=1_000_000)
    keep_checkpoints: int = option(3, "checkpoints kept on disk (older ones are deleted)", low=1, high=1_000)

    def __post_init__(self):
        super().__post_init__()
        if self.fitness_threshold is not None and self.fitness_threshold != self.fitness_threshold:
            raise ValueError("invalid TrainConfig.fitness_threshold=nan: expected a number (no fitness reaches NaN, so the run "
                             "would never stop on it; leave it unset for the env's reward_threshold)")


def algorithm_config(algorithm: str, config=None, pop_size: int | None = None):
    """The algorithm's validated config from a config object, a dict of fields or a .toml/.json path."""
    if algorithm not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algorithm!r}: expected one of {', '.join(ALGORITHMS)}")
    cls = ALGORITHMS[algorithm][1]
    cfg = cls() if config is None else cls.coerce(config, f"config for {algorithm}")
    if pop_size is not None:
        cfg = cfg.replace(pop_size=pop_size)
    return cfg


#: The TrainConfig fields a config.json written before they existed implies: that version's rules (the best by
#: training fitness, ties on validation; a stop on a generation's best training fitness; no step cap;
#: seeds not spread over a level set).
EARLIER_TRAIN_SETTINGS = {"validation_top": 0, "confirmation_episodes": 0, "max_episode_steps": None, "cover_levels": False}

#: Per algorithm, the fields a saved config written before they existed implies: that version's rules
#: (NEAT's weight mutation changing every weight of a genome).
EARLIER_ALGORITHM_SETTINGS = {"neat": {"weights_per_mutation": None}}


def saved_algorithm_config(algorithm: str, fields: dict) -> dict:
    """A run's saved algorithm config (config.json's ``algorithm_config``) with the fields it predates
    set as that version ran them (:data:`EARLIER_ALGORITHM_SETTINGS`), so that a resume goes on by
    the rules the run started with."""
    return {**EARLIER_ALGORITHM_SETTINGS.get(algorithm, {}), **fields}
