"""Platformer levels: text tile maps (package data, or your own files), parsed into plain Python data.

A level text holds header lines, then the map: exactly 15 rows of equal width (at least 20
columns, the width of the 320-pixel frame, and at most 4096), one character per 16x16-pixel tile,
row 0 at the top:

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
``F``  goal flag pole, drawn from this cell down to the ground (exactly one, right of ``S``)
====  ======================================================================

Header lines come before the map: ``@time <steps>`` (required: the level's time limit in env
steps, a positive integer) and ``@name <text>`` (optional); lines starting with ``;`` are
comments and blank lines are skipped. Left and right of the map are walls; above it is open
sky; below it is the pit the player dies in. Every error names the line (and the file) at fault.

:func:`resolve_level` turns what ``PlatformerEnv(level=...)`` accepts into a :class:`Level`:
one of :data:`LEVELS` (the shipped ``levels/level<N>.txt``), a file path, a level text (a
string with newlines) or a :class:`Level`; :meth:`Level.to_text` writes a level back as text.
"""

from __future__ import annotations

import functools
import numbers
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

__all__ = ["TILE", "ROWS", "MIN_COLS", "MAX_COLS", "LEVELS", "SOLID", "TILES", "Level", "load_level", "parse_level",
           "resolve_level"]

TILE = 16  # pixels per tile side
ROWS = 15  # map height in tiles (= the 240-pixel frame)
MIN_COLS = 20  # map width in tiles, at least the 320-pixel frame
MAX_COLS = 4096
LEVELS = (1, 2, 3)  # the shipped levels, valid ``level=`` numbers
SOLID = frozenset("XBHP?")  # characters that are solid tiles
TILES = ".XBHP?o^eSF"  # every character a map may hold


@dataclass(frozen=True)
class Level:
    """One parsed level; every field is plain data (tuples, ints, strings), so it pickles."""

    number: int  # 1, 2, 3 for the shipped levels, the level index for generated ones, 0 otherwise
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
    source: str = ""  # where it was read from: a file path, "level text", or "" (shipped or generated)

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

    @functools.cached_property
    def standing_spots(self) -> tuple[tuple[int, int], ...]:
        """Where an episode with ``start="random"`` may begin: ``(row, col)`` of every tile a player can
        stand in, from the start's column to 3 columns before the flag's, in column then row order:
        not solid, no spikes, a solid tile below it and none above (head room), and no enemy within
        2 columns (a walker is never met at once). The start tile is one of them."""
        grid, (_, first), (_, flag) = self.grid, self.start, self.flag
        near_enemy = {c + d for _, c in self.enemies for d in range(-2, 3)}
        spots = []
        for col in range(first, flag - 2):
            if col in near_enemy and col != first:
                continue
            for row in range(1, ROWS - 1):
                here = grid[row][col]
                if here not in SOLID and here != "^" and grid[row + 1][col] in SOLID and grid[row - 1][col] not in SOLID:
                    spots.append((row, col))
        if self.start not in spots:
            spots.insert(0, self.start)
        return tuple(spots)

    def to_text(self) -> str:
        """The level as a level text: ``parse_level(level.to_text(), level.number)`` gives it back
        (with ``source`` "level text"). A string, so it is what a JSON file records of a level."""
        return "\n".join([f"@name {self.name}", f"@time {self.time_limit}", *self.grid]) + "\n"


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


