"""Scaling over workers: env+network steps per second and parallel efficiency of the process (or Ray) backend.

    python benchmarks/scaling.py                                  # 1 and 2 workers, three envs
    python benchmarks/scaling.py --workers 1 2 4 8 16             # a 16-core machine
    python benchmarks/scaling.py --backend ray --address auto --workers 1 8 32 64   # a Ray cluster
    python benchmarks/scaling.py --env CartPole-v1 --generations 10 --repeats 5

What is timed: **whole runs, recorded and replayed.** For each env, our default NEAT (population
150, 3 episodes, seed 0) trains on a single-process backend until a generation's best training
fitness reaches the env's reward threshold or ``--generations`` have run (default: 50 on
CartPole-v1 and 150 on Flappy Bird, whole runs to the threshold; 5 on the platformer, whose
episodes run thousands of steps at ~20,000 steps/s, so a whole run is hours); every
generation's networks and seeds are kept. Each worker count then evaluates exactly those
generations, one ``evaluate`` call per generation on a backend made for the replay (as a
training run does: its workers start once; their start is not timed), and the script checks
every fitness and step count against the recording: identical at every worker count, or it says
NO and exits 1. With the process backend every configuration's backend is up at once (idle
workers take no CPU) and each generation is evaluated by each configuration in turn, the order
rotating: this machine has slow spells of several seconds (the same replay takes 1.0x to 1.7x
its best time), which a replay-by-replay order would give to one configuration and not another.
With Ray, one backend at a time (each actor holds a CPU), interleaved replay by replay.

Per env and worker count: env steps per second (env steps over the seconds spent in
``evaluate``, network passes included, the networks' build from genomes not: it is the same in
every configuration), the median of ``--repeats`` (default 3) replays (interleaved as above); the speed-up
over one worker and the parallel efficiency (speed-up / workers). On a machine shared with other
jobs, the wall-clock ratio is capped by the cycles the others leave (two pure-Python processes
run at about 1.0x one when the load average is twice the cores), so for the process backend on
Linux the script also reads each worker's CPU time (``/proc/PID/schedstat``) per generation:
``CPU-bound x 1`` is the 1-worker run's CPU time over the sum across generations of the busiest
worker's CPU time, the speed-up a machine with a free core per worker would give (the
main process's share and the pipe latency left out). The first row of each env is
the single-process ``batched`` backend the run was recorded on (what ``auto`` picks with one spare
CPU), for what a pool of one costs.

The envs: ``CartPole-v1`` (Gymnasium, no exact vector form: workers step it one episode at a
time), ``ggp/Platformer-v0`` (ours, no vector form) and ``ggp/FlappyBird-v0`` (an exact vector
form: each worker evaluates its chunk batched). On a loaded machine (other jobs on the cores)
the ratios in one run are what to read; ``uptime`` is printed with the table.
"""

from __future__ import annotations

import argparse
import os
import shlex
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from _tables import markdown_table  # noqa: E402  (benchmarks/ is on sys.path when run as a script)

from ggp_agents.evaluation import EnvTask  # noqa: E402
from ggp_agents.evaluation.backends import make_backend  # noqa: E402
from ggp_agents.evaluation.batched import BatchedBackend  # noqa: E402
from ggp_agents.neat import NEAT, NEATConfig  # noqa: E402
from ggp_agents.training import generation_seeds  # noqa: E402

ENVS = ("CartPole-v1", "ggp/Platformer-v0", "ggp/FlappyBird-v0")
#: Generations recorded at most (``--generations`` overrides): whole runs to the threshold where
#: they take seconds, the first generations of the platformer.
GENERATIONS = {"CartPole-v1": 50, "ggp/Platformer-v0": 5, "ggp/FlappyBird-v0": 150}
#: issue 14's targets: two workers' speed-up over one, over whole runs.
TARGETS = {"CartPole-v1": 1.7, "ggp/Platformer-v0": 1.7, "ggp/FlappyBird-v0": 1.5}


HEADER = ["env", "backend", "generations", "env steps", "steps/s", "x 1 worker", "efficiency", "CPU-bound x 1", "identical"]


@dataclass
class Recording:
    """A run's generations: (networks, seeds) each, and what the recording backend gave."""

    env_id: str
    task: EnvTask
    in_process: str
    generations: list  # [(networks, seeds)]
    fitnesses: list  # [list of floats] per generation
    steps: int


