"""Starting a run from another run's population: a staged curriculum, or a population carried to a related env.

``train(env_id, init_from=RUN_DIR)`` (``ggp train ENV_ID --init-from RUN_DIR``) reads the newest
intact checkpoint of the run in ``RUN_DIR`` (:func:`read_source`) and starts the new run from the
population it holds (:meth:`ggp_agents.strategy.Strategy.start_from`), on the new run's env and
with its own seed. The source run must be of the same algorithm, its networks must fit the new
env (the same observation and action spaces, as ``config.json`` records them) and, by default, the
new run takes the source's algorithm config; a config given instead must keep its population size.

The new run is a run of its own: generation 0, a log, checkpoints and a champion of its own, and
``config.json`` names the source under ``init_from`` (its directory, run id, config hash,
generation, env id and arguments; the identity is part of the new run's config hash). The source
run is only read, never changed: an unreadable newest checkpoint there is passed over with a
warning, not set aside. A resume of the new run continues from the new run's own checkpoints and
does not need the source any more. Only the algorithm's state carries over: a self-play run's hall
of fame (the backend's state) starts empty.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ggp_agents.training.config import saved_algorithm_config
from ggp_agents.training.files import RunFiles

__all__ = ["Source", "check_algorithm", "check_spaces", "read_source"]


@dataclass(frozen=True)
class Source:
    """A run's population as another run starts from it (see the module docstring)."""

    run_dir: Path
    run_id: str | None
    config_hash: str | None
    generation: int
    env_id: str
    env_kwargs: dict
    algorithm: str
    algorithm_config: dict
    spaces: dict | None
    strategy: dict

    def record(self) -> dict:
        """What the new run's config.json says of its source."""
        return {"run_dir": str(self.run_dir), "run_id": self.run_id, "config_hash": self.config_hash, "generation": self.generation,
                "env_id": self.env_id, "env_kwargs": self.env_kwargs}


def read_source(path: str | os.PathLike) -> Source:
    """The population of the run in directory ``path`` at its newest intact checkpoint.

    A missing directory, one without a run (no config.json) or without a checkpoint is a
    FileNotFoundError, a config.json or checkpoint that does not read a ValueError, each naming
    the file."""
    run_dir = Path(path)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"init_from: run directory not found: {run_dir}")
    if not (run_dir / "config.json").exists():
        raise FileNotFoundError(f"init_from: {run_dir} holds no run (no config.json): give the directory of a run of `ggp train`")
    files = RunFiles(run_dir)
    meta = files.read_config()
    algorithm = meta["train"].get("algorithm")
    if not isinstance(algorithm, str):
        raise ValueError(f"{files.config_path}: field 'train.algorithm' must be a string, found {algorithm!r}")
    checkpoint = files.latest_checkpoint(set_aside=False)
    return Source(run_dir=run_dir.resolve(), run_id=meta.get("run_id"), config_hash=meta.get("config_hash"),
                  generation=int(checkpoint["generation"]), env_id=meta["env_id"], env_kwargs=meta["env_kwargs"], algorithm=algorithm,
                  algorithm_config=saved_algorithm_config(algorithm, meta["algorithm_config"]), spaces=meta.get("spaces"),
                  strategy=checkpoint["strategy"])


def check_algorithm(source: Source, algorithm: str) -> None:
    """A ValueError unless a run of ``algorithm`` can start from ``source``'s population."""
    if source.algorithm != algorithm:
        raise ValueError(f"init_from={str(source.run_dir)!r} is a {source.algorithm} run; a {algorithm} run cannot start from its "
                         f"population: train with algorithm={source.algorithm!r} (--algo {source.algorithm})")


def check_spaces(source: Source, spaces: dict, env_id: str) -> None:
    """A ValueError unless ``source``'s networks fit ``env_id``, whose agent spaces are ``spaces``."""
    if source.spaces is not None and source.spaces != spaces:
        raise ValueError(f"init_from={str(source.run_dir)!r} trained on {source.env_id}, whose spaces ({_brief(source.spaces)}) "
                         f"differ from {env_id}'s ({_brief(spaces)}): its networks do not fit this env (the spaces' shapes, sizes "
                         "and bounds must match)")


def _brief(signature: dict) -> str:
    """A space signature (:meth:`SpaceAdapter.signature`) in a few words: ``observation Box[4], action Discrete(2)``."""
    def one(space: dict) -> str:
        kind = space.get("type", "?")
        if kind == "Box":
            return f"Box{space.get('shape')}"
        if kind == "Discrete":
            return f"Discrete({space.get('n')})"
        return str(kind)
    return f"observation {one(signature.get('observation', {}))}, action {one(signature.get('action', {}))}"
