"""Double pole balancing: evaluations to solve, ours beside neat-python 2.0 and the NEAT paper.

    python benchmarks/double_pole.py                          # with velocities, 50 runs each
    python benchmarks/double_pole.py --runs 10 --skip-neat-python
    python benchmarks/double_pole.py --task novel --runs 5    # without velocities (slow: population 1,000)

**With velocities** (``ggp/DoublePole-v0``, the Markov task of Stanley & Miikkulainen 2002,
section 4.2): a candidate plays one episode from the fixed start (the long pole at 0.07 rad); its
fitness is the number of steps both poles stay up, at most 100,000; a run is solved in the first
generation in which a candidate balances 100,000 steps. Evaluations count whole generations, the
solving one included; the note column also gives the count up to and including the first solver
in its generation (the networks a run evaluates before it holds a solution, as an evaluator that
stops at the solver counts). Our side is ``NEAT`` with the default
``NEATConfig`` (population 150) and ``network`` as given (``--network``, default
``feedforward``; the paper's networks could be recurrent); neat-python's is its stock XOR config
(``shared/reference/neat-python/config-xor-feedforward``) with 6 inputs, 1 output and the
threshold 100,000, its sigmoid output mapped to the force as ours is (the Box action
``2 * output - 1`` of ``[-1, 1]``).

**Without velocities** (``ggp/DoublePoleNoVel-v0``, cart position and the two angles): the
paper's protocol with population 1,000 and recurrent networks (so the paper's fixed compatibility
threshold, NEATConfig's default with recurrent networks; ``--target-species`` steers it): fitness is Gruau et al.'s
(``info["gruau_fitness"]`` over a 1,000-step trial, which rewards balancing without jiggle); each
generation the candidate with the best fitness is tested for 100,000 steps, and the run is solved
when it balances them. (The paper also asked the solver to balance 200 of 625 random starts for
1,000 steps; the script reports, for each solver, how many of the 625 it balances, as
``generalization``, and does not make it a condition.) neat-python runs the same protocol with
its stock XOR config made recurrent (``feed_forward = False``, 3 inputs, the same population).

Output: a markdown table per task (runs solved, mean / median / worst evaluations of the solved
runs, seconds per run) with the paper's figure, and the command line.
"""

from __future__ import annotations

import argparse
import os
import platform
import shlex
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

from ggp_agents.evaluation import EnvTask, SerialBackend  # noqa: E402
from ggp_agents.evaluation.batched import BatchedBackend  # noqa: E402
from ggp_agents.neat import NEAT, NEATConfig  # noqa: E402
from ggp_envs.double_pole import RANDOM_START  # noqa: E402

SOLVED = 100_000  # balanced steps that make a solution (the paper's test)
PAPER = {"markov": ("NEAT paper (table 1)", 3_600, "no failures"), "novel": ("NEAT paper (table 2)", 33_184, "")}
#: NEATConfig fields set from the command line (``--target-species``) for our runs
OVERRIDES: dict = {}
XOR_CONFIG = Path(__file__).resolve().parents[2] / "shared/reference/neat-python/config-xor-feedforward"


@dataclass
class Runs:
    name: str
    evaluations: list = field(default_factory=list)  # per solved run
    failures: int = 0
    seconds: list = field(default_factory=list)
    generalization: list = field(default_factory=list)
    to_solver: list = field(default_factory=list)  # per solved run: networks evaluated up to and including the first solver

    def row(self, budget: int) -> list[str]:
        solved = len(self.evaluations)
        n = solved + self.failures
        if not solved:
            return [self.name, f"0/{n}", "-", "-", "-", f"{statistics.median(self.seconds):.1f}", f"none within {budget:,}"]
        gen = f"; generalization {statistics.mean(self.generalization):.0f}/625" if self.generalization else ""
        if self.to_solver:
            gen += f"; counted up to the first solver: mean {statistics.mean(self.to_solver):,.0f}"
        return [self.name, f"{solved}/{n}", f"{statistics.mean(self.evaluations):,.0f}", f"{statistics.median(self.evaluations):,.0f}",
                f"{max(self.evaluations):,}", f"{statistics.median(self.seconds):.1f}", gen.lstrip("; ")]


