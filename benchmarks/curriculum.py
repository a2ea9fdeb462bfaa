"""A staged curriculum on the platformer: practice first, then the whole level from that population.

    python benchmarks/curriculum.py                          # levels 2 and 3 of ggp/Platformer-v1, seed 0
    python benchmarks/curriculum.py --levels 3 --seeds 3 --practice-seconds 300
    python benchmarks/curriculum.py --practice random --practice-seconds 450   # random starts, then from S
    python benchmarks/curriculum.py --practice level1                          # level 1, then level N

Levels 2 and 3 each hold a pit with one-tile pillars in it, the stepping stones, where the default
NEAT config stalls when it trains on the level alone (benchmarks/RESULTS.md, benchmarks/stepping_stones.py).
The practice levels in ``benchmarks/levels/`` are those pits cut out of the levels (``stones2.txt``:
level 2's columns 58-81, ``stones3.txt``: level 3's 42-71; enemies removed, the start 2 tiles in,
the flag 3 from the end, 600 steps), and each passes the completability search in v1.

Per level N and seed, with the default configuration throughout (only the stop settings set):

1. **practice**: ``train("ggp/Platformer-v1", "neat", seed=s, env_kwargs={"level": "stonesN.txt"})``
   until the env's reward threshold is confirmed on fresh seeds (the trainer's own stop: the
   champion reaches the flag there) or ``--practice-seconds`` of training (``--full-practice``: all of
   them, the threshold ignored); with ``--practice random``,
   level N itself with random starts instead (``{"level": N, "start": "random"}``: each episode from a
   standing spot drawn from its seed, so every part of the level is trained from the first generation);
   with ``--practice level1``, level 1 (whose walkers, pits and pipes come again in levels 2 and 3);
2. **the level**: a new run on level N alone from the practice run's population
   (``init_from``, :mod:`ggp_agents.training.init_from`), checked as ``benchmarks/solve.py`` checks its
   per-level bars (the champion on the run's 20 held-out seeds after each chunk; the bar is the flag
   in 18 of 20), for what is left of the ``--budget`` (900 s, the issue's 15 minutes, both stages
   together).

The table gives, per seed, the practice stage's seconds and generations and the outcome of the
level stage (the time of both stages to the bar, or the best held-out flag count reached).
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from solve import BARS, machine_note, solve  # noqa: E402  (benchmarks/ is on sys.path when run as a script)

from ggp_agents.training import train  # noqa: E402

LEVELS = Path(__file__).resolve().parent / "levels"
ENV_ID = "ggp/Platformer-v1"


PRACTICE = ("stones", "random", "level1")


def practice_kwargs(kind: str, level: int) -> dict:
    """The env arguments of the practice stage: level ``level``'s stepping stones alone, the level from random
    starts, or level 1 (the easiest hand-made level, learned in about 140 s)."""
    if kind == "level1":
        return {"level": 1}
    return {"level": str(LEVELS / f"stones{level}.txt")} if kind == "stones" else {"level": level, "start": "random"}


def practice(kind: str, level: int, seed: int, run_dir: Path, seconds: float, full: bool = False) -> tuple[float, int, str]:
    """Stage 1 for level ``level``: wall seconds, generations and why it stopped (``full``: the whole
    ``seconds``, not stopping at the env's threshold)."""
    start = time.perf_counter()
    stop = {"fitness_threshold": float("inf")} if full else {}
    result = train(ENV_ID, "neat", seed=seed, env_kwargs=practice_kwargs(kind, level), time_limit=seconds,
                   generations=None, heldout_episodes=0, out=run_dir, progress=False, **stop)
    return time.perf_counter() - start, result.generations, result.stopped_by


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--levels", type=int, nargs="+", default=[2, 3], choices=[2, 3], help="levels (default: 2 3)")
    parser.add_argument("--seeds", type=int, default=1, help="seeds 0 .. N-1 per level (default 1)")
    parser.add_argument("--first-seed", type=int, default=0, help="start the seeds here (default 0)")
    parser.add_argument("--budget", type=float, default=900.0, help="seconds for both stages together (default 900)")
    parser.add_argument("--practice-seconds", type=float, default=300.0, help="training seconds of the practice stage at most (default 300)")
    parser.add_argument("--out", type=Path, default=None, help="directory for the run directories (default: a new temporary one)")
    parser.add_argument("--practice", choices=PRACTICE, default="stones",
                        help="the practice stage: the level's stepping stones alone (stonesN.txt), the level from random starts, "
                             "or level 1 (default: stones)")
    parser.add_argument("--full-practice", action="store_true",
                        help="practise for the whole --practice-seconds, not stopping once the threshold is confirmed there")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.first_seed < 0:
        parser.error("--seeds must be at least 1 and --first-seed at least 0")
    if not 0 < args.practice_seconds < args.budget:
        parser.error(f"--practice-seconds must be positive and below --budget ({args.budget:g}), got {args.practice_seconds:g}")
    out = args.out if args.out is not None else Path(tempfile.mkdtemp(prefix="ggp-curriculum-"))
    print("`" + shlex.join(["python", "benchmarks/curriculum.py", *(sys.argv[1:] if argv is None else argv)]) + "`")
    print()
    print(f"{time.strftime('%Y-%m-%d %H:%M')}. {machine_note()} Run directories: {out}")
    print()
    print("| level | seed | practice: seconds, generations, stop | level: outcome (both stages' time) | met within budget |")
    print("|---:|---:|---|---|---|", flush=True)
    for level in args.levels:
        bar = BARS[f"{ENV_ID}[level={level}]"]
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            first = out / f"{args.practice}{level}-seed{seed}"
            seconds, generations, stopped_by = practice(args.practice, level, seed, first, args.practice_seconds, args.full_practice)
            outcome = solve(bar, seed, out / f"level{level}-seed{seed}", args.budget - seconds, init_from=first)
            outcome.seconds += seconds
            met = outcome.met and outcome.seconds <= args.budget
            print(f"| {level} | {seed} | {seconds:.0f} s, {generations} gens, {stopped_by} | {outcome.cell(bar)} | {'yes' if met else 'no'} |",
                  flush=True)
    print()
    print(f"Finished {time.strftime('%Y-%m-%d %H:%M')}; load average at the end {' / '.join(f'{x:.1f}' for x in os.getloadavg())}.", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
