"""Snake: steer a growing snake to food on a walled grid without biting a wall or itself.

The grid, the snake and the food are public attributes of :class:`SnakeEnv` (listed under
"State" in its docstring), which the batched :class:`~ggp_envs.vector.SnakeVectorEnv` reads;
:meth:`SnakeEnv.load_state` takes a whole state (the batched env's hand-off), and
:meth:`SnakeEnv.set_snake` / :meth:`SnakeEnv.set_food` set up positions for tests and tools.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from gymnasium import spaces

from ggp_envs._base import GameEnv, check_range
from ggp_envs.canvas import load_pygame
from ggp_envs.keys import key_bindings

__all__ = ["SnakeEnv", "heuristic"]

#: Headings, clockwise: 0 = up, 1 = right, 2 = down, 3 = left, as (dx, dy) with y growing downwards.
DIRS = ((0, -1), (1, 0), (0, 1), (-1, 0))
_ONE_HOT = ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))

CELL_PX = 16  # side of one grid cell in the rendered frame
BAR_PX = 24  # height of the score bar above the grid


class SnakeEnv(GameEnv):
    """Snake on a square grid with walls all around.

    ## Description

    The snake moves one cell per step in the direction it is heading. Each food it eats makes it
    one cell longer and puts a new food on a free cell chosen uniformly at random. It dies when
    its head moves into a wall or into its own body. The cell the tail is about to leave is not
    body: a snake may follow its own tail closely.

    ## Action Space

    ``Discrete(3)``, turns relative to the current heading (the snake can never reverse into
    its neck):

    | action | name     | effect                           |
    |--------|----------|----------------------------------|
    | 0      | left     | turn 90 degrees left, then move  |
    | 1      | straight | keep the heading, then move      |
    | 2      | right    | turn 90 degrees right, then move |

    ## Observation Space

    ``Box(low, high, (19,), float32)``. "Ahead", "left" and "right" are relative to the heading;
    a ray counts the free cells from the head in that direction before the first wall or body
    cell (the tail counts as body). ``g`` is ``grid_size``.

    | index | name          | meaning                                             | min | max |
    |-------|---------------|-----------------------------------------------------|-----|-----|
    | 0     | danger_ahead  | 1 if the cell ahead is wall or body, else 0         | 0   | 1   |
    | 1     | danger_left   | 1 if the cell to the left is wall or body, else 0   | 0   | 1   |
    | 2     | danger_right  | 1 if the cell to the right is wall or body, else 0  | 0   | 1   |
    | 3     | free_ahead    | free cells ahead / (g - 1)                          | 0   | 1   |
    | 4     | free_left     | free cells to the left / (g - 1)                    | 0   | 1   |
    | 5     | free_right    | free cells to the right / (g - 1)                   | 0   | 1   |
    | 6     | food_forward  | food offset along the heading / (g - 1)             | -1  | 1   |
    | 7     | food_side     | food offset to the right of the heading / (g - 1)   | -1  | 1   |
    | 8     | food_ahead    | 1 if food_forward > 0, else 0                       | 0   | 1   |
    | 9     | food_behind   | 1 if food_forward < 0, else 0                       | 0   | 1   |
    | 10    | food_left     | 1 if food_side < 0, else 0                          | 0   | 1   |
    | 11    | food_right    | 1 if food_side > 0, else 0                          | 0   | 1   |
    | 12    | heading_up    | 1 if heading up, else 0                             | 0   | 1   |
    | 13    | heading_right | 1 if heading right, else 0                          | 0   | 1   |
    | 14    | heading_down  | 1 if heading down, else 0                           | 0   | 1   |
    | 15    | heading_left  | 1 if heading left, else 0                           | 0   | 1   |
    | 16    | head_x        | head column / (g - 1), 0 = left wall side           | 0   | 1   |
    | 17    | head_y        | head row / (g - 1), 0 = top wall side               | 0   | 1   |
    | 18    | length        | snake length / g**2                                 | 0   | 1   |

    Once the grid is full there is no food and entries 6-11 are 0.

    ## Rewards

    +1 for each food eaten, -1 on death (wall or own body), 0 otherwise. ``info["score"]`` is
    the number of food eaten this episode; ``info["length"]`` the snake's length.

    ## Starting State

    A snake of length 3 with its head on the centre cell ``(g // 2, g // 2)``, heading in a
    direction drawn uniformly from the four, its body straight behind it; one food on a free
    cell drawn uniformly at random.

    Random draws, all ``u = self.np_random.random()``, in this order (so a batched version can
    reproduce them): the heading ``int(4 * u)``; then for each food, while at most half the
    cells are taken, up to 64 tries of cell ``int(g**2 * u)`` (row-major) until one is free,
    otherwise one draw ``int(n * u)`` into the ``n`` free cells listed row-major.

    ## Episode End

    - Terminated: the head hits a wall or the body (reward -1), or the snake fills the whole
      grid (a win; the last food gives +1).
    - Truncated: ``starvation_steps = max(1, round(starvation_factor * g**2))`` consecutive steps
      without eating; the step that completes that count returns ``truncated=True``.
    - The registration adds a ``TimeLimit`` of 20,000 steps.

    ## Arguments

    - ``grid_size`` (int in [5, 40], default 16): cells per side. The frame is
      ``16 * grid_size`` pixels wide and ``16 * grid_size + 24`` high (256 x 280 by default).
    - ``starvation_factor`` (number in [0.01, 100], default 2.0): steps allowed without food,
      in multiples of the grid area.
    - ``render_mode`` (None, "human" or "rgb_array").

    ## State

    Cells are indices into the ``(g + 2) x (g + 2)`` row-major grid whose border is wall: cell
    ``(x, y)`` is index ``(y + 1) * stride + x + 1`` (:meth:`index`, :meth:`cell`). Public
    attributes (the batched :class:`~ggp_envs.vector.SnakeVectorEnv` reads these):

    - ``body``: a deque of cell indices, tail first, head last; ``heading``: 0-3 as in ``DIRS``;
      ``head_x``, ``head_y``: the head's cell.
    - ``occupied``: a bytearray over the grid, 1 = wall or body.
    - ``food``: the food's cell index (-1 once the grid is full); ``food_x``, ``food_y``: its cell.
    - ``score``: food eaten this episode; ``steps_since_food``: steps since the last food.
    - Fixed by the arguments: ``stride`` (``g + 2``), ``walls`` (bytes, 1 on the border),
      ``interior`` (the grid's cell indices, row-major), ``heading_offsets`` (index change of
      a move per heading), ``cell_scale`` (``1 / (g - 1)``) and ``length_scale`` (``1 / g**2``),
      the observation's scales, and ``starvation_steps``.

    :meth:`load_state` puts a whole state in; :meth:`set_snake`, :meth:`set_food` and
    :meth:`place_food` change the position; :meth:`observation` is the current observation.

    ## Keyboard

    Left or A turns left, Right or D turns right, no key goes straight (:meth:`get_keys_to_action`,
    ``keyboard_noop = 1``). In ``ggp play ggp/Snake-v0`` a key press turns once, however long it is held.

    ## Version History

    - v0: first version.

    ## Example

    >>> import gymnasium as gym
    >>> import ggp_envs
    >>> env = gym.make("ggp/Snake-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["score"], info["length"]
    ((19,), 0, 3)
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 15}
    observation_names = (
        "danger_ahead",
        "danger_left",
        "danger_right",
        "free_ahead",
        "free_left",
        "free_right",
        "food_forward",
        "food_side",
        "food_ahead",
        "food_behind",
        "food_left",
        "food_right",
        "heading_up",
        "heading_right",
        "heading_down",
        "heading_left",
        "head_x",
        "head_y",
        "length",
    )
    action_names = ("left", "straight", "right")
    keyboard_noop = 1
    keyboard_help = "Left or A: turn left, Right or D: turn right (one turn a press)"
    keyboard_hold = False

    def get_keys_to_action(self) -> dict[tuple[int, ...], int]:
        """Keyboard play (:func:`gymnasium.utils.play.play` with ``noop=1``, ``ggp play``): Left or A
        turns left, Right or D turns right, no key goes straight (turns are relative to the heading)."""
        return key_bindings((0, ["LEFT", "a"]), (2, ["RIGHT", "d"]))

    def __init__(self, grid_size: int = 16, starvation_factor: float = 2.0, render_mode: str | None = None):
        super().__init__(render_mode)
        self.grid_size = g = check_range("grid_size", grid_size, 5, 40, integer=True)
        self.starvation_factor = check_range("starvation_factor", starvation_factor, 0.01, 100)
        self.starvation_steps = max(1, round(self.starvation_factor * g * g))
        self.width = CELL_PX * g
        self.height = CELL_PX * g + BAR_PX

        low = np.zeros(19, dtype=np.float32)
        low[6:8] = -1.0
        self.observation_space = spaces.Box(low, np.ones(19, dtype=np.float32), dtype=np.float32)
        self.action_space = spaces.Discrete(3)

        # Cells are indices into a (g + 2) x (g + 2) row-major grid whose border is wall, so one
        # occupancy lookup answers "wall or body?". Cell (x, y) is index (y + 1) * w + x + 1.
        self.stride = w = g + 2
        self.heading_offsets = (-w, 1, w, -1)  # index change per heading
        self.cell_scale = 1.0 / (g - 1)
        self.length_scale = 1.0 / (g * g)
        walls = bytearray(w * w)
        for i in range(w):
            walls[i] = walls[(w - 1) * w + i] = walls[i * w] = walls[i * w + w - 1] = 1
        self.walls = bytes(walls)
        self.interior = tuple(self.index(x, y) for y in range(g) for x in range(g))

        self.occupied = bytearray(self.walls)  # 1 = wall or body
        self.body: deque[int] = deque()  # cell indices, tail first, head last
        self.heading = 0
        self.head_x = self.head_y = 0
        self.food = -1  # cell index, -1 once the grid is full
        self.food_x = self.food_y = 0
        self.score = 0
        self.steps_since_food = 0
        self._done = (False, False)  # (terminated, truncated) of the last step
        self._over = True  # no episode before the first reset (step raises ResetNeeded)
        self._last_obs = None

    # ------------------------------------------------------------------ cells
    def index(self, x: int, y: int) -> int:
        """The cell index of column ``x``, row ``y`` (both in ``range(grid_size)``)."""
        return (y + 1) * self.stride + x + 1

    def cell(self, index: int) -> tuple[int, int]:
        """The ``(x, y)`` of a cell index."""
        y, x = divmod(index, self.stride)
        return x - 1, y - 1

    def set_snake(self, cells, heading: int) -> None:
        """Make the snake ``cells`` ((x, y) pairs, tail first, head last) heading ``heading``."""
        self._put_body([self.index(x, y) for x, y in cells], heading)

    def _put_body(self, body, heading: int) -> None:
        self.occupied = bytearray(self.walls)
        self.body = deque(body)
        for i in self.body:
            self.occupied[i] = 1
        self.heading = heading
        self.head_x, self.head_y = self.cell(self.body[-1])

    def set_food(self, index: int) -> None:
        """Put the food on cell ``index`` (-1: no food, the grid is full)."""
        self.food = index
        if index >= 0:
            self.food_x, self.food_y = self.cell(index)

    def place_food(self) -> None:
        """Put the food on a free cell drawn uniformly at random (none if the grid is full)."""
        g2 = self.grid_size * self.grid_size
        n = len(self.body)
        if n >= g2:
            self.set_food(-1)
            return
        rng = self.np_random
        occ = self.occupied
        g, w = self.grid_size, self.stride
        if 2 * n <= g2:  # at least half the cells free: rejection sampling takes < 2 draws on average
            for _ in range(64):
                c = int(rng.random() * g2)
                i = (c // g + 1) * w + c % g + 1
                if not occ[i]:
                    self.set_food(i)
                    return
        free = [i for i in self.interior if not occ[i]]
        self.set_food(free[int(rng.random() * len(free))])

    # ---------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        c = self.grid_size // 2
        heading = int(self.np_random.random() * 4)
        dx, dy = DIRS[heading]
        self.set_snake([(c - 2 * dx, c - 2 * dy), (c - dx, c - dy), (c, c)], heading)
        self.score = 0
        self.steps_since_food = 0
        self.place_food()
        self._done = (False, False)
        self._over = False
        self._last_obs = obs = self.observation()
        if self.render_mode == "human":
            self.render()
        return obs, {"score": 0, "length": 3}

    def step(self, action):
        # Python ints in range skip the general check (the hot path of a rollout).
        turn = (action if type(action) is int and 0 <= action < 3 else self._action_index(action)) - 1
        if self._over:
            if not self._started:
                raise self._not_started()
            info = {"score": self.score, "length": len(self.body)}
            return self._finished_step(self._last_obs, *self._done, info)
        h = self.heading = (self.heading + turn) & 3
        body = self.body
        occ = self.occupied
        new = body[-1] + self.heading_offsets[h]
        reward = 0.0
        terminated = truncated = False
        if occ[new] and new != body[0]:  # wall or body (the tail cell is about to be vacated)
            reward = -1.0
            terminated = True
        else:
            dx, dy = DIRS[h]
            self.head_x += dx
            self.head_y += dy
            if new == self.food:
                body.append(new)
                occ[new] = 1
                self.score += 1
                self.steps_since_food = 0
                reward = 1.0
                self.place_food()
                terminated = self.food < 0  # the snake fills the grid
            else:
                occ[body.popleft()] = 0
                body.append(new)
                occ[new] = 1
                self.steps_since_food += 1
                truncated = self.steps_since_food >= self.starvation_steps
        self._done = (terminated, truncated)
        self._over = terminated or truncated
        self._last_obs = obs = self.observation()
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, {"score": self.score, "length": len(body)}

    def load_state(
        self,
        *,
        body,
        heading: int,
        food: int,
        score: int,
        steps_since_food: int,
        np_random: np.random.Generator | None = None,
    ) -> None:
        """Go on from the given state (fields of "State" in the class docstring) as from a ``step``.

        ``body``: cell indices, tail first; ``food``: a cell index or -1. The occupancy, the
        head's and the food's cells follow from them. The episode is not over afterwards;
        ``np_random``, if given, replaces the generator (the next food is drawn from it).
        """
        self._put_body(body, heading)
        self.set_food(food)
        self.score = score
        self.steps_since_food = steps_since_food
        self._done = (False, False)
        self._over = False
        self._resume(np_random)
        self._last_obs = self.observation()

    def observation(self) -> np.ndarray:
        """The observation of the current state (a new float32 array)."""
        occ = self.occupied
        w = self.stride
        i = self.body[-1]
        h = self.heading
        # Free cells on the rays ahead, left and right: find() on the row, a strided slice for a column.
        if h & 1:  # heading right or left: the side rays are vertical
            up = occ[i - w :: -w].find(1)
            down = occ[i + w :: w].find(1)
            if h == 1:
                fa, fl, fr = occ.find(1, i + 1) - i - 1, up, down
            else:
                fa, fl, fr = i - occ.rfind(1, 0, i) - 1, down, up
        else:  # heading up or down: the side rays are horizontal
            right = occ.find(1, i + 1) - i - 1
            left = i - occ.rfind(1, 0, i) - 1
            if h == 0:
                fa, fl, fr = occ[i - w :: -w].find(1), left, right
            else:
                fa, fl, fr = occ[i + w :: w].find(1), right, left
        s = self.cell_scale
        if self.food >= 0:
            ux, uy = DIRS[h]
            dx = self.food_x - self.head_x
            dy = self.food_y - self.head_y
            fwd = dx * ux + dy * uy
            side = dy * ux - dx * uy
        else:
            fwd = side = 0
        return np.array(
            [
                1.0 if fa == 0 else 0.0,
                1.0 if fl == 0 else 0.0,
                1.0 if fr == 0 else 0.0,
                fa * s,
                fl * s,
                fr * s,
                fwd * s,
                side * s,
                1.0 if fwd > 0 else 0.0,
                1.0 if fwd < 0 else 0.0,
                1.0 if side < 0 else 0.0,
                1.0 if side > 0 else 0.0,
                *_ONE_HOT[h],
                self.head_x * s,
                self.head_y * s,
                len(self.body) * self.length_scale,
            ],
            dtype=np.float32,
        )

    # -------------------------------------------------------------- rendering
    def _background(self):
        """The score bar and the chequered grid (drawn once)."""
        bg = load_pygame().Surface((self.width, self.height))
        bg.fill((24, 26, 32), (0, 0, self.width, BAR_PX))
        for y in range(self.grid_size):
            for x in range(self.grid_size):
                shade = (34, 54, 38) if (x + y) % 2 else (40, 62, 44)
                bg.fill(shade, (x * CELL_PX, BAR_PX + y * CELL_PX, CELL_PX, CELL_PX))
        return bg

    def _draw(self, canvas) -> None:
        pygame = load_pygame()
        surface = canvas.surface
        surface.blit(canvas.cached("background", self._background), (0, 0))
        w = self.stride
        fill = surface.fill
        body = self.body
        side = CELL_PX - 2
        for i in body:
            y, x = divmod(i, w)
            fill((70, 190, 90), ((x - 1) * CELL_PX + 1, BAR_PX + (y - 1) * CELL_PX + 1, side, side))
        if body:
            hx, hy = self.head_x * CELL_PX, BAR_PX + self.head_y * CELL_PX
            fill((160, 240, 120), (hx, hy, CELL_PX, CELL_PX))
            ux, uy = DIRS[self.heading]
            cx, cy = hx + CELL_PX // 2 + ux * 3, hy + CELL_PX // 2 + uy * 3  # eyes, towards the heading
            for sign in (-1, 1):
                fill((20, 30, 20), (cx - uy * sign * 3 - 1, cy + ux * sign * 3 - 1, 3, 3))
        if self.food >= 0:
            r = CELL_PX // 2
            pygame.draw.circle(
                surface, (230, 60, 60), (self.food_x * CELL_PX + r, BAR_PX + self.food_y * CELL_PX + r), r - 2
            )
        canvas.text(f"Score {self.score}", (6, 5), 22)
        if self.width >= 160:
            canvas.text(f"Length {len(body)}", (self.width // 2, 5), 22, (170, 170, 170))


def heuristic(obs: np.ndarray) -> int:
    """A scripted player that reads only the observation.

    Among the moves whose next cell is free it prefers the ones that bring it closer to the food
    and breaks ties by the longer free ray; with no safe move it goes straight.
    """
    danger = (obs[1], obs[0], obs[2])  # indexed by action: left, straight, right
    free = (obs[4], obs[3], obs[5])
    toward = (obs[10] > 0.5, obs[8] > 0.5, obs[11] > 0.5)
    best, best_key = 1, None
    for a in (1, 0, 2):
        if danger[a] > 0.5:
            continue
        key = (toward[a], free[a])
        if best_key is None or key > best_key:
            best, best_key = a, key
    return best
