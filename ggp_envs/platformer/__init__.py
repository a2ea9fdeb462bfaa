"""The platformer game: ``ggp/Platformer-v0`` (see :class:`PlatformerEnv` for its spec sheet).

``level.py`` reads the tile-map levels (package data in ``levels/``), ``env.py`` holds the
rules and physics, ``draw.py`` the pictures.
"""

from .env import PlatformerEnv, heuristic

__all__ = ["PlatformerEnv", "heuristic"]
