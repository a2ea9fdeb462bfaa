"""``ggp/PlatformerGen-v0``: the platformer on generated levels, a new one (or one of a fixed set) per episode.

The game is :class:`~ggp_envs.platformer.env.PlatformerEnv`'s, unchanged; this shell only picks
each episode's level (Procgen's ``num_levels`` / ``start_level``) and asks
:mod:`ggp_envs.platformer.generator` for it.
"""

from __future__ import annotations

import inspect

from .._base import GameEnv, check_range
from .env import PlatformerEnv
from .generator import DIFFICULTIES, Difficulty, generate, resolve_difficulty
from .level_set import describe_generated, seed_rng

__all__ = ["MAX_LEVEL_INDEX", "PlatformerGenEnv"]

MAX_LEVEL_INDEX = 2**31 - 1  # level indices are 0 .. this


def _shared(name: str, blocks: int | None = None) -> str:
    """Section ``name`` of PlatformerEnv's spec sheet, heading included, as indented docstring text;
    with ``blocks``, only its first ``blocks`` blank-line-separated blocks (the heading is one)."""
    doc = inspect.cleandoc(PlatformerEnv.__doc__)
    start = doc.index(f"## {name}\n")
    end = doc.find("\n## ", start + 1)
    section = doc[start : end if end >= 0 else None].rstrip("\n")
    if blocks is not None:
        section = "\n\n".join(section.split("\n\n")[:blocks])
    return "\n    ".join(section.splitlines())


class PlatformerGenEnv(PlatformerEnv):
    __doc__ = f"""Run right through a generated level to the flag: a new level each episode, or one of a fixed set.

    ## Description

    The platformer of ``ggp/Platformer-v0`` (the same physics, rules, actions, observation and
    rewards) on levels made by :func:`ggp_envs.platformer.generator.generate`: a run of flat
    ground with pits, pipes, stairs, stepping stones and spikes between its stretches, and
    walking enemies, brick platforms, ``?`` blocks and coins on them. Every level is proven
    completable before it is played: actions that take the player from the start to the flag
    within the time limit (enemies aside: they can be stomped, jumped or waited out) were found
    in the env's own physics and replayed (:mod:`ggp_envs.platformer.reachability`).

    Each reset draws the episode's level index from the episode's seed, as Procgen does: with
    ``num_levels=N`` the index is ``start_level + k`` for ``k`` drawn uniformly from 0..N-1, so
    training sees a fixed set of N levels and indices from ``start_level + N`` on are unseen
    ones; with ``num_levels=0`` it is drawn from all of 0..2**31-2 (plus ``start_level``). The
    level of an index is the same on every machine; the last 512 are kept in memory, since
    generating one takes 20 to 100 ms.

    {_shared("Action Space")}

    {_shared("Observation Space")}

    {_shared("Rewards", blocks=2)}

    As on ``ggp/Platformer-v0``, an episode that reaches the flag returns about 150 (less the
    time, plus coins and stomps); one that does not returns less than 125, since a generated
    level holds at most 25 coins, ``?`` blocks and enemies together; hence the registered
    ``reward_threshold`` of 130.

    ## Info

    As ``ggp/Platformer-v0``'s, with ``level`` the level index played this episode.

    ## Starting State

    The episode's level (above); then as ``ggp/Platformer-v0``: the player on ``S`` shifted by
    -2..+2 px, enemies asleep with random directions and speeds, all from ``self.np_random``.

    ## Episode End

    - Termination: the player dies (falls below the map, touches spikes or an enemy's side)
      or reaches the flag (``info["flag"]`` is True).
    - Truncation: the level's time limit runs out: ``steps_per_tile`` (10) env steps per tile of
      the level's width, rounded up to 100 (1,300 to 2,000 steps); a time-out is not a death and
      costs no penalty. With ``stall_steps``, also that many steps without a new best x. The
      registered ``max_episode_steps`` is longer than every such limit.

    ## Arguments

    - ``num_levels`` (int, default 0): how many levels the episodes draw from; 0 is unlimited.
    - ``start_level`` (int, default 0): the first level index of the set.
    - ``difficulty`` (default ``"easy"``): ``"easy"``, ``"medium"`` or ``"hard"`` (the presets of
      :data:`ggp_envs.platformer.generator.DIFFICULTIES`), a
      :class:`~ggp_envs.platformer.generator.Difficulty`, or a dict of its fields (JSON data, so
      a champion file can record it), e.g. ``{{"pit_width": [2, 4]}}``.
    - ``render_mode``: ``None``, ``"human"`` or ``"rgb_array"``, as ``ggp/Platformer-v0``.
    - ``start`` (default ``"level"``): ``"level"`` starts on ``S``, ``"random"`` on a standing spot
      drawn each reset, as ``ggp/Platformer-v0``.
    - ``stall_steps`` (default None): end an episode after that many steps without a new best x,
      as ``ggp/Platformer-v0``.

    Out-of-range values are a ValueError naming the valid range.

    ## State

    As ``ggp/Platformer-v0``'s; ``level`` is the episode's
    :class:`~ggp_envs.platformer.level.Level` and ``level_index`` its index.
    :meth:`level_set` describes the set (indices, difficulty, and the unseen levels from
    ``start_level + num_levels`` on) and :meth:`seed_level` names the index a reset seed plays.

    ## Version History

    - v0: first version.

    ## Example

    >>> import gymnasium as gym
    >>> import ggp_envs
    >>> env = gym.make("ggp/PlatformerGen-v0", num_levels=10, difficulty="easy")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, 0 <= info["level"] < 10
    ((46,), True)
    """

    proof_env: type | None = None  # whose rules prove a level completable (None: v0's PlatformerEnv)

    def __init__(self, num_levels: int = 0, start_level: int = 0, difficulty: str | dict | Difficulty = "easy",
                 render_mode: str | None = None, start: str = "level", stall_steps: int | None = None):
        self.num_levels = check_range("num_levels", num_levels, 0, MAX_LEVEL_INDEX, integer=True)
        self.start_level = check_range("start_level", start_level, 0, MAX_LEVEL_INDEX, integer=True)
        self.difficulty = resolve_difficulty(difficulty)
        self.level_index = self.start_level
        super().__init__(level=generate(self.level_index, self.difficulty, self.proof_env), render_mode=render_mode, start=start,
                         stall_steps=stall_steps)

    def _level_of(self, rng) -> int:
        """An episode's level index, drawn from ``rng`` (the env's ``np_random`` just after seeding)."""
        return self.start_level + int(rng.integers(self.num_levels or MAX_LEVEL_INDEX))

    def level_set(self) -> dict:
        """The levels this env's episodes play, as JSON data (:mod:`ggp_envs.platformer.level_set`); the
        unseen ones (``unseen_kwargs``) of a fixed set of N are the indices from ``start_level + N`` on."""
        name = next((k for k, v in DIFFICULTIES.items() if v == self.difficulty), None)
        described = describe_generated(self.start_level, self.num_levels, self.difficulty, name)
        if self.num_levels and self.start_level + self.num_levels > MAX_LEVEL_INDEX:
            described["unseen_kwargs"] = None  # no index is left above the set
        return described

    def seed_level(self, seed: int) -> int:
        """The index of the level ``reset(seed=seed)`` plays."""
        return self._level_of(seed_rng(seed))

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        GameEnv.reset(self, seed=seed, options=options)
        self.level_index = self._level_of(self.np_random)
        self.set_level(generate(self.level_index, self.difficulty, self.proof_env))  # a new pymunk space, every episode
        self._reset_state(self.np_random)
        if self.render_mode == "human":
            self.render()
        return self.observation(), self.current_info()
