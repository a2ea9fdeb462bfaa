"""``ggp/Platformer-v0``: a side-scrolling platformer with pymunk physics.

The level files, their tile legend and their parsing live in :mod:`ggp_envs.platformer.level`
(legend: ``.`` empty, ``X`` ground, ``B`` brick, ``H`` hard block, ``P`` pipe, ``?`` question
block, ``o`` coin, ``^`` spikes, ``e`` walking enemy, ``S`` start, ``F`` flag); the pictures in
:mod:`ggp_envs.platformer.draw`; the pymunk space and the player's movement through it in
:mod:`ggp_envs.platformer.physics` (whose hot loop calls Chipmunk through
:mod:`ggp_envs.platformer.chipmunk`, the only module that touches pymunk's private binding).
This module holds the rules: items, enemies, rewards, episode end, observation.

Units are pixels and seconds, with y pointing down (screen coordinates); a tile is 16 pixels.
"""

from __future__ import annotations

import math
import os

import numpy as np
from gymnasium import spaces

from .._base import GameEnv, check_range
from ..canvas import load_pygame
from ..keys import key_bindings
from . import chipmunk
from .level import ROWS, TILE, Level
from .level_set import describe_levels, draw_index, resolve_levels, seed_rng
from .observation import (
    DEADLY,
    ENEMY_VIEW_X,
    ENEMY_VIEW_Y,
    ENEMY_VMAX,
    PAD_BOTTOM,
    PAD_LEFT,
    PAD_TOP,
    SOLID_CODE,
    V0,
    Codes,
    Layout,
    heuristic,
    tile_at,
)
from .physics import DT, JUMP_SPEED, MAX_FALL, PLAYER_HH, PLAYER_HW, RUN_SPEED, add_player, build_space, step_player

__all__ = ["PlatformerEnv", "heuristic", "tile_at"]

# ----------------------------------------------------------------------------- rules constants
BOUNCE_SPEED = 220.0  # px/s upwards after a stomp (JUMP_SPEED if jump is held)
ENEMY_HW, ENEMY_HH = 7.0, 7.0
ENEMY_SPEED = 30.0  # px/s, jittered by +-10 % per enemy and episode
ENEMY_WAKE = 14 * TILE  # an enemy starts walking when the player comes this close
SQUASH_STEPS = 10  # frames a stomped enemy stays visible

# ----------------------------------------------------------------------------- rewards and score
PROGRESS_REWARD = 100.0  # summed over new best x from the start to the flag
TIME_PENALTY = 0.01  # per step
COIN_REWARD = 1.0
STOMP_REWARD = 1.0
DEATH_PENALTY = -25.0
FLAG_REWARD = 50.0

# (move, run, jump) per action
ACTIONS = ((0, 0, 0), (1, 0, 0), (1, 0, 1), (1, 1, 0), (1, 1, 1), (0, 0, 1), (-1, 0, 0))

ASLEEP, WALKING, SQUASHED, GONE = 0, 1, 2, 3  # enemy states
MAX_STALL_STEPS = 100_000  # stall_steps' upper bound (longer than any level's time)
STARTS = ("level", "random")  # where an episode starts: the S tile, or a standing spot drawn each reset

_N_ACTIONS = len(ACTIONS)



