"""Env speed, side by side: every ggp/ game vs flappy-bird-gymnasium and Gymnasium's CartPole-v1.

    python benchmarks/envs.py [--steps 100000] [--frames 2000] [--repeats 3]

Steps per second go through ``gym.make`` with its default wrappers and uniformly random actions
(drawn beforehand), resets included; frames per second are ``render()`` calls in ``rgb_array``
mode at the game's native resolution. Each figure is the median of ``--repeats`` runs, the
anchors measured in the same process, interleaved with ours, so ratios are fair on a noisy machine.
The anchors need ``pip install -e ".[bench]"``; a missing one is reported and skipped.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import gymnasium as gym
import numpy as np

import ggp_envs  # noqa: F401

ANCHOR_FLAPPY = ("FlappyBird-v0 (flappy-bird-gymnasium)", "FlappyBird-v0", {"use_lidar": False})
ANCHOR_CARTPOLE = ("CartPole-v1 (Gymnasium)", "CartPole-v1", {})


def steps_per_second(env_id: str, kwargs: dict, steps: int, seed: int) -> float:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).integers(env.action_space.n, size=steps).tolist()
    step, reset = env.step, env.reset
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            reset()
    dt = time.perf_counter() - t0
    env.close()
    return steps / dt


def frames_per_second(env_id: str, kwargs: dict, frames: int, seed: int) -> tuple[float, tuple]:
    env = gym.make(env_id, render_mode="rgb_array", **kwargs)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    shape = env.render().shape
    elapsed = 0.0
    for _ in range(frames):
        _, _, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
        if terminated or truncated:
            env.reset()
        t0 = time.perf_counter()
        env.render()
        elapsed += time.perf_counter() - t0
    env.close()
    return frames / elapsed, shape


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--frames", type=int, default=2_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)

    rows = [(env_id, env_id, {}) for env_id in sorted(i for i in gym.registry if i.startswith("ggp/"))]
    anchors = []
    try:
        import flappy_bird_gymnasium  # noqa: F401

        anchors.append(ANCHOR_FLAPPY)
    except ImportError:
        print("flappy-bird-gymnasium is not installed (pip install -e '.[bench]'): skipped")
    anchors.append(ANCHOR_CARTPOLE)
    everything = anchors + rows

    sps = {name: [] for name, _, _ in everything}
    fps = {name: [] for name, _, _ in everything}
    shapes = {}
    for r in range(args.repeats):
        for name, env_id, kwargs in everything:
            sps[name].append(steps_per_second(env_id, kwargs, args.steps, seed=r))
            f, shapes[name] = frames_per_second(env_id, kwargs, args.frames, seed=r)
            fps[name].append(f)
    med_sps = {k: statistics.median(v) for k, v in sps.items()}
    med_fps = {k: statistics.median(v) for k, v in fps.items()}
    base = med_sps.get(ANCHOR_FLAPPY[0])
    base_fps = med_fps.get(ANCHOR_FLAPPY[0])

    print(f"\nmedian of {args.repeats} runs; {args.steps:,} random steps and {args.frames:,} rgb_array frames each\n")
    print("| env | steps/s | x flappy-bird-gymnasium | x CartPole-v1 | frames/s | frame (H, W) |")
    print("|---|---:|---:|---:|---:|---|")
    for name, _, _ in everything:
        ratio = f"{med_sps[name] / base:.2f}" if base else "n/a"
        ratio_cp = f"{med_sps[name] / med_sps[ANCHOR_CARTPOLE[0]]:.2f}"
        h, w = shapes[name][:2]
        print(f"| {name} | {med_sps[name]:,.0f} | {ratio} | {ratio_cp} | {med_fps[name]:,.0f} | ({h}, {w}) |")
    if base_fps:
        print("\nrendering vs flappy-bird-gymnasium: " + ", ".join(
            f"{name} {med_fps[name] / base_fps:.1f}x" for name, _, _ in rows))


if __name__ == "__main__":
    main()
