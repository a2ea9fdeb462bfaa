"""A tiny real training run for tests that read run directories (reports, comparisons)."""

from __future__ import annotations

from pathlib import Path

import ggp_agents


def train_small(path: Path, algorithm: str = "neat", env_id: str = "CartPole-v1", **kw) -> Path:
    """Train ``algorithm`` on ``env_id`` into ``path``: population 20, 3 generations, 1 episode, 3
    held-out episodes, no progress bar; ``kw`` overrides any of them. Returns ``path``."""
    settings = dict(pop_size=20, generations=3, episodes=1, heldout_episodes=3, out=path, progress=False)
    settings.update(kw)
    ggp_agents.train(env_id, algorithm, **settings)
    return path
