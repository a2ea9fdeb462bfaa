"""Whether a platformer level can be completed, shown by a witness played in the env's own physics.

:func:`find_witness` searches for an action sequence that takes the player from the start to the
flag, stepping a real :class:`~ggp_envs.platformer.env.PlatformerEnv` through its public state
contract (``place_player``, ``place_enemies``, ``steps``, ``x``/``y``/``vx``/``vy``/``on_ground``
and ``step``), so walls, pits, spikes, ceilings, momentum and the time limit are exactly the
game's. :func:`replay` plays a witness from the start in a fresh env; the level is completable
when it ends on the flag. That replay, not the search, is the proof: the search may prune, it
never invents a move.

What is checked, and what is not:

- The player starts at the centre of the ``S`` tile (an episode shifts it by up to 2 px).
- Enemies are removed. They are not in the proof: a walker can be stomped, jumped or waited
  out, and the generator only puts them on flat ground (see
  :mod:`ggp_envs.platformer.generator`), where that is always possible.
- The witness must reach the flag within the level's time limit.

The search is a depth-first search over *macros* from standing states: run or walk right a few
frames, jump right with jump held 1 to 16 frames (running, walking, steering back or not at all
in the air), step back or stand, each followed until the player stands again. Standing states
are merged on a grid (4 px in x, 4 px in y, 25 px/s in vx). States more than
:data:`BACK_WINDOW` tiles behind the furthest one reached are not expanded, and the search
gives up after ``budget`` env steps: both can only turn a completable level down (the generator
then draws again), never pass a level that is not.

A state is restored by placing the player (fast), which is not quite exact: Chipmunk's cached
contact impulses (pressed against a wall, just landed) are state too, and a difference of a few
ulps can grow into another outcome. So a witness that went through a restore is replayed from
the start, and :func:`is_completable` falls back to the exact search (every state restored by
replaying from the start: 5 to 20 times slower) when the fast one's witness fails its replay.
The shipped levels 1 and 3 pass the fast way, level 2 needs the exact one.
"""

from __future__ import annotations

from dataclasses import dataclass

from .env import PlatformerEnv
from .level import ROWS, TILE, Level
from .physics import PLAYER_HH

__all__ = ["BACK_WINDOW", "DEFAULT_BUDGET", "MACROS", "Witness", "completion", "find_witness", "is_completable", "replay"]

# actions (see PlatformerEnv): 0 idle, 1 right, 2 right+jump, 3 right+run, 4 right+run+jump, 5 jump, 6 left
#: Every macro: (action, frames) held, then the action held in the air until the player stands again.
MACROS: tuple[tuple[tuple[int, int], int], ...] = (
    ((3, 4), 3),  # run right
    ((4, 16), 3), ((4, 9), 3), ((4, 5), 3), ((4, 2), 3),  # running jumps, held long to short
    ((2, 16), 1), ((2, 6), 1), ((2, 2), 1),  # walking jumps
    ((4, 16), 0), ((4, 8), 0), ((4, 16), 6), ((4, 6), 6),  # jumps that stop short (no steering, or back)
    ((5, 16), 3), ((5, 16), 0),  # straight up, then forward or not
    ((1, 4), 1),  # walk right
    ((6, 6), 6), ((0, 6), 0),  # step back, slow down
)
AIR_FRAMES = 90  # a macro's flight is cut after this many frames (3 s)
BACK_WINDOW = 16  # tiles behind the furthest standing state that are still expanded
DEFAULT_BUDGET = 60_000  # env steps per search (about a second)
_GRID_X, _GRID_Y, _GRID_VX = 4.0, 4.0, 25.0


@dataclass(frozen=True)
class Witness:
    """An action sequence from the start (centred, enemies removed) to the flag, and what it cost to find."""

    actions: tuple[int, ...]
    continuous: bool  # found in one unbroken episode from the start (so it is a replay already)
    searched_steps: int  # env steps the search took
    states: int  # standing states it expanded


def _search_env(level: Level | PlatformerEnv, env_class: type | None = None) -> PlatformerEnv:
    """An env on ``level`` (or ``level`` itself, an env) at its start: the player centred on ``S``,
    standing still, no enemies. ``env_class`` (PlatformerEnv or a subclass: the rules of a
    version; None: PlatformerEnv, v0's) is the env made for a level."""
    env = level if isinstance(level, PlatformerEnv) else (env_class or PlatformerEnv)(level=level)
    _restart(env)
    return env


def _restart(env: PlatformerEnv) -> None:
    """Back to the start, as in a fresh env (a new pymunk space: no contacts cached)."""
    env.reset(seed=0)
    env.place_enemies([])
    r, c = env.level.start
    env.place_player(c * TILE + TILE / 2, (r + 1) * TILE - PLAYER_HH)