class PlatformerEnv(GameEnv):
    """Run right through a tile-map level to the flag: jump pits, pipes and walkers, collect coins.

    ## Description

    A side-scroller in the spirit of Super Mario Bros. The player (a 12x14-pixel box) is a
    pymunk body in a space of static boxes made from the level's solid tiles; the env sets its
    velocity through forces each pymunk step, so running has momentum (acceleration towards a
    top speed, friction, skidding) and jumps rise higher the longer jump is held (weaker gravity
    while rising with jump held). Levels are hand-made tile maps (package data, 15 tiles high):
    pits, pipes, stairs, bricks, ``?`` blocks that give a coin when bumped from below, spikes,
    coins and walking enemies. An enemy wakes when the player comes within 14 tiles, walks at
    about 30 px/s and turns at walls, ledges and spikes. Touching it while falling, with the
    player's centre above the enemy's (or the feet above its top a step before), is a stomp:
    it dies and the player bounces; any other contact kills the player. One step is 1/30 s.

    ## Action Space

    ``Discrete(7)``, as gym-super-mario-bros' SIMPLE_MOVEMENT: 0 idle, 1 right, 2 right+jump,
    3 right+run, 4 right+run+jump, 5 jump, 6 left. A jump starts whenever jump is held while
    standing on the ground; holding it longer gives a higher jump (about 1.7 tiles for a tap,
    5.2 tiles held to the top). Walking tops out at 90 px/s, running at 150 px/s; a held jump
    clears a pit of about 4 tiles walking and 7 tiles running.

    ## Observation Space

    ``Box(low, high, (46,), float32)``. The tile window covers rows -3..+1 (above to below) and
    columns -1..+5 (behind to ahead) around the tile holding the player's centre. A cell is
    0 empty, 1 solid, 0.5 coin, -1 deadly (spikes, or empty with no solid tile anywhere below
    it: a pit). Outside the map left/right is solid, above is empty (or -1 over a pit), below
    is -1. Enemies are the nearest two walking ones inside +-10 tiles horizontally and
    +-8 tiles vertically; absent ones read 0, 0, 0.

    | index | name | meaning | min | max |
    |-------|------|---------|-----|-----|
    | 0 | vx | horizontal velocity / 150 px/s (running top speed) | -1 | 1 |
    | 1 | vy | vertical velocity / 400 px/s, positive = falling | -1 | 1 |
    | 2 | on_ground | 1 when standing on a solid tile | 0 | 1 |
    | 3 | height | height of the feet above the bottom of the map / map height | 0 | 1 |
    | 4 | x_in_tile | the player's x inside its tile column / 16 | 0 | 1 |
    | 5-39 | tile_r{dr}_c{dc} | tile window, row-major: dr = -3..+1, dc = -1..+5 (``tile_r-3_c-1`` first) | -1 | 1 |
    | 40 | enemy1_dx | nearest enemy's x minus the player's / 160 px | -1 | 1 |
    | 41 | enemy1_dy | its y minus the player's / 128 px (positive = below) | -1 | 1 |
    | 42 | enemy1_present | 1 when an enemy is in view | 0 | 1 |
    | 43-45 | enemy2_dx, enemy2_dy, enemy2_present | the second nearest enemy | -1 | 1 |

    ## Rewards

    - Progress: ``+100 * (new best x - old best x) / (flag x - start x)`` for reaching a new
      best x position, so a run from the start to the flag earns 100 and walking back and
      forth earns nothing.
    - Time: ``-0.01`` every step.
    - Coin: ``+1`` per coin (touched or bumped out of a ``?`` block).
    - Stomp: ``+1`` per enemy stomped.
    - Death: ``-25`` for falling into a pit, touching spikes or touching an enemy from the side.
    - Flag: ``+50`` for reaching the flag pole.

    An episode that reaches the flag of level 1 returns about 150; one that does not returns
    at most about 125, hence the registered ``reward_threshold`` of 130.

    ## Info

    ``info`` holds ``x`` (player x in tiles), ``coins``, ``stomps``, ``flag`` (bool),
    ``level`` (the level's number: 1 to 3 for a shipped level, 0 for a file or a text),
    ``time_left`` (steps), ``death`` (``""``, ``"pit"``, ``"spikes"`` or
    ``"enemy"``), ``score`` = whole tiles of best progress + 10 per coin + 10 per stomp
    + 100 for the flag, and, with ``stall_steps`` set, ``stalled`` (bool: ended by it).

    ## Starting State

    The player stands still on the ``S`` tile, shifted by a uniform -2..+2 pixels; each enemy
    starts asleep with a random direction and a speed of 30 px/s +- 10 %, all drawn from
    ``self.np_random``. Coins and ``?`` blocks are restored. With ``start="random"`` the player
    then stands on a spot drawn uniformly from the level's
    :attr:`~ggp_envs.platformer.level.Level.standing_spots` (every tile from the ``S`` column to
    3 columns before the flag with a floor below, head room above, no spikes and no enemy within
    2 columns; shifted by the same -2..+2 pixels): the progress reward and ``score`` count from
    ``S`` (a new best x earns ``100 * dx / (flag x - S x)``, from the spot on), so a run from a
    later spot earns what is left of the level.

    ## Episode End

    - Termination: the player dies (falls below the map, touches spikes or an enemy's side)
      or reaches the flag (``info["flag"]`` is True).
    - Truncation: the level's time limit runs out (level 1: 1200 steps = 40 s, level 2: 1500,
      level 3: 1800); a time-out is not a death and costs no penalty. With ``stall_steps``, also
      that many steps without a new best x (Arguments). The registered
      ``max_episode_steps`` is longer than every level's limit.

    ## Arguments

    - ``level`` (default 1): which level: one of the shipped levels 1 (gentle), 2 (wider pits,
      stepping stones, more enemies) or 3 (running jumps, spikes, crowds); the path of a level
      file (str or path-like; a relative path is read from the working directory when the env
      is made); a level text (a str with at least one newline); or a
      :class:`~ggp_envs.platformer.level.Level`; or a non-empty list of these, each once, of
      which each reset draws one from ``self.np_random`` (a list of one level draws nothing and
      plays as that level). Anything else, a missing file or a bad level text is a ValueError
      naming the line (and file, and list item) at fault. The training files
      (``config.json``, ``champion.json``) store the argument as given: a number or a path as
      it is, a text as a string. A ``Level`` is not JSON: to train on one, pass
      ``level=lv.to_text()``.
    - ``render_mode``: ``None``, ``"human"`` or ``"rgb_array"`` (320x240 frames, a camera
      following the player, HUD with coins, time and level).
    - ``start`` (default ``"level"``): where an episode starts: ``"level"`` on ``S``;
      ``"random"`` on a standing spot drawn each reset (Starting State), so training meets every
      part of a level, not only the parts a policy already gets to (judge on ``"level"``: a
      held-out ``start="level"``). Anything else is a ValueError naming both.
    - ``stall_steps`` (default None: off): end an episode (truncated, ``info["stalled"]`` True)
      when the player's best x has not grown for this many steps, and charge the time penalty of
      the steps left, so it returns what standing still to the time-out would. For training:
      an episode stuck before an obstacle costs ``stall_steps`` steps instead of the rest of the
      level's time (two thirds of a level-2 run's env steps; ``benchmarks/solve.py``'s
      ``stall_steps=90`` bars). Judge a policy on whole episodes (None). An int from 1 to 100,000,
      else a ValueError naming the range.

    ## Levels

    A level is a text file: header lines, then the map. ``@time <steps>`` (required) is the
    level's time limit in env steps, ``@name <text>`` (optional) its name; ``;`` starts a
    comment line; blank lines are skipped. The map is exactly 15 rows of equal width, 20 to
    4096 columns, one character per 16-pixel tile, row 0 at the top: ``.`` empty, ``X``
    ground, ``B`` brick, ``H`` hard block, ``P`` pipe (all four solid), ``?`` question block
    (solid; bumped from below it gives one coin), ``o`` coin, ``^`` spikes (deadly in the lower
    half of the cell), ``e`` a walking enemy standing in the cell, ``S`` the player's start
    (exactly one) and ``F`` the flag (exactly one, right of ``S``; reaching its column wins).
    Left and right of the map are walls, above it is sky, below it a pit.
    :mod:`ggp_envs.platformer.generator` makes levels; ``ggp/PlatformerGen-v0`` plays them.

    ## State

    For tests and tools (the rules' own state is private): the player's ``x``, ``y``, ``vx``,
    ``vy`` and ``on_ground`` (read-only; :meth:`place_player` moves it), ``flag_x``,
    :meth:`tile_code` (a tile's observation code now), ``enemies`` (a list of
    ``[x, y, direction, speed, state, squashed_at_step]``, state 0 asleep, 1 walking,
    2 squashed, 3 gone; :meth:`place_enemies` replaces them), ``steps`` (steps taken this
    episode; the time limit counts them), ``space``, ``player_body`` and ``player_shape`` (the
    pymunk objects), :meth:`observation` and :meth:`current_info` (what ``step`` would return
    now); ``levels``, ``level_labels`` and ``level_index`` (the list of levels, how records name
    them, and the one this episode plays); :meth:`level_set` and :meth:`seed_level` describe the
    level set and which level a reset seed plays (:mod:`ggp_envs.platformer.level_set`).

    ## Keyboard

    Right walks, Right+Shift runs, Up or Space jumps (with Right: forwards, with Right+Shift: a
    running jump), Left walks back; no key idles (:meth:`get_keys_to_action`).

    ## Version History

    - v0: first version (lists of levels, ``start`` and ``stall_steps`` were added later without a
      new version: every argument v0 took before plays as it did).

    ## Example

    >>> import gymnasium as gym
    >>> import ggp_envs
    >>> env = gym.make("ggp/Platformer-v0", level=1)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["level"], info["flag"]
    ((46,), 1, False)
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}
    width = 320
    height = 240
    layout: Layout = V0  # where each observation entry is (observation.V0, V1)
    observation_names = V0.names
    action_names = ("idle", "right", "right_jump", "right_run", "right_run_jump", "jump", "left")
    keyboard_help = "Right: walk, Shift: run, Up or Space: jump, Left: back"

    def get_keys_to_action(self) -> dict[tuple[int, ...], int]:
        """Keyboard play (:func:`gymnasium.utils.play.play`, ``ggp play``): Right walks, with Shift
        runs, Up or Space jumps (with Right: forwards), Left walks back (with a jump key too: there is
        no jump backwards); no key, or Shift alone, idles."""
        jump, run = ["UP", "SPACE"], ["LSHIFT", "RSHIFT"]
        return key_bindings(
            (1, ["RIGHT"]), (2, ["RIGHT"], jump), (3, ["RIGHT"], run), (4, ["RIGHT"], run, jump),
            (5, jump), (5, jump, run), (6, ["LEFT"]), (6, ["LEFT"], jump), (6, ["LEFT"], run), (6, ["LEFT"], run, jump),
        )

    def __init__(self, level: int | str | os.PathLike | Level | list = 1, render_mode: str | None = None, start: str = "level",
                 stall_steps: int | None = None):
        if start not in STARTS:
            raise ValueError(f"invalid start={start!r}: expected one of {', '.join(map(repr, STARTS))} (the S tile, or a standing "
                             "spot drawn each reset)")
        self.start = start
        self.stall_steps = None if stall_steps is None else check_range("stall_steps", stall_steps, 1, MAX_STALL_STEPS, integer=True)
        super().__init__(render_mode)
        self.action_space = spaces.Discrete(len(ACTIONS))
        low = np.array(self.layout.low, dtype=np.float32)
        high = np.ones(len(low), dtype=np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.levels, self.level_labels = resolve_levels(level)
        self.level_index = 0  # the episode's level: self.levels[self.level_index]
        self.set_level(self.levels[0])
        self._reset_state()

    # ------------------------------------------------------------------------------ level set
    def level_set(self) -> dict:
        """The levels this env's episodes play, as JSON data (:mod:`ggp_envs.platformer.level_set`)."""
        return describe_levels(self.levels, self.level_labels)

    def seed_level(self, seed: int):
        """The label of the level ``reset(seed=seed)`` plays: a shipped level's number, a file's path or ``text:<hash>``."""
        return self.level_labels[draw_index(seed_rng(seed), len(self.levels))]

    # -------------------------------------------------------------------------------- building
    def set_level(self, level: Level) -> None:
        """Play ``level`` from the next :meth:`reset` on (its codes, its pymunk space, its picture)."""
        if getattr(self, "level", None) is not level:
            self.canvas.forget("level")
        self.level: Level = level
        self.level_number = level.number
        self._build_codes()
        self._build_space()

    def _build_codes(self) -> None:
        """The padded grid of observation codes for the level as it starts (:class:`observation.Codes`)."""
        grid = Codes(self.level)
        self._pw = grid.pw
        self._bare_codes, self._start_codes = grid.bare, grid.start
        self._start_items, self._start_blocks = grid.items, grid.blocks

    def _cell(self, row: int, col: int) -> int:
        """Index of tile (row, col) in the padded code grid."""
        return (row + PAD_TOP) * self._pw + col + PAD_LEFT

    def _build_space(self) -> None:
        """A new pymunk space of the level with the player in it (:func:`physics.build_space`)."""
        self.space, self.player_body, self.player_shape = build_space(self.level)
        self._handles = None  # their C handles, asked for on the first step

    def _new_player(self) -> None:
        """Replace the player's body and shape in the space by new ones (:func:`physics.add_player`)."""
        self.space.remove(self.player_body, self.player_shape)
        self.player_body, self.player_shape = add_player(self.space)
        self._handles = None

    def __getstate__(self) -> dict:  # C handles are not copied: a copy asks for its own
        state = dict(self.__dict__)
        state["_handles"] = None
        return state

    def _reset_state(self, rng: np.random.Generator | None = None) -> None:
        lv = self.level
        sr, sc = lv.start
        jitter = float(rng.uniform(-2.0, 2.0)) if rng is not None else 0.0
        self._x = sc * TILE + TILE / 2 + jitter
        self._y = (sr + 1) * TILE - PLAYER_HH
        self._vx = self._vy = 0.0
        self.player_body.position = (self._x, self._y)
        self.player_body.velocity = (0.0, 0.0)
        self.player_body.force = (0.0, 0.0)
        self._on_ground = True
        self._jumping = False  # rising from a jump with jump held since take-off
        self._jump_input = 0  # jump button this step
        self._rising_before = False  # moving up when this step began
        self._prev_y = self._y  # y when this step began
        self._facing = 1
        self._start_x = self._x
        self._flag_x = lv.flag[1] * TILE + TILE / 2
        self._best_x = self._x
        self._best_step = 0  # the step that last set a new best x (stall_steps counts from it)
        self._codes = list(self._start_codes)
        self._window_at = None  # the first cell of the tile window last observed (None: to be read again)
        self._items = dict(self._start_items)
        self._blocks = set(self._start_blocks)
        self.enemies = []  # [x, y, direction, speed, state, squash step]
        for r, c in lv.enemies:
            if rng is not None:
                direction = 1 if rng.random() < 0.5 else -1
                speed = ENEMY_SPEED * float(rng.uniform(0.9, 1.1))
            else:
                direction, speed = -1, ENEMY_SPEED
            self.enemies.append([c * TILE + TILE / 2, (r + 1) * TILE - ENEMY_HH, direction, speed, ASLEEP, 0])
        if self.start == "random" and rng is not None:  # drawn last: the draws before are the S start's
            spots = lv.standing_spots
            row, col = spots[int(rng.integers(len(spots)))]
            self._x, self._y = col * TILE + TILE / 2 + jitter, (row + 1) * TILE - PLAYER_HH
            self.player_body.position = (self._x, self._y)
            self._best_x = self._x  # progress is counted from here, its scale still the whole level's
        self._asleep_from = 0  # enemies[i] with i >= this are asleep (they are sorted by x)
        self._walking = []  # the walking enemies (the lists in self.enemies), in their order there
        self.steps = 0
        self._coins = 0
        self._stomps = 0
        self._flag = False
        self._dead = False
        self._death = ""  # what killed the player: "pit", "spikes" or "enemy"
        self._stalled = False  # ended by stall_steps
        self._terminated = self._truncated = False

    # ------------------------------------------------------------------- state, for tests and tools
    x = property(lambda self: self._x, doc="The player's centre x, px.")
    y = property(lambda self: self._y, doc="The player's centre y, px (down from the top of the map).")
    vx = property(lambda self: self._vx, doc="The player's horizontal velocity, px/s.")
    vy = property(lambda self: self._vy, doc="The player's vertical velocity, px/s (positive = falling).")
    on_ground = property(lambda self: self._on_ground, doc="Whether the player stands on a solid tile.")
    flag_x = property(lambda self: self._flag_x, doc="The x the player's centre must reach to touch the flag, px.")

    def tile_code(self, row: int, col: int) -> float:
        """The observation code of tile (``row``, ``col``) now: 0 empty, 1 solid, 0.5 coin, -1 deadly."""
        return self._codes[self._cell(row, col)]

    def place_player(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> None:
        """Put the player at (x, y) px with velocity (vx, vy) px/s; a move forward earns no progress reward."""
        self._x, self._y, self._vx, self._vy = float(x), float(y), float(vx), float(vy)
        self.player_body.position = (self._x, self._y)
        self.player_body.velocity = (self._vx, self._vy)
        self._on_ground = self._standing()
        self._best_x = max(self._best_x, self._x)

    def place_enemies(self, enemies) -> None:
        """Replace the enemies by ``enemies``, ``(x, y, direction, speed)`` each (px, +-1, px/s), all awake."""
        self.enemies = [[float(x), float(y), direction, float(speed), WALKING, 0] for x, y, direction, speed in enemies]
        self._asleep_from = len(self.enemies)
        self._walking = list(self.enemies)

    # ------------------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed, options=options)
        if len(self.levels) > 1 and self.levels[index := draw_index(self.np_random, len(self.levels))] is not self.level:
            self.level_index = index  # the episode's level, drawn from the seed (nothing is drawn for one level)
            self.set_level(self.levels[index])  # with a new pymunk space
        elif self.steps:  # a new player in the level's space: it plays as a new space would
            self._new_player()
        self._reset_state(self.np_random)
        if self.render_mode == "human":
            self.render()
        return self.observation(), self.current_info()

    def step(self, action):
        a = action if type(action) is int and 0 <= action < _N_ACTIONS else self._action_index(action)
        if self._terminated or self._truncated:
            return self._finished_step(self.observation(), self._terminated, self._truncated, self.current_info())
        move, run, jump = ACTIONS[a]
        if move:
            self._facing = move
        # the physics (physics.move_player), on the C handles of the space, asked for once
        self._rising_before = self._vy < 0.0
        self._prev_y = self._y
        self._jump_input = jump
        handles = self._handles
        if handles is None or handles[0] is not self.space or handles[1] is not self.player_body:
            handles = self._handles = (self.space, self.player_body, self.player_shape,
                                       chipmunk.handles(self.space, self.player_body, self.player_shape))
        x, y, self._vx, self._vy, self._jumping = step_player(handles[3], move, run, jump, self._on_ground, self._jumping)
        self._x, self._y = x, y
        self._on_ground = self._standing()
        reward = 0.0
        reward += self._touch_items_and_blocks()
        reward += self._update_enemies()
        if x > self._best_x:
            new_best = min(x, self._flag_x)
            if new_best > self._best_x:
                reward += PROGRESS_REWARD * (new_best - self._best_x) / (self._flag_x - self._start_x)
                self._best_x = new_best
                self._best_step = self.steps + 1
        reward -= TIME_PENALTY
        self.steps += 1
        if not self._dead and y - PLAYER_HH > ROWS * TILE:
            self._dead = True
            self._death = "pit"
        if self._dead:
            reward += DEATH_PENALTY
            self._terminated = True
        elif x >= self._flag_x:
            self._flag = True
            reward += FLAG_REWARD
            self._terminated = True
        elif self.steps >= self.level.time_limit:
            self._truncated = True
        elif self.stall_steps is not None and self.steps - self._best_step >= self.stall_steps:
            self._truncated = self._stalled = True
            reward -= TIME_PENALTY * (self.level.time_limit - self.steps)  # the rest of the time, as if spent standing
        if self.render_mode == "human":
            self.render()
        return self.observation(), reward, self._terminated, self._truncated, self.current_info()

    def current_info(self) -> dict:
        """The info of the current state (what ``step`` returns with it)."""
        progress = (self._best_x - self._start_x) / TILE
        info = {
            "x": self._x / TILE,
            "coins": self._coins,
            "stomps": self._stomps,
            "flag": self._flag,
            "level": self.level_number,
            "time_left": self.level.time_limit - self.steps,
            "death": self._death,
            "score": int(progress) + 10 * self._coins + 10 * self._stomps + (100 if self._flag else 0),
        }
        if self.stall_steps is not None:
            info["stalled"] = self._stalled
        return info

    # -------------------------------------------------------------------------------- rules
    def _standing(self) -> bool:
        """Whether the player's feet rest on a solid tile (tile test, a little under the feet)."""
        if self._vy < -1.0:
            return False
        pw = self._pw
        row = int((self._y + PLAYER_HH + 1.5) // TILE)
        if row < -PAD_TOP or row >= ROWS + PAD_BOTTOM:
            return False
        base = (row + PAD_TOP) * pw + PAD_LEFT
        left = int((self._x - PLAYER_HW + 2.0) // TILE)
        right = int((self._x + PLAYER_HW - 2.0) // TILE)
        return self._is_floor(base + max(left, -PAD_LEFT)) or self._is_floor(base + min(right, pw - PAD_LEFT - 1))

    def _is_floor(self, cell: int) -> bool:
        """Whether the code-grid cell under the feet holds them: in v0, any solid tile."""
        return self._codes[cell] == SOLID_CODE

    def _touch_items_and_blocks(self) -> float:
        """Coins and spikes the player overlaps; a ``?`` block bumped from below. Returns the reward."""
        reward = 0.0
        x, y = self._x, self._y
        items = self._items
        if items:
            pw = self._pw
            left = int((x - PLAYER_HW) // TILE) + PAD_LEFT
            right = int((x + PLAYER_HW) // TILE) + PAD_LEFT
            top = int((y - PLAYER_HH) // TILE) + PAD_TOP
            bottom = int((y + PLAYER_HH) // TILE) + PAD_TOP
            keys = {top * pw + left, top * pw + right, bottom * pw + left, bottom * pw + right}
            for key in keys:
                kind = items.get(key)
                if kind is None:
                    continue
                if kind == "o":
                    del items[key]
                    self._codes[key] = self._bare_codes[key]
                    self._window_at = None
                    self._coins += 1
                    reward += COIN_REWARD
                elif y + PLAYER_HH > (key // pw - PAD_TOP) * TILE + TILE / 2:  # spikes: the lower half
                    self._dead = True
                    self._death = "spikes"
        if self._blocks and self._rising_before and self._vy > -1.0:  # the rise stopped: a ceiling?
            head = y - PLAYER_HH
            row = int((head - 2.0) // TILE)
            key = self._cell(row, int(x // TILE))
            if head - (row + 1) * TILE < 2.5 and key in self._blocks:
                self._blocks.discard(key)
                self._coins += 1
                reward += COIN_REWARD
        return reward

    def _update_enemies(self) -> float:
        """Wake, walk and collide the enemies (the walking ones in their order). Returns the reward."""
        enemies, walking = self.enemies, self._walking
        x, y = self._x, self._y
        n = len(enemies)
        i = self._asleep_from
        while i < n and enemies[i][0] - x < ENEMY_WAKE:
            enemies[i][4] = WALKING
            walking.append(enemies[i])
            i += 1
        self._asleep_from = i
        if not walking:
            return 0.0
        codes, pw = self._codes, self._pw
        step_dt = DT
        reward = 0.0
        prev_feet = self._prev_y + PLAYER_HH  # where the feet were before this step
        stomped = stopped = False
        for e in walking:
            if e[4] != WALKING:
                stopped = True
                continue
            ex, ey, d = e[0], e[1], e[2]
            if ex < x - 2 * ENEMY_WAKE:
                e[4] = GONE
                stopped = True
                continue
            nx = ex + d * e[3] * step_dt
            front = int((nx + d * ENEMY_HW) // TILE)
            row = int(ey // TILE)
            base = (row + PAD_TOP) * pw + PAD_LEFT + front
            ahead = codes[base]
            if ahead == SOLID_CODE or ahead == DEADLY or codes[base + pw] != SOLID_CODE:  # wall, spikes, ledge
                e[2] = -d
            else:
                e[0] = ex = nx
            if abs(ex - x) < PLAYER_HW + ENEMY_HW and abs(ey - y) < PLAYER_HH + ENEMY_HH and not self._dead:
                if self._vy > 0.0 and (y < ey or prev_feet <= ey - ENEMY_HH + 6.0):  # falling onto it
                    e[4] = SQUASHED
                    e[5] = self.steps
                    self._stomps += 1
                    reward += STOMP_REWARD
                    stomped = stopped = True
                elif not stomped:
                    self._dead = True
                    self._death = "enemy"
        if stopped:
            self._walking = [e for e in walking if e[4] == WALKING]
        if stomped:  # bounce; holding jump bounces as high as a jump, and holding it on keeps rising
            self._jumping = True
            self._vy = -(JUMP_SPEED if self._jump_input else BOUNCE_SPEED)
            self.player_body.velocity = (self._vx, self._vy)
            self._on_ground = False
        return reward

    def observation(self) -> np.ndarray:
        """The observation of the current state (a new float32 array)."""
        x, y = self._x, self._y
        vx = self._vx / RUN_SPEED
        vy = self._vy / MAX_FALL
        height = (ROWS * TILE - y - PLAYER_HH) / (ROWS * TILE)
        obs = [
            -1.0 if vx < -1.0 else (1.0 if vx > 1.0 else vx),
            -1.0 if vy < -1.0 else (1.0 if vy > 1.0 else vy),
            1.0 if self._on_ground else 0.0,
            0.0 if height < 0.0 else (1.0 if height > 1.0 else height),
            (x % TILE) / TILE,
        ]
        # the tile window, rows of the code grid
        layout = self.layout
        row = int(y // TILE)
        row = -1 if row < -1 else (ROWS + 1 if row > ROWS + 1 else row)
        col = int(x // TILE)
        last = self.level.cols - 1
        col = -1 if col < -1 else (last if col > last else col)
        b = (row + PAD_TOP + layout.rows[0]) * self._pw + col + PAD_LEFT + layout.cols[0]
        if b != self._window_at:  # the window moved (or a code in the grid changed: _window_at = None)
            codes, pw, w = self._codes, self._pw, len(layout.cols)
            window = codes[b : b + w]
            for k in range(1, len(layout.rows)):
                window += codes[b + k * pw : b + k * pw + w]
            self._window, self._window_at = window, b
        obs += self._window
        # the two nearest walking enemies in view
        d1 = d2 = math.inf
        e1 = e2 = None
        for e in self._walking:
            if e[4] != WALKING:  # stopped since the last step (by a tool writing its state)
                continue
            dx, dy = e[0] - x, e[1] - y
            if -ENEMY_VIEW_X < dx < ENEMY_VIEW_X and -ENEMY_VIEW_Y < dy < ENEMY_VIEW_Y:
                d = dx * dx + dy * dy
                if d < d1:
                    d2, e2 = d1, e1
                    d1, e1 = d, e
                elif d < d2:
                    d2, e2 = d, e
        velocity = layout.enemy_velocity
        for e in (e1, e2):
            if e is None:
                obs += (0.0, 0.0, 0.0, 0.0) if velocity else (0.0, 0.0, 0.0)
            elif velocity:
                v = e[2] * e[3] / ENEMY_VMAX
                obs += ((e[0] - x) / ENEMY_VIEW_X, (e[1] - y) / ENEMY_VIEW_Y, -1.0 if v < -1.0 else (1.0 if v > 1.0 else v), 1.0)
            else:
                obs += ((e[0] - x) / ENEMY_VIEW_X, (e[1] - y) / ENEMY_VIEW_Y, 1.0)
        return np.array(obs, dtype=np.float32)

    # ------------------------------------------------------------------------------ drawing
    def _draw(self, canvas) -> None:
        from . import draw

        pygame = load_pygame()
        surface = canvas.surface
        level_w = self.level.cols * TILE
        cam = int(min(max(self._x - 8 * TILE, 0), level_w - self.width))
        scenery = canvas.cached("level", lambda: draw.paint_level(pygame, self.level))
        surface.blit(scenery, (0, 0), (cam, 0, self.width, self.height))
        for r, c in self.level.coins:
            if self._cell(r, c) in self._items and cam - TILE < c * TILE < cam + self.width:
                draw.draw_coin(pygame, surface, c * TILE - cam, r * TILE)
        for r, c in self.level.blocks:
            if self._cell(r, c) in self._blocks and cam - TILE < c * TILE < cam + self.width:
                draw.draw_block(pygame, surface, c * TILE - cam, r * TILE)
        for e in self.enemies:
            squashed = e[4] == SQUASHED and self.steps - e[5] < SQUASH_STEPS
            if (e[4] in (ASLEEP, WALKING) or squashed) and cam - TILE < e[0] < cam + self.width + TILE:
                draw.draw_enemy(pygame, surface, int(e[0]) - cam, int(e[1]), int(ENEMY_HW), squashed, self.steps)
        draw.draw_player(
            pygame, surface, int(self._x) - cam, int(self._y), int(PLAYER_HW), int(PLAYER_HH), self._facing, self._dead
        )
        time_left = max(self.level.time_limit - self.steps, 0) // 30
        canvas.text(f"COINS {self._coins:02d}", (6, 4), 18)
        canvas.text(f"LEVEL {self.level_number}", (130, 4), 18)
        canvas.text(f"TIME {time_left:03d}", (250, 4), 18)
        if self._flag:
            canvas.text("COURSE CLEAR!", (110, 100), 24)

