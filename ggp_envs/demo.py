"""Record each game played by its scripted player to MP4 and GIF, headless, with a short report.

    python -m ggp_envs.demo [--out runs/demo] [--games FlappyBird,Pong] [--seed 0] [--max-steps 1500]

Every ggp game module has a ``heuristic(obs) -> action`` baseline that reads only the
observation; this plays it, writes ``<Game>.mp4`` and ``<Game>.gif`` and a ``report.md`` table of
what each scored. Needs the ``video`` extra (``pip install -e ".[report]"``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import gymnasium as gym
import numpy as np

import ggp_envs


def heuristic_for(env_id: str):
    """The scripted player of a ggp game: the ``heuristic`` function of its module."""
    module = importlib.import_module(gym.spec(env_id).entry_point.split(":")[0])
    return module.heuristic


def play(env_id: str, seed: int, max_steps: int) -> tuple[list[np.ndarray], dict]:
    env = gym.make(env_id, render_mode="rgb_array")
    policy = heuristic_for(env_id)
    obs, info = env.reset(seed=seed)
    frames, total, steps = [env.render()], 0.0, 0
    terminated = truncated = False
    while not (terminated or truncated) and steps < max_steps:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        frames.append(env.render())
        total += float(reward)
        steps += 1
    env.close()
    return frames, {"score": info.get("score"), "return": total, "steps": steps, "ended": terminated or truncated}


def write_video(path: Path, frames: list[np.ndarray], fps: int) -> None:
    """Write MP4 or GIF (by suffix) to a temporary name, then rename it into place."""
    import imageio.v3 as iio

    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        if path.suffix == ".gif":
            step = max(1, round(fps / 15))  # ~15 fps keeps GIFs small
            iio.imwrite(tmp, np.stack(frames[::step]), duration=1000 * step / fps, loop=0)
        else:
            iio.imwrite(tmp, np.stack(frames), fps=fps, codec="libx264", macro_block_size=1)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="runs/demo", help="output folder (default runs/demo)")
    parser.add_argument("--games", default="all", help="comma-separated game names, e.g. FlappyBird,Snake (default all)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=1500, help="steps per recording (default 1500)")
    args = parser.parse_args(argv)
    try:
        import imageio.v3  # noqa: F401
    except ImportError:
        parser.error('recording needs the video extra: pip install -e ".[report]"')

    names = {env_id.split("/")[1].rsplit("-", 1)[0]: env_id for env_id in ggp_envs.ENVS}
    wanted = list(names) if args.games == "all" else [g.strip() for g in args.games.split(",")]
    unknown = [g for g in wanted if g not in names]
    if unknown:
        parser.error(f"unknown game(s) {', '.join(unknown)}; choose from {', '.join(names)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for game in wanted:
        env_id = names[game]
        frames, result = play(env_id, args.seed, args.max_steps)
        fps = gym.make(env_id).unwrapped.metadata["render_fps"]
        for suffix in (".mp4", ".gif"):
            write_video(out / f"{game}{suffix}", frames, fps)
        rows.append((env_id, result, game))
        print(f"{env_id}: score {result['score']} in {result['steps']} steps -> {out / game}.mp4, .gif")
    lines = [
        "# Scripted players",
        "",
        f"Seed {args.seed}, at most {args.max_steps} steps each, made by `python -m ggp_envs.demo`.",
        "",
        "| env | score | return | steps | video |",
        "|---|---:|---:|---:|---|",
    ]
    for env_id, r, game in rows:
        lines.append(f"| `{env_id}` | {r['score']} | {r['return']:.2f} | {r['steps']} | [{game}.mp4]({game}.mp4) ![]({game}.gif) |")
    tmp = out / ".report.md.tmp"
    tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    os.replace(tmp, out / "report.md")
    print(f"report: {out / 'report.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