def balanced_steps(env, act, seed: int = 0, limit: int = SOLVED, options=None) -> int:
    """Steps ``act`` keeps both poles up from ``reset(seed=seed)``, at most ``limit``."""
    obs, _ = env.reset(seed=seed, options=options)
    for t in range(limit):
        obs, _, terminated, _, _ = env.step(act(obs))
        if terminated:
            return t
    return limit


def generalization(network, adapter, velocities: bool) -> int:
    """Of the 625 starts of the generalization test (each variable at 0.05, 0.25, 0.5, 0.75, 0.95 of
    its range, the short pole at rest), how many ``network`` balances for 1,000 steps."""
    env = gym.make("ggp/DoublePole-v0" if velocities else "ggp/DoublePoleNoVel-v0", max_episode_steps=None).unwrapped
    fractions = (0.05, 0.25, 0.5, 0.75, 0.95)
    count = 0
    for a in fractions:
        for b in fractions:
            for c in fractions:
                for d in fractions:
                    env.reset(seed=0)
                    x, v, t1, w1 = ((2 * f - 1) * r for f, r in zip((a, b, c, d), RANDOM_START))
                    env.load_state(x, v, t1, w1)
                    state = network.initial_state()
                    obs = env.observation()
                    for _ in range(1000):
                        obs, _, terminated, _, _ = env.step(adapter.decode(network.activate(adapter.encode(obs), state)))
                        if terminated:
                            break
                    else:
                        count += 1
    env.close()
    return count


# ------------------------------------------------------------------------------ ours
def run_ours_markov(runs: int, max_generations: int, network: str) -> Runs:
    task = EnvTask("ggp/DoublePole-v0")
    backend = SerialBackend(task)
    out = Runs(f"ggp NEAT ({network})")
    for seed in range(runs):
        start = time.perf_counter()
        neat = NEAT(NEATConfig(network=network, **OVERRIDES), backend.adapter.n_inputs, backend.adapter.n_outputs, seed=seed)
        solved = False
        for g in range(max_generations):
            result = backend.evaluate([neat.network(c) for c in neat.ask()], [0])
            if result.fitnesses.max() >= SOLVED:
                solved = True
                out.evaluations.append((g + 1) * neat.config.pop_size)
                out.to_solver.append(g * neat.config.pop_size + int(np.argmax(result.fitnesses >= SOLVED)) + 1)
                break
            neat.tell(result.fitnesses)
        out.failures += not solved
        out.seconds.append(time.perf_counter() - start)
        print(f"  {out.name} seed {seed}: {'solved' if solved else 'failed'} after {g + 1} generations, {out.seconds[-1]:.1f} s",
              file=sys.stderr, flush=True)
    backend.close()
    return out


def run_ours_novel(runs: int, max_generations: int, pop_size: int) -> Runs:
    trial = EnvTask("ggp/DoublePoleNoVel-v0", {"max_episode_steps": 1000}, fitness_key="gruau_fitness")
    backend = BatchedBackend(trial)  # the population's trials in lockstep (the serial fitnesses, bit for bit)
    test, adapter = gym.make("ggp/DoublePoleNoVel-v0"), backend.adapter
    out = Runs(f"ggp NEAT (recurrent, population {pop_size})")
    for seed in range(runs):
        start = time.perf_counter()
        cfg = NEATConfig(network="recurrent", pop_size=pop_size, **OVERRIDES)
        neat = NEAT(cfg, backend.adapter.n_inputs, backend.adapter.n_outputs, seed=seed)
        for g in range(max_generations):
            nets = [neat.network(c) for c in neat.ask()]
            result = backend.evaluate(nets, [0])
            best = nets[int(np.argmax(result.fitnesses))]
            state = best.initial_state()
            if balanced_steps(test, lambda obs, net=best, state=state: adapter.decode(net.activate(adapter.encode(obs), state))) >= SOLVED:
                out.evaluations.append((g + 1) * pop_size)
                out.generalization.append(generalization(best, adapter, velocities=False))
                break
            neat.tell(result.fitnesses)
        else:
            out.failures += 1
        out.seconds.append(time.perf_counter() - start)
        print(f"  {out.name} seed {seed}: generation {g + 1}, {out.seconds[-1]:.1f} s", file=sys.stderr, flush=True)
    backend.close()
    return out


