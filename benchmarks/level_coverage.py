"""How many distinct training levels a stream's K episodes play: each seed's level as it falls vs spread (``cover_levels``).

    python benchmarks/level_coverage.py [--runs 200]

On ``ggp/PlatformerGen-v0`` with ``num_levels=N``, for each (N, K) the validation stream of
``--runs`` run seeds (0, 1, ...) is taken twice: plain (the seeds ``validation_seeds`` gives,
each playing the level it draws: the trainer's rule before level sets, and with
``cover_levels=False``) and spread over the N levels (:class:`ggp_agents.training.seeds.SeedStreams`,
the default). The table gives the mean and the least number of distinct levels the K episodes
play, and the most episodes any one level gets. No env is stepped: levels come from
``seed_level``, so the figures are exact, not timings.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter

import gymnasium as gym
import numpy as np

import ggp_envs  # noqa: F401  (registers the ids)
from ggp_agents.envs import level_set
from ggp_agents.training.seeds import SeedStreams

CASES = ((10, 5), (10, 3), (10, 20), (3, 20), (100, 5))  # (N levels, K episodes)


def coverage(n: int, k: int, runs: int, spread: bool) -> tuple[float, int, int]:
    """Mean and least distinct levels over the runs, and the most episodes one level got in a run."""
    env = gym.make("ggp/PlatformerGen-v0", num_levels=n)
    levels = level_set(env)
    distinct, most = [], 0
    for seed in range(runs):
        played = Counter(levels.seed_level(s) for s in SeedStreams(seed, levels if spread else None).validation(k))
        distinct.append(len(played))
        most = max(most, max(played.values()))
    env.close()
    return float(np.mean(distinct)), min(distinct), most


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=200, help="run seeds per case (default 200)")
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error(f"--runs must be at least 1, got {args.runs}")
    print(f"`python benchmarks/level_coverage.py --runs {args.runs}`\n")
    print("| N levels | K episodes | plain: distinct levels, mean (least) | plain: most episodes on one level "
          "| spread: distinct levels, mean (least) | spread: most episodes on one level |")
    print("|---:|---:|---:|---:|---:|---:|")
    for n, k in CASES:
        (pm, pl, pmost), (sm, sl, smost) = coverage(n, k, args.runs, False), coverage(n, k, args.runs, True)
        print(f"| {n} | {k} | {pm:.2f} ({pl}) | {pmost} | {sm:.2f} ({sl}) | {smost} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
