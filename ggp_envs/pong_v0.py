"""Two-player Pong as a PettingZoo environment: ``paddle_0`` (left) against ``paddle_1`` (right).

A thin adapter over the same :class:`ggp_envs.pong.rules.PongRules` as the single-player
``ggp/Pong-v0``; the physics live there. Both paddles move at once, so the native form is a
:class:`pettingzoo.ParallelEnv` (:func:`parallel_env`); :func:`env` is its AEC form through
PettingZoo's ``parallel_to_aec``.

>>> from ggp_envs import pong_v0
>>> env = pong_v0.parallel_env(target_score=3)
>>> observations, infos = env.reset(seed=0)
>>> sorted(observations), observations["paddle_1"].shape, infos["paddle_0"]
(['paddle_0', 'paddle_1'], (7,), {'score': 0, 'opponent_score': 0})

:func:`register_pettingzoo` puts the id ``"ggp/pong_v0"`` in PettingZoo's registry (PettingZoo
1.28 and later), so that ``pettingzoo.make("parallel", "ggp/pong_v0")`` works.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pettingzoo
from gymnasium import logger, spaces
from gymnasium.utils import seeding
from pettingzoo.utils.conversions import parallel_to_aec, parallel_to_aec_wrapper

from ggp_envs._base import check_range, check_render_mode
from ggp_envs.canvas import Canvas
from ggp_envs.keys import key_bindings
from ggp_envs.pong import rules as R
from ggp_envs.pong.draw import draw_pong
from ggp_envs.pong.rules import PongRules
from ggp_envs.pong.single import PongEnv

__all__ = ["PongParallelEnv", "parallel_env", "env", "raw_env", "register_pettingzoo", "ID"]

ID = "ggp/pong_v0"  #: the id in PettingZoo's registry
AGENTS = ("paddle_0", "paddle_1")  #: left, right


class PongParallelEnv(pettingzoo.ParallelEnv):
    """Two-player Pong: each paddle tries to make the other miss.

    ## Description

    The game of ``ggp/Pong-v0`` (same rules object, same court, ball and paddles) with the
    computer paddle replaced by a second agent: ``paddle_0`` moves the left paddle and
    ``paddle_1`` the right one, both at 4 px/frame, both acting every frame. The full rules
    are in :mod:`ggp_envs.pong.rules`.

    ## Agents

    ``possible_agents = ["paddle_0", "paddle_1"]``; both play until the match ends, then
    ``agents`` is empty until ``reset``.

    ## Action Space

    ``Discrete(3)`` for each agent: 0 = up, 1 = stay, 2 = down. The mirror view is left-right
    only, so "up" (towards the top wall) means the same for both paddles.

    ## Observation Space

    ``Box(-1, 1, (7,), float32)`` for each agent, the same as the single-player env's, from the
    agent's own side: ``paddle_1`` sees the court mirrored left-right, so its own end is at
    ``ball_x = -1`` and ``ball_vx < 0`` means the ball comes towards it. One policy can play
    either side.

    | index | name       | meaning                                          | min   | max  |
    |-------|------------|--------------------------------------------------|-------|------|
    | 0     | own_y      | own paddle centre y                              | -0.85 | 0.85 |
    | 1     | own_vy     | own paddle movement in the last frame            | -1    | 1    |
    | 2     | opponent_y | opponent paddle centre y                         | -0.85 | 0.85 |
    | 3     | ball_x     | ball centre x, -1 = own end (clipped)            | -1    | 1    |
    | 4     | ball_y     | ball centre y (-1 = top)                         | -0.975| 0.975|
    | 5     | ball_vx    | ball x velocity / 10 (< 0: towards own end)      | -1    | 1    |
    | 6     | ball_vy    | ball y velocity / 10 (< 0: upwards)              | -1    | 1    |

    ## Rewards

    Zero-sum: on the frame a point is scored the winner of the point gets +1 and the other
    agent -1; 0 for both on other frames.

    ## Starting State

    Scores 0-0, both paddles centred, the ball in the centre served at 4 px/frame towards a
    random side at a random angle within 30 degrees of horizontal, drawn from the env's
    ``np_random`` (seeded by ``reset(seed=...)`` exactly as the single-player env seeds its own,
    so the same seed gives the same serves).

    ## Episode End

    Both agents are terminated when either side reaches ``target_score`` points, and both are
    truncated after ``max_cycles`` frames. ``infos[agent]`` holds ``"score"`` (the agent's
    points) and ``"opponent_score"``.

    ## Arguments

    * ``target_score`` (int in [1, 100], default 11): points that win the match.
    * ``max_cycles`` (int in [1, 10_000_000], default 20_000): frames before truncation.
    * ``render_mode``: None, ``"human"`` or ``"rgb_array"`` (320 x 240 frames, 60 fps; the
      same picture as the single-player env, ``paddle_0`` blue, ``paddle_1`` orange, drawn on
      the public ``canvas``, a :class:`~ggp_envs.canvas.Canvas`).

    ## Keyboard

    Two people on one keyboard: ``paddle_0`` (left) W up, S down; ``paddle_1`` (right) Up and
    Down arrows; no key stays (:meth:`get_keys_to_action`, ``keyboard_noop = 1``). ``ggp play
    ggp/pong_v0`` plays it; ``--versus CHAMPION`` or ``--versus computer`` takes the right paddle.

    ## Version History

    * v0: first version.
    """

    metadata = {
        "name": "pong_v0",
        "render_modes": ["human", "rgb_array"],
        "render_fps": PongEnv.metadata["render_fps"],
        "is_parallelizable": True,
    }
    observation_names = PongEnv.observation_names
    action_names = PongEnv.action_names
    keyboard_noop = 1
    #: each agent's keys in words
    keyboard_help = {"paddle_0": "W: up, S: down", "paddle_1": "Up: up, Down: down"}

    def get_keys_to_action(self, agent: str) -> dict[tuple[int, ...], int]:
        """``agent``'s keyboard controls, ``{sorted tuple of pygame key codes: action}``: ``paddle_0``
        W up, S down; ``paddle_1`` the Up and Down arrows; no key stays (``keyboard_noop``)."""
        keys = {"paddle_0": ("w", "s"), "paddle_1": ("UP", "DOWN")}[self._known(agent)]
        return key_bindings((0, [keys[0]]), (2, [keys[1]]))

    def __init__(self, render_mode: str | None = None, target_score: int = 11, max_cycles: int = 20_000):
        self.target_score = check_range("target_score", target_score, 1, 100, integer=True)
        self.max_cycles = check_range("max_cycles", max_cycles, 1, 10_000_000, integer=True)
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self.np_random, self.np_random_seed = seeding.np_random()
        self.rules = PongRules(self.np_random, self.target_score)
        self.canvas = Canvas(R.WIDTH, R.HEIGHT, self.metadata["render_fps"], type(self).__name__)
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        # one space object per agent, so each agent's sampling can be seeded on its own
        self._observation_spaces = {a: spaces.Box(-1.0, 1.0, (7,), np.float32) for a in AGENTS}
        self._action_spaces = {a: spaces.Discrete(3) for a in AGENTS}
        self._cycles = 0
        self._started = False
        self._ended_warned = False

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: str) -> spaces.Box:
        return self._observation_spaces[self._known(agent)]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._action_spaces[self._known(agent)]

    @staticmethod
    def _known(agent) -> str:
        if agent not in AGENTS:
            raise ValueError(f"unknown agent {agent!r}: expected one of {', '.join(AGENTS)}")
        return agent

    # ------------------------------------------------------------------- play
    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start a new match; ``seed`` reseeds ``np_random`` (else its draws go on)."""
        if seed is not None:
            self.np_random, self.np_random_seed = seeding.np_random(seed)
        self.rules.reset(self.np_random)
        self.agents = list(AGENTS)
        self._cycles = 0
        self._started = True
        self._ended_warned = False
        if self.render_mode == "human":
            self.render()
        return self._observations(), self._infos()

    def step(self, actions: Mapping):
        """Advance one frame with ``{"paddle_0": a0, "paddle_1": a1}``, each 0 = up, 1 = stay, 2 = down."""
        if not self.agents:
            return self._finished_step()
        left, right = self._actions(actions)
        r = self.rules
        scorer = r.step(left, right)
        self._cycles += 1
        if scorer < 0:
            rewards = {"paddle_0": 0.0, "paddle_1": 0.0}
            terminated = False
        else:
            won = 1.0 if scorer == 0 else -1.0
            rewards = {"paddle_0": won, "paddle_1": -won}
            terminated = r.winner >= 0
        truncated = self._cycles >= self.max_cycles
        observations = self._observations()
        infos = self._infos()
        if terminated or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return (
            observations,
            rewards,
            {"paddle_0": terminated, "paddle_1": terminated},
            {"paddle_0": truncated, "paddle_1": truncated},
            infos,
        )

    def _observations(self) -> dict[str, np.ndarray]:
        return {"paddle_0": self.rules.observe(0), "paddle_1": self.rules.observe(1)}

    def _infos(self) -> dict[str, dict]:
        left, right = self.rules.score_left, self.rules.score_right
        return {
            "paddle_0": {"score": left, "opponent_score": right},
            "paddle_1": {"score": right, "opponent_score": left},
        }

    def _actions(self, actions) -> tuple[int, int]:
        """``(left, right)`` as ints from the actions dict; a ValueError naming what is wrong."""
        if not isinstance(actions, Mapping):
            raise ValueError(
                f"invalid actions {actions!r}: expected a dict with one action per agent, "
                f"e.g. {{'paddle_0': 1, 'paddle_1': 1}}"
            )
        if len(actions) != 2 or "paddle_0" not in actions or "paddle_1" not in actions:
            for agent in actions:
                self._known(agent)
            missing = [a for a in AGENTS if a not in actions]
            raise ValueError(
                f"no action for {', '.join(missing)}: every live agent ({', '.join(AGENTS)}) acts each frame"
            )
        return _action_index("paddle_0", actions["paddle_0"]), _action_index("paddle_1", actions["paddle_1"])

    def _finished_step(self):
        if not self._started:
            raise RuntimeError("call reset() before step(): the match has not started")
        if not self._ended_warned:
            logger.warn(
                "You are calling 'step()' even though the match has ended (no agents left). "
                "Call 'reset()' first; further steps return empty dicts."
            )
            self._ended_warned = True
        return {}, {}, {}, {}, {}

    # -------------------------------------------------------------- rendering
    def render(self):
        """An ``(240, 320, 3)`` uint8 frame in ``rgb_array`` mode; in ``human`` mode draws the window."""
        if self.render_mode is None:
            logger.warn(
                "You are calling render method without specifying any render mode. "
                'You can specify the render_mode at initialization, e.g. pong_v0.parallel_env(render_mode="rgb_array")'
            )
            return None
        draw_pong(self.canvas, self.rules)
        return self.canvas.present(self.render_mode)

    def close(self):
        self.canvas.close()


