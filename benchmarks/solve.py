"""Time to solve: wall time until the default configuration's champion meets each game's bar.

    python benchmarks/solve.py                              # every env, seeds 0, 1, 2
    python benchmarks/solve.py --envs CartPole-v1 ggp/Pong-v0 --seeds 1
    python benchmarks/solve.py --budget-scale 0.1 --seeds 1 # a quick check that it works
    python benchmarks/solve.py --envs 'ggp/Platformer-v1[level=2,stall_steps=90]' --neat weights_per_mutation=25 --train episodes=5

For each env and each seed 0 .. N-1 (``--seeds N``) one NEAT run with the **default
configuration**: ``train(env_id, "neat", seed=s)`` with the default ``NEATConfig`` and the
default ``TrainConfig`` (fitness = the episode return, 5 episodes per candidate (3 before 2026-12-25), the default
backend); only the stop settings are set by this script (``--neat FIELD=VALUE`` and ``--train FIELD=VALUE`` change
a NEATConfig or TrainConfig field, to measure a setting against the default). The run is one ``train`` call whose
``callback`` (:mod:`ggp_agents.training.callback`) checks the bar every so often: the champion
(``Progress.champion()``, what ``champion.json`` would hold) plays 20 episodes on the run's held-out seeds
(:func:`ggp_agents.training.heldout_seeds`), never seen in training, and the bar is checked on
the final ``info`` of each episode. The run stops when the bar is met or its time budget is
spent.

**Wall time** counts everything from the ``train`` call to the check that met the bar:
training, writing the run directory and checkpoints, and the held-out checks themselves. A
check is skipped (its result reused) when the champion has not changed since the last one,
since it would replay the same network on the same seeds. Chunks are sized so checks cost
little: CartPole is checked after every generation; the other games after 5 generations,
then after each stretch of ~10 s of training (``--min-chunk-seconds``), or 3 times the last
check's duration, or 5 generations at the run's pace, whichever is longest: a time is thus the
end of the stretch in which the bar was met. (Until 2026-12-24 each stretch was a ``resume`` of
the run, whose restarts, the process backend's workers above all, took up to a third of a
platformer bar's wall time; the times in benchmarks/RESULTS.md before then include them.)
The row's time is the median over the seeds; a seed that does not meet its bar counts as
slower than every seed that does.

Bars (issue 7) on 20 held-out episodes:

- ``CartPole-v1``: mean return >= 475, budget 5 s;
- ``ggp/Pong-v0``: wins >= 90 % of games (a game is one episode to ``target_score`` 11;
  a win is ``info["score"] > info["opponent_score"]`` at its end) against the default
  computer paddle, budget 2 min;
- ``ggp/FlappyBird-v0``: mean ``info["score"]`` (pipes) >= 100, budget 5 min;
- ``ggp/Snake-v0``: mean ``info["score"]`` (food) >= 20 on the default grid, budget 10 min;
- ``ggp/Platformer-v0``: reaches the flag of level 1 (``info["flag"]``) in the majority of
  the episodes (at least 11 of 20), budget 15 min. The issue says "reaches the flag of its
  first level"; this is our reading of it for a stochastic start.

Not in the default list (issue 13's targets: ``--envs 'ggp/Platformer-v1[level=1]' ...``):

- ``ggp/Platformer-v0[level=N]`` and ``ggp/Platformer-v1[level=N]`` for N = 1, 2, 3: trained
  on level N alone (``env_kwargs={"level": N}``), the flag in at least 90 % (18 of 20) of the
  held-out episodes, budget 15 min.
- ``ggp/Platformer-v1[level=N,start=random]``: the same bar, trained with random starts
  (``env_kwargs={"level": N, "start": "random"}``: each episode from a standing spot drawn from
  its seed), the held-out episodes played from the ``S`` tile (``{"level": N}``).
- ``ggp/Platformer-v1[level=N,stall_steps=90]``: the same bar, trained on episodes that end after
  90 steps (3 s) without a new best x (``stall_steps``, charged the rest of the level's time),
  the held-out episodes whole (``{"level": N}``).

A bar that is not met reports the best metric any check reached and the time spent.

The runs are ordinary run directories, in a temporary folder or
``--out DIR``: ``ggp runs DIR`` lists them and ``ggp report 'DIR/ggp-Pong-v0-seed*'`` compares
the seeds of one env. They hold no held-out figures (``heldout_episodes=0``: this script checks
its bars itself, and the bars are not fitness thresholds) and no threshold (``inf``: never stop on it).

Output: the command line and machine note, then a markdown table on stdout, a row printed as
soon as each env is done; progress (one line per check) goes to stderr.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import shlex
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import numpy as np  # noqa: E402

from ggp_agents.champion import load_champion  # noqa: E402
from ggp_agents.cli import parse_env_args  # noqa: E402
from ggp_agents.neat import NEATConfig  # noqa: E402
from ggp_agents.training import TrainConfig, heldout_seeds, train  # noqa: E402
from ggp_agents.training.result import NoChampionError  # noqa: E402

HELDOUT = 20  # held-out episodes per check (issue 7)
MIN_CHUNK_SECONDS = 10.0  # train at least this long between checks (scaled down with small budgets)
CHECK_SHARE = 3.0  # ... and at least this many times the last check's duration


@dataclass(frozen=True)
class Bar:
    """What "solved" means for one env: a metric over the held-out episodes and its threshold."""

    name: str  # the env id, with its env_kwargs in brackets when it has some
    text: str  # the bar, for the table
    budget: float  # seconds
    min_chunk: int  # generations between checks, at least
    metric: Callable[[list[float], list[dict]], float]  # (returns, final infos) -> metric
    threshold: float
    show: Callable[[float], str]  # a metric value, for the table
    env_kwargs: dict | None = None  # the env's arguments (train's env_kwargs)
    check_kwargs: dict | None = None  # the env's arguments for the held-out checks (None: env_kwargs)

    @property
    def env_id(self) -> str:
        return self.name.split("[")[0]


def _mean_return(returns, infos):
    return float(np.mean(returns))


def _wins(returns, infos):
    return float(sum(i["score"] > i["opponent_score"] for i in infos))


def _mean_score(returns, infos):
    return float(np.mean([i["score"] for i in infos]))


def _flags(returns, infos):
    return float(sum(bool(i["flag"]) for i in infos))


BARS = {
    b.name: b
    for b in (
        Bar("CartPole-v1", "mean return >= 475", 5.0, 1, _mean_return, 475.0, lambda m: f"mean return {m:.1f}"),
        Bar("ggp/Pong-v0", "wins >= 90 % of games to 11", 120.0, 5, _wins, 18, lambda m: f"{m:.0f}/{HELDOUT} wins"),
        Bar("ggp/FlappyBird-v0", "mean >= 100 pipes", 300.0, 5, _mean_score, 100.0, lambda m: f"mean {m:.1f} pipes"),
        Bar("ggp/Snake-v0", "mean >= 20 food", 600.0, 5, _mean_score, 20.0, lambda m: f"mean {m:.1f} food"),
        Bar("ggp/Platformer-v0", "flag of level 1 in > 50 % of episodes", 900.0, 5, _flags, 11, lambda m: f"flag in {m:.0f}/{HELDOUT}"),
    )
}
DEFAULT = list(BARS)
LEVEL_BARS = {  # issue 13: each shipped level learned alone, the flag in 90 % of the held-out episodes
    b.name: b
    for version in (0, 1)
    for level in (1, 2, 3)
    for b in [Bar(f"ggp/Platformer-v{version}[level={level}]", f"flag of level {level} in >= 90 % of episodes", 900.0, 5,
                  _flags, 18, lambda m: f"flag in {m:.0f}/{HELDOUT}", {"level": level})]
}
BARS.update(LEVEL_BARS)
RANDOM_START_BARS = {  # the same bars, trained with random starts (start="random"), checked from the S tile
    b.name: b
    for level in (1, 2, 3)
    for b in [Bar(f"ggp/Platformer-v1[level={level},start=random]", f"flag of level {level} (from S) in >= 90 % of episodes", 900.0, 5,
                  _flags, 18, lambda m: f"flag in {m:.0f}/{HELDOUT}", {"level": level, "start": "random"}, {"level": level})]
}
BARS.update(RANDOM_START_BARS)
STALL_STEPS = 90  # 3 s without a new best x
STALL_BARS = {  # the same bars, trained on episodes cut after STALL_STEPS steps without progress, checked on whole ones
    b.name: b
    for level in (1, 2, 3)
    for b in [Bar(f"ggp/Platformer-v1[level={level},stall_steps={STALL_STEPS}]", f"flag of level {level} (whole episodes) in >= 90 % of episodes",
                  900.0, 5, _flags, 18, lambda m: f"flag in {m:.0f}/{HELDOUT}", {"level": level, "stall_steps": STALL_STEPS}, {"level": level})]
}
BARS.update(STALL_BARS)


@dataclass
class Outcome:
    """One seed's run: when (if ever) it met the bar, and how far it got."""

    seed: int
    met: bool
    seconds: float  # to the bar if met, else the time spent
    generations: int
    best_metric: float
    check_seconds: float  # of ``seconds``, spent in held-out checks
    checks: int

    def cell(self, bar: Bar) -> str:
        if self.met:
            return f"{self.seconds:.1f} s (gen {self.generations})"
        return f"not met: best {bar.show(self.best_metric)} after {self.seconds:.0f} s (gen {self.generations})"


