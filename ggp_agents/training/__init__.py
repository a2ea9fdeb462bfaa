"""Training by env id: the trainer loop and what it keeps.

- :mod:`~ggp_agents.training.config`: :class:`TrainConfig` and the algorithms;
- :mod:`~ggp_agents.training.seeds`: training, validation, confirmation and held-out seed streams;
- :mod:`~ggp_agents.training.champion_policy`: the champion, chosen on validation seeds, and the
  confirmation of the fitness threshold on fresh seeds;
- :mod:`~ggp_agents.training.files`: config.json, log.jsonl, checkpoints;
- :mod:`~ggp_agents.training.run_dir`: where a run writes (the default directory, new or empty ones only);
- :mod:`~ggp_agents.training.levels`: level sets, trained on and held out;
- :mod:`~ggp_agents.training.result`: :class:`TrainResult` and the log row of a generation;
- :mod:`~ggp_agents.training.trainer`: :func:`train`, :func:`resume` and the loop.
"""

from ggp_agents.training.config import ALGORITHMS, TrainConfig, algorithm_config
from ggp_agents.training.seeds import confirmation_seeds, generation_seeds, heldout_seeds, validation_seeds
from ggp_agents.training.trainer import TrainResult, resume, train

__all__ = [
    "ALGORITHMS", "TrainConfig", "TrainResult", "algorithm_config", "confirmation_seeds", "generation_seeds", "heldout_seeds", "resume",
    "train", "validation_seeds",
]
