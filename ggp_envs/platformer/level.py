"""Platformer levels: text tile maps shipped as package data, parsed into plain Python data.

A level file (``levels/level<N>.txt``) holds header lines, then the map, 15 rows of equal width,
one character per 16x16-pixel tile (row 0 at the top):

====  ======================================================================
char  tile
====  ======================================================================
``.``  empty (sky)
``X``  ground (solid)
``B``  brick (solid)
``H``  hard block, e.g. stairs (solid)
``P``  pipe (solid; drawn green)
``?``  question block (solid; bumping it from below once gives a coin)
``o``  coin (collected by touching it)
``^``  spikes (not solid; touching the lower half of the cell kills)
``e``  a walking enemy, standing in this cell (the cell itself is empty)
``S``  player start, standing in this cell (exactly one)
``F``  goal flag pole, drawn from this cell down to the ground (exactly one)
====  ======================================================================

Header lines come first: ``@name <text>`` and ``@time <steps>`` (the level's time limit in
env steps); lines starting with ``;`` are comments.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources

__all__ = ["TILE", "ROWS", "LEVELS", "SOLID", "Level", "load_level", "parse_level"]

TILE = 16  # pixels per tile side
ROWS = 15  # map height in tiles (= the 240-pixel frame)
LEVELS = (1, 2, 3)  # valid ``level=`` arguments
SOLID = frozenset("XBHP?")  # characters that are solid tiles


@dataclass(frozen=True)
class Level:
    """One parsed level; every field is plain data (tuples, ints, strings)."""

    number: int
    name: str
    time_limit: int  # env steps
    grid: tuple[str, ...]  # ROWS strings of equal length, the map as written
    start: tuple[int, int]  # (row, col) of "S"
    flag: tuple[int, int]  # (row, col) of "F"
    enemies: tuple[tuple[int, int], ...]  # (row, col) of every "e", sorted by column
    coins: tuple[tuple[int, int], ...]  # (row, col) of every "o"
    blocks: tuple[tuple[int, int], ...]  # (row, col) of every "?"
    spikes: tuple[tuple[int, int], ...]  # (row, col) of every "^"
    rects: tuple[tuple[int, int, int, int], ...]  # solid tiles merged: (col0, row0, col1, row1), ends exclusive

    @property
    def cols(self) -> int:
        return len(self.grid[0])

    def solid(self, row: int, col: int) -> bool:
        """Whether tile (row, col) is solid; left/right of the map is solid, above and below is not."""
        if col < 0 or col >= self.cols:
            return True
        if row < 0 or row >= ROWS:
            return False
        return self.grid[row][col] in SOLID


def merge_solids(grid: tuple[str, ...]) -> tuple[tuple[int, int, int, int], ...]:
    """Cover the solid tiles with few rectangles: runs per row, then equal runs merged downwards."""
    runs_by_row = []
    for line in grid:
        runs, col = [], 0
        while col < len(line):
            if line[col] in SOLID:
                start = col
                while col < len(line) and line[col] in SOLID:
                    col += 1
                runs.append((start, col))
            else:
                col += 1
        runs_by_row.append(runs)
    rects = []
    open_rects: dict[tuple[int, int], int] = {}  # (col0, col1) -> first row
    for row, runs in enumerate(runs_by_row + [[]]):
        current = set(runs)
        for key in list(open_rects):
            if key not in current:
                rects.append((key[0], open_rects.pop(key), key[1], row))
        for key in runs:
            open_rects.setdefault(key, row)
    return tuple(sorted(rects, key=lambda r: (r[1], r[0])))


def parse_level(text: str, number: int = 0) -> Level:
    """Parse a level file's text; raises ValueError naming the problem."""
    name, time_limit, rows = f"level {number}", None, []
    for raw in text.splitlines():
        line = raw.rstrip()
        if not line or line.startswith(";"):
            continue
        if line.startswith("@"):
            key, _, value = line[1:].partition(" ")
            if key == "name":
                name = value.strip()
            elif key == "time":
                time_limit = int(value)
            else:
                raise ValueError(f"level {number}: unknown header @{key}; expected @name or @time")
            continue
        rows.append(line)
    if len(rows) != ROWS:
        raise ValueError(f"level {number}: expected {ROWS} map rows, got {len(rows)}")
    if len({len(r) for r in rows}) != 1:
        raise ValueError(f"level {number}: map rows have different lengths {sorted({len(r) for r in rows})}")
    if time_limit is None or time_limit <= 0:
        raise ValueError(f"level {number}: missing or non-positive @time header")
    found: dict[str, list[tuple[int, int]]] = {ch: [] for ch in "SFeo?^"}
    for r, line in enumerate(rows):
        for c, ch in enumerate(line):
            if ch in found:
                found[ch].append((r, c))
            elif ch not in SOLID and ch != ".":
                raise ValueError(f"level {number}: unknown tile {ch!r} at row {r}, column {c}")
    for ch in "SF":
        if len(found[ch]) != 1:
            raise ValueError(f"level {number}: expected exactly one {ch!r}, found {len(found[ch])}")
    grid = tuple(rows)
    return Level(
        number=number,
        name=name,
        time_limit=time_limit,
        grid=grid,
        start=found["S"][0],
        flag=found["F"][0],
        enemies=tuple(sorted(found["e"], key=lambda rc: (rc[1], rc[0]))),
        coins=tuple(found["o"]),
        blocks=tuple(found["?"]),
        spikes=tuple(found["^"]),
        rects=merge_solids(grid),
    )


@functools.lru_cache(maxsize=None)
def load_level(number: int) -> Level:
    """Level ``number`` (one of :data:`LEVELS`) read from the package data."""
    if isinstance(number, bool) or not isinstance(number, int) or number not in LEVELS:
        raise ValueError(f"invalid level={number!r}: expected one of {', '.join(map(str, LEVELS))}")
    text = resources.files(__package__).joinpath("levels", f"level{number}.txt").read_text(encoding="utf-8")
    return parse_level(text, number)
