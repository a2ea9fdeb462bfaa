"""Training throughput: env steps per second, network included, during NEAT training, and time to the threshold.

    python benchmarks/throughput.py                  # Flappy Bird: 8 generations, population 150, 3 episodes
    python benchmarks/throughput.py --skip-serial --generations 120 --repeats 1   # a whole run
    python benchmarks/throughput.py --generations 5 --warmup 20
    python benchmarks/throughput.py --skip-serial --width 128 --width 256   # full occupancy on fewer slots
    python benchmarks/throughput.py --env ggp/Pong-v0                 # against neat-python on boing-gym's Pong
    python benchmarks/throughput.py --env ggp/Snake-v0                # against neat-python on our own Snake
    python benchmarks/throughput.py --env ggp/Pong-v0 --peer ggp      # neat-python on our Pong instead
    python benchmarks/throughput.py --threshold-seconds 0             # leave out the runs to the threshold

``--env`` is ``ggp/FlappyBird-v0`` (default), ``ggp/Pong-v0`` or ``ggp/Snake-v0``. Three runs in one
process, each repeated ``--repeats`` times, interleaved; the table shows each one's median:

* **ggp batched**: our NEAT on the env with :class:`ggp_agents.evaluation.batched.BatchedBackend`
  (every candidate's episodes in lockstep on one vector env, one batched network pass per step);
* **ggp batched, W slots** (``--width W``, repeatable): the batched backend with its vector env
  cut to at most W slots, each playing one queued episode after another (full occupancy; the
  default width, :data:`ggp_agents.evaluation.batched.WIDTH`, starts a generation's episodes
  all at once); the same fitnesses;
* **ggp serial**: the same run on :class:`ggp_agents.evaluation.serial.SerialBackend` (one episode, one
  network call per step). It gets the same seeds and must give the same fitnesses: the table
  says whether every generation's fitnesses were identical;
* **neat-python 2.0**, the peer, on the best comparable game there is (``--peer``):

  - ``ggp/FlappyBird-v0``: flappy-bird-gymnasium (``gym.make("FlappyBird-v0", use_lidar=False)``,
    12 inputs, observations as it gives them);
  - ``ggp/Pong-v0``: boing-gym's ``Boing-v0`` (the Pong of *Code the Classics*, a match to 10
    points against its computer bat, reward +1/-1 per point as ours; ``render_mode=None``, the
    9 state values mapped to [-1, 1] by its declared bounds, since they are pixels and scores);
  - ``ggp/Snake-v0``: our own env through Gymnasium (the Snake games on PyPI that we checked,
    gymnasium-snake-game, snake-env, snake-environment, have image observations, no seeding or
    no Gymnasium API); ``--peer ggp`` does the same for the other two games, so both sides play
    the very same game.

  neat-python uses its own ``FeedForwardNetwork`` and its stock XOR config
  (``shared/reference/neat-python/config-xor-feedforward``) changed only in ``num_inputs``,
  ``num_outputs`` and ``fitness_threshold``, written to a temporary file. Each genome plays the
  same seeds as ours (:func:`ggp_agents.training.generation_seeds`), the action is the argmax of
  its outputs, an episode is cut at our env's ``max_episode_steps``.

Per run: env steps, the seconds spent evaluating (``eval steps/s``: building every network
from its genome and playing the episodes; for ours, ``strategy.network`` and the backend's
``evaluate``; for neat-python, its eval function) and over the whole loop (``train steps/s``:
ask, compile, evaluate, tell). The default 8 generations are the start of training (short
episodes, many at once; Pong: 2 generations of one run each, its matches last 800-2,700 steps);
``--generations 120`` covers a whole run to Flappy Bird's threshold, whose last generations are
a few long episodes (thousands of steps each, one after another). With ``--warmup G`` our NEAT
first evolves G untimed generations (on the batched backend), so the figures are those of a
later stage; neat-python starts fresh.

**To threshold** (one more run of ours, batched, and of the peer, from the start): generations,
evaluations (genomes evaluated, ``--episodes`` episodes each) and wall seconds (the whole loop)
until a generation's best fitness, the mean return over its episodes, reaches our env's
``reward_threshold`` (the criterion neat-python's ``fitness_criterion = max`` uses), capped at
``--threshold-generations`` and ``--threshold-seconds`` per side: a side that does not get there
is reported "not reached in N generations". On a third-party game the same number is a bar of
another game: compare generations there with care, or use ``--peer ggp``.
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
from typing import Callable

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from _neat_python import TimedEval  # noqa: E402  (benchmarks/ is on sys.path when run as a script)
from _tables import markdown_table  # noqa: E402

import ggp_envs  # noqa: E402, F401  (registers the ggp/ ids)
from ggp_agents.evaluation import EnvTask, SerialBackend  # noqa: E402
from ggp_agents.evaluation.batched import BatchedBackend  # noqa: E402
from ggp_agents.neat import NEAT, NEATConfig  # noqa: E402
from ggp_agents.training import generation_seeds  # noqa: E402

NEAT_PYTHON_CONFIG = Path(__file__).resolve().parents[2] / "shared/reference/neat-python/config-xor-feedforward"
TARGET = 50.0  # issue 7: at least 50x neat-python's rate (Flappy Bird)


@dataclass(frozen=True)
class Game:
    """A third-party game neat-python plays beside one of ours."""

    env_id: str  # its Gymnasium id
    label: str  # the table's env column
    module: str  # imported to register env_id
    package: str  # what to pip install
    kwargs: dict  # for gym.make
    scale: bool  # map each observation entry from its declared bounds to [-1, 1]


THIRD_PARTY = {
    "ggp/FlappyBird-v0": Game("FlappyBird-v0", "FlappyBird-v0 (flappy-bird-gymnasium)", "flappy_bird_gymnasium",
                              "flappy-bird-gymnasium", {"use_lidar": False}, False),
    "ggp/Pong-v0": Game("Boing-v0", "Boing-v0 (boing-gym)", "boing_gym", "boing-gym", {"render_mode": None}, True),
}
ENV_IDS = ("ggp/FlappyBird-v0", "ggp/Pong-v0", "ggp/Snake-v0")
#: Per env: timed generations and repeats by default (sized so the whole script, runs to the
#: threshold included, takes under ~10 minutes here).
DEFAULTS = {"ggp/FlappyBird-v0": (8, 3), "ggp/Pong-v0": (2, 1), "ggp/Snake-v0": (8, 3)}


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


@dataclass
class Reach:
    """A run to the threshold: generations and evaluations up to the one that reached it."""

    reached: bool
    generations: int
    evaluations: int
    seconds: float
    best: float

    def text(self) -> str:
        if self.reached:
            return f"{self.generations} gens, {self.evaluations:,} evals, {self.seconds:.1f} s"
        return f"not reached in {self.generations} gens ({self.seconds:.0f} s, best {self.best:.2f})"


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


def ours_to_threshold(task, threshold: float, max_generations: int, max_seconds: float, pop_size: int, episodes: int,
                      seed: int) -> Reach:
    backend = BatchedBackend(task)
    strategy = NEAT(NEATConfig(pop_size=pop_size), backend.adapter.n_inputs, backend.adapter.n_outputs, seed=seed)
    evaluations, start = 0, time.perf_counter()
    while strategy.generation < max_generations and time.perf_counter() - start < max_seconds:
        candidates = strategy.ask()
        networks = [strategy.network(c) for c in candidates]
        result = backend.evaluate(networks, generation_seeds(seed, strategy.generation, episodes))
        strategy.tell(result.fitnesses)
        evaluations += len(candidates)
        if strategy.best_fitness >= threshold:
            break
    backend.close()
    reached = strategy.best_fitness >= threshold
    return Reach(reached, strategy.generation, evaluations, time.perf_counter() - start, strategy.best_fitness)


# ------------------------------------------------------------------ neat-python
def neat_python_config(path: Path, n_inputs: int, n_outputs: int, workdir: Path, threshold: float = 1e30):
    """The reference XOR config with our sizes and ``threshold`` as its fitness stop, as a neat.Config."""
    import neat

    text = path.read_text(encoding="utf-8")
    for key, value in (("num_inputs", n_inputs), ("num_outputs", n_outputs), ("fitness_threshold", repr(float(threshold)))):
        text, n = re.subn(rf"(?m)^{key}\s*=.*$", f"{key} = {value}", text)
        if n != 1:
            raise ValueError(f"{path}: expected one {key} line, found {n}")
    out = workdir / "config-feedforward"
    out.write_text(text, encoding="utf-8")
    return neat.Config(neat.DefaultGenome, neat.DefaultReproduction, neat.DefaultSpeciesSet, neat.DefaultStagnation, str(out))


@dataclass(frozen=True)
class Peer:
    """neat-python's side: the env it plays and how."""

    label: str  # the table's env column
    make: Callable[[], gym.Env]
    scale: bool

    def fitness_function(self):
        """``(fitness(net, seeds) -> (mean return, env steps), close)`` on one env of this peer."""
        env = self.make()
        low, high = env.observation_space.low.astype(np.float64), env.observation_space.high.astype(np.float64)
        mid, half = (high + low) / 2, (high - low) / 2

        def fitness(net, seeds) -> tuple[float, int]:
            total, steps = 0.0, 0
            for s in seeds:
                obs, _ = env.reset(seed=s)
                while True:
                    out = net.activate((obs - mid) / half if self.scale else obs)
                    obs, reward, terminated, truncated, _ = env.step(int(np.argmax(out)))
                    total += reward
                    steps += 1
                    if terminated or truncated:
                        break
            return total / len(seeds), steps

        return fitness, env


