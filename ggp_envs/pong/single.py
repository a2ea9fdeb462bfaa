"""Single-player Pong: the agent's left paddle against the built-in computer paddle.

A thin adapter over :class:`ggp_envs.pong.rules.PongRules`; the physics live there. The state
is public: ``PongEnv.rules`` and ``PongEnv.computer`` (:class:`~ggp_envs.pong.rules.ComputerPaddle`),
and :meth:`PongEnv.load_state` sets both at once (the batched env's hand-off).
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ggp_envs._base import GameEnv, check_range
from ggp_envs.keys import key_bindings
from ggp_envs.pong import rules as R
from ggp_envs.pong.draw import draw_pong
from ggp_envs.pong.rules import ComputerPaddle, PongRules

__all__ = ["PongEnv", "heuristic"]


class PongEnv(GameEnv):
    """Pong against a computer paddle: return the ball, make the computer miss.

    ## Description

    The agent moves the left paddle, the built-in :class:`~ggp_envs.pong.rules.ComputerPaddle`
    the right one. The ball bounces off the top and bottom walls; off a paddle its angle depends
    on where it hits (flat at the centre, up to 60 degrees at the edges) and each return speeds
    it up by 0.5 px/frame from 4 up to 10. A side scores when the ball leaves the court behind
    the other paddle; the next serve goes from the centre towards the side that lost the point.
    The court is 320 x 240 px, paddles 6 x 36 px, ball 6 x 6 px, the agent's paddle moves
    4 px/frame. The full rules (and what ends a very long rally) are in
    :mod:`ggp_envs.pong.rules`.

    ## Action Space

    ``Discrete(3)``: 0 = up, 1 = stay, 2 = down.

    ## Observation Space

    ``Box(-1, 1, (7,), float32)``, from the agent's (left) side. Positions are scaled from the
    court to [-1, 1] (y: -1 = top; x: -1 = the agent's end), velocities are divided by the
    agent's paddle speed (index 1) or by the ball's top speed of 10 px/frame (5, 6).

    | index | name       | meaning                                     | min   | max  |
    |-------|------------|---------------------------------------------|-------|------|
    | 0     | own_y      | agent paddle centre y                       | -0.85 | 0.85 |
    | 1     | own_vy     | agent paddle movement in the last frame     | -1    | 1    |
    | 2     | opponent_y | computer paddle centre y                    | -0.85 | 0.85 |
    | 3     | ball_x     | ball centre x (clipped past the court ends) | -1    | 1    |
    | 4     | ball_y     | ball centre y                               | -0.975| 0.975|
    | 5     | ball_vx    | ball x velocity (< 0: towards the agent)    | -1    | 1    |
    | 6     | ball_vy    | ball y velocity (< 0: upwards)              | -1    | 1    |

    The declared space is [-1, 1] for every entry.

    ## Rewards

    +1 for each point the agent wins, -1 for each point it loses, 0 on other frames.

    ## Starting State

    Scores 0-0, both paddles centred, the ball in the centre served at 4 px/frame towards a
    random side at a random angle within 30 degrees of horizontal (from the env's seeded
    ``np_random``, which also draws the computer's aiming errors).

    ## Episode End

    Terminated when either side reaches ``target_score`` points. The registration adds a
    ``max_episode_steps`` truncation. ``info["score"]`` is the agent's points and
    ``info["opponent_score"]`` the computer's.

    ## Arguments

    * ``target_score`` (int in [1, 100], default 11): points that win the game.
    * ``computer_speed`` (float in [0.5, 8], default 3.5): the computer paddle's speed, px/frame.
    * ``computer_reaction`` (int in [0, 60], default 3): frames of lag in what the computer sees
      of the ball.
    * ``computer_error`` (float in [0, 5], default 0.5): the computer aims its centre a random
      offset up to this many paddle half-lengths (18 px) from the ball, drawn anew for each ball
      coming at it; above about 1.2 it misses some balls it stands in front of.
    * ``render_mode``: None, ``"human"`` or ``"rgb_array"`` (320 x 240 frames, 60 fps).

    The defaults are beaten by a paddle that follows the ball's height (:func:`heuristic`)
    but not by random play.

    ## State

    Public: ``rules``, the :class:`~ggp_envs.pong.rules.PongRules` of the match (ball, paddles,
    scores, rally; its ``rng`` is ``np_random``), and ``computer``, the
    :class:`~ggp_envs.pong.rules.ComputerPaddle` on the right (what it saw of the ball, its
    aim), each with its ``state_fields``. :meth:`load_state` sets them together (for the batched
    :class:`~ggp_envs.vector.PongVectorEnv`'s hand-off).

    ## Keyboard

    Up or W moves up, Down or S down, no key stays (:meth:`get_keys_to_action`, ``keyboard_noop = 1``).

    ## Version History

    * v0: first version.

    ## Example

    >>> import gymnasium as gym
    >>> import ggp_envs
    >>> env = gym.make("ggp/Pong-v0", computer_speed=4.0)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["score"], info["opponent_score"]
    ((7,), 0, 0)
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 60}
    width = R.WIDTH
    height = R.HEIGHT
    observation_names = ("own_y", "own_vy", "opponent_y", "ball_x", "ball_y", "ball_vx", "ball_vy")
    action_names = ("up", "stay", "down")
    keyboard_noop = 1
    keyboard_help = "Up or W: up, Down or S: down"

    def get_keys_to_action(self) -> dict[tuple[int, ...], int]:
        """Keyboard play (:func:`gymnasium.utils.play.play` with ``noop=1``, ``ggp play``): Up or W
        moves the left paddle up, Down or S down; no key stays."""
        return key_bindings((0, ["UP", "w"]), (2, ["DOWN", "s"]))

    def __init__(self, render_mode: str | None = None, target_score: int = 11, computer_speed: float = 3.5,
                 computer_reaction: int = 3, computer_error: float = 0.5):
        super().__init__(render_mode)
        self.target_score = check_range("target_score", target_score, 1, 100, integer=True)
        self.computer_speed = check_range("computer_speed", computer_speed, 0.5, R.MAX_PADDLE_SPEED)
        self.computer_reaction = check_range("computer_reaction", computer_reaction, 0, 60, integer=True)
        self.computer_error = check_range("computer_error", computer_error, 0.0, 5.0)
        self.observation_space = spaces.Box(-1.0, 1.0, (7,), np.float32)
        self.action_space = spaces.Discrete(3)
        self.rules = PongRules(self.np_random, self.target_score, R.PADDLE_SPEED, self.computer_speed)
        self.computer = ComputerPaddle(self.rules, 1, self.computer_reaction, self.computer_error)
        self._over = False
        self._last = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.rules.reset(self.np_random)
        self.computer.reset()
        self._over = False
        obs = self.rules.observe(0)
        info = {"score": 0, "opponent_score": 0}
        self._last = (obs, info)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        a = self._action_index(action)
        if self._over:
            return self._finished_step(self._last[0], True, False, self._last[1])
        r = self.rules
        scorer = r.step(a, self.computer.act())
        if scorer < 0:
            reward = 0.0
            terminated = False
        else:
            reward = 1.0 if scorer == 0 else -1.0
            terminated = r.winner >= 0
        obs = r.observe(0)
        info = {"score": r.score_left, "opponent_score": r.score_right}
        if terminated:
            self._over = True
            self._last = (obs, info)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, info

    def load_state(self, *, rules: dict, computer: dict, np_random: np.random.Generator | None = None) -> None:
        """Go on from the given state as from a ``step``: ``rules`` and ``computer`` map their
        ``state_fields`` to values (see :meth:`PongRules.load_state`, :meth:`ComputerPaddle.load_state`).

        The match is not over afterwards; ``np_random``, if given, replaces the generator (the
        rules' serves and the computer's aims are drawn from it).
        """
        self.rules.load_state(**rules)
        self.computer.load_state(**computer)
        self._over = False
        self._resume(np_random)
        if np_random is not None:
            self.rules.rng = np_random

    # ---------------------------------------------------------------- drawing
    def _draw(self, canvas) -> None:
        draw_pong(canvas, self.rules)


_AIM = 0.1  # 12 px: how far off the paddle centre the heuristic meets the ball


def heuristic(obs: np.ndarray) -> int:
    """Follow the ball's height while it comes; hit it off-centre, away from the opponent.

    While the ball comes towards the agent the paddle centre aims a little below the ball when
    the opponent is in the lower half (so the ball leaves upwards) and above it otherwise;
    while the ball goes away the paddle drifts back to the centre.
    """
    own_y, opponent_y, ball_y, ball_vx = obs[0], obs[2], obs[4], obs[5]
    if ball_vx < 0.0:
        target = ball_y + (_AIM if opponent_y > 0.0 else -_AIM)
    else:
        target = 0.0
    if target < own_y - 0.03:
        return 0
    if target > own_y + 0.03:
        return 2
    return 1
