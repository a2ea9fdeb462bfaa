"""XOR benchmark: our NEAT, our CNE and stock neat-python 2.0, each over N seeded runs.

    python benchmarks/xor.py                      # 100 runs each, at most 300 generations
    python benchmarks/xor.py --runs 10 --algorithms cne neat-python
    python benchmarks/xor.py --runs 10 --algorithms neat cne --out runs/xor && ggp report 'runs/xor/xor-*'

Run ``r`` of every algorithm uses seed ``r`` (0 .. N-1). Per algorithm it prints the success
rate, the evaluations to solve (generations times population size, up to and including the
solving generation; over the solved runs), the hidden nodes of the winners, the wall time per
generation, and ratios against neat-python; then a markdown table for ``benchmarks/RESULTS.md``.

Success criteria:

* ``solved`` (ours, the main rows): all four outputs on the right side of 0.5
  (:func:`ggp_agents.problems.xor.xor_solved`, run by :func:`~ggp_agents.problems.xor.solve_xor`).
* ``fitness>=3.9`` (neat-python's own termination: ``fitness_threshold = 3.9`` with
  ``fitness_criterion = max`` in its config). Fitness is 4 - SSE for all three. A fitness of 3.9
  implies ``solved`` (every error is below 0.32) but not the other way round, so ours are also
  run with this stricter criterion for a like-for-like comparison (``--criterion``).

neat-python is seeded through ``Population(config, seed=...)`` (it seeds the global ``random``
module, the only source of randomness it uses) and evaluated exactly as its XOR example does
(``FeedForwardNetwork.activate`` on each case, fitness 4 - SSE). Requires the ``bench`` extra.

``--out DIR`` also writes each of our runs as an ordinary run directory,
``DIR/xor-<neat|cne>-<solved|threshold>-seed<S>`` (config.json, log.jsonl with the trainer's log
rows, summary.json; no champion.json, XOR being no Gymnasium env): ``ggp runs DIR`` lists them,
``ggp report 'DIR/xor-*'`` compares them. neat-python's runs are not written.
"""

from __future__ import annotations

import argparse
import json
import shlex
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

from _tables import fmt, markdown_table  # noqa: E402  (benchmarks/ is on sys.path when run as a script)

from ggp_agents.cne import CNE, CNEConfig
from ggp_agents.config import atomic_write_text
from ggp_agents.problems.xor import XOR_INPUTS, XOR_TARGETS, evaluate_xor, solve_xor
from ggp_agents.training import TrainConfig
from ggp_agents.training.files import RunFiles
from ggp_agents.training.result import log_row

DEFAULT_NEAT_PYTHON_CONFIG = Path(__file__).resolve().parents[2] / "shared/reference/neat-python/config-xor-feedforward"
THRESHOLD = 3.9
#: Seed report, table 7.2: CNE solved XOR in 1 to 199 epochs, 34.5 on average, over 50 runs.
SEED_REPORT_CNE = {"runs": 50, "min": 1, "max": 199, "mean": 34.5}


@dataclass
class Run:
    solved: bool
    generations: int
    evaluations: int
    seconds: float
    hidden_nodes: float | None  # of the winner; None when unsolved


@dataclass
class Result:
    algorithm: str
    criterion: str
    pop_size: int
    runs: list[Run] = field(default_factory=list)

    @property
    def wins(self) -> list[Run]:
        return [r for r in self.runs if r.solved]

    def mean_evaluations(self) -> float:
        return statistics.fmean(r.evaluations for r in self.wins) if self.wins else float("nan")

    def ms_per_generation(self) -> float:
        return statistics.median(1000.0 * r.seconds / r.generations for r in self.runs)

    def us_per_evaluation(self) -> float:
        """Wall time per network evaluated, all overheads included (populations differ in size)."""
        return statistics.median(1e6 * r.seconds / r.evaluations for r in self.runs)


