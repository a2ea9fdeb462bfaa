"""Platformer levels drawn from a seed, each proven completable before it is handed out.

``generate(seed, difficulty)`` gives the same :class:`~ggp_envs.platformer.level.Level` for the
same arguments, on every machine: every draw comes from one ``numpy.random.Generator`` made from
the seed. A level is a run of flat ground with obstacles between stretches of it: pits,
pipes, stairs, stepping stones over a pit, spikes; its flat stretches carry walking enemies,
brick platforms with ``?`` blocks and coins. Each draw goes through
:func:`ggp_envs.platformer.reachability.completion` (a search in the env's own physics for
actions that take the player from the start to the flag in one episode, enemies aside); a draw
that fails is thrown away and the generator draws again from the same generator (so the retries
are as deterministic as the first draw). After :data:`MAX_ATTEMPTS` failures it is an error;
over the seeds the tests try, no level needs more than a few draws.

Enemies are not in the proof: they walk only on the flat stretch they start on (they turn at
walls and ledges), on stretches of 5 tiles or more, at most one per
:attr:`Difficulty.enemy_spacing` tiles of it, never on the first and last stretch, so the
player can jump over one, stomp it or wait for it to turn.

:class:`Difficulty` holds the knobs; :data:`DIFFICULTIES` names three presets, ``"easy"``,
``"medium"`` and ``"hard"``. The ``ggp/PlatformerGen-v0`` env
(:class:`ggp_envs.platformer.generated.PlatformerGenEnv`) plays these levels.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, fields

import numpy as np

from .level import MAX_COLS, ROWS, Level, parse_level
from .reachability import Witness, completion

__all__ = ["DIFFICULTIES", "MAX_ATTEMPTS", "MAX_ITEMS", "Difficulty", "Generated", "draw_level", "generate", "generate_checked", "resolve_difficulty"]

MAX_ATTEMPTS = 50
#: At most this many coins, ``?`` blocks and enemies in a level, so that an episode that misses
#: the flag returns less than 100 + 25 (the registered threshold of PlatformerGen-v0 is 130).
MAX_ITEMS = 25
GROUND = ROWS - 2  # the top ground row; ground is two rows thick
FEATURES = ("pit", "pipe", "stairs", "stones", "spikes")


@dataclass(frozen=True)
class Difficulty:
    """The knobs of a generated level. Ranges are ``(low, high)``, both included; a feature whose
    weight is 0 never appears."""

    length: tuple[int, int] = (90, 110)  # tiles from the start to the flag
    run_up: tuple[int, int] = (4, 8)  # flat tiles between two obstacles
    pit_width: tuple[int, int] = (1, 2)  # tiles; a held running jump clears about 7
    pipe_height: tuple[int, int] = (2, 2)  # tiles above the ground; a held jump rises about 5
    stairs_height: tuple[int, int] = (2, 3)  # steps of one tile up, then down again
    stones: tuple[int, int] = (1, 2)  # stepping stones over one pit
    stone_gap: tuple[int, int] = (1, 2)  # tiles of pit on either side of a stone
    spike_width: tuple[int, int] = (1, 1)  # tiles of spikes on the ground
    weights: tuple[float, float, float, float, float] = (3.0, 3.0, 1.0, 0.0, 0.0)  # pit, pipe, stairs, stones, spikes
    enemy_spacing: int = 12  # at most one enemy per this many tiles of a flat stretch (one on 5 or more)
    enemy_rate: float = 0.4  # chance of each such enemy
    platform_rate: float = 0.3  # chance a long flat stretch gets a brick platform with ? blocks and coins
    coin_rate: float = 0.3  # chance of a row of coins over a flat stretch
    steps_per_tile: int = 10  # time limit: this many env steps per tile of length, rounded up to 100

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "weights":
                if len(value) != len(FEATURES) or any(not (w >= 0) for w in value) or sum(value) <= 0:
                    raise ValueError(f"invalid weights={value!r}: expected {len(FEATURES)} weights >= 0 "
                                     f"({', '.join(FEATURES)}), not all 0")
            elif isinstance(value, tuple):
                limits = _LIMITS[f.name]
                if len(value) != 2 or not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in value) \
                        or not limits[0] <= value[0] <= value[1] <= limits[1]:
                    raise ValueError(f"invalid {f.name}={value!r}: expected (low, high) integers with "
                                     f"{limits[0]} <= low <= high <= {limits[1]}")
            else:
                low, high = _LIMITS[f.name]
                if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                        or not low <= value <= high:
                    raise ValueError(f"invalid {f.name}={value!r}: expected a number in [{low}, {high}]")


_LIMITS = {
    "length": (20, MAX_COLS - 40), "run_up": (1, 40), "pit_width": (1, 12), "pipe_height": (1, 10),
    "stairs_height": (1, 10), "stones": (1, 6), "stone_gap": (1, 8), "spike_width": (1, 8),
    "enemy_spacing": (3, 1000), "enemy_rate": (0.0, 1.0), "platform_rate": (0.0, 1.0), "coin_rate": (0.0, 1.0),
    "steps_per_tile": (1, 100),
}

#: The named presets: easy (short pits, low pipes, few enemies), medium (level 2's kind:
#: stepping stones, wider pits, taller pipes), hard (level 3's: running jumps, spikes, crowds).
DIFFICULTIES = {
    "easy": Difficulty(),
    "medium": Difficulty(
        length=(110, 140), run_up=(3, 7), pit_width=(2, 3), pipe_height=(2, 3), stairs_height=(3, 4),
        stones=(1, 2), stone_gap=(2, 2), spike_width=(1, 2), weights=(3.0, 3.0, 1.0, 1.5, 1.0),
        enemy_spacing=8, enemy_rate=0.5,
    ),
    "hard": Difficulty(
        length=(140, 180), run_up=(3, 7), pit_width=(3, 5), pipe_height=(3, 4), stairs_height=(4, 5),
        stones=(2, 3), stone_gap=(2, 3), spike_width=(1, 3), weights=(3.0, 2.0, 1.0, 2.0, 2.0),
        enemy_spacing=5, enemy_rate=0.6, platform_rate=0.25,
    ),
}


def resolve_difficulty(difficulty) -> Difficulty:
    """A :class:`Difficulty` from a preset's name, a Difficulty, or a dict of its fields (JSON data)."""
    if isinstance(difficulty, Difficulty):
        return difficulty
    if isinstance(difficulty, str) and difficulty in DIFFICULTIES:
        return DIFFICULTIES[difficulty]
    if isinstance(difficulty, dict):
        known = {f.name for f in fields(Difficulty)}
        unknown = sorted(set(difficulty) - known)
        if unknown:
            raise ValueError(f"invalid difficulty: unknown field(s) {', '.join(unknown)}; expected some of {', '.join(sorted(known))}")
        return Difficulty(**{k: tuple(v) if isinstance(v, list) else v for k, v in difficulty.items()})
    raise ValueError(f"invalid difficulty={difficulty!r}: expected one of {', '.join(map(repr, DIFFICULTIES))}, "
                     "a Difficulty or a dict of its fields")