# ------------------------------------------------------------------------ neat-python
def neat_python_config(directory: Path, changes: dict | None = None) -> Path:
    """neat-python's stock XOR config with 6 inputs, 1 output and the threshold 100,000 (or ``changes``)."""
    text = XOR_CONFIG.read_text(encoding="utf-8")
    changes = {"num_inputs": "6", "num_outputs": "1", "fitness_threshold": str(SOLVED), **(changes or {})}
    lines = []
    for line in text.splitlines():
        key = line.split("=")[0].strip()
        lines.append(f"{key} = {changes[key]}" if key in changes else line)
    path = directory / "config-double-pole"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def run_neat_python_markov(runs: int, max_generations: int) -> Runs:
    import neat  # the bench extra: pip install neat-python==2.0.0

    with tempfile.TemporaryDirectory() as tmp:
        config = neat.Config(neat.DefaultGenome, neat.DefaultReproduction, neat.DefaultSpeciesSet, neat.DefaultStagnation,
                             str(neat_python_config(Path(tmp))))
    env = gym.make("ggp/DoublePole-v0")

    def eval_genomes(genomes, config):
        for _, genome in genomes:
            net = neat.nn.FeedForwardNetwork.create(genome, config)
            genome.fitness = float(balanced_steps(env, lambda obs, net=net: [2.0 * net.activate(obs)[0] - 1.0]))

    out = Runs("neat-python 2.0 (stock config)")
    for seed in range(runs):
        start = time.perf_counter()
        population = neat.Population(config, seed=seed)
        try:
            winner = population.run(eval_genomes, max_generations)
            solved = winner.fitness >= SOLVED
        except neat.CompleteExtinctionException:
            solved = False
        generations = population.generation + 1 if solved else population.generation  # run() stops before counting it
        if solved:
            out.evaluations.append(generations * config.pop_size)
        else:
            out.failures += 1
        out.seconds.append(time.perf_counter() - start)
        print(f"  neat-python seed {seed}: {'solved' if solved else 'failed'} after {generations} generations", file=sys.stderr, flush=True)
    env.close()
    return out


