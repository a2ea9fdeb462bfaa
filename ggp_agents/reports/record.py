"""Headless videos of a champion playing: ``record(champion, "play.mp4")`` or ``"play.gif"``.

The champion plays greedily (as in training) in its env's ``rgb_array`` render mode, so no
display is needed. Episode ``e`` (from 1) starts from ``reset(seed=seed + e - 1)``, the seeds
:meth:`~ggp_agents.champion.Champion.evaluate` uses. Every frame carries a label in its top-left
corner: the episode number and the score, which is ``info["score"]`` when the env reports one
(our games do: pipes passed, points, food eaten, coins) and the running return otherwise.

Frames: one after ``reset`` and one after every step, so an episode of ``n`` steps gives
``n + 1`` frames; an episode is cut after ``max_steps`` steps (default 3000) to keep files
small. Formats, chosen by the file's suffix:

- ``.mp4``: H.264 (libx264, yuv420p) through imageio-ffmpeg, which brings its own ffmpeg; odd
  frame sizes are padded by one pixel of the frame's edge to even ones (H.264 needs them).
- ``.gif``: through Pillow, every frame reduced to 256 colours (fast octree) and kept in memory
  until the end (one byte a pixel). GIF delays are whole hundredths of a second and browsers slow down delays under
  two, so above 50 fps only every k-th frame is kept (k = ceil(fps / 50)) and the delay is
  rounded to hundredths. Pillow merges a frame identical to the one before into it (a longer
  delay), which the changing label makes rare.

The file is written under a temporary name in the same folder and renamed when complete.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
from pathlib import Path

import numpy as np

from ggp_agents.champion import Champion, load_champion
from ggp_agents.champions import find_champion
from ggp_agents.envs import TWO_PLAYER, agent_spaces, make_env, resolve
from ggp_agents.reports._optional import require
from ggp_agents.selfplay.matches import COMPUTER
from ggp_agents.spaces import SpaceAdapter

__all__ = [
    "FORMATS", "DEFAULT_MAX_STEPS", "record", "record_match", "video_writer", "env_render_fps", "main_record", "add_record_arguments",
    "run_record",
]

#: Output suffixes :func:`record` writes.
FORMATS = (".mp4", ".gif")
#: Steps per episode after which the recording of an episode stops.
DEFAULT_MAX_STEPS = 3000
#: Highest frame rate a GIF is written at (see the module docstring).
GIF_MAX_FPS = 50


def check_format(out: str | os.PathLike) -> str:
    """The suffix of ``out`` if :func:`record` can write it, else a ValueError listing the formats."""
    suffix = Path(out).suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"unknown video format {Path(out).suffix or '(no suffix)'!r} for {out}: expected one of {', '.join(FORMATS)}")
    return suffix


def _check_count(name: str, value, low: int, allow_none: bool = False) -> None:
    if value is None and allow_none:
        return
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"invalid {name}={value!r}: expected an integer >= {low}" + (" or None" if allow_none else ""))


# ------------------------------------------------------------------------------ frames
def as_rgb_frame(frame) -> np.ndarray:
    """An env's ``render()`` result as a ``(height, width, 3)`` uint8 array."""
    if frame is None:
        raise ValueError("the env's render() returned None in rgb_array mode; it must return an image array")
    a = np.asarray(frame)
    if a.ndim == 2:
        a = np.repeat(a[:, :, None], 3, axis=2)
    if a.ndim != 3 or a.shape[2] not in (3, 4) or a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"the env's render() returned an array of shape {a.shape}; expected (height, width, 3)")
    a = a[:, :, :3]
    if a.dtype != np.uint8:
        if np.issubdtype(a.dtype, np.floating) and a.size and float(np.nanmax(a)) <= 1.0:
            a = a * 255.0
        a = np.clip(np.nan_to_num(a), 0, 255).astype(np.uint8)
    return np.ascontiguousarray(a)