def _key(x: float, y: float, vx: float) -> tuple[int, int, int]:
    return int(x // _GRID_X), int(y // _GRID_Y), round(vx / _GRID_VX)


def _play_macro(env: PlatformerEnv, macro, actions: list[int]) -> str:
    """Play ``macro`` from the env's state, appending its actions: "stand", "flag", "fail" (the
    feet below the map: nothing left to land on) or "over" (the episode ended: dead or timed out)."""
    (first, frames), air = macro
    bottom = ROWS * TILE - PLAYER_HH
    for t in range(frames + AIR_FRAMES):
        if t >= frames and env.on_ground:
            return "stand"
        action = first if t < frames else air
        actions.append(action)
        _, _, terminated, truncated, info = env.step(action)
        if info["flag"]:
            return "flag"
        if terminated or truncated:
            return "over"
        if env.y > bottom:
            return "fail"
    return "stand" if env.on_ground else "fail"


def find_witness(level: Level | PlatformerEnv, budget: int = DEFAULT_BUDGET, exact: bool = False) -> Witness | None:
    """An action sequence that reaches the flag of ``level`` (see the module docstring; ``level``
    may be an env on it, which the search then uses), or None
    if the search finds none within ``budget`` env steps. ``exact`` restores every state by
    replaying from the start (5 to 20 times slower; see :func:`_restore`), so the witness found
    is exactly what :func:`replay` plays."""
    env = _search_env(level)
    # a node: (state, parent index, the actions from the parent, clean); the stack holds [node, next macro]
    nodes: list[tuple[tuple, int, list[int], bool]] = [((env.x, env.y, env.vx, env.vy, 0), -1, [], True)]
    seen = {_key(env.x, env.y, env.vx)}
    stack = [[0, 0]]
    best_x, spent, live = env.x, 0, 0  # live: the node the env is at now (-1: none)
    back = BACK_WINDOW * TILE
    while stack and spent < budget:
        top = stack[-1]
        index, m = top
        x = nodes[index][0][0]
        if m >= len(MACROS) or x < best_x - back:
            stack.pop()
            continue
        top[1] += 1
        if live != index:
            spent += _restore(env, nodes, index, exact)
        continuous = nodes[index][3] and (live == index or index == 0 or exact)
        actions: list[int] = []
        outcome = _play_macro(env, MACROS[m], actions)
        spent += len(actions)
        live = -1
        if outcome == "flag":
            return Witness(_path(nodes, index) + tuple(actions), continuous, spent, len(nodes))
        if outcome == "over":
            _restart(env)
            live = 0
        if outcome in ("over", "fail"):
            continue
        key = _key(env.x, env.y, env.vx)
        if key in seen:
            continue
        seen.add(key)
        nodes.append(((env.x, env.y, env.vx, env.vy, env.steps), index, actions, continuous))
        live = len(nodes) - 1
        best_x = max(best_x, env.x)
        stack.append([live, 0])
    return None


def _restore(env: PlatformerEnv, nodes, index: int, exact: bool) -> int:
    """Put the env in node ``index``'s state; returns the env steps that took.

    Not ``exact``: place the player there (fast, but Chipmunk's cached contact impulses, pressed
    against a wall or just landed, are part of the state too, so the future may differ by a few
    ulps, which now and then grows into a different outcome). ``exact``: from the start, replay
    the actions that led there.
    """
    if index == 0:  # the start: as in a fresh env
        _restart(env)
        return 0
    if not exact:
        x, y, vx, vy, steps = nodes[index][0]
        env.place_player(x, y, vx, vy)
        env.steps = steps
        return 0
    _restart(env)
    actions = _path(nodes, index)
    for action in actions:
        env.step(action)
    return len(actions)


def _path(nodes, index: int) -> tuple[int, ...]:
    parts = []
    while index > 0:
        _, parent, actions, _ = nodes[index]
        parts.append(actions)
        index = parent
    return tuple(a for part in reversed(parts) for a in part)


def replay(level: Level | PlatformerEnv, actions) -> bool:
    """Whether ``actions``, played from the start of ``level`` (centred, no enemies) in a fresh env,
    reach the flag within the time limit. ``level`` may be an env on it (it is restarted first)."""
    env = _search_env(level)
    for action in actions:
        _, _, terminated, truncated, info = env.step(action)
        if info["flag"]:
            return True
        if terminated or truncated:
            return False
    return False


def is_completable(level: Level, budget: int = DEFAULT_BUDGET, fallback: bool = True) -> bool:
    """Whether a witness is found that reaches the flag in one unbroken episode from the start:
    found so (:attr:`Witness.continuous`), or shown so by :func:`replay`. That is the proof.

    The fast search goes first; if it finds no such witness and ``fallback``, the exact search
    has another go within the same ``budget``.
    """
    return completion(level, budget, fallback) is not None


def completion(level: Level, budget: int = DEFAULT_BUDGET, fallback: bool = True,
               env_class: type | None = None) -> Witness | None:
    """The witness :func:`is_completable` accepts, or None; searched and replayed in an
    ``env_class`` (a version's rules; None: ``PlatformerEnv``, v0's)."""
    env = _search_env(level, env_class)
    for exact in (False, True) if fallback else (False,):
        witness = find_witness(env, budget, exact=exact)
        if witness is not None and (witness.continuous or replay(env, witness.actions)):
            return witness
    return None