def _action_index(agent: str, action) -> int:
    if isinstance(action, (int, np.integer)) and not isinstance(action, bool) and 0 <= action < 3:
        return int(action)
    if isinstance(action, np.ndarray) and action.ndim == 0 and action.dtype.kind in "iu" and 0 <= action < 3:
        return int(action)
    choices = ", ".join(f"{i} = {name}" for i, name in enumerate(PongEnv.action_names))
    raise ValueError(f"invalid action {action!r} for {agent}: expected an integer in Discrete(3): {choices}")


# ------------------------------------------------------------- constructors
def parallel_env(**kwargs) -> PongParallelEnv:
    """The native parallel env; ``kwargs`` as in :class:`PongParallelEnv`."""
    return PongParallelEnv(**kwargs)


def raw_env(**kwargs):
    """The AEC form without PettingZoo's order-enforcing wrapper."""
    return parallel_to_aec_wrapper(parallel_env(**kwargs))


def env(**kwargs):
    """The AEC form (``parallel_to_aec``, order-enforced): ``paddle_0`` then ``paddle_1`` each frame."""
    return parallel_to_aec(parallel_env(**kwargs))


def register_pettingzoo() -> bool:
    """Register :data:`ID` in PettingZoo's "parallel" and "aec" registries; idempotent.

    Returns False, registering nothing, on a PettingZoo without a registry (before 1.28).
    """
    register = getattr(pettingzoo, "register", None)
    if register is None:
        return False
    key = pettingzoo.EnvSpec(id=ID).id  # the registry's spelling: "ggp/pong-v0"
    for env_type, registry, entry_point in (
        ("parallel", pettingzoo.parallel_registry, "ggp_envs.pong_v0:parallel_env"),
        ("aec", pettingzoo.aec_registry, "ggp_envs.pong_v0:env"),
    ):
        if key not in registry:
            register(env_type, ID, entry_point=entry_point)
    return True