class Overlay:
    """Draws a line of white text on a black box in a frame's top-left corner (pygame.font).

    Labels are rendered once and kept (they repeat from frame to frame); pygame's font module
    needs no display.
    """

    PAD = 4

    def __init__(self, frame_height: int):
        import pygame

        pygame.font.init()
        self._pygame = pygame
        self.font = pygame.font.Font(None, max(12, round(frame_height / 22)))
        self._cache: dict[str, np.ndarray] = {}

    def label(self, text: str) -> np.ndarray:
        """The label as an ``(h, w, 3)`` uint8 array, box included."""
        arr = self._cache.get(text)
        if arr is None:
            surf = self.font.render(text, True, (255, 255, 255), (0, 0, 0))
            glyphs = self._pygame.surfarray.array3d(surf).transpose(1, 0, 2)
            p = self.PAD
            arr = np.zeros((glyphs.shape[0] + 2 * p, glyphs.shape[1] + 2 * p, 3), dtype=np.uint8)
            arr[p:-p, p:-p] = glyphs
            if len(self._cache) > 512:
                self._cache.clear()
            self._cache[text] = arr
        return arr

    def draw(self, frame: np.ndarray, text: str) -> np.ndarray:
        """A copy of ``frame`` with ``text`` in its top-left corner (cut to fit small frames)."""
        out = frame.copy()
        lab = self.label(text)
        h, w = min(lab.shape[0], out.shape[0]), min(lab.shape[1], out.shape[1])
        out[:h, :w] = lab[:h, :w]
        return out


# ------------------------------------------------------------------------------ writers
class _Mp4Writer:
    def __init__(self, path: Path, fps: float):
        iio = require("imageio.v2", "writing MP4 videos")
        require("imageio_ffmpeg", "writing MP4 videos")
        self._writer = iio.get_writer(
            str(path), format="FFMPEG", mode="I", fps=fps, codec="libx264", pixelformat="yuv420p",
            macro_block_size=1, ffmpeg_log_level="error",
        )
        self.frames = 0

    def append(self, frame: np.ndarray) -> None:
        h, w = frame.shape[:2]
        if h % 2 or w % 2:
            frame = np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")
        self._writer.append_data(frame)
        self.frames += 1

    def close(self) -> None:
        self._writer.close()


class _GifWriter:
    def __init__(self, path: Path, fps: float):
        self._image = require("PIL.Image", "writing GIFs")
        self.path = path
        self.stride = max(1, math.ceil(fps / GIF_MAX_FPS - 1e-9))
        self.delay_ms = 10 * max(2, round(100.0 * self.stride / fps))
        self._frames: list = []
        self._seen = 0
        self.frames = 0

    def append(self, frame: np.ndarray) -> None:
        if self._seen % self.stride == 0:
            Image = self._image
            self._frames.append(Image.fromarray(frame, "RGB").quantize(256, method=Image.Quantize.FASTOCTREE))
            self.frames += 1
        self._seen += 1

    def close(self) -> None:
        if not self._frames:
            return
        first, *rest = self._frames
        first.save(self.path, format="GIF", save_all=True, append_images=rest, duration=self.delay_ms, loop=0)
        self._frames = []


# ------------------------------------------------------------------------------ record
def env_render_fps(env) -> float:
    fps = env.metadata.get("render_fps")
    return float(fps) if isinstance(fps, (int, float)) and fps > 0 else 30.0


def render_modes(champion: Champion) -> list[str]:
    """The render modes the champion's env declares (``metadata["render_modes"]``)."""
    env, _ = champion.make_env()
    try:
        return list(env.metadata.get("render_modes") or [])
    finally:
        env.close()


def _check_rgb_array(champion: Champion) -> None:
    modes = render_modes(champion)
    if "rgb_array" not in modes:
        raise ValueError(
            f"{champion.env_id} cannot be recorded: it has no 'rgb_array' render mode "
            f"(its render_modes are {modes or 'none'}); record needs an env that renders frames as arrays"
        )


def _score_text(episode: int, episodes: int, info: dict, total: float) -> str:
    if "score" in info:
        score = info["score"]
        shown = format(score, ".6g") if isinstance(score, float) else str(score)
        return f"episode {episode}/{episodes}   score {shown}"
    return f"episode {episode}/{episodes}   return {format(total, '.6g')}"


