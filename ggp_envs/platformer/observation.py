"""The platformer's observation: its layouts (v0's and v1's, declared tables of names), the padded
grid of tile codes it reads its window from, and the scripted player that reads only it.

:class:`~ggp_envs.platformer.env.PlatformerEnv` builds the observation of a state from the code
grid made here (:class:`Codes`); its spec sheet tells what every entry means.
"""

from __future__ import annotations

import numpy as np

from .level import ROWS, SOLID, TILE, Level

__all__ = [
    "COIN_CODE", "DEADLY", "EMPTY", "ENEMY_VIEW_X", "ENEMY_VIEW_Y", "ENEMY_VMAX", "I_ENEMIES", "I_TILES", "LAYOUTS",
    "N_TILES", "OBS_NAMES", "PAD_BOTTOM", "PAD_LEFT", "PAD_RIGHT", "PAD_TOP", "SOLID_CODE", "V0", "V1", "WIN_COLS",
    "WIN_ROWS", "Codes", "Layout", "heuristic", "layout_of", "tile_at",
]

ENEMY_VIEW_X, ENEMY_VIEW_Y = 10 * TILE, 8 * TILE  # enemies inside this box are observed
ENEMY_VMAX = 33.0  # px/s, an enemy's top speed (30 px/s + 10 %): v1's enemy vx is its velocity / this
PAD_TOP, PAD_BOTTOM, PAD_LEFT, PAD_RIGHT = 4, 3, 2, 9  # padding of the code grid around the map
EMPTY, SOLID_CODE, DEADLY, COIN_CODE = 0.0, 1.0, -1.0, 0.5
I_TILES = 5  # index of the first tile entry


class Layout:
    """Where each entry of an observation is: the player's five numbers, a window of tiles (``rows``
    relative to the player's row, negative above; ``cols`` relative to its column, positive ahead)
    and the two nearest enemies, ``enemy_fields`` each."""

    def __init__(self, version: int, rows: range, cols: range, enemy_fields: tuple[str, ...]):
        self.version, self.rows, self.cols, self.enemy_fields = version, tuple(rows), tuple(cols), enemy_fields
        self.n_tiles = len(self.rows) * len(self.cols)
        self.i_enemies = I_TILES + self.n_tiles
        self.names = (
            ("vx", "vy", "on_ground", "height", "x_in_tile")
            + tuple(f"tile_r{dr:+d}_c{dc:+d}" for dr in self.rows for dc in self.cols)
            + tuple(f"enemy{k}_{what}" for k in (1, 2) for what in enemy_fields)
        )
        enemy_low = [0.0 if what == "present" else -1.0 for what in enemy_fields]
        self.low = [-1.0, -1.0, 0.0, 0.0, 0.0] + [-1.0] * self.n_tiles + enemy_low * 2
        self.present = enemy_fields.index("present")  # offset of "present" in an enemy's fields
        self.enemy_velocity = "vx" in enemy_fields

    def tile_index(self, dr: int, dc: int) -> int:
        """Index of the tile-window entry ``dr`` rows below and ``dc`` columns ahead of the player's tile."""
        return I_TILES + (dr - self.rows[0]) * len(self.cols) + dc - self.cols[0]


#: v0's observation (46 entries): a 5 x 7 tile window, enemies as (dx, dy, present).
V0 = Layout(0, range(-3, 2), range(-1, 6), ("dx", "dy", "present"))
#: v1's observation (63 entries): the window reaches 8 columns ahead (a running jump's length) and each
#: enemy has its velocity, which v0 left out (an enemy walks either way from its random start).
V1 = Layout(1, range(-3, 2), range(-1, 9), ("dx", "dy", "vx", "present"))
LAYOUTS = {len(layout.names): layout for layout in (V0, V1)}

# v0's layout as module names (what the tests and tools of v0 read)
WIN_ROWS, WIN_COLS = V0.rows, V0.cols
OBS_NAMES, N_TILES, I_ENEMIES = V0.names, V0.n_tiles, V0.i_enemies


def layout_of(obs) -> Layout:
    """The layout of a platformer observation, told by its length (46: v0, 63: v1)."""
    try:
        return LAYOUTS[len(obs)]
    except KeyError:
        raise ValueError(f"a platformer observation has {', '.join(map(str, LAYOUTS))} entries, not {len(obs)}") from None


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
    """The tile-window entry ``dr`` rows below and ``dc`` columns ahead of the player's tile (v0 or v1)."""
    return obs[layout_of(obs).tile_index(dr, dc)]


def heuristic(obs: np.ndarray) -> int:
    """A scripted player that reads only the observation.

    It runs right. Standing, it jumps when a wall, a pit or spikes is within two tiles ahead or
    an enemy is 1.25..3 tiles in front at its height or below ahead, and backs off from an
    enemy closer than that. In the air it holds jump while rising only when a wall, a pit or an
    enemy is ahead (else the jump stays a short hop). It reads v0's and v1's observations alike
    (:func:`layout_of`), and v1's enemy velocities not at all.
    """
    layout = layout_of(obs)
    stride, present = len(layout.enemy_fields), layout.present
    enemies = [
        (obs[k] * ENEMY_VIEW_X, obs[k + 1] * ENEMY_VIEW_Y)
        for k in (layout.i_enemies, layout.i_enemies + stride) if obs[k + present] > 0.5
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
