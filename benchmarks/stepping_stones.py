"""How hard the stepping stones of the platformer's levels 2 and 3 are for simple reactive players.

    python benchmarks/stepping_stones.py              # levels 2 and 3 of ggp/Platformer-v1
    python benchmarks/stepping_stones.py --version 0

Levels 2 and 3 both hold a pit (10 and 16 tiles wide) with one-tile pillars standing in it, 3 and 4
apart and 2-4 tiles high: the player must jump from the ground onto the first and hop from pillar
to pillar. The default NEAT config masters everything before them and then stalls there
(benchmarks/RESULTS.md). This script asks how much precision that takes. The player is put on the
ground a few tiles before the pit, at 8 offsets within a tile and 3 speeds (standing, walking,
running: 24 approaches), and a memoryless rule that reads only the observation plays from there;
an approach counts as crossed when the player stands on the far side. It scores every rule of a
small family and prints the best ones and the scripted player's own rate (``heuristic``):

* standing: jump with ``jump`` (2 walking, 4 running) when a wall is ahead, or when the tile
  ahead at foot level is a gap and ``x_in_tile`` is at least ``threshold`` (else move with ``walk``,
  1 walking or 3 running);
* in the air: hold ``steer`` (1 right, 2 right+jump, 3 right+run, 4 right+run+jump).

Deterministic: the same figures every run.
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import gymnasium as gym  # noqa: E402

import ggp_envs  # noqa: E402, F401  (registers the ggp/ ids)
from ggp_envs.platformer.level import TILE  # noqa: E402
from ggp_envs.platformer.observation import SOLID_CODE, heuristic, tile_at  # noqa: E402

#: Per level: the column the approaches start from, and the column past the pit.
SEGMENTS = {2: (60, 77), 3: (44, 66)}
OFFSETS = tuple(k / 8 for k in range(8))  # of a tile
SPEEDS = (0.0, 90.0, 150.0)  # px/s: standing, walking, running
MAX_STEPS = 600  # 20 s: far more than a crossing takes


def crossed(env, rule, start: int, end: int, offset: float, vx: float) -> bool:
    u = env.unwrapped
    env.reset(seed=0)
    u.place_player((start + offset) * TILE, u.y, vx, 0.0)
    obs, *_ = env.step(0)
    for _ in range(MAX_STEPS):
        if u.x >= end * TILE and u.on_ground:
            return True
        obs, _, terminated, truncated, _ = env.step(rule(obs))
        if terminated or truncated:
            return False
    return False


def reactive(jump: int, threshold: float, steer: int, walk: int):
    def rule(obs) -> int:
        if obs[2] > 0.5:  # standing
            if any(tile_at(obs, dr, 1) == SOLID_CODE for dr in (0, -1, -2, -3)):
                return jump
            if tile_at(obs, 1, 1) != SOLID_CODE:
                return jump if obs[4] >= threshold else walk
            return walk
        return steer
    return rule


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", type=int, choices=(0, 1), default=1, help="the platformer's version (default 1)")
    parser.add_argument("--top", type=int, default=5, help="rules shown per level (default 5)")
    args = parser.parse_args(argv)
    approaches = list(itertools.product(OFFSETS, SPEEDS))
    print(f"ggp/Platformer-v{args.version}: {len(approaches)} approaches per level ({len(OFFSETS)} offsets x speeds "
          f"{', '.join(f'{v:g}' for v in SPEEDS)} px/s)\n")
    print("| level | player | crossed |")
    print("|---|---|---:|")
    for level, (start, end) in SEGMENTS.items():
        env = gym.make(f"ggp/Platformer-v{args.version}", level=level)
        scores = [(sum(crossed(env, heuristic, start, end, o, v) for o, v in approaches), "the scripted player (heuristic)")]
        for jump, threshold, steer, walk in itertools.product((2, 4), (0.0, 0.25, 0.5, 0.75), (1, 2, 3, 4), (1, 3)):
            rule = reactive(jump, threshold, steer, walk)
            n = sum(crossed(env, rule, start, end, o, v) for o, v in approaches)
            scores.append((n, f"jump {jump} at x_in_tile >= {threshold:g}, walk {walk}, steer {steer}"))
        env.close()
        print(f"| {level} | {scores[0][1]} | {scores[0][0]}/{len(approaches)} |")
        for n, name in sorted(scores[1:], key=lambda s: -s[0])[: args.top]:
            print(f"| {level} | {name} | {n}/{len(approaches)} |")
        print(f"| {level} | rules with at least one crossing | {sum(n > 0 for n, _ in scores[1:])} of {len(scores) - 1} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
