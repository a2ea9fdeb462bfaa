"""The platformer's observation: its layout (a declared table of names), the padded grid of tile
codes it reads its window from, and the scripted player that reads only it.

:class:`~ggp_envs.platformer.env.PlatformerEnv` builds the observation of a state from the code
grid made here (:class:`Codes`); its spec sheet tells what every entry means.
"""

from __future__ import annotations

import numpy as np

from .level import ROWS, SOLID, TILE, Level

__all__ = [
    "COIN_CODE", "DEADLY", "EMPTY", "ENEMY_VIEW_X", "ENEMY_VIEW_Y", "I_ENEMIES", "I_TILES", "N_TILES", "OBS_NAMES",
    "PAD_BOTTOM", "PAD_LEFT", "PAD_RIGHT", "PAD_TOP", "SOLID_CODE", "WIN_COLS", "WIN_ROWS", "Codes",
    "heuristic", "tile_at",
]

ENEMY_VIEW_X, ENEMY_VIEW_Y = 10 * TILE, 8 * TILE  # enemies inside this box are observed
WIN_ROWS = tuple(range(-3, 2))  # tile rows relative to the player's row (negative = above)
WIN_COLS = tuple(range(-1, 6))  # tile columns relative to the player's column (positive = ahead)
PAD_TOP, PAD_BOTTOM, PAD_LEFT, PAD_RIGHT = 4, 3, 2, 6  # padding of the code grid around the map
EMPTY, SOLID_CODE, DEADLY, COIN_CODE = 0.0, 1.0, -1.0, 0.5

OBS_NAMES = (
    ("vx", "vy", "on_ground", "height", "x_in_tile")
    + tuple(f"tile_r{dr:+d}_c{dc:+d}" for dr in WIN_ROWS for dc in WIN_COLS)
    + tuple(f"enemy{k}_{what}" for k in (1, 2) for what in ("dx", "dy", "present"))
)
N_TILES = len(WIN_ROWS) * len(WIN_COLS)
I_TILES = 5  # index of the first tile entry
I_ENEMIES = I_TILES + N_TILES


class Codes:
    """A level's padded grid of observation codes as it starts, one flat list row by row.

    ``pw`` is the padded width (``cols + PAD_LEFT + PAD_RIGHT``); tile (row, col) is entry
    :meth:`cell`. ``bare`` has no coins, ``start`` has them; ``items`` maps the cells of coins
    (``"o"``) and spikes (``"^"``) to their tile, ``blocks`` holds the cells of ``?`` blocks.
    """

    def __init__(self, level: Level):
        cols = level.cols
        self.pw = pw = cols + PAD_LEFT + PAD_RIGHT
        codes = [SOLID_CODE] * (pw * (ROWS + PAD_TOP + PAD_BOTTOM))
        grid = level.grid
        for c in range(cols):
            floor_below = False  # a solid tile at this row or below in this column
            for r in range(ROWS + PAD_BOTTOM - 1, -PAD_TOP - 1, -1):
                if r >= ROWS:
                    code = DEADLY
                elif r < 0:
                    code = EMPTY if floor_below else DEADLY
                elif grid[r][c] in SOLID:
                    floor_below = True
                    code = SOLID_CODE
                elif grid[r][c] == "^":
                    code = DEADLY
                else:
                    code = EMPTY if floor_below else DEADLY
                codes[(r + PAD_TOP) * pw + c + PAD_LEFT] = code
        self.bare = codes
        self.start = list(codes)
        for r, c in level.coins:
            self.start[self.cell(r, c)] = COIN_CODE
        self.items = {self.cell(r, c): "o" for r, c in level.coins}
        self.items.update({self.cell(r, c): "^" for r, c in level.spikes})
        self.blocks = frozenset(self.cell(r, c) for r, c in level.blocks)

    def cell(self, row: int, col: int) -> int:
        """Index of tile (row, col) in the padded code grid."""
        return (row + PAD_TOP) * self.pw + col + PAD_LEFT


def tile_at(obs: np.ndarray, dr: int, dc: int) -> float:
    """The tile-window entry ``dr`` rows below and ``dc`` columns ahead of the player's tile."""
    return obs[I_TILES + (dr - WIN_ROWS[0]) * len(WIN_COLS) + dc - WIN_COLS[0]]


def heuristic(obs: np.ndarray) -> int:
    """A scripted player that reads only the observation.

    It runs right. Standing, it jumps when a wall, a pit or spikes is within two tiles ahead or
    an enemy is 1.25..3 tiles in front at its height or below ahead, and backs off from an
    enemy closer than that. In the air it holds jump while rising only when a wall, a pit or an
    enemy is ahead (else the jump stays a short hop).
    """
    enemies = [
        (obs[k] * ENEMY_VIEW_X, obs[k + 1] * ENEMY_VIEW_Y) for k in (I_ENEMIES, I_ENEMIES + 3) if obs[k + 2] > 0.5
    ]
    if obs[2] < 0.5:  # in the air: hold jump while rising only to clear a wall, a pit or an enemy
        high = any(tile_at(obs, dr, dc) == SOLID_CODE for dr in (-2, -1, 0) for dc in (1, 2, 3))
        far = any(tile_at(obs, 1, dc) == DEADLY for dc in (0, 1, 2, 3))
        enemy = any(0.0 < dx < 5 * TILE and -2 * TILE < dy < 5 * TILE for dx, dy in enemies)
        return 4 if obs[1] < 0.0 and (high or far or enemy) else 3
    wall = any(tile_at(obs, dr, dc) == SOLID_CODE for dr in (0, -1) for dc in (1, 2))
    hazard = any(tile_at(obs, dr, dc) == DEADLY for dr in (0, 1) for dc in (1, 2))
    enemy = False
    for dx, dy in enemies:
        if 0.0 < dx < 1.25 * TILE and abs(dy) < TILE:  # too close to jump over: back off
            return 6
        if 0.0 < dx < 3 * TILE and abs(dy) < TILE or -TILE < dx < 5 * TILE and TILE < dy < 5 * TILE:
            enemy = True  # in front at the same height, or below ahead: jump (over or onto it)
    return 4 if wall or hazard or enemy else 3