def record(env_id: str, generations: int, pop_size: int, episodes: int, seed: int) -> Recording:
    """Train our NEAT on ``env_id`` until the threshold (best training fitness) or ``generations``."""
    task = EnvTask(env_id)
    backend = BatchedBackend(task)  # what `auto` picks on one spare CPU
    strategy = NEAT(NEATConfig(pop_size=pop_size), backend.adapter.n_inputs, backend.adapter.n_outputs, seed=seed)
    threshold = task.env.reward_threshold
    gens, fitnesses, steps = [], [], 0
    for _ in range(generations):
        seeds = generation_seeds(seed, strategy.generation, episodes)
        networks = [strategy.network(c) for c in strategy.ask()]
        result = backend.evaluate(networks, seeds)
        gens.append((networks, seeds))
        fitnesses.append(result.fitnesses.tolist())
        steps += result.steps
        strategy.tell(result.fitnesses)
        if threshold is not None and max(result.fitnesses) >= threshold:
            break
    backend.close()
    return Recording(env_id, task, backend.name, gens, fitnesses, steps)


def _cpu_seconds(pid: int) -> float | None:
    """CPU time of process ``pid`` so far (Linux), or None."""
    try:
        with open(f"/proc/{pid}/schedstat", encoding="ascii") as f:
            return int(f.read().split()[0]) / 1e9
    except (OSError, ValueError, IndexError):
        return None


class Tally:
    """One configuration's figures over a replay: seconds spent in ``evaluate``, the workers' CPU seconds and the
    sum over generations of the busiest worker's (None where unknown), and whether every fitness and step count matched."""

    def __init__(self):
        self.seconds, self.cpu, self.critical, self.same, self.steps = 0.0, 0.0, 0.0, True, 0

    def evaluate(self, backend, networks, seeds, expected) -> None:
        """Time one generation on ``backend`` and add it."""
        pids = [p.pid for p in getattr(backend, "processes", [])]
        before = [_cpu_seconds(p) for p in pids]
        t = time.perf_counter()
        result = backend.evaluate(networks, seeds)
        self.seconds += time.perf_counter() - t
        after = [_cpu_seconds(p) for p in pids]
        if self.cpu is not None and pids and None not in before + after and pids == [p.pid for p in backend.processes]:
            used = [a - b for a, b in zip(after, before)]
            self.cpu += sum(used)
            self.critical += max(used)
        else:  # not a process pool, no /proc, or a worker was replaced
            self.cpu = self.critical = None
        self.same &= result.fitnesses.tolist() == expected
        self.steps += result.steps


def replay(backend, rec: Recording) -> Tally:
    """The recording's generations on ``backend``, one after another."""
    tally = Tally()
    for (networks, seeds), expected in zip(rec.generations, rec.fitnesses):
        tally.evaluate(backend, networks, seeds, expected)
    return tally