# ------------------------------------------------------------------ our algorithms
def run_until_threshold(strategy, max_generations: int, on_generation=None) -> tuple[bool, int, int]:
    """Like :func:`solve_xor`, but a run ends when the best fitness reaches ``THRESHOLD``."""
    evaluations = 0
    for generation in range(1, max_generations + 1):
        candidates = strategy.ask()
        networks = [strategy.network(c) for c in candidates]
        fitnesses, _ = evaluate_xor(networks)
        evaluations += len(candidates)
        metrics = strategy.tell(fitnesses)
        if on_generation is not None:
            on_generation(networks, fitnesses, metrics)
        if max(fitnesses) >= THRESHOLD:
            return True, generation, evaluations
    return False, max_generations, evaluations


class RunDirectory:
    """One of our XOR runs written as an ordinary run directory (config.json, log.jsonl, summary.json)
    that ``ggp report`` and ``ggp runs`` read: the log rows are the trainer's own (``log_row``).
    There is no champion.json (XOR is no Gymnasium env) and no held-out figure; ``solved`` is the run's criterion."""

    def __init__(self, path: Path, strategy, seed: int, max_generations: int, criterion: str):
        self.files, self.strategy = RunFiles(path), strategy
        if (path / "config.json").exists():
            raise FileExistsError(f"{path} already holds a run; choose another --out")
        train = TrainConfig(algorithm=type(strategy).__name__.lower(), seed=seed, generations=max_generations, episodes=1,
                            heldout_episodes=0, validation_episodes=0, validation_top=0, confirmation_episodes=0)
        self.files.write_config({
            "env_id": "XOR", "env_kwargs": {}, "train": train.to_dict(), "algorithm_config": strategy.config.to_dict(),
            "selfplay_config": None, "fitness_threshold": THRESHOLD if criterion == "threshold" else None,
            "problem": f"benchmarks/xor.py, criterion {criterion!r}: fitness 4 - SSE over the four cases",
        })
        self.evaluations, self.elapsed, self.last = 0, 0.0, time.perf_counter()

    def __call__(self, networks, fitnesses, metrics) -> None:
        now = time.perf_counter()
        seconds, self.last = now - self.last, now
        self.evaluations += len(networks)
        self.elapsed += seconds
        best = self.strategy.best_fitness
        totals = {"best_so_far": best, "champion_fitness": best, "champion_validation": None, "champion_confirmation": None,
                  "threshold_confirmed": None, "evaluations": self.evaluations, "env_steps": 0, "retries": 0, "elapsed": self.elapsed}
        result = SimpleNamespace(fitnesses=fitnesses, steps=0)
        self.files.append_log(log_row(self.strategy.generation, networks, result, seconds, metrics or {}, totals))

    def finish(self, solved: bool) -> None:
        summary = {"fitness": self.strategy.best_fitness, "heldout_mean": None, "heldout_std": None, "solved": solved,
                   "generations": self.strategy.generation, "evaluations": self.evaluations, "env_steps": 0, "elapsed": self.elapsed,
                   "stopped_by": "solved" if solved else "generations"}
        atomic_write_text(self.files.run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")


def run_ours(name: str, make_strategy, runs: int, max_generations: int, criterion: str, out: Path | None = None) -> Result:
    result = None
    for seed in range(runs):
        strategy = make_strategy(seed)
        if result is None:
            result = Result(name, criterion, strategy.config.pop_size)
        log = None
        if out is not None:
            log = RunDirectory(out / f"xor-{type(strategy).__name__.lower()}-{criterion}-seed{seed}", strategy, seed, max_generations, criterion)
        start = time.perf_counter()
        if criterion == "solved":
            solved, generations, evaluations = solve_xor(strategy, max_generations, log)
        else:
            solved, generations, evaluations = run_until_threshold(strategy, max_generations, log)
        seconds = time.perf_counter() - start
        if log is not None:
            log.finish(solved)
        hidden = None
        if solved:  # the solving generation was told, so strategy.best is its winner
            net = strategy.network(strategy.best)
            hidden = net.n_nodes - net.n_outputs
        result.runs.append(Run(solved, generations, evaluations, seconds, hidden))
    return result


# ------------------------------------------------------------------ neat-python
def run_neat_python(config_path: Path, runs: int, max_generations: int) -> Result:
    import neat  # the bench extra: pip install neat-python==2.0.0

    config = neat.Config(
        neat.DefaultGenome, neat.DefaultReproduction, neat.DefaultSpeciesSet, neat.DefaultStagnation, str(config_path)
    )
    cases = [tuple(map(float, x)) for x in XOR_INPUTS]
    targets = [float(t) for t in XOR_TARGETS]

    def eval_genomes(genomes, config):
        for _, genome in genomes:
            net = neat.nn.FeedForwardNetwork.create(genome, config)
            genome.fitness = 4.0
            for xi, xo in zip(cases, targets):
                genome.fitness -= (net.activate(xi)[0] - xo) ** 2

    result = Result("neat-python 2.0", f"fitness>={config.fitness_threshold:g}", config.pop_size)
    outputs = set(config.genome_config.output_keys)
    for seed in range(runs):
        start = time.perf_counter()
        population = neat.Population(config, seed=seed)
        try:
            winner = population.run(eval_genomes, max_generations)
            solved = winner.fitness >= config.fitness_threshold
        except neat.CompleteExtinctionException:
            winner, solved = None, False
        seconds = time.perf_counter() - start
        # Population.run stops before counting up the solving generation (0-based).
        generations = population.generation + 1 if solved else population.generation
        hidden = None
        if solved:
            net = neat.nn.FeedForwardNetwork.create(winner, config)
            hidden = sum(1 for node, *_ in net.node_evals if node not in outputs)
        result.runs.append(Run(solved, generations, generations * config.pop_size, seconds, hidden))
    return result


# ------------------------------------------------------------------ report
def summary_row(r: Result, reference: Result | None) -> list[str]:
    wins = r.wins
    evals = [w.evaluations for w in wins]
    hidden = [w.hidden_nodes for w in wins]
    if reference is not None and reference is not r and reference.wins:
        ratio_evals = fmt(r.mean_evaluations() / reference.mean_evaluations(), 2) + "x"
        ratio_ms = fmt(r.ms_per_generation() / reference.ms_per_generation(), 2) + "x"
    else:
        ratio_evals = ratio_ms = "-"
    return [
        r.algorithm,
        r.criterion,
        str(r.pop_size),
        f"{len(wins)}/{len(r.runs)} ({100.0 * len(wins) / len(r.runs):.0f} %)",
        fmt(statistics.fmean(evals)) if evals else "-",
        fmt(statistics.median(evals)) if evals else "-",
        fmt(max(evals)) if evals else "-",
        fmt(statistics.fmean(w.generations for w in wins), 1) if wins else "-",
        fmt(statistics.fmean(hidden), 1) if hidden else "-",
        fmt(r.ms_per_generation(), 2),
        fmt(r.us_per_evaluation(), 0),
        ratio_evals,
        ratio_ms,
    ]


HEADER = [
    "algorithm", "success criterion", "pop", "solved", "mean evals", "median evals", "max evals",
    "mean generations", "hidden nodes (winners, mean)", "ms / generation (median)", "us / evaluation (median)",
    "mean evals vs neat-python", "ms / generation vs neat-python",
]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100, help="seeded runs per algorithm (seeds 0 .. runs-1)")
    parser.add_argument("--max-generations", type=int, default=300, help="generations before a run counts as failed")
    parser.add_argument(
        "--algorithms", nargs="+", default=["neat", "cne", "neat-python"], choices=["neat", "cne", "neat-python"],
        help="which algorithms to run",
    )
    parser.add_argument(
        "--criterion", choices=["solved", "threshold", "both"], default="both",
        help="success criterion for ours: all outputs on the right side of 0.5, best fitness >= 3.9, or both",
    )
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help="also write each of our runs as a run directory in DIR (xor-<algorithm>-<criterion>-seed<S>) for "
                        "`ggp report 'DIR/xor-neat-*'` and `ggp runs DIR`; the log writes add to the times measured")
    parser.add_argument("--neat-python-config", type=Path, default=DEFAULT_NEAT_PYTHON_CONFIG, help="neat-python config file")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.max_generations < 1:
        parser.error("--runs and --max-generations must be at least 1")
    command = " ".join(["python benchmarks/xor.py", shlex.join(sys.argv[1:] if argv is None else argv)]).strip()

    ours = []
    if "neat" in args.algorithms:
        try:
            from ggp_agents.neat import NEAT, NEATConfig
        except ImportError as e:
            print(f"NEAT skipped: ggp_agents.neat is not importable ({e})")
        else:
            ours.append(("NEAT (ggp)", lambda seed: NEAT(NEATConfig(), 2, 1, seed=seed)))
    if "cne" in args.algorithms:
        ours.append(("CNE (ggp)", lambda seed: CNE(CNEConfig(), 2, 1, seed=seed)))
    criteria = ["solved", "threshold"] if args.criterion == "both" else [args.criterion]

    results: list[Result] = []
    reference = None
    if "neat-python" in args.algorithms:
        if not args.neat_python_config.is_file():
            parser.error(f"neat-python config not found: {args.neat_python_config} (pass --neat-python-config)")
        try:
            reference = run_neat_python(args.neat_python_config, args.runs, args.max_generations)
        except ImportError:
            parser.error("neat-python is not installed: pip install 'ggp[bench]' (or neat-python==2.0.0)")
        results.append(reference)
    for name, make in ours:
        for criterion in criteria:
            label = "solved" if criterion == "solved" else f"fitness>={THRESHOLD:g}"
            results.append(run_ours(name, make, args.runs, args.max_generations, criterion, args.out))
            results[-1].criterion = label

    for r in results:
        wins = r.wins
        print(f"\n{r.algorithm} [{r.criterion}], population {r.pop_size}, {len(r.runs)} runs of at most {args.max_generations} generations")
        print(f"  success rate        {len(wins)}/{len(r.runs)}")
        if wins:
            evals = [w.evaluations for w in wins]
            gens = [w.generations for w in wins]
            print(f"  evaluations         mean {statistics.fmean(evals):,.0f}, median {statistics.median(evals):,.0f}, max {max(evals):,}")
            print(f"  generations         mean {statistics.fmean(gens):.1f}, median {statistics.median(gens):.0f}, min {min(gens)}, max {max(gens)}")
            print(f"  hidden nodes        mean {statistics.fmean(w.hidden_nodes for w in wins):.1f} (winners)")
        print(f"  ms per generation   median {r.ms_per_generation():.2f} ({r.us_per_evaluation():.0f} us per evaluation)")
        if r.algorithm == "CNE (ggp)" and wins:
            gens = [w.generations for w in wins]
            s = SEED_REPORT_CNE
            print(
                f"  seed report (table 7.2): CNE {s['mean']} epochs on average (min {s['min']}, max {s['max']}) over {s['runs']} runs; "
                f"ours {statistics.fmean(gens):.1f} generations on average (min {min(gens)}, max {max(gens)}) over {len(r.runs)} runs"
            )

    print(f"\nCommand: {command}\n")
    print(markdown_table(HEADER, [summary_row(r, reference) for r in results], numbers_right=False))
    print(
        "\nEvaluations = generations x population size, up to and including the solving generation, over solved runs. "
        "Ratios are ours / neat-python (mean evaluations; median ms per generation). "
        f"Seed report table 7.2: CNE {SEED_REPORT_CNE['mean']} epochs on average over {SEED_REPORT_CNE['runs']} runs."
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