class _Map:
    """A level map built column by column (each column a list of ROWS characters)."""

    def __init__(self):
        self.cols: list[list[str]] = []

    def column(self, ground: bool = True) -> list[str]:
        col = ["."] * ROWS
        if ground:
            col[GROUND] = col[GROUND + 1] = "X"
        self.cols.append(col)
        return col

    def __len__(self) -> int:
        return len(self.cols)


def _between(rng: np.random.Generator, bounds: tuple[int, int]) -> int:
    return int(rng.integers(bounds[0], bounds[1] + 1))


def _flat(m: _Map, rng: np.random.Generator, d: Difficulty, width: int, enemies: bool) -> None:
    """A flat stretch with, perhaps, enemies, a brick platform with ? blocks, and coins."""
    start = len(m)
    for _ in range(width):
        m.column()
    if width >= 8 and rng.random() < d.platform_rate:  # bricks 4 tiles up, a ? among them, coins on top
        size = min(width - 4, _between(rng, (3, 5)))
        left = start + 2 + int(rng.integers(0, width - 4 - size + 1))
        question = left + int(rng.integers(0, size))
        for c in range(left, left + size):
            m.cols[c][GROUND - 4] = "?" if c == question else "B"
            if rng.random() < 0.5:
                m.cols[c][GROUND - 5] = "o"
    elif width >= 4 and rng.random() < d.coin_rate:  # coins two tiles up, in reach of a hop
        left = start + 1 + int(rng.integers(0, width - 3))
        for c in range(left, min(left + 3, start + width - 1)):
            m.cols[c][GROUND - 2] = "o"
    if enemies and width >= 5:
        for k in range(max(1, width // d.enemy_spacing)):
            if rng.random() < d.enemy_rate:
                span = min(d.enemy_spacing, width - 2)
                m.cols[start + 1 + k * span + int(rng.integers(0, span - 1))][GROUND - 1] = "e"


def _obstacle(m: _Map, rng: np.random.Generator, d: Difficulty, kind: str) -> None:
    if kind == "pit":
        for _ in range(_between(rng, d.pit_width)):
            m.column(ground=False)
    elif kind == "pipe":
        h = _between(rng, d.pipe_height)
        for _ in range(2):
            col = m.column()
            for r in range(GROUND - h, GROUND):
                col[r] = "P"
    elif kind == "stairs":
        h = _between(rng, d.stairs_height)
        heights = list(range(1, h + 1)) + [h] * _between(rng, (0, 2)) + list(range(h, 0, -1))
        for height in heights:
            col = m.column()
            for r in range(GROUND - height, GROUND):
                col[r] = "H"
    elif kind == "stones":
        for _ in range(_between(rng, d.stones)):
            for _ in range(_between(rng, d.stone_gap)):
                m.column(ground=False)
            top = GROUND - _between(rng, (0, 2))  # a stone's top is 0 to 2 tiles above the ground
            for _ in range(_between(rng, (1, 2))):
                col = m.column(ground=False)
                for r in range(top, ROWS):
                    col[r] = "H"
        for _ in range(_between(rng, d.stone_gap)):
            m.column(ground=False)
    elif kind == "spikes":
        for _ in range(_between(rng, d.spike_width)):
            m.column()[GROUND - 1] = "^"
    else:  # pragma: no cover - FEATURES lists every kind
        raise AssertionError(kind)


def _cap_items(m: _Map) -> None:
    """Coins beyond :data:`MAX_ITEMS` coins, ``?`` blocks and enemies, from the right, become sky."""
    cells = [ch for col in m.cols for ch in col]
    extra = sum(ch in "o?e" for ch in cells) - MAX_ITEMS
    for col in reversed(m.cols):
        for r in range(ROWS):
            if extra > 0 and col[r] == "o":
                col[r] = "."
                extra -= 1


def draw_level(rng: np.random.Generator, difficulty: Difficulty, number: int = 0) -> Level:
    """One level drawn from ``rng`` (not checked: :func:`generate` checks it)."""
    d = difficulty
    m = _Map()
    _flat(m, rng, d, 8, enemies=False)
    m.cols[2][GROUND - 1] = "S"
    length = _between(rng, d.length)
    weights = np.asarray(d.weights, dtype=float) / sum(d.weights)
    while len(m) < length:
        _obstacle(m, rng, d, FEATURES[int(rng.choice(len(FEATURES), p=weights))])
        _flat(m, rng, d, _between(rng, d.run_up), enemies=True)
    _flat(m, rng, d, 4, enemies=False)
    flag = len(m)
    _flat(m, rng, d, 12, enemies=False)  # the flag, then ground past the camera's last stop
    m.cols[flag][GROUND - 9] = "F"
    _cap_items(m)
    time_limit = 100 * math.ceil(len(m) * d.steps_per_tile / 100)
    grid = ["".join(col[r] for col in m.cols) for r in range(ROWS)]
    text = "\n".join([f"@name generated {number}", f"@time {time_limit}", *grid])
    return parse_level(text, number)


@dataclass(frozen=True)
class Generated:
    """What :func:`generate_checked` found: the level, its proof, and the draws it took."""

    level: Level
    witness: Witness  # actions from the start to the flag (see ggp_envs.platformer.reachability.replay)
    attempts: int  # draws until one passed (1: the first did)


def generate_checked(seed: int, difficulty="easy", budget: int = 30_000, env_class: type | None = None) -> Generated:
    """The first draw from ``numpy.random.default_rng(seed)`` that is proven completable (a
    witness found within ``budget`` env steps reaches the flag in one episode), with its witness
    and the number of draws. A RuntimeError after :data:`MAX_ATTEMPTS` failed draws.

    ``env_class`` is the env whose rules the proof plays by: v0's ``PlatformerEnv`` (None) or
    a later version's class (v1 has no wall climbing, so a v0 proof is not always one in v1)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"invalid seed={seed!r}: expected an integer >= 0")
    d = resolve_difficulty(difficulty)
    rng = np.random.default_rng(int(seed))
    for attempt in range(1, MAX_ATTEMPTS + 1):
        level = draw_level(rng, d, int(seed))
        witness = completion(level, budget, fallback=False, env_class=env_class)
        if witness is not None:
            return Generated(level, witness, attempt)
    raise RuntimeError(f"no completable level in {MAX_ATTEMPTS} draws for seed {seed} and difficulty {asdict(d)}: "
                       "make the difficulty easier (narrower pits, lower pipes)")


@functools.lru_cache(maxsize=512)
def _cached(seed: int, difficulty: Difficulty, env_class: type | None) -> Level:
    return generate_checked(seed, difficulty, env_class=env_class).level


def generate(seed: int, difficulty="easy", env_class: type | None = None) -> Level:
    """The completable level of ``seed`` at ``difficulty`` (a preset's name, a :class:`Difficulty`
    or a dict of its fields), proven in ``env_class``'s rules (None: v0's, see
    :func:`generate_checked`); the last 512 are kept, so asking again is free."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"invalid seed={seed!r}: expected an integer >= 0")
    return _cached(int(seed), resolve_difficulty(difficulty), env_class)
