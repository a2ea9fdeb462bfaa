"""Flappy Bird: steer a bird through gaps in scrolling pipes by flapping.

The rules are plain Python arithmetic on floats in :meth:`FlappyBirdEnv.step`; every piece of
state is a public attribute (listed under "State" in the class docstring) and
:meth:`FlappyBirdEnv.load_state` takes a whole state, so a batched version can be checked
against this one and hand an episode over to it. :func:`heuristic` is a scripted player that
reads only the observation.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ggp_envs._base import GameEnv, check_range
from ggp_envs.canvas import load_pygame
from ggp_envs.keys import key_bindings

__all__ = ["FlappyBirdEnv", "heuristic"]

# Fixed geometry of the world, in pixels (y grows downwards, as on screen).
WIDTH = 288  #: frame width
HEIGHT = 512  #: frame height
GROUND_Y = 400  #: top of the ground; the playfield is 0 <= y < GROUND_Y
BIRD_X = 60  #: horizontal centre of the bird, which never moves sideways
BIRD_R = 12  #: half side of the bird's square hitbox (24 x 24 px)
PIPE_W = 52  #: pipe width
PIPE_MARGIN = 60  #: shortest pipe stump above and below a gap
MAX_FALL = 10.0  #: fastest fall, px/frame
VELOCITY_SCALE = 20.0  #: the velocity entry of the observation is velocity / VELOCITY_SCALE
START_Y = GROUND_Y / 2  #: the bird's starting height (centre)
FIRST_PIPE_X = WIDTH  #: left edge of the first pipe at reset: just off the right of the screen

ALIVE_REWARD = 0.01  #: reward of every step the bird survives
PIPE_REWARD = 1.0  #: extra reward of the step on which a pipe is passed
DEATH_REWARD = -1.0  #: the whole reward of the step on which the bird dies

# A pipe with left edge x overlaps the bird horizontally while PIPE_TOUCH_X <= x < BIRD_RIGHT.
BIRD_RIGHT = BIRD_X + BIRD_R  #: right edge of the bird
PIPE_TOUCH_X = BIRD_X - BIRD_R - PIPE_W  #: left edge of a pipe whose right edge touches the bird's left edge
_LIP = 12  # height of the wider lip at a pipe's mouth (drawing only)
_STRIPE = 24  # period of the ground's stripes (drawing only)


class FlappyBirdEnv(GameEnv):
    """Flap through the gaps of endlessly scrolling pipes.

    ## Description

    A bird hangs at a fixed horizontal position while pipes scroll towards it from the right at
    ``scroll_speed`` px per frame. Each frame gravity pulls the bird down (``velocity += gravity``,
    falling at most 10 px/frame); a flap sets the velocity to ``-flap_strength`` (upwards). Each
    pipe has a gap of ``gap_size`` px whose top edge is drawn uniformly from
    ``[60, 400 - 60 - gap_size]`` (``self.np_random``), so at least 60 px of pipe stand above and
    below every gap. Consecutive pipes are ``pipe_spacing`` px apart (left edge to left edge).
    The world is 288 x 512 px: the playfield is ``0 <= y < 400`` with the ground below it; the bird
    is a 24 x 24 px square centred at ``x = 60``; pipes are 52 px wide. One step is one frame at
    30 frames per second.

    ## Action Space

    ``Discrete(2)``: 0 = idle (let gravity act), 1 = flap.

    ## Observation Space

    ``Box(low, high, (8,), float32)``. Heights are divided by the playfield height (400 px, so 0 is
    the top of the screen and 1 the ground), horizontal distances by the screen width (288 px), and
    every entry is clipped to its range. The "next pipe" is the first pipe the bird has not yet
    completely passed (it stays the next pipe while the bird flies through it).

    | index | name          | meaning                                                   | min   | max |
    |-------|---------------|-----------------------------------------------------------|-------|-----|
    | 0     | bird_y        | bird's centre below the top of the screen / 400           | 0     | 1   |
    | 1     | bird_vy       | vertical velocity / 20 (negative = rising)                | -1    | 1   |
    | 2     | pipe1_dx      | next pipe's left edge minus the bird's centre x / 288     | -1    | 1   |
    | 3     | pipe1_top     | next pipe: top edge of the gap / 400                      | 0     | 1   |
    | 4     | pipe1_bottom  | next pipe: bottom edge of the gap / 400                   | 0     | 1   |
    | 5     | pipe2_dx      | pipe after it: left edge minus the bird's centre x / 288  | -1    | 1   |
    | 6     | pipe2_top     | pipe after it: top edge of the gap / 400                  | 0     | 1   |
    | 7     | pipe2_bottom  | pipe after it: bottom edge of the gap / 400               | 0     | 1   |

    The distances are clipped at 1 (a pipe one screen width away or farther); while the bird is
    inside the next pipe its distance is negative, down to -(52 + 12) / 288.

    ## Rewards

    +0.01 for every step the bird survives, and +1 more on the step it passes a pipe (its right
    edge goes past the bird's left edge), so that step gives 1.01. The step on which the bird dies
    gives exactly -1 (no survival or pipe reward). ``info["score"]`` is the number of pipes passed.

    ## Starting State

    The bird is at height 200 (the middle of the playfield) with velocity 0; the first pipe's
    left edge is at x = 288, just off the right of the screen; at the default speed it reaches the
    bird on frame 55 and is passed on frame 74. Only the gap heights are random.

    ## Episode End

    ``terminated`` when the bird touches a pipe, the ground (bottom edge at y >= 400) or the top
    of the screen (top edge at y <= 0: the ceiling kills too). There is no internal truncation;
    the registered id truncates after ``max_episode_steps``.

    ## Arguments

    - ``gap_size`` (float, default 100, in [40, 250]): height of the gap in each pipe, px.
    - ``pipe_spacing`` (float, default 180, in [100, 400]): horizontal distance between the left
      edges of consecutive pipes, px.
    - ``scroll_speed`` (float, default 4, in [1, 12]): pipe speed, px per frame.
    - ``gravity`` (float, default 1, in [0.2, 3]): downward acceleration, px per frame squared.
    - ``flap_strength`` (float, default 9, in [1, 20]): upward speed a flap sets, px per frame.
    - ``render_mode`` (None, ``"human"`` or ``"rgb_array"``).

    Out-of-range values raise ``ValueError`` naming the argument and its range. The defaults are
    playable for a good player (:func:`heuristic` passes hundreds of pipes) while random flapping
    passes almost none; extreme combinations (tiny gaps, fast scrolling, weak flaps) can make a
    game impossible.

    ## State

    Public attributes, all plain floats, ints and lists (the batched
    :class:`~ggp_envs.vector.FlappyBirdVectorEnv` reads the fixed ones and hands a state over
    through :meth:`load_state`):

    - ``bird_y``, ``bird_vy``: the bird's centre height (px, down from the top) and velocity (px/frame).
    - ``pipe_x``: left edge of the next pipe; pipe ``k`` of ``gap_tops`` is at ``pipe_x + k * pipe_spacing``.
    - ``gap_tops``: the gap top edges of the next ``n_pipes`` pipes, next first (drawn ahead, so
      drawing never draws random numbers); ``passed_gap_top``: the pipe passed last (None before the first).
    - ``score``, ``frame``: pipes passed and steps taken this episode; ``done``: the bird died.
    - ``n_pipes`` (fixed by the arguments): ``int(288 // pipe_spacing) + 3``; ``gap_top_low`` and
      ``gap_top_high``: the range of a gap's top edge, ``top = low + (high - low) * u``.

    :meth:`load_state` puts a whole state in; :meth:`observation` gives the observation of the
    current state.

    ## Keyboard

    Space or Up flaps, no key idles (:meth:`get_keys_to_action`; ``ggp play ggp/FlappyBird-v0``).

    ## Version History

    - v0: first version.

    ## Example

    >>> import gymnasium as gym
    >>> import ggp_envs
    >>> env = gym.make("ggp/FlappyBird-v0", gap_size=120)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["score"]
    ((8,), 0)
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}
    width = WIDTH
    height = HEIGHT
    observation_names = (
        "bird_y",
        "bird_vy",
        "pipe1_dx",
        "pipe1_top",
        "pipe1_bottom",
        "pipe2_dx",
        "pipe2_top",
        "pipe2_bottom",
    )
    action_names = ("idle", "flap")
    keyboard_help = "Space or Up: flap"

    def get_keys_to_action(self) -> dict[tuple[int, ...], int]:
        """Keyboard play (:func:`gymnasium.utils.play.play`, ``ggp play``): Space or Up flaps; no key idles."""
        return key_bindings((1, ["SPACE"]), (1, ["UP"]), (1, ["SPACE"], ["UP"]))

    def __init__(
        self,
        gap_size: float = 100.0,
        pipe_spacing: float = 180.0,
        scroll_speed: float = 4.0,
        gravity: float = 1.0,
        flap_strength: float = 9.0,
        render_mode: str | None = None,
    ):
        super().__init__(render_mode=render_mode)
        self.gap_size = check_range("gap_size", gap_size, 40, 250)
        self.pipe_spacing = check_range("pipe_spacing", pipe_spacing, 100, 400)
        self.scroll_speed = check_range("scroll_speed", scroll_speed, 1, 12)
        self.gravity = check_range("gravity", gravity, 0.2, 3)
        self.flap_strength = check_range("flap_strength", flap_strength, 1, 20)

        self.observation_space = spaces.Box(
            low=np.array([0, -1, -1, 0, 0, -1, 0, 0], dtype=np.float32),
            high=np.ones(8, dtype=np.float32),
            dtype=np.float32,
        )
        self.action_space = spaces.Discrete(2)

        # Range of a gap's top edge, and how many upcoming pipes to keep so every pipe on
        # screen is known before it is drawn (rendering never draws random numbers).
        self.gap_top_low = float(PIPE_MARGIN)
        self.gap_top_high = GROUND_Y - PIPE_MARGIN - self.gap_size
        self.n_pipes = int(WIDTH // self.pipe_spacing) + 3

        # Game state (set by reset).
        self.bird_y = START_Y
        self.bird_vy = 0.0
        self.pipe_x = float(FIRST_PIPE_X)  # left edge of the next pipe; pipe i is at pipe_x + i * spacing
        self.gap_tops: list[float] = []  # gap top of the next pipe and those after it
        self.passed_gap_top: float | None = None  # the pipe passed last (still drawn while on screen)
        self.score = 0
        self.frame = 0
        self.done = True  # no episode before the first reset (step raises ResetNeeded)
        self._obs = None  # the observation of the current state

    # -------------------------------------------------------------------- rules
    def _new_gap_top(self) -> float:
        return self.gap_top_low + (self.gap_top_high - self.gap_top_low) * float(self.np_random.random())

    def observation(self) -> np.ndarray:
        """The observation of the current state (a new float32 array)."""
        y = self.bird_y / GROUND_Y
        y = 0.0 if y < 0.0 else (1.0 if y > 1.0 else y)
        vy = self.bird_vy / VELOCITY_SCALE
        vy = -1.0 if vy < -1.0 else (1.0 if vy > 1.0 else vy)
        dx1 = (self.pipe_x - BIRD_X) / WIDTH
        dx2 = dx1 + self.pipe_spacing / WIDTH
        if dx1 > 1.0:
            dx1 = 1.0
        if dx2 > 1.0:
            dx2 = 1.0
        top1, top2 = self.gap_tops[0], self.gap_tops[1]
        gap = self.gap_size
        return np.array(
            [
                y,
                vy,
                dx1,
                top1 / GROUND_Y,
                (top1 + gap) / GROUND_Y,
                dx2,
                top2 / GROUND_Y,
                (top2 + gap) / GROUND_Y,
            ],
            dtype=np.float32,
        )

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed, options=options)
        self.bird_y = START_Y
        self.bird_vy = 0.0
        self.pipe_x = float(FIRST_PIPE_X)
        low, span = self.gap_top_low, self.gap_top_high - self.gap_top_low
        self.gap_tops = [low + span * u for u in self.np_random.random(self.n_pipes).tolist()]
        self.passed_gap_top = None
        self.score = 0
        self.frame = 0
        self.done = False
        self._obs = self.observation()
        if self.render_mode == "human":
            self.render()
        return self._obs, {"score": 0}

    def step(self, action):
        if type(action) is not int or not 0 <= action <= 1:
            action = self._action_index(action)
        if self.done:
            if not self._started:
                raise self._not_started()
            return self._finished_step(self._obs, True, False, {"score": self.score})
        self.frame += 1

        # Bird: a flap sets the velocity, otherwise gravity accelerates the fall up to MAX_FALL.
        if action == 1:
            vy = -self.flap_strength
        else:
            vy = self.bird_vy + self.gravity
            if vy > MAX_FALL:
                vy = MAX_FALL
        y = self.bird_y + vy
        self.bird_vy = vy
        self.bird_y = y

        # Pipes scroll left; only the next pipe can touch the bird (pipe_spacing >= 100 > 52 + 24).
        x = self.pipe_x - self.scroll_speed
        self.pipe_x = x
        top = self.gap_tops[0]
        if (
            y + BIRD_R >= GROUND_Y
            or y - BIRD_R <= 0.0
            or (PIPE_TOUCH_X <= x < BIRD_RIGHT and (y - BIRD_R < top or y + BIRD_R > top + self.gap_size))
        ):
            self.done = True
            self._obs = self.observation()
            if self.render_mode == "human":
                self.render()
            return self._obs, DEATH_REWARD, True, False, {"score": self.score}

        reward = ALIVE_REWARD
        if x < PIPE_TOUCH_X:  # the bird has cleared the next pipe
            self.score += 1
            reward += PIPE_REWARD
            self.pipe_x = x + self.pipe_spacing
            self.passed_gap_top = self.gap_tops.pop(0)
            self.gap_tops.append(self._new_gap_top())
        self._obs = self.observation()
        if self.render_mode == "human":
            self.render()
        return self._obs, reward, False, False, {"score": self.score}

    def load_state(
        self,
        *,
        bird_y: float,
        bird_vy: float,
        pipe_x: float,
        gap_tops: list[float],
        passed_gap_top: float | None,
        score: int,
        frame: int,
        np_random: np.random.Generator | None = None,
    ) -> None:
        """Go on from the given state (the fields of "State" in the class docstring) as from a ``step``.

        The episode is not over afterwards; ``np_random``, if given, replaces the generator
        (the next pipes are drawn from it). ``gap_tops`` must hold ``n_pipes`` gap tops.
        """
        if len(gap_tops) != self.n_pipes:
            raise ValueError(f"invalid gap_tops: expected n_pipes={self.n_pipes} gap tops, got {len(gap_tops)}")
        self.bird_y = bird_y
        self.bird_vy = bird_vy
        self.pipe_x = pipe_x
        self.gap_tops = list(gap_tops)
        self.passed_gap_top = passed_gap_top
        self.score = score
        self.frame = frame
        self.done = False
        self._resume(np_random)
        self._obs = self.observation()

    # ---------------------------------------------------------------- rendering
    def _sprites(self, pygame) -> dict:
        """Surfaces drawn once with pygame primitives and blitted every frame."""
        key = (255, 0, 255)  # colour key: transparent pixels of the sprites

        sky = pygame.Surface((WIDTH, GROUND_Y))  # the ground strip covers the rest
        top, bottom = (78, 192, 202), (170, 226, 230)
        for y in range(GROUND_Y):
            t = y / GROUND_Y
            pygame.draw.line(sky, tuple(int(a + (b - a) * t) for a, b in zip(top, bottom)), (0, y), (WIDTH, y))
        for cx, cy, k in ((40, 70, 1.0), (170, 40, 0.8), (250, 110, 1.2), (110, 150, 0.7)):
            for ox, oy, r in ((0, 0, 16), (18, -6, 20), (38, 0, 15), (18, 6, 16)):
                pygame.draw.circle(sky, (245, 250, 250), (int(cx + ox * k), int(cy + oy * k)), int(r * k))
        for i, h in enumerate((30, 55, 40, 70, 35, 60, 45, 28, 65, 50, 38, 58)):
            pygame.draw.rect(sky, (150, 210, 190), (i * 24, GROUND_Y - h, 22, h))
        for x in range(0, WIDTH + 40, 40):
            pygame.draw.circle(sky, (110, 190, 110), (x, GROUND_Y), 26)

        # The ground, one stripe period wider than the screen so it can scroll.
        ground = pygame.Surface((WIDTH + _STRIPE, HEIGHT - GROUND_Y))
        ground.fill((222, 216, 149))
        pygame.draw.rect(ground, (84, 56, 71), (0, 0, WIDTH + _STRIPE, 3))
        for x in range(0, WIDTH + 2 * _STRIPE, _STRIPE):
            pygame.draw.polygon(ground, (150, 218, 80), ((x, 3), (x + 12, 3), (x + 6, 15), (x - 6, 15)))
        pygame.draw.line(ground, (100, 160, 50), (0, 15), (WIDTH + _STRIPE, 15), 2)

        # A pipe as tall as the playfield with its lip at one end: the upper pipe shows its
        # bottom part, the lower pipe (the same image flipped) its top part.
        body, dark, light = (116, 191, 46), (84, 56, 71), (158, 228, 89)
        upper = pygame.Surface((PIPE_W + 4, GROUND_Y))
        upper.fill(key)
        pygame.draw.rect(upper, body, (2, -2, PIPE_W, GROUND_Y - _LIP + 2))
        pygame.draw.rect(upper, dark, (2, -2, PIPE_W, GROUND_Y - _LIP + 2), 2)
        pygame.draw.line(upper, light, (10, 0), (10, GROUND_Y - _LIP - 2), 4)
        pygame.draw.rect(upper, body, (0, GROUND_Y - _LIP, PIPE_W + 4, _LIP))
        pygame.draw.rect(upper, dark, (0, GROUND_Y - _LIP, PIPE_W + 4, _LIP), 2)
        upper.set_colorkey(key, pygame.RLEACCEL)
        lower = pygame.transform.flip(upper, False, True)
        lower.set_colorkey(key, pygame.RLEACCEL)

        # The bird, filling its hitbox, with the wing up (rising) or down (falling).
        birds = []
        for wing_dy in (-4, 3):
            bird = pygame.Surface((2 * BIRD_R + 8, 2 * BIRD_R))
            bird.fill(key)
            r = BIRD_R
            pygame.draw.ellipse(bird, (250, 205, 40), (0, 0, 2 * r + 2, 2 * r))
            pygame.draw.ellipse(bird, (84, 56, 71), (0, 0, 2 * r + 2, 2 * r), 2)
            pygame.draw.ellipse(bird, (255, 245, 200), (2, r - 3 + wing_dy, 12, 8))
            pygame.draw.circle(bird, (255, 255, 255), (r + 6, r - 4), 5)
            pygame.draw.circle(bird, (0, 0, 0), (r + 8, r - 4), 2)
            pygame.draw.polygon(bird, (240, 110, 40), ((r + 9, r + 1), (2 * r + 7, r + 4), (r + 9, r + 7)))
            bird.set_colorkey(key, pygame.RLEACCEL)
            birds.append(bird)
        return {"sky": sky, "ground": ground, "upper": upper, "lower": lower, "birds": birds}

    def _draw(self, canvas) -> None:
        sprites = canvas.cached("sprites", lambda: self._sprites(load_pygame()))
        surface = canvas.surface
        surface.blit(sprites["sky"], (0, 0))

        upper, lower, gap = sprites["upper"], sprites["lower"], self.gap_size
        pipes = [(self.pipe_x + i * self.pipe_spacing, top) for i, top in enumerate(self.gap_tops)]
        if self.passed_gap_top is not None:
            pipes.append((self.pipe_x - self.pipe_spacing, self.passed_gap_top))
        for x, top in pipes:
            if x < WIDTH + 2:
                x, top, bottom = int(x) - 2, int(top), int(top + gap)
                surface.blit(upper, (x, 0), (0, GROUND_Y - top, PIPE_W + 4, top))
                surface.blit(lower, (x, bottom), (0, 0, PIPE_W + 4, GROUND_Y - bottom))

        offset = int(self.frame * self.scroll_speed) % _STRIPE
        surface.blit(sprites["ground"], (-offset, GROUND_Y))
        bird = sprites["birds"][0 if self.bird_vy < 0 else 1]
        surface.blit(bird, (BIRD_X - BIRD_R - 1, int(self.bird_y) - BIRD_R))

        text = str(self.score)
        canvas.text(text, (WIDTH // 2 - 7 * len(text) + 2, 32), 48, (60, 60, 60))
        canvas.text(text, (WIDTH // 2 - 7 * len(text), 30), 48)


# The scripted player plans with the default physics.
_GRAVITY, _FLAP, _SPEED = 1.0, 9.0, 4.0
_LOOKAHEAD = 36  # frames searched ahead
_SEARCH_BUDGET = 400  # simulated frames per decision at most
_SAFETY = 2.0  # px kept clear of every surface while planning


def heuristic(obs: np.ndarray) -> int:
    """A scripted player for the default settings that reads only ``obs``.

    It looks ahead: from the observed state it searches, idling before flapping, for a sequence of
    actions that keeps the bird clear of the next two pipes, the ground and the ceiling for the
    next ``_LOOKAHEAD`` frames, and plays that sequence's first action. If no safe sequence turns
    up within the search budget it flaps when the bird would sink below the next gap.
    """
    y = float(obs[0]) * GROUND_Y
    vy = float(obs[1]) * VELOCITY_SCALE
    pipes = (
        (BIRD_X + float(obs[2]) * WIDTH, float(obs[3]) * GROUND_Y, float(obs[4]) * GROUND_Y),
        (BIRD_X + float(obs[5]) * WIDTH, float(obs[6]) * GROUND_Y, float(obs[7]) * GROUND_Y),
    )
    budget = [_SEARCH_BUDGET]
    for action in (0, 1):
        if _safe_after(action, y, vy, 0, pipes, budget):
            return action
    return 1 if y + min(vy + _GRAVITY, MAX_FALL) > pipes[0][2] - BIRD_R - 6 else 0


def _safe_after(action: int, y: float, vy: float, t: int, pipes, budget: list) -> bool:
    """Whether ``action`` at frame ``t`` can be followed by a safe path up to the horizon."""
    budget[0] -= 1
    if budget[0] < 0:
        return False
    vy = -_FLAP if action == 1 else min(vy + _GRAVITY, MAX_FALL)
    y += vy
    t += 1
    if y + BIRD_R >= GROUND_Y - _SAFETY or y - BIRD_R <= _SAFETY:
        return False
    shift = t * _SPEED
    for x, top, bottom in pipes:
        x -= shift
        if BIRD_X - BIRD_R - PIPE_W - _SAFETY <= x < BIRD_X + BIRD_R + _SAFETY:
            if y - BIRD_R < top + _SAFETY or y + BIRD_R > bottom - _SAFETY:
                return False
    if t >= _LOOKAHEAD:
        return True
    return _safe_after(0, y, vy, t, pipes, budget) or _safe_after(1, y, vy, t, pipes, budget)
