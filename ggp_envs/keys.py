"""Keyboard mappings as data: :func:`key_bindings` builds a game's ``get_keys_to_action()``.

The form is the one :func:`gymnasium.utils.play.play` expects: ``{sorted tuple of pygame key
codes: action}``. pygame is imported on the first call. The window loop that plays them is
:mod:`ggp_envs.keyboard`.
"""

from __future__ import annotations

from itertools import product
from typing import Any

import numpy as np

from ggp_envs.canvas import load_pygame

__all__ = ["key_bindings"]


def key_bindings(*bindings: tuple) -> dict[tuple[int, ...], Any]:
    """``{sorted tuple of pygame key codes: action}`` from ``(action, group, group, ...)`` bindings.

    A group is a sequence of alternative keys, named as pygame's ``K_`` constants without the
    prefix (``"UP"``, ``"SPACE"``, ``"LSHIFT"``, ``"w"``); a binding maps every combination of one
    key from each of its groups to its action: ``(2, ["RIGHT"], ["UP", "SPACE"])`` is Right+Up and
    Right+Space. A combination bound to two different actions, or an unknown key name, is a ValueError.
    """
    pygame = load_pygame()
    mapping: dict[tuple[int, ...], Any] = {}
    for action, *groups in bindings:
        codes = []
        for group in groups:
            unknown = [k for k in group if not hasattr(pygame, f"K_{k}")]
            if unknown:
                raise ValueError(f"unknown key name(s) {unknown}: expected pygame K_ constant names without K_, e.g. 'UP', 'SPACE', 'w'")
            codes.append([getattr(pygame, f"K_{k}") for k in group])
        for combo in product(*codes):
            key = tuple(sorted(set(combo)))
            if key in mapping and not _same_action(mapping[key], action):
                raise ValueError(f"keys {key} are bound to two actions, {mapping[key]!r} and {action!r}")
            mapping[key] = action
    return mapping


def _same_action(a, b) -> bool:
    return bool(np.array_equal(a, b))
