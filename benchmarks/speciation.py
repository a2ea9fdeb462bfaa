"""Speciation settings side by side: a fixed threshold against thresholds steered toward N species.

    python benchmarks/speciation.py                                  # XOR and double pole, targets 0 4 8 12
    python benchmarks/speciation.py --tasks xor --runs 50 --targets 0 8
    python benchmarks/speciation.py --tasks flappy platformer --runs 3 --targets 0 8

Each setting is the default ``NEATConfig`` with ``target_species`` (and ``threshold_step``) as
given; ``--targets 0`` is the paper's fixed threshold of 3.0. Run ``r`` of every setting uses
seed ``r``. Per task and setting it prints the runs solved, the evaluations to solve (mean,
median, worst; over solved runs) and the species: the mean number over all generations of all
runs, and the share of generations with a single species.

Tasks:

* ``xor``: solved when all four outputs are on the right side of 0.5, at most 300 generations
  (as ``benchmarks/xor.py``).
* ``pole``: double pole balancing with velocities, ``ggp/DoublePole-v0``; solved when a network
  balances 100,000 steps, at most 100 generations (as ``benchmarks/double_pole.py``; the NEAT
  paper's table 1: 3,600 evaluations on average).
* ``flappy``, ``pong``, ``snake``, ``platformer``: the default training run
  (:func:`ggp_agents.train`, default ``TrainConfig``, stop on the env's reward threshold, which
  holds only on validation seeds) for at most ``--game-generations``; "solved" is the run's own
  verdict (held-out mean over the threshold), evaluations are the run's count.

Evaluation counts are deterministic, so they do not depend on the machine's load; times do.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, field

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from ggp_agents.evaluation import EnvTask  # noqa: E402
from ggp_agents.evaluation.batched import BatchedBackend  # noqa: E402
from ggp_agents.neat import NEAT, NEATConfig  # noqa: E402
from ggp_agents.problems.xor import evaluate_xor  # noqa: E402

GAMES = {"flappy": "ggp/FlappyBird-v0", "pong": "ggp/Pong-v0", "snake": "ggp/Snake-v0", "platformer": "ggp/Platformer-v0"}
TASKS = ("xor", "pole", *GAMES)
POLE_SOLVED = 100_000


@dataclass
class Outcome:
    evaluations: list = field(default_factory=list)  # per solved run
    failures: int = 0
    species: list = field(default_factory=list)  # every generation of every run
    seconds: list = field(default_factory=list)

    def row(self, task: str, setting: str) -> list[str]:
        n = len(self.evaluations) + self.failures
        single = sum(1 for s in self.species if s == 1) / max(1, len(self.species))
        cells = [task, setting, f"{len(self.evaluations)}/{n}"]
        if self.evaluations:
            cells += [f"{statistics.fmean(self.evaluations):,.0f}", f"{statistics.median(self.evaluations):,.0f}", f"{max(self.evaluations):,}"]
        else:
            cells += ["-", "-", "-"]
        cells += [f"{statistics.fmean(self.species):.1f}" if self.species else "-", f"{100 * single:.0f} %",
                  f"{statistics.median(self.seconds):.1f}"]
        return cells


def config_for(target: int, step: float | None) -> NEATConfig:
    return NEATConfig(target_species=target) if step is None else NEATConfig(target_species=target, threshold_step=step)


def run_xor(cfg: NEATConfig, seed: int, out: Outcome, max_generations: int = 300) -> None:
    neat = NEAT(cfg, 2, 1, seed=seed)
    for g in range(1, max_generations + 1):
        fitnesses, solved = evaluate_xor([neat.network(c) for c in neat.ask()])
        out.species.append(neat.tell(fitnesses)["species"])
        if any(solved):
            out.evaluations.append(g * cfg.pop_size)
            return
    out.failures += 1


def run_pole(cfg: NEATConfig, seed: int, out: Outcome, backend, max_generations: int = 100) -> None:
    neat = NEAT(cfg, backend.adapter.n_inputs, backend.adapter.n_outputs, seed=seed)
    for g in range(1, max_generations + 1):
        result = backend.evaluate([neat.network(c) for c in neat.ask()], [0])
        out.species.append(neat.tell(result.fitnesses)["species"])
        if result.fitnesses.max() >= POLE_SOLVED:
            out.evaluations.append(g * cfg.pop_size)
            return
    out.failures += 1


def run_game(cfg: NEATConfig, seed: int, out: Outcome, env_id: str, generations: int) -> None:
    from ggp_agents import train

    with tempfile.TemporaryDirectory() as tmp:
        result = train(env_id, "neat", config=cfg, seed=seed, generations=generations, out=tmp)
        lines = (result.run_dir / "log.jsonl").read_text(encoding="utf-8").splitlines()
        out.species += [json.loads(line)["species"] for line in lines if line.strip()]
    if result.solved:
        out.evaluations.append(result.evaluations)
    else:
        out.failures += 1
    print(f"    {env_id} seed {seed}: {result.generations} generations, stopped by {result.stopped_by}, held-out "
          f"{result.heldout_mean:.1f} (threshold {result.threshold}), solved {result.solved}", file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", choices=TASKS, default=["xor", "pole"], help="tasks to run (default: %(default)s)")
    parser.add_argument("--targets", nargs="+", type=int, default=[0, 4, 8, 12], help="target_species settings (0: fixed threshold)")
    parser.add_argument("--step", type=float, default=None, help="threshold_step for every steered setting (default: NEATConfig's)")
    parser.add_argument("--runs", type=int, default=20, help="seeded runs per task and setting (seeds 0 .. runs-1)")
    parser.add_argument("--game-generations", type=int, default=300, help="generation budget of a game run")
    args = parser.parse_args(argv)
    if args.runs < 1 or any(t < 0 for t in args.targets):
        parser.error("--runs must be at least 1 and --targets at least 0")
    print(f"`python benchmarks/speciation.py {shlex.join(argv if argv is not None else sys.argv[1:])}`\n")
    rows = []
    pole = BatchedBackend(EnvTask("ggp/DoublePole-v0")) if "pole" in args.tasks else None
    for task in args.tasks:
        for target in args.targets:
            cfg = config_for(target, args.step)
            setting = "fixed 3.0" if target == 0 else f"target {target}, step {cfg.threshold_step:g}"
            out = Outcome()
            for seed in range(args.runs):
                start = time.perf_counter()
                if task == "xor":
                    run_xor(cfg, seed, out)
                elif task == "pole":
                    run_pole(cfg, seed, out, pole)
                else:
                    run_game(cfg, seed, out, GAMES[task], args.game_generations)
                out.seconds.append(time.perf_counter() - start)
            rows.append(out.row(task, setting))
            print("  " + " | ".join(rows[-1]), file=sys.stderr, flush=True)
    if pole is not None:
        pole.close()
    header = ["task", "speciation", "solved", "mean evaluations", "median", "worst", "mean species", "one species", "median s per run"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for row in rows:
        print("| " + " | ".join(row) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