def replay_interleaved(backends: list, rec: Recording) -> list[Tally]:
    """The recording's generations on every backend in turn, generation by generation (the order rotating), so a
    slow spell of the machine, which lasts seconds here, hits every configuration alike."""
    tallies = [Tally() for _ in backends]
    for g, ((networks, seeds), expected) in enumerate(zip(rec.generations, rec.fitnesses)):
        for i in range(len(backends)):
            k = (g + i) % len(backends)
            tallies[k].evaluate(backends[k], networks, seeds, expected)
    return tallies


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", action="append", choices=ENVS, help="env to measure (repeatable; default all three)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="worker counts (default 1 2)")
    parser.add_argument("--backend", choices=("process", "ray"), default="process", help="the parallel backend (default process)")
    parser.add_argument("--address", default=None, help="Ray cluster address for --backend ray ('auto', 'HOST:PORT')")
    parser.add_argument("--generations", type=int, default=None,
                        help="at most this many generations per run (default: CartPole-v1 50, the platformer 5, Flappy Bird 150)")
    parser.add_argument("--pop-size", type=int, default=150, help="population (default 150)")
    parser.add_argument("--episodes", type=int, default=3, help="episodes per candidate per generation (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    parser.add_argument("--repeats", type=int, default=3, help="replays per configuration; the median is shown (default 3)")
    args = parser.parse_args(argv)
    if min(args.generations or 1, args.pop_size, args.episodes, args.repeats, *args.workers) < 1:
        parser.error("--generations, --pop-size, --episodes, --repeats and --workers must be at least 1")
    if args.address is not None and args.backend != "ray":
        parser.error("--address is for --backend ray")
    command = "python benchmarks/scaling.py" + "".join(" " + shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv))
    workers = sorted(set(args.workers))
    if args.backend == "ray":  # one Ray instance for every backend of the run
        ray = _start_ray(args.address, max(workers))
    rows, all_same, met = [], True, {}
    for env_id in args.env or ENVS:
        rec = record(env_id, args.generations or GENERATIONS[env_id], args.pop_size, args.episodes, args.seed)
        print(f"{env_id}: recorded {len(rec.generations)} generations, {rec.steps:,} steps on {rec.in_process}", flush=True)
        configs = [(rec.in_process, None)] + [(args.backend, w) for w in workers]
        times, cpus = [[] for _ in configs], [[] for _ in configs]
        tallies = []  # (configuration, Tally) of every replay
        if args.backend == "process":  # every configuration up at once (idle workers take no CPU), interleaved by generation
            backends = [make_backend(name, rec.task, workers=w) for name, w in configs]
            for backend in backends:
                backend.evaluate(rec.generations[0][0][:2], rec.generations[0][1])  # workers up, envs made
            for _ in range(args.repeats):
                tallies += enumerate(replay_interleaved(backends, rec))
            for backend in backends:
                backend.close()
        else:  # Ray: one backend at a time (each actor holds a CPU), interleaved by replay, so a slow spell hits each
            for _ in range(args.repeats):
                for k, (name, w) in enumerate(configs):
                    backend = make_backend(name, rec.task, workers=w)
                    backend.evaluate(rec.generations[0][0][:2], rec.generations[0][1])  # workers up, envs made; not timed
                    tallies.append((k, replay(backend, rec)))
                    backend.close()
        for k, tally in tallies:
            times[k].append(tally.seconds)
            cpus[k].append((tally.cpu, tally.critical))
        same = all(tally.same and tally.steps == rec.steps for _, tally in tallies)
        all_same &= same
        rates = [rec.steps / statistics.median(t) for t in times]
        # per configuration: the median over repeats of the workers' CPU seconds and of the critical path
        cpu = [None if None in [c for pair in u for c in pair] else
               (statistics.median(c for c, _ in u), statistics.median(k for _, k in u)) for u in cpus]
        at_one = configs.index((args.backend, 1)) if 1 in workers else None
        one = None if at_one is None else rates[at_one]
        for i, ((name, w), rate) in enumerate(zip(configs, rates)):
            speedup = None if one is None or w is None else rate / one
            bound = None if w is None or at_one is None or cpu[i] is None or cpu[at_one] is None else cpu[at_one][0] / cpu[i][1]
            rows.append([env_id, name if w is None else f"{name}, {w} worker{'s' if w > 1 else ''}", str(len(rec.generations)),
                         f"{rec.steps:,}", f"{rate:,.0f}", "-" if speedup is None else f"{speedup:.2f}x",
                         "-" if speedup is None else f"{speedup / w:.0%}", "-" if bound is None else f"{bound:.2f}x",
                         "yes" if same else "NO"])
            if w == 2 and speedup is not None:
                met[env_id] = (speedup, bound)
        print(markdown_table(HEADER, rows[-len(configs):]), flush=True)
    load = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip() if os.name == "posix" else "?"
    print()
    print(f"`{command}` ({time.strftime('%Y-%m-%d %H:%M')}, {os.cpu_count()} CPUs, uptime: {load}; population "
          f"{args.pop_size}, {args.episodes} episodes, seed {args.seed}, median of {args.repeats} replays, interleaved "
          f"{'generation by generation' if args.backend == 'process' else 'replay by replay'}; "
          f"fitnesses and steps identical to the recording at every worker count: {'yes' if all_same else 'NO'})")
    print()
    print(markdown_table(HEADER, rows))
    for env_id, (speedup, bound) in met.items():
        target = TARGETS[env_id]
        print(f"{env_id}: 2 workers {speedup:.2f}x one on the clock (target {target}x: {'met' if speedup >= target else 'not met'})"
              + ("" if bound is None else f", {bound:.2f}x CPU-bound ({'met' if bound >= target else 'not met'})"))
    if args.backend == "ray":
        ray.shutdown()
    return 0 if all_same else 1


def _start_ray(address: str | None, cpus: int):
    """Ray, connected to ``address`` or started here with ``cpus`` CPUs (the largest worker count)."""
    import logging

    try:
        import ray
    except ImportError:
        sys.exit('--backend ray needs Ray: pip install "ggp[ray]"')
    quiet = dict(log_to_driver=False, logging_level=logging.WARNING)
    if address is None:
        ray.init(num_cpus=cpus, include_dashboard=False, **quiet)
    else:
        ray.init(address=address, **quiet)
    return ray


if __name__ == "__main__":
    sys.exit(main())
