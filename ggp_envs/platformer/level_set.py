"""Level sets: which levels a platformer's episodes play, said as data a trainer can record.

Both platformer envs describe the levels they play through two public methods, a small
duck-typed protocol that any env may offer (``ggp_agents`` reads it where present, and trains
every other env as before):

- ``env.level_set()``: JSON data with at least ``count`` (how many distinct levels the episodes
  draw from; None: unlimited), ``summary`` (one line for people, e.g. ``"generated levels 0-9
  (easy)"``) and ``unseen_kwargs`` (env arguments, overriding the env's own, whose episodes play
  levels apart from these; None when the env knows of no such set); the rest says which levels
  they are (level numbers, file paths and SHA-256 hashes of the level texts, generated indices
  and the difficulty).
- ``env.seed_level(seed)``: the label of the level ``env.reset(seed=seed)`` plays (an int: a
  shipped level's number or a generated level's index; a str: a level file's path, or
  ``"text:<hash>"`` for a level text), without playing it (and still after ``close()``). A
  trainer uses it to give a candidate's K episodes K different levels.

Each reset draws the episode's level index from ``self.np_random`` just after seeding it
(:func:`draw_index`), so ``seed_level`` and ``reset`` agree by construction; a set of one level
draws nothing (``ggp/Platformer-v0`` with one level plays exactly as before level sets).
"""

from __future__ import annotations

import hashlib
import numbers
import os
from dataclasses import asdict

import numpy as np
from gymnasium.utils import seeding

from .level import LEVELS, Level, resolve_level

__all__ = ["describe_generated", "describe_levels", "draw_index", "level_digest", "resolve_levels", "seed_rng"]


def seed_rng(seed: int) -> np.random.Generator:
    """The generator ``reset(seed=seed)`` seeds ``self.np_random`` with (Gymnasium's seeding)."""
    return seeding.np_random(seed)[0]


def draw_index(rng: np.random.Generator, n: int) -> int:
    """An episode's level index in ``range(n)``, drawn from ``rng`` (nothing drawn when ``n`` is 1)."""
    return int(rng.integers(n)) if n > 1 else 0


def level_digest(level: Level) -> str:
    """The first 16 hex digits of the SHA-256 of the level's text (:meth:`Level.to_text`): the same level, the same digest."""
    return hashlib.sha256(level.to_text().encode("utf-8")).hexdigest()[:16]


def _label(arg, level: Level):
    """How a level of a set is named in records: its number, its file's path, or ``text:<digest>``."""
    if isinstance(arg, numbers.Integral):
        return int(arg)
    if isinstance(arg, os.PathLike) or (isinstance(arg, str) and "\n" not in arg):
        return os.fspath(arg)
    return f"text:{level_digest(level)}"


def resolve_levels(level) -> tuple[tuple[Level, ...], tuple]:
    """The levels and their labels meant by ``PlatformerEnv(level=...)``: one level (anything
    :func:`~ggp_envs.platformer.level.resolve_level` takes) or a non-empty list or tuple of them.
    An empty list, a nested one, a level given twice or a bad item is a ValueError naming it."""
    if not isinstance(level, (list, tuple)):
        lv = resolve_level(level)
        return (lv,), (_label(level, lv),)
    choices = f"expected a non-empty list of levels, each one of {', '.join(map(str, LEVELS))}, a level file's path or a level text"
    if not level:
        raise ValueError(f"invalid level=[]: {choices}")
    levels, labels = [], []
    for i, item in enumerate(level):
        if isinstance(item, (list, tuple)):
            raise ValueError(f"invalid level={level!r}: item {i} is a list; {choices}")
        try:
            lv = resolve_level(item)
        except ValueError as e:
            raise ValueError(f"level={_short(level)}, item {i}: {e}") from None
        label = _label(item, lv)
        if label in labels:
            raise ValueError(f"invalid level={_short(level)}: level {label!r} is given twice (items {labels.index(label)} and {i})")
        levels.append(lv)
        labels.append(label)
    return tuple(levels), tuple(labels)


def _short(level) -> str:
    text = repr(level)
    return text if len(text) <= 120 else text[:117] + "..."


def describe_levels(levels: tuple[Level, ...], labels: tuple) -> dict:
    """:meth:`PlatformerEnv.level_set` of hand-made levels or level files."""
    items = []
    for lv, label in zip(levels, labels):
        item = {"level": label, "name": lv.name, "sha256": level_digest(lv)}
        items.append(item)
    shown = ", ".join(str(x) for x in labels[:10]) + (f", ... ({len(labels)} in all)" if len(labels) > 10 else "")
    return {"kind": "platformer levels", "count": len(levels), "summary": f"level{'s' if len(levels) > 1 else ''} {shown}",
            "levels": items, "unseen_kwargs": None}


def describe_generated(start: int, num_levels: int, difficulty, name: str | None) -> dict:
    """:meth:`PlatformerGenEnv.level_set`: indices ``start .. start+num_levels-1`` (``num_levels`` 0:
    ``start`` on, unlimited) of the generator at ``difficulty`` (a Difficulty; ``name`` its preset's, or None)."""
    kind = name or "custom difficulty"
    if num_levels:
        span = f"{start}" if num_levels == 1 else f"{start}-{start + num_levels - 1}"
        summary = f"generated level{'s' if num_levels > 1 else ''} {span} ({kind})"
        unseen = {"start_level": start + num_levels, "num_levels": 0}
    else:
        summary, unseen = f"generated levels {start} on, unlimited ({kind})", None
    fields = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(difficulty).items()}
    return {"kind": "generated", "count": num_levels or None, "summary": summary, "start_level": start, "num_levels": num_levels,
            "difficulty": name, "difficulty_fields": fields, "unseen_kwargs": unseen}
