"""Platformer training with and without ``stall_steps``, side by side: time per generation, and what is learned.

    python benchmarks/stall_cut.py                                  # levels 1 and 2 of ggp/Platformer-v1, 40 generations
    python benchmarks/stall_cut.py --levels 2 3 --generations 60 --repeats 2 --stall 60 90 150

``stall_steps=N`` (an argument of every platformer) ends an episode once the player's best x has not
grown for N steps, charging the time penalty of the steps left, so a policy stuck before an obstacle
returns what it would have at the time-out, after N steps instead of the rest of the level's 1,200 to
1,800. Per level, the same run (default NEAT config and TrainConfig, seed 0, ``--generations``
generations, the threshold off so every run does them all) is trained on whole episodes and on each
``--stall`` cut, the order alternating between repeats. Per run the table gives:

- seconds of training (the log's elapsed at the last generation) and env steps per generation;
- the ratio of the whole-episode run's seconds to this one's, within the repeat (the speed-up);
- the champion's flags on the run's 20 held-out seeds, played on **whole** episodes
  (``solve.play_heldout`` with ``{"level": N}``): whether the cut changed what was learned.

Every figure is the median over ``--repeats``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from _tables import markdown_table  # noqa: E402
from solve import machine_note, play_heldout  # noqa: E402

from ggp_agents.training import train  # noqa: E402

ENV_ID = "ggp/Platformer-v1"


def run(level: int, stall: int | None, generations: int, out: Path) -> dict:
    """One training run; its seconds, env steps and the champion's flags on whole held-out episodes."""
    kwargs = {"level": level} if stall is None else {"level": level, "stall_steps": stall}
    train(ENV_ID, "neat", env_kwargs=kwargs, out=out, seed=0,
          generations=generations, fitness_threshold=math.inf, heldout_episodes=0)
    log = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    _, infos = play_heldout(out, 0, {"level": level})
    return {"seconds": log[-1]["elapsed"], "steps": log[-1]["env_steps"] / len(log),
            "flags": sum(bool(i["flag"]) for i in infos), "best": max(r["best"] for r in log)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--levels", type=int, nargs="+", default=[1, 2], choices=[1, 2, 3])
    parser.add_argument("--stall", type=int, nargs="+", default=[90], help="stall_steps cuts to compare with whole episodes (default 90)")
    parser.add_argument("--generations", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args(argv)
    if args.generations < 1 or args.repeats < 1 or min(args.stall) < 1:
        parser.error("--generations, --repeats and every --stall must be at least 1")
    print(f"`python benchmarks/stall_cut.py {' '.join(sys.argv[1:] if argv is None else argv)}`\n")
    print(f"{time.strftime('%Y-%m-%d %H:%M')}. {machine_note()}\n")
    cuts = [None, *args.stall]
    results: dict = {}
    with tempfile.TemporaryDirectory(prefix="ggp-stall-") as tmp:
        for r in range(args.repeats):
            for level in args.levels:
                for stall in cuts if r % 2 == 0 else cuts[::-1]:
                    res = run(level, stall, args.generations, Path(tmp) / f"l{level}-s{stall}-r{r}")
                    results.setdefault((level, stall), []).append(res)
                    print(f"repeat {r + 1}: level {level}, stall_steps {stall}: {res['seconds']:.1f} s, "
                          f"{res['steps']:,.0f} steps/generation, {res['flags']}/20 flags", flush=True)
    rows = []
    for level in args.levels:
        whole = results[level, None]
        for stall in cuts:
            xs = results[level, stall]
            speedup = statistics.median(w["seconds"] / x["seconds"] for w, x in zip(whole, xs))
            rows.append([str(level), "whole episodes" if stall is None else f"stall_steps={stall}",
                         f"{statistics.median(x['seconds'] for x in xs):.1f}", f"{statistics.median(x['steps'] for x in xs):,.0f}",
                         f"{speedup:.2f}x", f"{statistics.median(x['flags'] for x in xs):g}/20",
                         f"{statistics.median(x['best'] for x in xs):.1f}"])
    print()
    print(f"{args.generations} generations each, default config, seed 0; median of {args.repeats} repeat(s); "
          "flags: the champion on 20 held-out whole episodes\n")
    print(markdown_table(["level", "training episodes", "training s", "env steps / generation", "speed-up",
                          "held-out flags (whole episodes)", "best training fitness"], rows))
    print(f"\nFinished {time.strftime('%Y-%m-%d %H:%M')}.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
