"""Generalization: train on N generated platformer levels, play unseen ones (issue 13).

    python benchmarks/generalization.py                               # N = 10, 100, 500; 30 min each
    python benchmarks/generalization.py --levels 10 100 --minutes 8
    python benchmarks/generalization.py --levels 2 --generations 1 --pop-size 10   # a quick check

For each N of ``--levels`` one NEAT run with the **default configuration** (default
``NEATConfig`` and ``TrainConfig``: 5 episodes per candidate (3 before 2026-12-25, in every figure of RESULTS.md's
generalization section), fitness = the episode return, the
``auto`` backend, which is serial here: the platformer has no vector form), in the Procgen manner:
``train("ggp/PlatformerGen-v0", "neat", env_kwargs={"num_levels": N, "start_level": 0,
"difficulty": D}, seed=s, time_limit=...)``. A candidate's K episodes play K distinct training
levels of 0 .. N-1 (the trainer's ``cover_levels``: it picks the episode seeds so; each seed
decides its level as ``reset`` always did), and so do the validation episodes. The run trains for its whole budget
(``--minutes`` of the trainer's own clock, checked between generations, so a run ends up to one
generation late): the fitness threshold is set to infinity, as in ``benchmarks/solve.py``, so
that every N gets the same time. Only the stop settings are set (and ``heldout_episodes=0``: this
script does its own, larger evaluation); ``--episodes-per-candidate``, ``--pop-size`` and
``--generations`` change the config for experiments and quick checks, and the table says so.

The champion (``champion.json`` of the run) then plays, greedily, one episode per level from
each of the reset seeds ``heldout_seeds(seed, --episodes)`` (the run's held-out stream, apart
from every training seed; the seed decides only the start offset and the enemies, not the level):

- **training levels**: each of the N levels, or ``--max-train-levels`` (100) of them spread
  evenly over 0 .. N-1 when N is larger;
- **unseen levels**: ``--unseen`` (100) generated levels of the same difficulty, indices
  ``UNSEEN_START`` (1,000,000) + k, in no training set of this script (N must be smaller);
- **hand-made levels**: ``ggp/Platformer-v0`` levels 1, 2 and 3 (the same observation and action
  spaces as the generated levels; checked against the champion's file before playing).

A level is pinned by making ``ggp/PlatformerGen-v0`` with ``num_levels=1, start_level=k``: every
reset then draws ``k + 0``. Per level set the table gives the **flag rate** (``info["flag"]`` at
the episode's end) and the **mean completion**: the share of the way from the start to the flag
the player's best x reached (``info["x"]`` in tiles, the env's public ``flag_x``), 1 at the flag.
The **gap** is training minus unseen (points); how the unseen episodes ended (the flag, an
enemy, a pit, spikes, or the time limit) says what the champion has not learned. Training
figures: generations, evaluations, the trainer's seconds and the wall time of the ``train`` call,
env steps per second of training (the env and the network together, the validation episodes
included); "levels played" counts the distinct training levels the generations' episodes and
the validation episodes (the champion is chosen on them) actually played, as the run recorded
them (each ``log.jsonl`` row's ``levels`` and ``config.json``'s ``levels.validation``): with few
generations and a large N many of the N levels are never played, and are unseen in all but name.

Everything is deterministic for a seed except where the time limit cuts a run (the number of
generations depends on the machine's speed); ``--reuse --out DIR`` plays the champions of the
finished runs in DIR again (for instance with more ``--episodes``) instead of training. Output:
the command, the machine note, the table on stdout; progress on stderr. Run directories go to a
temporary folder or ``--out DIR``.
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import os
import platform
import shlex
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import numpy as np  # noqa: E402

from ggp_agents.champion import Champion, load_champion  # noqa: E402
from ggp_agents.envs import make_env  # noqa: E402
from ggp_agents.reports.report import load_run  # noqa: E402
from ggp_agents.spaces import SpaceAdapter  # noqa: E402
from ggp_agents.training import TrainConfig, TrainResult, heldout_seeds, train  # noqa: E402
from ggp_envs.platformer.generated import PlatformerGenEnv  # noqa: E402
from ggp_envs.platformer.level import TILE  # noqa: E402

GEN_ID = "ggp/PlatformerGen-v0"  # the ids played; --version 1 sets them to the -v1 ids (set_version)
HANDMADE_ID = "ggp/Platformer-v0"


def set_version(version: int) -> None:
    """Play ``ggp/PlatformerGen-v{version}`` and ``ggp/Platformer-v{version}`` from now on."""
    global GEN_ID, HANDMADE_ID
    GEN_ID, HANDMADE_ID = f"ggp/PlatformerGen-v{version}", f"ggp/Platformer-v{version}"
HANDMADE_LEVELS = (1, 2, 3)
UNSEEN_START = 1_000_000  # unseen level indices start here; training sets are 0 .. N-1 with N below it
DEFAULT_DIFFICULTY = inspect.signature(PlatformerGenEnv.__init__).parameters["difficulty"].default


@dataclass(frozen=True)
class Episode:
    """One episode of the champion on one level."""

    level: int  # the generated level's index, or the hand-made level's number
    seed: int  # the reset seed
    flag: bool
    completion: float  # best x from the start towards the flag, 0 .. 1
    steps: int
    total: float  # the return
    end: str  # "flag", "time" (the time limit), or what killed the player: "pit", "spikes", "enemy"


ENDS = ("flag", "enemy", "pit", "spikes", "time")


@dataclass(frozen=True)
class Training:
    """What a finished run's ``summary.json`` says about its training."""

    run_dir: Path
    generations: int
    evaluations: int
    env_steps: int
    elapsed: float  # the trainer's seconds
    fitness: float  # the champion's training fitness
    wall: float | None  # seconds of the train call (None: a reused run)

    @classmethod
    def of_run(cls, run_dir: Path, wall: float | None = None) -> Training:
        s = load_run(run_dir).summary
        if s is None:
            raise ValueError(f"{run_dir} has not finished (no summary.json)")
        return cls(Path(run_dir), int(s["generations"]), int(s["evaluations"]), int(s["env_steps"]), float(s["elapsed"]),
                   float(s["fitness"]), wall)