def run_neat_python_novel(runs: int, max_generations: int, pop_size: int) -> Runs:
    """neat-python 2.0 on the paper's no-velocity protocol: its stock XOR config with 3 inputs,
    recurrent networks (``feed_forward = False``, ``neat.nn.RecurrentNetwork``) and the population
    ours has; the same Gruau fitness over a 1,000-step trial and the same 100,000-step test of each
    generation's best."""
    import neat  # the bench extra: pip install neat-python==2.0.0

    changes = {"num_inputs": "3", "feed_forward": "False", "pop_size": str(pop_size), "fitness_threshold": "1e300"}
    with tempfile.TemporaryDirectory() as tmp:
        config = neat.Config(neat.DefaultGenome, neat.DefaultReproduction, neat.DefaultSpeciesSet, neat.DefaultStagnation,
                             str(neat_python_config(Path(tmp), changes)))
    trial, test = gym.make("ggp/DoublePoleNoVel-v0", max_episode_steps=1000), gym.make("ggp/DoublePoleNoVel-v0")
    solved_at: list[int] = []

    def policy(net):
        net.reset()
        return lambda obs: [2.0 * net.activate(obs)[0] - 1.0]

    def eval_genomes(genomes, config):
        best, best_fitness = None, -np.inf
        for _, genome in genomes:
            net = neat.nn.RecurrentNetwork.create(genome, config)
            act, info = policy(net), {}
            obs, _ = trial.reset(seed=0)
            for _ in range(1000):
                obs, _, terminated, truncated, info = trial.step(act(obs))
                if terminated or truncated:
                    break
            genome.fitness = float(info["gruau_fitness"])
            if genome.fitness > best_fitness:
                best, best_fitness = net, genome.fitness
        if balanced_steps(test, policy(best)) >= SOLVED:
            solved_at.append(len(genomes))

    out = Runs(f"neat-python 2.0 (recurrent, population {pop_size})")
    for seed in range(runs):
        start = time.perf_counter()
        population = neat.Population(config, seed=seed)
        solved_at.clear()
        generations = 0
        try:
            while generations < max_generations and not solved_at:
                population.run(eval_genomes, 1)
                generations += 1
        except neat.CompleteExtinctionException:
            pass
        if solved_at:
            out.evaluations.append(generations * pop_size)
        else:
            out.failures += 1
        out.seconds.append(time.perf_counter() - start)
        print(f"  neat-python seed {seed}: {'solved' if solved_at else 'failed'} after {generations} generations, "
              f"{out.seconds[-1]:.1f} s", file=sys.stderr, flush=True)
    trial.close()
    test.close()
    return out


# ------------------------------------------------------------------------------ main
def table(task: str, results: list[Runs], budget: int) -> str:
    name, figure, note = PAPER[task]
    header = ["", "solved", "mean evaluations", "median", "worst", "s per run", "note"]
    rows = [r.row(budget) for r in results] + [[name, "", f"{figure:,}", "", "", "", note]]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", choices=("markov", "novel"), default="markov", help="with velocities (markov) or without (novel)")
    parser.add_argument("--runs", type=int, default=50, help="seeded runs per learner (default: %(default)s)")
    parser.add_argument("--max-generations", type=int, default=100, help="generations before a run counts as failed")
    parser.add_argument("--network", choices=("feedforward", "recurrent"), default="feedforward", help="our NEAT's networks (markov)")
    parser.add_argument("--pop-size", type=int, default=1000, help="our population on the no-velocity task (paper: 1,000)")
    parser.add_argument("--skip-neat-python", action="store_true", help="only our NEAT")
    parser.add_argument("--target-species", type=int, default=None,
                        help="our NEATConfig.target_species (default: NEATConfig's, which steers toward 8 species with "
                        "feed-forward networks and keeps the paper's fixed threshold with recurrent ones)")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.max_generations < 1:
        parser.error("--runs and --max-generations must be at least 1")
    if args.target_species is not None:
        if args.target_species < 0:
            parser.error("--target-species must be at least 0")
        OVERRIDES["target_species"] = args.target_species
    print(f"`python benchmarks/{Path(__file__).name} {shlex.join(argv if argv is not None else sys.argv[1:])}` "
          f"({platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()})\n")
    if args.task == "markov":
        results = [run_ours_markov(args.runs, args.max_generations, args.network)]
        if not args.skip_neat_python:
            results.append(run_neat_python_markov(args.runs, args.max_generations))
        budget = args.max_generations * 150
    else:
        results = [run_ours_novel(args.runs, args.max_generations, args.pop_size)]
        if not args.skip_neat_python:
            results.append(run_neat_python_novel(args.runs, args.max_generations, args.pop_size))
        budget = args.max_generations * args.pop_size
    print(table(args.task, results, budget))
    ours = results[0]
    if len(results) > 1 and ours.evaluations and results[1].evaluations:
        ratio = statistics.mean(results[1].evaluations) / statistics.mean(ours.evaluations)
        print(f"\nneat-python needs {ratio:.2f}x our mean evaluations on the runs each solved "
              f"({len(results[1].evaluations)}/{args.runs} against {len(ours.evaluations)}/{args.runs}).")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