def play_heldout(run_dir: Path, seed: int, env_kwargs: dict | None = None) -> tuple[list[float], list[dict]]:
    """The champion's return and final info on each of the run's held-out seeds (on the env it trained on,
    or with ``env_kwargs`` instead)."""
    return play_champion(load_champion(run_dir), seed, env_kwargs)


def play_champion(champion, seed: int, env_kwargs: dict | None = None) -> tuple[list[float], list[dict]]:
    """:func:`play_heldout` of a loaded (or in-memory) :class:`~ggp_agents.champion.Champion`."""
    env, adapter = champion.make_env(env_kwargs=env_kwargs)
    returns, infos = [], []
    try:
        for s in heldout_seeds(seed, HELDOUT):
            obs, info = env.reset(seed=s)
            act, total, done = champion.policy(adapter), 0.0, False
            while not done:
                obs, reward, terminated, truncated, info = env.step(act(obs))
                total += float(reward)
                done = terminated or truncated
            returns.append(total)
            infos.append(info)
    finally:
        env.close()
    return returns, infos


class _Checks:
    """The callback of a :func:`solve` run: the bar checked on the champion every so often, the run stopped
    when it is met or the budget's wall time is spent."""

    def __init__(self, bar: Bar, seed: int, budget: float, chunk_seconds: float):
        self.bar, self.seed, self.budget, self.chunk_seconds = bar, seed, budget, chunk_seconds
        self.start = time.perf_counter()
        self.met, self.seconds, self.generations = False, 0.0, 0  # seconds: to the check that met the bar
        self.best, self.check_seconds, self.checks = -math.inf, 0.0, 0
        self.last_network, self.last_metric = None, None
        self.due_generation, self.due_elapsed = bar.min_chunk, 0.0  # the next check: after both

    def __call__(self, progress) -> bool:
        self.generations = progress.generation
        if time.perf_counter() - self.start >= self.budget:
            return True
        if progress.generation < self.due_generation or progress.elapsed < self.due_elapsed:
            return False
        t = time.perf_counter()
        champion = progress.champion()
        if champion.data["network"] == self.last_network:  # same champion, same seeds: same result
            metric = self.last_metric
        else:
            metric = self.bar.metric(*play_champion(champion, self.seed, self.bar.check_kwargs))
            self.checks += 1
        self.last_network, self.last_metric = champion.data["network"], metric
        check = time.perf_counter() - t
        self.check_seconds += check
        self.best = max(self.best, metric)
        self.seconds = time.perf_counter() - self.start
        print(
            f"{self.bar.name} seed {self.seed}: gen {progress.generation}, {self.seconds:.1f} s, champion fitness "
            f"{progress.row['champion_fitness']:.4g}, held-out {self.bar.show(metric)} (check {check:.1f} s)",
            file=sys.stderr,
            flush=True,
        )
        self.met = metric >= self.bar.threshold
        # the next check: CartPole's after the next generation; the others' after ~chunk_seconds of training, 3x this
        # check's time, or min_chunk generations at the run's pace, whichever is longest
        per_generation = progress.elapsed / progress.generation
        self.due_generation = progress.generation + 1
        if self.bar.min_chunk > 1:
            self.due_elapsed = progress.elapsed + max(self.chunk_seconds, CHECK_SHARE * check, self.bar.min_chunk * per_generation)
        return self.met