@dataclass
class Row:
    """One N: its training run and the champion's episodes on each level set."""

    n: int
    training: Training
    played: int  # distinct training levels the run played (its generations' and validation episodes)
    train: list[Episode]
    unseen: list[Episode]
    handmade: dict[int, list[Episode]]
    eval_seconds: float


# ------------------------------------------------------------------------------ level sets
def training_levels(n: int, cap: int = 100) -> list[int]:
    """The training levels the champion is tested on: all of 0 .. n-1, or ``cap`` of them spread evenly."""
    m = min(n, cap)
    return [i * n // m for i in range(m)]


def unseen_levels(count: int = 100, start: int = UNSEEN_START) -> list[int]:
    """``count`` level indices from ``start`` on, apart from every training set 0 .. N-1 with N <= ``start``."""
    return list(range(start, start + count))


def gen_kwargs(n: int, start: int, difficulty) -> dict:
    return {"num_levels": n, "start_level": start, "difficulty": difficulty}


def pinned_level_env(k: int, difficulty):
    """``ggp/PlatformerGen-v0`` playing exactly level ``k`` at every reset (``num_levels=1, start_level=k``)."""
    return make_env(GEN_ID, gen_kwargs(1, k, difficulty))


def levels_played(run_dir: Path) -> set[int]:
    """The training levels the run played, as it recorded them: its generations' episodes (each log
    row's ``levels``) and the validation episodes the champion was chosen on."""
    run = load_run(run_dir)
    return {int(k) for row in run.log for k in row.get("levels", ())} | {int(k) for k in (run.config.get("levels") or {}).get("validation", ())}


# ------------------------------------------------------------------------------ playing
def check_spaces(champion: Champion, env, where: str) -> SpaceAdapter:
    """The adapter of ``env``'s spaces, which must be those the champion was trained on."""
    adapter = SpaceAdapter(env.observation_space, env.action_space, champion.network.output_activation)
    if adapter.signature() != champion.data["spaces"]:
        raise ValueError(f"{where} has spaces {adapter.signature()}, but the champion was trained on {champion.data['spaces']}")
    return adapter


def play(champion: Champion, env, adapter: SpaceAdapter, seed: int) -> Episode:
    """One greedy episode from ``reset(seed=seed)``: flag, completion, steps, return."""
    obs, info = env.reset(seed=int(seed))
    level = int(info["level"])
    start = best = float(info["x"])
    flag_x = env.unwrapped.flag_x / TILE
    act, total, steps, done = champion.policy(adapter), 0.0, 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(act(obs))
        total += float(reward)
        steps += 1
        best = max(best, float(info["x"]))
        done = terminated or truncated
    flag = bool(info["flag"])
    completion = 1.0 if flag else min(1.0, max(0.0, (best - start) / (flag_x - start)))
    end = "flag" if flag else (info["death"] or "time")
    return Episode(level, int(seed), flag, completion, steps, total, end)


def play_generated(champion: Champion, levels: list[int], difficulty, seeds: list[int]) -> list[Episode]:
    """The champion on each generated level of ``levels``, one episode per reset seed."""
    out = []
    for k in levels:
        env = pinned_level_env(k, difficulty)
        try:
            adapter = check_spaces(champion, env, f"{GEN_ID} level {k}")
            out += [play(champion, env, adapter, s) for s in seeds]
        finally:
            env.close()
    return out


def play_handmade(champion: Champion, seeds: list[int]) -> dict[int, list[Episode]]:
    """The champion on ``ggp/Platformer-v0`` levels 1, 2 and 3, one episode per reset seed."""
    out = {}
    for number in HANDMADE_LEVELS:
        env = make_env(HANDMADE_ID, {"level": number})
        try:
            adapter = check_spaces(champion, env, f"{HANDMADE_ID} level {number}")
            out[number] = [play(champion, env, adapter, s) for s in seeds]
        finally:
            env.close()
    return out


def flag_rate(episodes: list[Episode]) -> float:
    return sum(e.flag for e in episodes) / len(episodes) if episodes else math.nan


def mean_completion(episodes: list[Episode]) -> float:
    return math.fsum(e.completion for e in episodes) / len(episodes) if episodes else math.nan


# ------------------------------------------------------------------------------ one N
def train_on_levels(n: int, difficulty, seed: int, run_dir: Path, minutes: float | None, generations: int | None = None,
                    pop_size: int | None = None, episodes_per_candidate: int | None = None) -> TrainResult:
    """The default NEAT config on training levels 0 .. n-1 for ``minutes`` (and/or ``generations``)."""
    settings = {"episodes": episodes_per_candidate} if episodes_per_candidate is not None else {}
    return train(GEN_ID, "neat", env_kwargs=gen_kwargs(n, 0, difficulty), seed=seed, pop_size=pop_size,
                 time_limit=None if minutes is None else 60.0 * minutes, generations=generations,
                 fitness_threshold=float("inf"), heldout_episodes=0, out=run_dir, progress=False, **settings)


def run_one(n: int, args, out: Path) -> Row:
    """Train on N levels, then play the champion on the training, unseen and hand-made levels."""
    if not 1 <= n <= UNSEEN_START:
        raise ValueError(f"N={n}: expected 1 <= N <= {UNSEEN_START:,}, so that the unseen levels are in no training set")
    run_dir = out / (f"levels{n}-seed{args.seed}" + (f"-v{args.version}" if args.version else ""))
    if args.reuse and (run_dir / "summary.json").exists():
        training = reused(run_dir, n, args)
    else:
        t = time.perf_counter()
        train_on_levels(n, args.difficulty, args.seed, run_dir, args.minutes, args.generations, args.pop_size, args.episodes_per_candidate)
        training = Training.of_run(run_dir, wall=time.perf_counter() - t)
    print(f"N={n}: {training.generations} generations, {training.evaluations} evaluations, {training.elapsed:.0f} s of training, "
          f"champion fitness {training.fitness:.4g}", file=sys.stderr, flush=True)
    t = time.perf_counter()
    champion = load_champion(run_dir)
    played = levels_played(run_dir)
    seeds = heldout_seeds(args.seed, args.episodes)
    row = Row(n, training, len(played),
              train=play_generated(champion, training_levels(n, args.max_train_levels), args.difficulty, seeds),
              unseen=play_generated(champion, unseen_levels(args.unseen), args.difficulty, seeds),
              handmade=play_handmade(champion, seeds), eval_seconds=0.0)
    row.eval_seconds = time.perf_counter() - t
    print(f"N={n}: evaluated in {row.eval_seconds:.0f} s", file=sys.stderr, flush=True)
    return row


def reused(run_dir: Path, n: int, args) -> Training:
    """A finished run of ``run_dir`` (``--reuse``), checked to be the one these settings would train."""
    config = load_run(run_dir).config
    want = config["env_kwargs"] == gen_kwargs(n, 0, args.difficulty) and config["train"]["seed"] == args.seed \
        and config["train"]["episodes"] == episodes_of(args) and config["env_id"] == GEN_ID
    if not want:
        raise ValueError(f"--reuse: {run_dir} was trained with {config['env_kwargs']}, seed {config['train']['seed']}, "
                         f"{config['train']['episodes']} episodes per candidate; these settings ask for {gen_kwargs(n, 0, args.difficulty)}, "
                         f"seed {args.seed}, {episodes_of(args)}: choose another --out or drop --reuse")
    return Training.of_run(run_dir)


def episodes_of(args) -> int:
    return args.episodes_per_candidate if args.episodes_per_candidate is not None else TrainConfig().episodes


# ------------------------------------------------------------------------------ the table
def pct(x: float) -> str:
    return "-" if x != x else f"{100 * x:.0f} %"


def points(x: float) -> str:
    return "-" if x != x else f"{100 * x:+.0f}"


def ends(episodes: list[Episode]) -> str:
    """How the episodes ended, e.g. ``flag 58, enemy 30, pit 12`` (counts; none left out)."""
    counts = {e: sum(x.end == e for x in episodes) for e in ENDS}
    return ", ".join(f"{e} {c}" for e, c in counts.items() if c)


HEADER = ["N (training levels)", "generations", "evaluations", "training s (wall s)", "env steps/s", "levels played",
          "training: flag", "training: completion", "unseen: flag", "unseen: completion", "gap: flag (points)",
          "gap: completion (points)", "unseen: how episodes end"] + [f"level {k}: flag, completion" for k in HANDMADE_LEVELS]


def table_row(row: Row) -> list[str]:
    r = row.training
    tested = len({e.level for e in row.train})
    wall = "reused" if r.wall is None else f"{r.wall:.0f}"
    return [
        f"{row.n} ({tested} tested)" if tested < row.n else str(row.n),
        str(r.generations), f"{r.evaluations:,}", f"{r.elapsed:.0f} ({wall})", f"{r.env_steps / r.elapsed:,.0f}" if r.elapsed > 0 else "-",
        f"{row.played}/{row.n}",
        pct(flag_rate(row.train)), pct(mean_completion(row.train)),
        pct(flag_rate(row.unseen)), pct(mean_completion(row.unseen)),
        points(flag_rate(row.train) - flag_rate(row.unseen)),
        points(mean_completion(row.train) - mean_completion(row.unseen)), ends(row.unseen),
    ] + [f"{sum(e.flag for e in eps)}/{len(eps)}, {pct(mean_completion(eps))}" for eps in row.handmade.values()]


def markdown_lines(row: list[str] | None = None) -> str:
    """The table's header (``row`` None) or one of its rows, in markdown."""
    if row is None:
        return "| " + " | ".join(HEADER) + " |\n|---|" + "---:|" * (len(HEADER) - 1)
    return "| " + " | ".join(row) + " |"


def machine_note() -> str:
    load = " / ".join(f"{x:.1f}" for x in os.getloadavg())
    return (f"{platform.node() or 'machine'}: {os.cpu_count()} CPUs, {platform.processor() or platform.machine()}, "
            f"Python {platform.python_version()}, numpy {np.__version__}; load average (1/5/15 min) {load}. "
            "The machine is shared with other work, so the number of generations in a time budget is noisy.")


def parse_difficulty(text: str):
    """A preset's name, or a JSON object of Difficulty fields."""
    if text.lstrip().startswith("{"):
        return json.loads(text)
    return text


def parse_args(argv=None) -> argparse.Namespace:
    """The command line's settings, checked (``argv`` None: ``sys.argv``)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--levels", type=int, nargs="+", default=[10, 100, 500], metavar="N", help="training set sizes (default 10 100 500)")
    parser.add_argument("--minutes", type=float, default=30.0, help="training time per run, minutes of the trainer's clock (default 30)")
    parser.add_argument("--seed", type=int, default=0, help="the runs' seed (default 0)")
    parser.add_argument("--difficulty", type=parse_difficulty, default=DEFAULT_DIFFICULTY,
                        help=f"'easy', 'medium', 'hard' or a JSON object of Difficulty fields (default the env's: {DEFAULT_DIFFICULTY!r})")
    parser.add_argument("--episodes", type=int, default=1, help="evaluation episodes per level, from the held-out seeds (default 1)")
    parser.add_argument("--unseen", type=int, default=100, help="unseen generated levels to test on (default 100)")
    parser.add_argument("--max-train-levels", type=int, default=100, help="training levels tested at most, spread evenly (default 100)")
    parser.add_argument("--episodes-per-candidate", type=int, default=None,
                        help=f"TrainConfig.episodes: a candidate's K episodes cover K levels (default the config's, {TrainConfig().episodes})")
    parser.add_argument("--pop-size", type=int, default=None, help="NEAT population (default the config's)")
    parser.add_argument("--generations", type=int, default=None, help="also stop after this many generations (default: no limit)")
    parser.add_argument("--out", type=Path, default=None, help="directory for the run directories (default: a new temporary one)")
    parser.add_argument("--version", type=int, choices=(0, 1), default=0,
                        help="the platformer's version: 0 (default) or 1 (ggp/PlatformerGen-v1 and ggp/Platformer-v1: no wall climbing, "
                        "a wider observation)")
    parser.add_argument("--reuse", action="store_true",
                        help="play the champions of finished runs already in --out (same N, seed, difficulty) instead of training "
                        "again: to evaluate with other --episodes, --unseen, --max-train-levels")
    args = parser.parse_args(argv)
    for name in ("episodes", "unseen", "max_train_levels"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1, got {getattr(args, name)}")
    bad = [n for n in args.levels if not 1 <= n <= UNSEEN_START]
    if bad:
        parser.error(f"--levels must be in 1 .. {UNSEEN_START:,} (unseen levels start there), got {bad}")
    if not args.minutes > 0:
        parser.error(f"--minutes must be positive, got {args.minutes}")
    if args.reuse and args.out is None:
        parser.error("--reuse plays the runs found in --out DIR: give --out")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    set_version(args.version)
    out = args.out if args.out is not None else Path(tempfile.mkdtemp(prefix="ggp-generalization-"))

    print("`" + shlex.join(["python", "benchmarks/generalization.py", *(sys.argv[1:] if argv is None else argv)]) + "`")
    print()
    print(f"{time.strftime('%Y-%m-%d %H:%M')}. {machine_note()}")
    print()
    changed = [f"{k} {v}" for k, v in (("episodes per candidate", args.episodes_per_candidate), ("pop_size", args.pop_size),
                                        ("generations", args.generations)) if v is not None]
    print(f"NEAT, default NEATConfig and TrainConfig{' except ' + ', '.join(changed) if changed else ''} "
          f"({episodes_of(args)} episodes per candidate, on as many distinct levels of the N); {args.minutes:g} min of training per N, "
          f"seed {args.seed}, difficulty {json.dumps(args.difficulty)}. Champion tested greedily, {args.episodes} episode(s) "
          f"per level from the held-out seeds: on the training levels (at most {args.max_train_levels}), on {args.unseen} unseen "
          f"levels ({UNSEEN_START:,} on) of {GEN_ID} and on {HANDMADE_ID} levels 1-3. Flag = share of episodes ending at the flag; "
          f"completion = mean share of the way to the flag; gap = training minus unseen. Run directories: {out}")
    print(flush=True)
    print(markdown_lines(), flush=True)
    for n in args.levels:
        print(markdown_lines(table_row(run_one(n, args, out))), flush=True)
    print()
    print(f"Finished {time.strftime('%Y-%m-%d %H:%M')}; load average at the end {' / '.join(f'{x:.1f}' for x in os.getloadavg())}.",
          flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