class Stop(Exception):
    """Raised by a capped eval function when its time is up."""


def run_neat_python(peer: Peer, config_path: Path, generations: int, episodes: int, seed: int, threshold: float = 1e30,
                    max_seconds: float = float("inf")) -> tuple[Run, Reach]:
    import neat

    fitness, env = peer.fitness_function()
    n_inputs, n_outputs = env.observation_space.shape[0], int(env.action_space.n)
    timed = TimedEval(fitness, seed, episodes)
    evaluations, start = 0, time.perf_counter()

    def eval_genomes(genomes, config) -> None:
        nonlocal evaluations
        if time.perf_counter() - start >= max_seconds:
            raise Stop
        timed(genomes, config)
        evaluations += len(genomes)

    with tempfile.TemporaryDirectory(prefix="ggp-throughput-") as tmp:
        config = neat_python_config(config_path, n_inputs, n_outputs, Path(tmp), threshold)
        population = neat.Population(config, seed=seed)
        try:
            population.run(eval_genomes, generations)
        except Stop:
            pass
        loop_seconds = time.perf_counter() - start
    env.close()
    best = population.best_genome.fitness
    run = Run("neat-python 2.0", timed.generations, timed.steps, timed.seconds, loop_seconds, best, [])
    return run, Reach(best >= threshold, timed.generations, evaluations, loop_seconds, best)