def parse_level(text: str, number: int = 0, source: str = "") -> Level:
    """Parse a level text (see the module docstring); raises ValueError naming the line at fault.

    ``source`` (a file name) starts every error message; without it they start ``level <number>``.
    """
    where = source or f"level {number}"

    def error(lineno: int | None, message: str) -> ValueError:
        return ValueError(f"{where}, line {lineno}: {message}" if lineno else f"{where}: {message}")

    name, time_limit, rows, linenos = f"level {number}", None, [], []
    last = 0
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.rstrip()
        last = lineno
        if not line or line.startswith(";"):
            continue
        if line.startswith("@"):
            key, _, value = line[1:].partition(" ")
            if rows:
                raise error(lineno, f"header @{key} after the map; headers (@name, @time) come before it")
            if key == "name":
                name = value.strip()
            elif key == "time":
                try:
                    time_limit = int(value)
                except ValueError:
                    time_limit = 0
                if time_limit <= 0:
                    raise error(lineno, f"@time {value.strip()!r} is not a positive integer (the time limit in env steps)")
            else:
                raise error(lineno, f"unknown header @{key}; expected @name or @time")
            continue
        if len(rows) == ROWS:
            raise error(lineno, f"map row {ROWS + 1}: expected {ROWS} map rows, got more")
        if len(line) != len(rows[0] if rows else line):
            raise error(lineno, f"map row {len(rows)} is {len(line)} tiles wide, but row 0 (line {linenos[0]}) is "
                                f"{len(rows[0])}: map rows have different lengths")
        rows.append(line)
        linenos.append(lineno)
    if len(rows) != ROWS:
        raise error(last, f"expected {ROWS} map rows, got {len(rows)}")
    if not MIN_COLS <= len(rows[0]) <= MAX_COLS:
        raise error(linenos[0], f"the map is {len(rows[0])} tiles wide; expected {MIN_COLS} to {MAX_COLS}")
    if time_limit is None:
        raise error(None, "missing @time header (the time limit in env steps, e.g. '@time 1200' before the map)")
    found: dict[str, list[tuple[int, int]]] = {ch: [] for ch in "SFeo?^"}
    for r, line in enumerate(rows):
        for c, ch in enumerate(line):
            if ch in found:
                found[ch].append((r, c))
            elif ch not in SOLID and ch != ".":
                raise error(linenos[r], f"unknown tile {ch!r} at row {r}, column {c}; expected one of {' '.join(TILES)}")
    for ch, what in (("S", "player start"), ("F", "flag")):
        spots = found[ch]
        if len(spots) != 1:
            at = "; ".join(f"line {linenos[r]}, column {c}" for r, c in spots)
            at = at or f"none in the map, lines {linenos[0]}-{linenos[-1]}"
            raise error(linenos[spots[1][0]] if len(spots) > 1 else None,
                        f"expected exactly one {ch!r} ({what}), found {len(spots)} ({at})")
    if found["F"][0][1] <= found["S"][0][1]:
        r, c = found["F"][0]
        raise error(linenos[r], f"the flag 'F' (column {c}) must stand right of the start 'S' (column {found['S'][0][1]})")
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
        source=source,
    )


@functools.lru_cache(maxsize=None)
def load_level(number: int) -> Level:
    """Level ``number`` (one of :data:`LEVELS`) read from the package data."""
    if isinstance(number, bool) or not isinstance(number, int) or number not in LEVELS:
        raise ValueError(f"invalid level={number!r}: expected one of {', '.join(map(str, LEVELS))}")
    text = resources.files(__package__).joinpath("levels", f"level{number}.txt").read_text(encoding="utf-8")
    return parse_level(text, number)


def _invalid(level, why: str = "") -> ValueError:
    choices = ", ".join(map(str, LEVELS))
    return ValueError(f"invalid level={level!r}: expected one of {choices}, the path of a level file, "
                      f"a level's text (a string with newlines) or a Level{why}")


def resolve_level(level) -> Level:
    """The :class:`Level` meant by ``level``: a shipped level's number (one of :data:`LEVELS`),
    a level file's path (str or path-like), a level text (a str containing a newline) or a
    :class:`Level` itself. Anything else, or a path that is not a readable level file, is a
    ValueError saying so."""
    if isinstance(level, Level):
        return level
    if isinstance(level, numbers.Integral) and not isinstance(level, bool):
        if int(level) in LEVELS:
            return load_level(int(level))
        raise _invalid(level)
    if isinstance(level, str) and "\n" in level:
        return parse_level(level, source="level text")
    if isinstance(level, (str, os.PathLike)):
        path = Path(level)
        if not path.is_file():
            raise _invalid(level, f" (there is no file {str(path)!r}" + (f" in {os.getcwd()}" if not path.is_absolute() else "") + ")")
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise ValueError(f"invalid level={level!r}: cannot read the level file {str(path)!r}: {e}") from None
        return parse_level(text, source=str(path))
    raise _invalid(level)
