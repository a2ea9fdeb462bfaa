"""Training throughput: env steps per second, network included, during NEAT training on Flappy Bird.

    python benchmarks/throughput.py                  # 8 generations, population 150, 3 episodes
    python benchmarks/throughput.py --skip-serial --generations 120 --repeats 1   # a whole run
    python benchmarks/throughput.py --generations 5 --warmup 20
    python benchmarks/throughput.py --skip-serial --width 128 --width 256   # full occupancy on fewer slots

Three runs in one process, each repeated ``--repeats`` times (default 3), interleaved; the table
shows each one's median:

* **ggp batched**: our NEAT on ``ggp/FlappyBird-v0`` with :class:`ggp_agents.evaluation.batched.BatchedBackend`
  (every candidate's episodes in lockstep on one vector env, one batched network pass per step);
* **ggp batched, W slots** (``--width W``, repeatable): the batched backend with its vector env
  cut to at most W slots, each playing one queued episode after another (full occupancy; the
  default width, :data:`ggp_agents.evaluation.batched.WIDTH`, starts a generation's episodes
  all at once); the same fitnesses;
* **ggp serial**: the same run on :class:`ggp_agents.evaluation.serial.SerialBackend` (one episode, one
  network call per step). It gets the same seeds and must give the same fitnesses: the table
  says whether every generation's fitnesses were identical;
* **neat-python 2.0** on flappy-bird-gymnasium (``gym.make("FlappyBird-v0", use_lidar=False)``,
  12 inputs) with its own ``FeedForwardNetwork``, its stock XOR config
  (``shared/reference/neat-python/config-xor-feedforward``) changed only in ``num_inputs = 12``,
  ``num_outputs = 2`` and an unreachable ``fitness_threshold``, written to a temporary file.
  Each genome plays the same seeds as ours (:func:`ggp_agents.training.generation_seeds`), the
  action is the argmax of its outputs, an episode is cut at 10,000 steps (ours' limit).

Per run: env steps, the seconds spent evaluating (``eval steps/s``: building every network
from its genome and playing the episodes; for ours, ``strategy.network`` and the backend's
``evaluate``; for neat-python, its eval function) and over the whole loop (``train steps/s``:
ask, compile, evaluate, tell). The default 8 generations are the start of training (short
episodes, many at once); ``--generations 120`` covers a whole run to Flappy Bird's threshold,
whose last generations are a few long episodes (thousands of steps each, one after another).
With ``--warmup G`` our NEAT first evolves G untimed generations (on the batched backend), so
the figures are those of a later stage; neat-python starts fresh.
The raw speed of each vector env without a network, at 1,024 sub-envs, is measured by
``benchmarks/vector_envs.py``.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from _neat_python import TimedEval  # noqa: E402  (benchmarks/ is on sys.path when run as a script)
from _tables import markdown_table  # noqa: E402

from ggp_agents.evaluation import EnvTask, SerialBackend  # noqa: E402
from ggp_agents.evaluation.batched import BatchedBackend  # noqa: E402
from ggp_agents.neat import NEAT, NEATConfig  # noqa: E402
from ggp_agents.training import generation_seeds  # noqa: E402

ENV_ID = "ggp/FlappyBird-v0"
THEIR_ENV_ID = "FlappyBird-v0"  # flappy-bird-gymnasium
MAX_STEPS = 10_000
NEAT_PYTHON_CONFIG = Path(__file__).resolve().parents[2] / "shared/reference/neat-python/config-xor-feedforward"
TARGET = 50.0  # issue 7: at least 50x neat-python's rate


@dataclass
class Run:
    name: str
    generations: int
    steps: int
    eval_seconds: float
    loop_seconds: float
    best: float
    fitnesses: list  # per generation, to compare the backends

    @property
    def eval_rate(self) -> float:
        return self.steps / self.eval_seconds

    @property
    def loop_rate(self) -> float:
        return self.steps / self.loop_seconds


# ------------------------------------------------------------------ ours
def run_ours(name: str, backend, generations: int, warmup: int, pop_size: int, episodes: int, seed: int) -> Run:
    adapter = backend.adapter
    strategy = NEAT(NEATConfig(pop_size=pop_size), adapter.n_inputs, adapter.n_outputs, seed=seed)
    if warmup:
        warm = BatchedBackend(backend.task)
        for _ in range(warmup):
            networks = [strategy.network(c) for c in strategy.ask()]
            strategy.tell(warm.evaluate(networks, generation_seeds(seed, strategy.generation, episodes)).fitnesses)
        warm.close()
    steps, eval_seconds, fitnesses = 0, 0.0, []
    start = time.perf_counter()
    for _ in range(generations):
        candidates = strategy.ask()
        seeds = generation_seeds(seed, strategy.generation, episodes)
        t = time.perf_counter()  # building the networks counts, as in neat-python's eval function
        networks = [strategy.network(c) for c in candidates]
        result = backend.evaluate(networks, seeds)
        eval_seconds += time.perf_counter() - t
        steps += result.steps
        fitnesses.append(result.fitnesses.tolist())
        strategy.tell(result.fitnesses)
    loop_seconds = time.perf_counter() - start
    backend.close()
    return Run(name, generations, steps, eval_seconds, loop_seconds, strategy.best_fitness, fitnesses)


# ------------------------------------------------------------------ neat-python
def neat_python_config(path: Path, n_inputs: int, n_outputs: int, workdir: Path):
    """The reference XOR config with our sizes and no fitness stop, as a neat.Config."""
    import neat

    text = path.read_text(encoding="utf-8")
    for key, value in (("num_inputs", n_inputs), ("num_outputs", n_outputs), ("fitness_threshold", "1e30")):
        text, n = re.subn(rf"(?m)^{key}\s*=.*$", f"{key} = {value}", text)
        if n != 1:
            raise ValueError(f"{path}: expected one {key} line, found {n}")
    out = workdir / "config-flappy-feedforward"
    out.write_text(text, encoding="utf-8")
    return neat.Config(neat.DefaultGenome, neat.DefaultReproduction, neat.DefaultSpeciesSet, neat.DefaultStagnation, str(out))


def run_neat_python(config_path: Path, generations: int, episodes: int, seed: int) -> Run:
    import flappy_bird_gymnasium  # noqa: F401  (registers FlappyBird-v0)
    import neat

    env = gym.make(THEIR_ENV_ID, use_lidar=False, max_episode_steps=MAX_STEPS, disable_env_checker=True)
    n_inputs, n_outputs = env.observation_space.shape[0], int(env.action_space.n)

    def fitness(net, seeds) -> tuple[float, int]:
        total, steps = 0.0, 0
        for s in seeds:
            obs, _ = env.reset(seed=s)
            while True:
                out = net.activate(obs)
                obs, reward, terminated, truncated, _ = env.step(int(np.argmax(out)))
                total += reward
                steps += 1
                if terminated or truncated:
                    break
        return total / len(seeds), steps

    eval_genomes = TimedEval(fitness, seed, episodes)

    with tempfile.TemporaryDirectory(prefix="ggp-throughput-") as tmp:
        config = neat_python_config(config_path, n_inputs, n_outputs, Path(tmp))
        start = time.perf_counter()
        population = neat.Population(config, seed=seed)
        winner = population.run(eval_genomes, generations)
        loop_seconds = time.perf_counter() - start
    env.close()
    return Run("neat-python 2.0", eval_genomes.generations, eval_genomes.steps, eval_genomes.seconds, loop_seconds, winner.fitness, [])


# ------------------------------------------------------------------ report
def median_run(runs: list) -> Run:
    """The run with the median evaluation time (the same work each time: same seeds, same results)."""
    ordered = sorted(runs, key=lambda r: r.eval_seconds)
    return ordered[(len(ordered) - 1) // 2]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--generations", type=int, default=8, help="timed generations per run (default 8)")
    parser.add_argument("--warmup", type=int, default=0, help="untimed generations of our NEAT before timing (default 0)")
    parser.add_argument("--pop-size", type=int, default=150, help="population (default 150, neat-python's config)")
    parser.add_argument("--episodes", type=int, default=3, help="episodes per genome per generation (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    parser.add_argument("--neat-python-config", type=Path, default=NEAT_PYTHON_CONFIG, help="neat-python XOR config to adapt")
    parser.add_argument("--skip-serial", action="store_true", help="leave out our serial backend")
    parser.add_argument("--width", type=int, action="append", default=[],
                        help="also run the batched backend on at most this many vector-env slots (repeatable)")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each, interleaved; the table shows the median (default 3)")
    args = parser.parse_args(argv)
    if min(args.generations, args.pop_size, args.episodes, args.repeats, *args.width) < 1 or args.warmup < 0:
        parser.error("--generations, --pop-size, --episodes, --repeats and --width must be at least 1, --warmup at least 0")
    if not args.neat_python_config.is_file():
        parser.error(f"neat-python config not found: {args.neat_python_config} (pass --neat-python-config)")
    try:
        import flappy_bird_gymnasium  # noqa: F401
        import neat  # noqa: F401
    except ImportError as e:
        parser.error(f"{e.name} is not installed: pip install 'ggp[bench]' (neat-python==2.0.0, flappy-bird-gymnasium)")
    if args.pop_size != 150:
        print(f"note: neat-python keeps its config's pop_size = 150; ours uses {args.pop_size}")

    command = "python benchmarks/throughput.py" + "".join(" " + shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv))
    task = EnvTask(ENV_ID)
    common = dict(generations=args.generations, warmup=args.warmup, pop_size=args.pop_size, episodes=args.episodes, seed=args.seed)
    makers = [lambda: run_ours("ggp NEAT, batched", BatchedBackend(task), **common)]
    for w in args.width:
        makers.append(lambda w=w: run_ours(f"ggp NEAT, batched, {w} slots", BatchedBackend(task, width=w), **common))
    if not args.skip_serial:
        makers.append(lambda: run_ours("ggp NEAT, serial", SerialBackend(task), **common))
    makers.append(lambda: run_neat_python(args.neat_python_config, args.generations, args.episodes, args.seed))
    trials = [[] for _ in makers]
    for _ in range(args.repeats):  # the runs interleaved, so a slow spell of the machine hits each
        for maker, done in zip(makers, trials):
            done.append(maker())
            print(f"{done[-1].name}: {done[-1].steps:,} steps, {done[-1].eval_rate:,.0f} eval steps/s", flush=True)
    runs = [median_run(done) for done in trials]
    theirs = runs[-1]

    same = "-" if len(runs) == 2 else ("yes" if all(r.fitnesses == runs[0].fitnesses for r in runs[1:-1]) else "NO")
    repeatable = all(r.fitnesses == done[0].fitnesses for done in trials[:-1] for r in done)
    print()
    print(f"`{command}` (population {args.pop_size}, {args.episodes} episodes per genome, {args.generations} timed "
          f"generations{f' after {args.warmup} untimed ones (ours)' if args.warmup else ''}, seed {args.seed}, "
          f"median of {args.repeats} interleaved runs each, ours identical in every repeat: {'yes' if repeatable else 'NO'}; "
          f"fitnesses of all our runs (batched, serial, slots) identical in every generation: {same})")
    print()
    header = ["run", "env", "generations", "env steps", "eval s", "eval steps/s", "train steps/s", "eval x neat-python",
              "train x neat-python", "best fitness"]
    rows = []
    for r in runs:
        env = THEIR_ENV_ID + " (flappy-bird-gymnasium)" if r is theirs else ENV_ID
        rows.append([
            r.name, env, str(r.generations), f"{r.steps:,}", f"{r.eval_seconds:.2f}", f"{r.eval_rate:,.0f}",
            f"{r.loop_rate:,.0f}", f"{r.eval_rate / theirs.eval_rate:.1f}x", f"{r.loop_rate / theirs.loop_rate:.1f}x",
            f"{r.best:.2f}",
        ])
    print(markdown_table(header, rows))
    ratio = runs[0].eval_rate / theirs.eval_rate
    print()
    print(f"Target (issue 7): at least {TARGET:g}x neat-python's rate: {'met' if ratio >= TARGET else 'not met'} "
          f"({ratio:.1f}x, eval steps/s). Raw vector-env speed at 1,024 sub-envs: python benchmarks/vector_envs.py --envs 1024")
    return 0


if __name__ == "__main__":
    sys.exit(main())
