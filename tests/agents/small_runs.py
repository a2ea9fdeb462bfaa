"""A tiny real training run for tests that read run directories (reports, comparisons), and reading a run's log."""

from __future__ import annotations

import json
from pathlib import Path

import ggp_agents


def train_small(path: Path, algorithm: str = "neat", env_id: str = "CartPole-v1", **kw) -> Path:
    """Train ``algorithm`` on ``env_id`` into ``path``: population 20, 3 generations, 1 episode, 3
    held-out episodes, no progress bar; ``kw`` overrides any of them. Returns ``path``."""
    settings = dict(pop_size=20, generations=3, episodes=1, heldout_episodes=3, out=path, progress=False)
    settings.update(kw)
    ggp_agents.train(env_id, algorithm, **settings)
    return path


#: the log columns that time a generation (they differ between two runs of the same seed)
TIMING = ("evals_per_s", "steps_per_s", "seconds", "elapsed")


def read_log(run_dir) -> list[dict]:
    """The rows of a run's ``log.jsonl``."""
    return [json.loads(line) for line in (Path(run_dir) / "log.jsonl").read_text(encoding="utf-8").splitlines()]


def untimed(rows) -> str:
    """The log without its timing columns, as text (so NaN compares equal to NaN)."""
    return json.dumps([{k: v for k, v in row.items() if k not in TIMING} for row in rows])