@contextlib.contextmanager
def video_writer(out: Path, fps: float):
    """A writer (``append(frame)``) for ``out`` (.mp4 or .gif) that writes to a temporary name beside it
    and renames it into place on success; on any error the partial file is removed."""
    suffix = check_format(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.{os.getpid()}.tmp{suffix}")
    writer = None
    try:
        writer = (_Mp4Writer if suffix == ".mp4" else _GifWriter)(tmp, fps)
        yield writer
        writer.close()
        writer = None
        os.replace(tmp, out)
    except BaseException:
        if writer is not None:
            try:
                writer.close()
            except Exception:  # the original error matters more
                pass
        if tmp.exists():
            tmp.unlink()
        raise


def record(
    champion: str | os.PathLike | Champion,
    out: str | os.PathLike,
    episodes: int = 1,
    seed: int = 0,
    fps: float | None = None,
    max_steps: int | None = DEFAULT_MAX_STEPS,
) -> Path:
    """Play ``champion`` (a champion.json, its run directory, or a loaded :class:`Champion`)
    for ``episodes`` episodes and write the video to ``out`` (``.mp4`` or ``.gif``).

    ``fps`` defaults to the env's ``metadata["render_fps"]`` (30 when it has none);
    ``max_steps`` cuts each episode after that many steps (None: never). Returns ``out``.
    See the module docstring for frame counts and formats.
    """
    out = Path(out)
    check_format(out)  # before any work: an unknown suffix is an error at once
    _check_count("episodes", episodes, 1)
    _check_count("seed", seed, 0)
    _check_count("max_steps", max_steps, 1, allow_none=True)
    if fps is not None and not (isinstance(fps, (int, float)) and not isinstance(fps, bool) and math.isfinite(fps) and fps > 0):
        raise ValueError(f"invalid fps={fps!r}: expected a positive number (or None for the env's render_fps)")
    if not isinstance(champion, Champion):
        champion = find_champion(champion)
    _check_rgb_array(champion)
    env, adapter = champion.make_env(render_mode="rgb_array")
    fps = float(fps) if fps is not None else env_render_fps(env)
    try:
        with video_writer(out, fps) as writer:
            overlay, size = None, None
            for e in range(1, episodes + 1):
                obs, info = env.reset(seed=seed + e - 1)
                act = champion.policy(adapter)  # a recurrent network starts each episode from its initial state
                total, steps, done = 0.0, 0, False
                while True:
                    frame = as_rgb_frame(env.render())
                    if size is None:
                        size, overlay = frame.shape, Overlay(frame.shape[0])
                    elif frame.shape != size:
                        raise ValueError(
                            f"{champion.env_id} rendered a frame of shape {frame.shape} after frames of shape {size}; a video needs one size"
                        )
                    writer.append(overlay.draw(frame, _score_text(e, episodes, info, total)))
                    if done or steps == max_steps:
                        break
                    obs, reward, terminated, truncated, info = env.step(act(obs))
                    total += float(reward)
                    steps += 1
                    done = terminated or truncated
    finally:
        env.close()
    return out


# ------------------------------------------------------------------------------ command line
def add_record_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The arguments of ``ggp record`` (for a subcommand parser)."""
    parser.add_argument("champion", metavar="CHAMPION", help="a champion.json, the run directory holding one, or a shipped champion's name")
    parser.add_argument("--episodes", type=int, default=1, metavar="N", help="episodes to record (default 1)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="reset seed of the first episode; the next get S+1, ... (default 0)")
    parser.add_argument("--out", default=None, metavar="FILE",
                        help="FILE.mp4 or FILE.gif (default: champion.mp4 beside the champion; NAME.mp4 here for a shipped one)")
    parser.add_argument("--fps", type=float, default=None, metavar="F", help="frames per second (default: the env's render_fps)")
    parser.add_argument(
        "--max-steps", type=int, default=DEFAULT_MAX_STEPS, metavar="N",
        help=f"cut each episode after N steps, 0 for no limit (default {DEFAULT_MAX_STEPS})",
    )
    return parser


def run_record(args: argparse.Namespace) -> Path:
    """Do what parsed ``ggp record`` arguments ask; prints and returns the path written."""
    champion = Path(args.champion)
    if args.out is not None:
        out = Path(args.out)
    elif champion.is_file() or (champion / "champion.json").is_file() or champion.suffix.lower() == ".json":
        out = (champion if champion.is_dir() else champion.parent) / "champion.mp4"
    else:  # a shipped champion's name: never write into the installed package
        out = Path(f"{args.champion}.mp4")
    path = record(args.champion, out, episodes=args.episodes, seed=args.seed, fps=args.fps, max_steps=args.max_steps or None)
    print(path)
    return path


def main_record(argv: list[str] | None = None) -> int:
    """``ggp record CHAMPION [--episodes N] [--seed S] [--out FILE.mp4|FILE.gif] [--fps F] [--max-steps N]``."""
    parser = argparse.ArgumentParser(prog="ggp record", description="Record a champion playing, headless, as an MP4 or a GIF.")
    run_record(add_record_arguments(parser).parse_args(argv))
    return 0


# ------------------------------------------------------------------------ two-player matches
def record_match(
    champion,
    out: str | os.PathLike,
    opponent: str = COMPUTER,
    seed: int = 0,
    target_score: int | None = None,
    fps: float | None = None,
    max_cycles: int | None = 3000,
) -> Path:
    """Record a self-play champion (a champion.json, its run directory or a loaded Champion) in a match.

    ``opponent`` is ``"computer"`` (the champion as ``paddle_0`` in ``ggp/Pong-v0``, the
    default computer paddle on the right), ``"champion"`` (itself on the other side) or the
    path of another champion (as ``paddle_1``); both of the latter in
    ``pong_v0.parallel_env(render_mode="rgb_array")``. One match from ``reset(seed=seed)`` to
    ``target_score`` (default: the champion's env arguments', else the env's) or ``max_cycles``
    frames (None: no cut). ``out`` is ``.mp4`` or ``.gif``, written as
    :func:`ggp_agents.reports.record.record` writes them. Returns ``out``.
    """
    import pettingzoo

    out = Path(out)
    check_format(out)  # before any work: an unknown suffix is an error at once
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"invalid seed={seed!r}: expected an integer >= 0")
    if max_cycles is not None and (isinstance(max_cycles, bool) or not isinstance(max_cycles, (int, np.integer)) or max_cycles < 1):
        raise ValueError(f"invalid max_cycles={max_cycles!r}: expected an integer >= 1 or None")
    if not isinstance(champion, Champion):
        champion = load_champion(champion)
    kwargs = dict(champion.env_kwargs)
    if target_score is not None:
        kwargs["target_score"] = target_score
    ref = resolve(champion.env_id, kwargs)
    if not ref.two_player:
        raise ValueError(f"record_match records two-player champions ({', '.join(TWO_PLAYER)}); {champion.path} plays {ref.env_id}")
    env_id = ref.env_id
    adapter = SpaceAdapter(*agent_spaces(ref), champion.network.output_activation)
    if adapter.signature() != champion.data["spaces"]:
        raise ValueError(f"{champion.path}: {env_id} now has spaces {adapter.signature()}, but the champion was trained on {champion.data['spaces']}")
    if opponent == COMPUTER:
        env = make_env(ref, render_mode="rgb_array")
        title = "champion vs computer"
    else:
        if opponent == "champion":
            other = champion
        else:
            other = load_champion(opponent)
            if not resolve(other.env_id).two_player:
                raise ValueError(f"{other.path} plays the one-player {other.env_id}; it cannot take a side in {env_id}")
            if other.data["spaces"] != champion.data["spaces"]:
                raise ValueError(f"{other.path} was trained on other spaces than {champion.path}; they cannot play each other")
        env = pettingzoo.make("parallel", env_id, render_mode="rgb_array", **kwargs)
        title = "champion vs champion"
    fps = float(fps) if fps is not None else env_render_fps(env)
    try:
        with video_writer(out, fps) as writer:
            overlay = None
            if opponent == COMPUTER:
                obs, info = env.reset(seed=int(seed))
                score = lambda: f"{info['score']} : {info['opponent_score']}"  # noqa: E731
            else:
                observations, infos = env.reset(seed=int(seed))
                score = lambda: f"{infos['paddle_0']['score']} : {infos['paddle_1']['score']}"  # noqa: E731
            act = champion.policy(adapter)
            act_other = None if opponent == COMPUTER else other.policy(adapter)  # each side its own state
            steps, done = 0, False
            while True:
                frame = as_rgb_frame(env.render())
                overlay = overlay or Overlay(frame.shape[0])
                writer.append(overlay.draw(frame, f"{title}   {score()}"))
                if done or steps == max_cycles:
                    break
                if opponent == COMPUTER:
                    obs, _, terminated, truncated, info = env.step(act(obs))
                    done = terminated or truncated
                else:
                    actions = {"paddle_0": act(observations["paddle_0"]), "paddle_1": act_other(observations["paddle_1"])}
                    observations, _, terminations, truncations, infos = env.step(actions)
                    done = any(terminations.values()) or any(truncations.values())
                steps += 1
    finally:
        env.close()
    return out
