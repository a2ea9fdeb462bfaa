"""The champions ggp ships, found by name: ``ggp play flappy_bird``, ``ggp eval pong``.

Each is a ``champion.json`` in this folder, trained by ``benchmarks/ship_champions.py`` with
NEAT's default configuration at a fixed seed; ``index.json`` records, per name, its file, env
id, seed, the command that trains it and its figures on the run's held-out seeds (never a
training, validation or confirmation seed). ``tests/agents/test_shipped_champions.py`` replays
each on those seeds and asserts the same figures.

:func:`find_champion` is how the command line reads a ``CHAMPION`` argument: a path to a
``champion.json`` or to a run directory holding one, else a shipped name.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import gymnasium as gym
import numpy as np

from ggp_agents.champion import Champion, load_champion
from ggp_agents.config import atomic_write_text
from ggp_agents.evaluation.serial import run_episode
from ggp_agents.training.seeds import heldout_seeds

__all__ = [
    "CHAMPIONS_DIR", "INDEX_FORMAT", "UnknownChampion", "find_champion", "heldout_figures", "read_index", "shipped", "shipped_names_hint",
    "write_index",
]

CHAMPIONS_DIR = Path(__file__).resolve().parent
INDEX_FORMAT = "ggp-shipped-champions"


class UnknownChampion(ValueError):
    """A ``CHAMPION`` argument that is neither an existing path nor a shipped name."""


def read_index() -> dict:
    """``index.json``: ``{"format", "format_version", "champions": {name: entry}}`` (empty if absent)."""
    path = CHAMPIONS_DIR / "index.json"
    if not path.exists():
        return {"format": INDEX_FORMAT, "format_version": 1, "champions": {}}
    return json.loads(path.read_text(encoding="utf-8"))


def write_index(index: dict) -> None:
    """Write ``index.json`` (to a temporary name, then renamed), names sorted."""
    data = {"format": INDEX_FORMAT, "format_version": 1, "champions": dict(sorted(index["champions"].items()))}
    atomic_write_text(CHAMPIONS_DIR / "index.json", json.dumps(data, indent=2) + "\n")


def shipped() -> dict[str, dict]:
    """Every shipped champion's index entry, by name."""
    return read_index()["champions"]


def find_champion(text: str | os.PathLike) -> Champion:
    """The champion a ``CHAMPION`` argument names: an existing ``champion.json`` or run directory
    holding one, else a shipped name (``flappy_bird``). Another existing path, or a missing
    ``*.json`` one, is :func:`~ggp_agents.champion.load_champion`'s FileNotFoundError; anything
    else is :class:`UnknownChampion` listing the shipped names."""
    path = Path(text)
    if path.is_file() or (path / "champion.json").is_file():
        return load_champion(path)
    entry = shipped().get(str(text))
    if entry is not None:
        return load_champion(CHAMPIONS_DIR / entry["file"])
    if path.exists() or path.suffix.lower() == ".json":
        return load_champion(path)  # its error says what is missing
    raise UnknownChampion(f"no champion {str(text)!r}: not an existing champion.json or run directory, nor a shipped name; {shipped_names_hint()}")


def shipped_names_hint() -> str:
    """``"shipped champions: flappy_bird (ggp/FlappyBird-v0), ..."`` for error messages."""
    names = ", ".join(f"{n} ({e['env_id']})" for n, e in shipped().items())
    return f"shipped champions: {names or 'none'}"


class _LastInfo(gym.Wrapper):
    """Keeps the last ``info`` of an episode (for its score)."""

    def reset(self, **kwargs):
        obs, self.last_info = self.env.reset(**kwargs)
        return obs, self.last_info

    def step(self, action):
        obs, reward, terminated, truncated, self.last_info = self.env.step(action)
        return obs, reward, terminated, truncated, self.last_info


def heldout_figures(champion: Champion, seed: int, episodes: int) -> dict:
    """The champion on the held-out seeds of a run with ``seed``: the seeds, each episode's fitness
    (the training fitness key's figure) and ``info["score"]``, their means (as the trainer takes them)."""
    fitness_key = (champion.data.get("heldout") or {}).get("fitness_key")
    env, adapter = champion.make_env()
    env = _LastInfo(env)
    seeds, fitnesses, scores = heldout_seeds(seed, episodes), [], []
    try:
        for s in seeds:
            fitnesses.append(run_episode(env, adapter, champion.network, s, fitness_key)[0])
            score = env.last_info.get("score")
            scores.append(score.item() if isinstance(score, np.generic) else score)
    finally:
        env.close()
    known = [float(x) for x in scores if x is not None]
    return {
        "seeds": seeds,
        "fitness_key": fitness_key,
        "fitness": fitnesses,
        "mean": float(np.mean(fitnesses)),
        "score": scores,
        "mean_score": float(np.mean(known)) if known else None,
    }
