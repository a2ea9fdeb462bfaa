"""What every ggp game shares: argument and action checks, rendering, pickling, play after the end.

A game subclasses :class:`GameEnv` and writes only what is its own: ``reset``, ``step``
(calling :meth:`GameEnv._action_index` first and :meth:`GameEnv._finished_step` once the
episode is over) and ``_draw(surface)``, which paints one frame on a pygame ``Surface`` of
``(width, height)``. Rendering in ``rgb_array`` mode needs no display and no window.
"""

from __future__ import annotations

import os
import sys
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import logger

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

__all__ = ["GameEnv", "check_range", "check_choice"]

# little-endian masks that put a pixel's red, green and blue bytes in that order
_RGB_MASKS = (0xFF, 0xFF00, 0xFF0000, 0) if sys.byteorder == "little" else (0xFF0000, 0xFF00, 0xFF, 0)


def check_range(name: str, value: Any, low: float, high: float, *, integer: bool = False) -> Any:
    """Return ``value`` if ``low <= value <= high`` (and an int when ``integer``), else raise ValueError."""
    kind = "an integer" if integer else "a number"
    ok_type = isinstance(value, (int, np.integer)) if integer else isinstance(value, (int, float, np.integer, np.floating))
    if isinstance(value, bool) or not ok_type or not (low <= value <= high):
        raise ValueError(f"invalid {name}={value!r}: expected {kind} in [{low}, {high}]")
    return int(value) if integer else float(value)


def check_choice(name: str, value: Any, choices) -> Any:
    """Return ``value`` if it is one of ``choices``, else raise ValueError listing them."""
    if value not in choices:
        raise ValueError(f"invalid {name}={value!r}: expected one of {', '.join(map(repr, choices))}")
    return value


class GameEnv(gym.Env):
    """Base class of the ggp games (not registered itself).

    Subclasses set ``metadata["render_fps"]``, ``width``/``height`` (the native frame size),
    ``observation_names`` and ``action_names`` (one short name per observation entry and per
    action, used in documentation, the README table and network drawings).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}
    width: int = 320
    height: int = 240
    observation_names: tuple[str, ...] = ()
    action_names: tuple[str, ...] = ()

    def __init__(self, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"invalid render_mode={render_mode!r}: expected None or one of {self.metadata['render_modes']}"
            )
        self.render_mode = render_mode
        self._canvas = None  # pygame.Surface, made on first render
        self._window = None
        self._clock = None
        self._fonts: dict[int, Any] = {}
        self._text_cache: dict[tuple, Any] = {}
        self._ended_warned = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Seed ``self.np_random`` (subclasses call this first, then draw their start from it)."""
        super().reset(seed=seed, options=options)
        self._ended_warned = False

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

    # ---------------------------------------------------------------- rendering
    def _pygame(self):
        try:
            import pygame
        except ImportError as e:  # pragma: no cover - pygame is a core dependency
            raise gym.error.DependencyNotInstalled(
                'pygame is not installed: run `pip install "ggp"` (it depends on pygame) or `pip install pygame`'
            ) from e
        return pygame

    def render(self):
        if self.render_mode is None:
            spec_id = self.spec.id if self.spec is not None else type(self).__name__
            logger.warn(
                "You are calling render method without specifying any render mode. "
                f'You can specify the render_mode at initialization, e.g. gym.make("{spec_id}", render_mode="rgb_array")'
            )
            return None
        pygame = self._pygame()
        if self._canvas is None:
            if not pygame.font.get_init():
                pygame.font.init()
            # 24-bit with R, G, B in byte order, so a frame is one contiguous copy of the pixels
            self._canvas = pygame.Surface((self.width, self.height), 0, 24, _RGB_MASKS)
        self._draw(self._canvas)
        if self.render_mode == "rgb_array":
            return self._frame()
        if self._window is None:
            pygame.display.init()
            pygame.display.set_caption(type(self).__name__)
            self._window = pygame.display.set_mode((self.width, self.height))
            self._clock = pygame.time.Clock()
        pygame.event.pump()
        self._window.blit(self._canvas, (0, 0))
        pygame.display.flip()
        self._clock.tick(self.metadata["render_fps"])
        return None

    def _frame(self) -> np.ndarray:
        """The canvas as an ``(height, width, 3)`` uint8 array (a copy)."""
        canvas = self._canvas
        if canvas.get_bytesize() == 3 and canvas.get_masks()[:3] == _RGB_MASKS[:3]:
            rows = np.frombuffer(canvas.get_buffer(), np.uint8).reshape(self.height, canvas.get_pitch())
            return rows[:, : 3 * self.width].reshape(self.height, self.width, 3).copy()
        return np.transpose(self._pygame().surfarray.pixels3d(canvas), (1, 0, 2)).copy()

    def _draw(self, surface) -> None:  # pragma: no cover - every game overrides it
        raise NotImplementedError

    def _text(self, surface, text: str, pos: tuple[int, int], size: int = 20, color=(255, 255, 255)) -> None:
        """Draw ``text`` with pygame's bundled font; rendered strings are cached."""
        key = (text, size, color)
        img = self._text_cache.get(key)
        if img is None:
            font = self._fonts.get(size)
            if font is None:
                font = self._fonts[size] = self._pygame().font.Font(None, size)
            if len(self._text_cache) > 512:
                self._text_cache.clear()
            img = self._text_cache[key] = font.render(text, True, color)
        surface.blit(img, pos)

    def close(self):
        if self._window is not None:
            pygame = self._pygame()
            pygame.display.quit()
        self._window = None
        self._clock = None
        self._canvas = None
        self._fonts = {}
        self._text_cache = {}

    # ----------------------------------------------------------------- pickling
    def __getstate__(self):
        state = self.__dict__.copy()
        for key in ("_canvas", "_window", "_clock"):
            state[key] = None
        state["_fonts"] = {}
        state["_text_cache"] = {}
        return state

    def __deepcopy__(self, memo):
        import copy

        clone = type(self).__new__(type(self))
        memo[id(self)] = clone
        for key, value in self.__getstate__().items():
            setattr(clone, key, copy.deepcopy(value, memo))
        return clone
