"""Where a ggp game draws: one pygame surface, its ``rgb_array`` frame, text, cached pictures, the window.

:class:`Canvas` is the only place that knows how ggp renders; :class:`ggp_envs._base.GameEnv`
(every Gymnasium game) and the two-player :class:`ggp_envs.pong_v0.PongParallelEnv` each own
one. pygame is imported lazily (:func:`load_pygame`), on the first drawing, with an error that
names the package to install; in ``rgb_array`` mode no display and no window are opened.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["Canvas", "load_pygame"]

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

# the masks that put a pixel's red, green and blue bytes in that order in memory
_RGB_MASKS = (0xFF, 0xFF00, 0xFF0000, 0) if sys.byteorder == "little" else (0xFF0000, 0xFF00, 0xFF, 0)
_MAX_TEXTS = 512  # rendered strings kept before the text cache starts over


def load_pygame():
    """The ``pygame`` module; ``gymnasium.error.DependencyNotInstalled`` naming the install if it is missing."""
    try:
        import pygame
    except ImportError as e:  # pragma: no cover - pygame is a core dependency
        from gymnasium.error import DependencyNotInstalled

        raise DependencyNotInstalled(
            'pygame is not installed: run `pip install "ggp"` (it depends on pygame) or `pip install pygame`'
        ) from e
    return pygame


class Canvas:
    """A ``width x height`` pygame surface to draw frames on, and everything that shows them.

    - :attr:`surface`: the pygame ``Surface`` (24-bit, bytes in R, G, B order), made on first use.
    - :meth:`text`: a string in pygame's bundled font (rendered strings are cached).
    - :meth:`cached`: a picture made once (a background, sprites) and kept until :meth:`close`
      (or :meth:`forget`).
    - :meth:`frame`: the surface as an ``(height, width, 3)`` uint8 array (one copy of the pixels).
    - :meth:`show`: the surface in a window titled ``caption``, at most ``fps`` frames per second
      (the window and its clock are made on the first call; :attr:`window` is None until then).
    - :meth:`present`: what ``render()`` returns for a render mode: :meth:`frame` or :meth:`show`.
    - :meth:`close`: closes the window and drops every pygame object (made again when needed).

    Pickling and copying keep the size, fps and caption and drop the pygame objects.
    """

    def __init__(self, width: int, height: int, fps: float, caption: str):
        self.width = int(width)
        self.height = int(height)
        self.fps = fps
        self.caption = caption
        self.window = None  #: the display surface in human mode, None until the first :meth:`show`
        self._surface = None
        self._clock = None
        self._fonts: dict[int, Any] = {}
        self._texts: dict[tuple, Any] = {}
        self._pictures: dict[str, Any] = {}

    @property
    def surface(self):
        """The pygame ``Surface`` frames are drawn on (made on first use)."""
        if self._surface is None:
            pygame = load_pygame()
            if not pygame.font.get_init():
                pygame.font.init()
            # 24-bit with R, G, B in byte order, so a frame is one contiguous copy of the pixels
            self._surface = pygame.Surface((self.width, self.height), 0, 24, _RGB_MASKS)
        return self._surface

    def text(self, text: str, pos: tuple[int, int], size: int = 20, color=(255, 255, 255)) -> None:
        """Draw ``text`` with its top left at ``pos`` in pygame's bundled font of ``size`` px."""
        key = (text, size, color)
        img = self._texts.get(key)
        if img is None:
            font = self._fonts.get(size)
            if font is None:
                font = self._fonts[size] = load_pygame().font.Font(None, size)
            if len(self._texts) > _MAX_TEXTS:
                self._texts.clear()
            img = self._texts[key] = font.render(text, True, color)
        self.surface.blit(img, pos)

    def cached(self, key: str, make: Callable[[], Any]) -> Any:
        """The picture stored under ``key``, made by ``make()`` the first time (kept until :meth:`close`)."""
        picture = self._pictures.get(key)
        if picture is None:
            picture = self._pictures[key] = make()
        return picture

    def forget(self, key: str) -> None:
        """Drop the picture stored under ``key`` (if any): the next :meth:`cached` makes it again."""
        self._pictures.pop(key, None)

    def frame(self) -> np.ndarray:
        """The surface as an ``(height, width, 3)`` uint8 array (a copy)."""
        surface = self.surface
        rows = np.frombuffer(surface.get_buffer(), np.uint8).reshape(self.height, surface.get_pitch())
        return rows[:, : 3 * self.width].reshape(self.height, self.width, 3).copy()

    def show(self) -> None:
        """Put the surface in the window (opened on the first call) and wait out the frame at ``fps``."""
        pygame = load_pygame()
        if self.window is None:
            pygame.display.init()
            pygame.display.set_caption(self.caption)
            self.window = pygame.display.set_mode((self.width, self.height))
            self._clock = pygame.time.Clock()
        pygame.event.pump()
        self.window.blit(self.surface, (0, 0))
        pygame.display.flip()
        self._clock.tick(self.fps)

    def present(self, render_mode: str):
        """What ``render()`` returns once the frame is drawn: :meth:`frame` for ``"rgb_array"``, else :meth:`show` (None)."""
        if render_mode == "rgb_array":
            return self.frame()
        self.show()
        return None

    def close(self) -> None:
        """Close the window (if open) and drop the surface, fonts and cached pictures."""
        if self.window is not None:
            load_pygame().display.quit()
        self.window = None
        self._clock = None
        self._surface = None
        self._fonts = {}
        self._texts = {}
        self._pictures = {}

    def __getstate__(self):
        state = self.__dict__.copy()
        state.update(window=None, _surface=None, _clock=None, _fonts={}, _texts={}, _pictures={})
        return state