#: The TrainConfig fields :func:`solve` sets itself (``--train`` may not).
SOLVE_SETS = ("algorithm", "seed", "fitness_threshold", "heldout_episodes", "generations", "time_limit")


def solve(bar: Bar, seed: int, run_dir: Path, budget: float, min_chunk_seconds: float = MIN_CHUNK_SECONDS,
          init_from: Path | None = None, neat: dict | None = None, settings: dict | None = None) -> Outcome:
    """Train ``bar.env_id`` with the default configuration until its champion meets the bar or ``budget`` runs out
    (from the population of the run in ``init_from``, if given: benchmarks/curriculum.py; ``neat``: NEATConfig fields
    set to other values than their defaults, for trying a setting against the default; ``settings``: TrainConfig fields
    likewise, the stop settings excepted)."""
    checks = _Checks(bar, seed, budget, min(min_chunk_seconds, budget / 12))
    try:  # the callback stops the run on the wall clock; the time limit (training seconds) cuts a generation past it
        train(bar.env_id, "neat", config=neat or None, seed=seed, fitness_threshold=float("inf"), heldout_episodes=0, out=run_dir, progress=False,
              env_kwargs=bar.env_kwargs, init_from=init_from, generations=None, time_limit=budget, callback=checks, **(settings or {}))
    except NoChampionError:  # the budget ended before the first generation did
        pass
    seconds = checks.seconds if checks.met else time.perf_counter() - checks.start
    return Outcome(seed, checks.met, seconds, checks.generations, checks.best, checks.check_seconds, checks.checks)