def make_peer(env_id: str, peer: str, max_steps: int) -> Peer:
    if peer == "ggp":
        return Peer(f"{env_id} (ours, via Gymnasium)", lambda: gym.make(env_id, max_episode_steps=max_steps, disable_env_checker=True),
                    False)
    game = THIRD_PARTY[env_id]
    __import__(game.module)
    return Peer(f"{game.label}", lambda: gym.make(game.env_id, max_episode_steps=max_steps, disable_env_checker=True, **game.kwargs),
                game.scale)


# ------------------------------------------------------------------ report
def median_run(runs: list) -> Run:
    """The run with the median evaluation time (the same work each time: same seeds, same results)."""
    ordered = sorted(runs, key=lambda r: r.eval_seconds)
    return ordered[(len(ordered) - 1) // 2]


def parse_args(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default=ENV_IDS[0], help=f"one of {', '.join(ENV_IDS)} (default {ENV_IDS[0]})")
    parser.add_argument("--peer", choices=("third-party", "ggp"), default=None,
                        help="what neat-python plays: the third-party game (default where there is one: Flappy Bird, Pong) "
                             "or our env itself (ggp; the only choice for Snake)")
    parser.add_argument("--generations", type=int, default=None, help="timed generations per run (default 8; Pong 2)")
    parser.add_argument("--warmup", type=int, default=0, help="untimed generations of our NEAT before timing (default 0)")
    parser.add_argument("--pop-size", type=int, default=150, help="population (default 150, neat-python's config)")
    parser.add_argument("--episodes", type=int, default=3, help="episodes per genome per generation (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    parser.add_argument("--neat-python-config", type=Path, default=NEAT_PYTHON_CONFIG, help="neat-python XOR config to adapt")
    parser.add_argument("--skip-serial", action="store_true", help="leave out our serial backend")
    parser.add_argument("--width", type=int, action="append", default=[],
                        help="also run the batched backend on at most this many vector-env slots (repeatable)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="runs of each, interleaved; the table shows the median (default 3; Pong 1)")
    parser.add_argument("--threshold-generations", type=int, default=200,
                        help="runs to the threshold stop after this many generations (default 200)")
    parser.add_argument("--threshold-seconds", type=float, default=150.0,
                        help="... or after the generation that ends past this many seconds, per side (default 150; 0: no such runs)")
    args = parser.parse_args(argv)
    if args.env not in ENV_IDS:
        parser.error(f"unknown --env {args.env!r}: expected one of {', '.join(ENV_IDS)}")
    if args.peer is None:
        args.peer = "third-party" if args.env in THIRD_PARTY else "ggp"
    if args.peer == "third-party" and args.env not in THIRD_PARTY:
        parser.error(f"--peer third-party: there is no third-party game for {args.env}; use --peer ggp")
    generations, repeats = DEFAULTS[args.env]
    args.generations = generations if args.generations is None else args.generations
    args.repeats = repeats if args.repeats is None else args.repeats
    if min(args.generations, args.pop_size, args.episodes, args.repeats, args.threshold_generations, *args.width) < 1 or args.warmup < 0:
        parser.error("--generations, --pop-size, --episodes, --repeats, --threshold-generations and --width must be at least 1, "
                     "--warmup at least 0")
    if not args.threshold_seconds >= 0:
        parser.error(f"--threshold-seconds must be at least 0 (0 leaves out the runs to the threshold), got {args.threshold_seconds}")
    if not args.neat_python_config.is_file():
        parser.error(f"neat-python config not found: {args.neat_python_config} (pass --neat-python-config)")
    needed = [("neat", "neat-python==2.0.0")]
    if args.peer == "third-party":
        needed.append((THIRD_PARTY[args.env].module, THIRD_PARTY[args.env].package))
    for module, package in needed:
        try:
            __import__(module)
        except ImportError:
            parser.error(f"{module} is not installed: pip install {package} (or pip install 'ggp[bench]')")
    if args.pop_size != 150:
        print(f"note: neat-python keeps its config's pop_size = 150; ours uses {args.pop_size}")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    command = "python benchmarks/throughput.py" + "".join(" " + shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv))
    spec = gym.spec(args.env)
    threshold, max_steps = spec.reward_threshold, spec.max_episode_steps
    peer = make_peer(args.env, args.peer, max_steps)
    task = EnvTask(args.env)
    common = dict(generations=args.generations, warmup=args.warmup, pop_size=args.pop_size, episodes=args.episodes, seed=args.seed)
    makers = [lambda: run_ours("ggp NEAT, batched", BatchedBackend(task), **common)]
    for w in args.width:
        makers.append(lambda w=w: run_ours(f"ggp NEAT, batched, {w} slots", BatchedBackend(task, width=w), **common))
    if not args.skip_serial:
        makers.append(lambda: run_ours("ggp NEAT, serial", SerialBackend(task), **common))
    makers.append(lambda: run_neat_python(peer, args.neat_python_config, args.generations, args.episodes, args.seed)[0])
    trials = [[] for _ in makers]
    for _ in range(args.repeats):  # the runs interleaved, so a slow spell of the machine hits each
        for maker, done in zip(makers, trials):
            done.append(maker())
            print(f"{done[-1].name}: {done[-1].steps:,} steps, {done[-1].eval_rate:,.0f} eval steps/s", flush=True)
    runs = [median_run(done) for done in trials]
    theirs = runs[-1]

    reach = {}
    if args.threshold_seconds > 0:
        caps = dict(max_seconds=args.threshold_seconds)
        reach[runs[0].name] = ours_to_threshold(task, threshold, args.threshold_generations, pop_size=args.pop_size,
                                                episodes=args.episodes, seed=args.seed, **caps)
        print(f"{runs[0].name} to {threshold:g}: {reach[runs[0].name].text()}", flush=True)
        reach[theirs.name] = run_neat_python(peer, args.neat_python_config, args.threshold_generations, args.episodes, args.seed,
                                             threshold, **caps)[1]
        print(f"{theirs.name} to {threshold:g}: {reach[theirs.name].text()}", flush=True)

    same = "-" if len(runs) == 2 else ("yes" if all(r.fitnesses == runs[0].fitnesses for r in runs[1:-1]) else "NO")
    repeatable = all(r.fitnesses == done[0].fitnesses for done in trials[:-1] for r in done)
    print()
    print(f"`{command}` (population {args.pop_size}, {args.episodes} episodes per genome, {args.generations} timed "
          f"generations{f' after {args.warmup} untimed ones (ours)' if args.warmup else ''}, seed {args.seed}, "
          f"median of {args.repeats} interleaved runs each, ours identical in every repeat: {'yes' if repeatable else 'NO'}; "
          f"fitnesses of all our runs (batched, serial, slots) identical in every generation: {same}; "
          f"peer: neat-python on {peer.label}{'' if args.peer == 'ggp' or args.env not in THIRD_PARTY else ', a third-party game'})")
    print()
    header = ["run", "env", "generations", "env steps", "eval s", "eval steps/s", "train steps/s", "eval x neat-python",
              "train x neat-python", "best fitness"]
    if reach:
        header.append(f"to threshold {threshold:g} (one run, caps {args.threshold_generations} gens / {args.threshold_seconds:g} s)")
    rows = []
    for r in runs:
        rows.append([
            r.name, peer.label if r is theirs else args.env, str(r.generations), f"{r.steps:,}", f"{r.eval_seconds:.2f}",
            f"{r.eval_rate:,.0f}", f"{r.loop_rate:,.0f}", f"{r.eval_rate / theirs.eval_rate:.1f}x", f"{r.loop_rate / theirs.loop_rate:.1f}x",
            f"{r.best:.2f}",
        ] + ([reach[r.name].text() if r.name in reach else "-"] if reach else []))
    print(markdown_table(header, rows))
    ratio = runs[0].eval_rate / theirs.eval_rate
    print()
    if args.env == "ggp/FlappyBird-v0" and args.peer == "third-party":
        print(f"Target (issue 7): at least {TARGET:g}x neat-python's rate: {'met' if ratio >= TARGET else 'not met'} "
              f"({ratio:.1f}x, eval steps/s). Raw vector-env speed at 1,024 sub-envs: python benchmarks/vector_envs.py --envs 1024")
    else:
        print(f"Batched NEAT / neat-python: {ratio:.1f}x (eval steps/s), {runs[0].loop_rate / theirs.loop_rate:.1f}x (train steps/s).")
    if reach:
        print(threshold_summary(reach[runs[0].name], reach[theirs.name], threshold))
    return 0


def threshold_summary(ours: Reach, theirs: Reach, threshold: float) -> str:
    """One line: how much sooner (wall time, generations) ours reached ``threshold``."""
    if ours.reached and theirs.reached:
        return (f"To the threshold {threshold:g}: neat-python took {theirs.seconds / ours.seconds:.1f}x our wall time and "
                f"{theirs.generations / ours.generations:.1f}x our generations.")
    if ours.reached:
        return (f"To the threshold {threshold:g}: ours in {ours.seconds:.1f} s ({ours.generations} generations); neat-python not "
                f"within {theirs.seconds:.0f} s ({theirs.generations} generations, best {theirs.best:.2f}): more than "
                f"{theirs.seconds / ours.seconds:.1f}x our wall time.")
    if theirs.reached:
        return f"To the threshold {threshold:g}: neat-python in {theirs.seconds:.1f} s; ours not within {ours.seconds:.0f} s."
    return f"To the threshold {threshold:g}: neither side within its caps."


if __name__ == "__main__":
    sys.exit(main())
