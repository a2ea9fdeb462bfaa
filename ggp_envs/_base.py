"""What every ggp game shares: argument and action checks, rendering, play after the end, state hand-off.

Keyboard play: a game's ``get_keys_to_action()`` maps sorted tuples of pygame key codes to
actions, as :func:`gymnasium.utils.play.play` expects (built with :func:`ggp_envs.keys.key_bindings`);
``keyboard_noop`` is the action while no listed combination is held (pass it as ``play``'s
``noop``: Gymnasium 1.4 refuses an empty tuple in the mapping), ``keyboard_help`` says the keys
in words and ``keyboard_hold`` whether a held key goes on acting (False: a press acts once).

A game subclasses :class:`GameEnv` and writes only what is its own: ``reset``, ``step``
(calling :meth:`GameEnv._action_index` first and :meth:`GameEnv._finished_step` once the
episode is over) and ``_draw(canvas)``, which paints one frame on a
:class:`~ggp_envs.canvas.Canvas` of ``(width, height)`` (its ``surface``, ``text`` and
``cached`` pictures). Rendering in ``rgb_array`` mode needs no display and no window. A game
with a batched version also has a public ``load_state(...)`` that takes a whole episode's state
(see ``ggp_envs.vector``), ending with :meth:`GameEnv._resume`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import logger

from ggp_envs.canvas import Canvas

__all__ = ["GameEnv", "check_range", "check_render_mode"]


def check_range(name: str, value: Any, low: float, high: float, *, integer: bool = False) -> Any:
    """Return ``value`` if ``low <= value <= high`` (and an int when ``integer``), else raise ValueError."""
    kind = "an integer" if integer else "a number"
    ok_type = isinstance(value, (int, np.integer)) if integer else isinstance(value, (int, float, np.integer, np.floating))
    if isinstance(value, bool) or not ok_type or not (low <= value <= high):
        raise ValueError(f"invalid {name}={value!r}: expected {kind} in [{low}, {high}]")
    return int(value) if integer else float(value)


def check_render_mode(render_mode: str | None, render_modes: list[str]) -> str | None:
    """Return ``render_mode`` if it is None or one of ``render_modes``, else raise ValueError listing them."""
    if render_mode is not None and render_mode not in render_modes:
        raise ValueError(f"invalid render_mode={render_mode!r}: expected None or one of {render_modes}")
    return render_mode


class GameEnv(gym.Env):
    """Base class of the ggp games (not registered itself).

    Subclasses set ``metadata["render_fps"]``, ``width``/``height`` (the native frame size),
    ``observation_names`` and ``action_names`` (one short name per observation entry and per
    action, used in documentation, the README table and network drawings), and draw a frame in
    ``_draw(canvas)``. :attr:`canvas` is the :class:`~ggp_envs.canvas.Canvas` they draw on.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}
    width: int = 320
    height: int = 240
    observation_names: tuple[str, ...] = ()
    action_names: tuple[str, ...] = ()
    #: the action while no key combination of :meth:`get_keys_to_action` is held
    keyboard_noop: Any = 0
    #: the keys in words, for the screen and the README
    keyboard_help: str = ""
    #: True: a held key acts every step; False: a key press acts on one step (a turn in Snake)
    keyboard_hold: bool = True

    def __init__(self, render_mode: str | None = None):
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self._canvas: Canvas | None = None  # made on first use
        self._ended_warned = False
        self._started = False  # an episode was set up by reset (or a loaded state)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Seed ``self.np_random`` (subclasses call this first, then draw their start from it)."""
        super().reset(seed=seed, options=options)
        self._ended_warned = False
        self._started = True

    def _not_started(self) -> gym.error.ResetNeeded:
        """The error of a ``step`` before the first ``reset`` (a game whose state exists only after a
        reset starts "ended" and raises this from its ended branch: no cost on the hot path)."""
        return gym.error.ResetNeeded(f"{type(self).__name__}: call reset() before step() (there is no episode yet)")

    # ------------------------------------------------------------------ actions
    def _action_index(self, action) -> int:
        """The action as a Python int in ``range(n)``; a clear ValueError otherwise."""
        n = self.action_space.n
        if type(action) is int:
            if 0 <= action < n:
                return action
        elif isinstance(action, np.integer):
            a = int(action)
            if 0 <= a < n:
                return a
        elif isinstance(action, np.ndarray) and action.ndim == 0 and action.dtype.kind in "iu":
            a = int(action)
            if 0 <= a < n:
                return a
        choices = ", ".join(f"{i} = {name}" for i, name in enumerate(self.action_names))
        raise ValueError(
            f"invalid action {action!r} for {type(self).__name__}: expected an integer in Discrete({n}): {choices}"
        )

    def _finished_step(self, obs, terminated: bool, truncated: bool, info: dict):
        """The transition returned by ``step`` once the episode has ended and ``reset`` was not called.

        As Gymnasium's classic-control games do: warn once, then return the final observation
        with zero reward and the same end flags, changing nothing.
        """
        if not self._ended_warned:
            logger.warn(
                "You are calling 'step()' even though this environment has already returned "
                "terminated = True or truncated = True. Call 'reset()' first; further steps return "
                "the final observation with zero reward."
            )
            self._ended_warned = True
        return obs, 0.0, terminated, truncated, dict(info)

    def _resume(self, np_random: np.random.Generator | None) -> None:
        """The end of a game's ``load_state``: the loaded episode goes on (the end-of-episode warning
        is due again), with ``np_random`` as the generator if given (else the current one is kept)."""
        if np_random is not None:
            self.np_random = np_random
        self._ended_warned = False
        self._started = True

    # ---------------------------------------------------------------- rendering
    @property
    def canvas(self) -> Canvas:
        """The :class:`~ggp_envs.canvas.Canvas` frames are drawn on (``width x height``, made on first use)."""
        if self._canvas is None:
            self._canvas = Canvas(self.width, self.height, self.metadata["render_fps"], type(self).__name__)
        return self._canvas

    def render(self):
        if self.render_mode is None:
            spec_id = self.spec.id if self.spec is not None else type(self).__name__
            logger.warn(
                "You are calling render method without specifying any render mode. "
                f'You can specify the render_mode at initialization, e.g. gym.make("{spec_id}", render_mode="rgb_array")'
            )
            return None
        canvas = self.canvas
        self._draw(canvas)
        return canvas.present(self.render_mode)

    def _draw(self, canvas: Canvas) -> None:  # pragma: no cover - every game overrides it
        raise NotImplementedError

    def close(self):
        if self._canvas is not None:
            self._canvas.close()