def median_time(outcomes: list[Outcome]) -> float:
    """The median time to the bar, a seed that missed it counting as slower than any that met it (inf)."""
    return statistics.median_high(sorted(o.seconds if o.met else math.inf for o in outcomes))


def machine_note() -> str:
    load = " / ".join(f"{x:.1f}" for x in os.getloadavg())
    return (
        f"{platform.node() or 'machine'}: {os.cpu_count()} CPUs, {platform.processor() or platform.machine()}, "
        f"Python {platform.python_version()}, numpy {np.__version__}; load average (1/5/15 min) {load}. "
        "The machine is shared with other work running at the same time, so times are noisy."
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", nargs="+", default=DEFAULT, metavar="ENV_ID",
                        help=f"envs to run (default: all of {', '.join(DEFAULT)}; also {', '.join([*LEVEL_BARS, *RANDOM_START_BARS, *STALL_BARS])})")
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0 .. N-1 per env (default 3); the row is their median")
    parser.add_argument("--first-seed", type=int, default=0, help="start the seeds here: --first-seed K --seeds N runs K .. K+N-1 (default 0)")
    parser.add_argument("--budget-scale", type=float, default=1.0, help="multiply every time budget (e.g. 0.1 for a quick check)")
    parser.add_argument("--out", type=Path, default=None,
                        help="directory for the run directories, which `ggp report` and `ggp runs` read (default: a new temporary one)")
    parser.add_argument("--min-chunk-seconds", type=float, default=MIN_CHUNK_SECONDS,
                        help=f"train at least this long between held-out checks (default {MIN_CHUNK_SECONDS:g}); "
                        "smaller resolves fast runs better, at the cost of more checks")
    parser.add_argument("--neat", action="append", metavar="FIELD=VALUE",
                        help="set a NEATConfig field to another value than its default (repeatable; the value read as JSON, "
                        "as ggp train's --env-arg): to try a setting against the default, e.g. --neat weights_per_mutation=25")
    parser.add_argument("--train", action="append", metavar="FIELD=VALUE",
                        help="set a TrainConfig field likewise (repeatable; not the stop settings this script sets: "
                        f"{', '.join(SOLVE_SETS)}), e.g. --train episodes=5")
    args = parser.parse_args(argv)
    try:
        neat = parse_env_args(args.neat, "--neat")
        NEATConfig.from_dict(neat)
        settings = parse_env_args(args.train, "--train")
        if fixed := sorted(set(settings) & set(SOLVE_SETS)):
            raise ValueError(f"--train cannot set {', '.join(fixed)}: this script sets {', '.join(SOLVE_SETS)} itself")
        defaults = TrainConfig.from_dict(settings)
    except (TypeError, ValueError) as e:
        parser.error(str(e))
    unknown = [e for e in args.envs if e not in BARS]
    if unknown:
        parser.error(f"unknown env(s) {', '.join(unknown)}: expected some of {', '.join(BARS)}")
    if args.seeds < 1:
        parser.error(f"--seeds must be at least 1, got {args.seeds}")
    if args.first_seed < 0:
        parser.error(f"--first-seed must be at least 0, got {args.first_seed}")
    if not args.budget_scale > 0:
        parser.error(f"--budget-scale must be positive, got {args.budget_scale}")
    if not args.min_chunk_seconds > 0:
        parser.error(f"--min-chunk-seconds must be positive, got {args.min_chunk_seconds}")
    out = args.out if args.out is not None else Path(tempfile.mkdtemp(prefix="ggp-solve-"))

    print("`" + shlex.join(["python", "benchmarks/solve.py", *(sys.argv[1:] if argv is None else argv)]) + "`")
    print()
    print(f"{time.strftime('%Y-%m-%d %H:%M')}. {machine_note()}")
    print()
    changed = ", ".join([*(f"NEATConfig.{k}={v!r}" for k, v in neat.items()), *(f"TrainConfig.{k}={v!r}" for k, v in settings.items())])
    print(
        f"{'Default configuration' if not changed else 'Changed: ' + changed + '; otherwise the default configuration'}: "
        f"NEAT (backend {defaults.backend!r}, {defaults.episodes} episodes per candidate, fitness = episode return); "
        "only the stop settings are set. "
        f"Bars on {HELDOUT} held-out episodes (the run's heldout_seeds). Wall time includes training, "
        f"run-directory writes and the held-out checks (share of time in checks in its own column). "
        f"Platformer's bar is our reading of 'reaches the flag of its first level': the flag in a majority "
        f"(at least 11) of the {HELDOUT} episodes. Run directories: {out}"
    )
    print()
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    print("| env | bar | budget | " + " | ".join(f"seed {s}" for s in seeds) + " | median time | met within budget | checks (time share) |")
    print("|---|---|---:|" + "---|" * len(seeds) + "---:|---|---:|", flush=True)
    for env_id in args.envs:
        bar = BARS[env_id]
        budget = bar.budget * args.budget_scale
        slug = env_id.replace("/", "-").replace("[", "-").replace("]", "").replace("=", "")
        outcomes = [solve(bar, s, out / f"{slug}-seed{s}", budget, args.min_chunk_seconds, neat=neat, settings=settings) for s in seeds]
        median = median_time(outcomes)
        n_met = sum(o.met for o in outcomes)
        share = sum(o.check_seconds for o in outcomes) / max(1e-9, sum(o.seconds for o in outcomes))
        in_budget = sum(o.met and o.seconds <= budget for o in outcomes)
        verdict = ("yes" if median <= budget else "no") + f" ({n_met}/{len(seeds)} seeds met the bar, {in_budget} within budget)"
        cells = " | ".join(o.cell(bar) for o in outcomes)
        shown = "not met" if math.isinf(median) else f"{median:.1f} s"
        checks = sum(o.checks for o in outcomes)
        print(f"| {env_id} | {bar.text} | {budget:g} s | {cells} | {shown} | {verdict} | {checks} ({share:.0%}) |", flush=True)
    print()
    print(f"Finished {time.strftime('%Y-%m-%d %H:%M')}; load average at the end {' / '.join(f'{x:.1f}' for x in os.getloadavg())}.", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
