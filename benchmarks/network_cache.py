"""Would compiling only the genomes that changed pay? Per-generation network build costs, measured.

    python benchmarks/network_cache.py                          # NEAT and CNE on Flappy Bird, 60 generations
    python benchmarks/network_cache.py --algorithm neat --generations 120

Trains the default strategy (population 150, 3 episodes, seed 0) on ``ggp/FlappyBird-v0`` with the
batched backend and, in every generation, times

* **build**: ``strategy.network(c)`` for every candidate (what the trainer does today);
* **keys**: an exact content key for every candidate (NEAT: the node and connection genes as
  ordered tuples, so a genome mutated in place gets a new key; CNE: the chromosome's bytes);
* **cached build**: a cache of the previous generation's networks by that key (hits reused, misses
  compiled, entries not in this generation dropped), keys included; every reused network is
  checked equal, array by array, to a freshly compiled one;
* **evaluate**: the batched backend's ``evaluate`` of the generation, for scale.

Times are CPU time of this process (``time.process_time``), steadier than wall time when other
programs share the cores.

It prints the medians per generation (ms), the share of candidates found in the previous
generation (NEAT's elites: one champion per species of more than ``elite_species_size``
members; CNE's ``elitism``), and what the cache would save per generation and over the run.
The cache is a prototype in this script, not in ggp_agents (see RESULTS.md for why).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import numpy as np  # noqa: E402
from _tables import markdown_table  # noqa: E402  (benchmarks/ is on sys.path when run as a script)

from ggp_agents.cne import CNE, CNEConfig  # noqa: E402
from ggp_agents.evaluation import EnvTask  # noqa: E402
from ggp_agents.evaluation.batched import BatchedBackend  # noqa: E402
from ggp_agents.neat import NEAT, NEATConfig  # noqa: E402
from ggp_agents.training import generation_seeds  # noqa: E402

ENV_ID = "ggp/FlappyBird-v0"


def content_key(candidate):
    """An exact key: equal keys mean equal genes in the same order (compiling reads that order)."""
    if isinstance(candidate, np.ndarray):
        return candidate.tobytes()
    return tuple(candidate.nodes.items()), tuple(candidate.conns.items())


def same_network(a, b) -> bool:
    arrays = lambda n: (*n.weights, *n.biases, *n.recurrent)  # noqa: E731
    return (a.node_keys == b.node_keys and a.hidden_activation == b.hidden_activation and len(arrays(a)) == len(arrays(b))
            and all(x.shape == y.shape and x.tobytes() == y.tobytes() for x, y in zip(arrays(a), arrays(b))))


def timed(fn, *args):
    """``fn(*args)`` and the CPU seconds it took (process time: steadier than wall time on a shared machine)."""
    t = time.process_time()
    out = fn(*args)
    return out, time.process_time() - t


def build_all(strategy, candidates) -> list:
    return [strategy.network(c) for c in candidates]


def cached_build(strategy, candidates, cache: dict):
    """This generation's networks through ``cache`` (the last one's, by content key): the new cache,
    the networks and the number of hits."""
    fresh, networks, hits = {}, [], 0
    for c in candidates:
        k = content_key(c)
        net = cache.get(k)
        if net is None:
            net = strategy.network(c)
        else:
            hits += 1
        fresh[k] = net
        networks.append(net)
    return fresh, networks, hits


def measure(algorithm: str, generations: int, seed: int) -> dict:
    backend = BatchedBackend(EnvTask(ENV_ID))
    n_in, n_out = backend.adapter.n_inputs, backend.adapter.n_outputs
    strategy = NEAT(NEATConfig(), n_in, n_out, seed=seed) if algorithm == "neat" else CNE(CNEConfig(), n_in, n_out, seed=seed)
    cache: dict = {}
    rows = {"build": [], "keys": [], "cached": [], "evaluate": [], "hits": []}
    pop = 0
    for _ in range(generations):
        candidates = strategy.ask()
        pop = len(candidates)
        # The two builds alternate in order: the second of two runs warmer.
        if strategy.generation % 2:
            (fresh, reused, hits), t_cached = timed(cached_build, strategy, candidates, cache)
            networks, t_build = timed(build_all, strategy, candidates)
        else:
            networks, t_build = timed(build_all, strategy, candidates)
            (fresh, reused, hits), t_cached = timed(cached_build, strategy, candidates, cache)
        _, t_keys = timed(list, map(content_key, candidates))
        if not all(same_network(a, b) for a, b in zip(networks, reused)):
            raise SystemExit("a cached network differs from a fresh compile")
        cache = fresh  # bounded: only this generation's networks
        result, t_eval = timed(backend.evaluate, networks, generation_seeds(seed, strategy.generation, 3))
        strategy.tell(result.fitnesses)
        for name, value in (("build", t_build), ("keys", t_keys), ("cached", t_cached), ("evaluate", t_eval), ("hits", hits)):
            rows[name].append(value)
    backend.close()
    med = {k: statistics.median(v[1:]) for k, v in rows.items()}  # generation 0 has nothing to reuse
    total = {k: sum(v) for k, v in rows.items()}
    return {"algorithm": algorithm, "pop": pop, "med": med, "total": total, "best": strategy.best_fitness}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algorithm", choices=("neat", "cne", "both"), default="both", help="strategy (default both)")
    parser.add_argument("--generations", type=int, default=60, help="generations (default 60)")
    parser.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    args = parser.parse_args(argv)
    if args.generations < 2:
        parser.error(f"--generations must be at least 2 (generation 0 has nothing to reuse), got {args.generations}")
    algorithms = ("neat", "cne") if args.algorithm == "both" else (args.algorithm,)
    header = ["algorithm", "population", "reused from last gen", "build ms", "keys ms", "cached build ms (keys incl.)",
              "saved ms/gen", "evaluate ms/gen", "saved over the run"]
    rows = []
    for algorithm in algorithms:
        r = measure(algorithm, args.generations, args.seed)
        med, total = r["med"], r["total"]
        saved = med["build"] - med["cached"]
        run = total["build"] - total["cached"]
        whole = total["build"] + total["evaluate"]
        rows.append([algorithm, str(r["pop"]), f"{med['hits']:.0f} ({med['hits'] / r['pop']:.0%})", f"{1e3 * med['build']:.2f}",
                     f"{1e3 * med['keys']:.2f}", f"{1e3 * med['cached']:.2f}", f"{1e3 * saved:+.2f}", f"{1e3 * med['evaluate']:.1f}",
                     f"{run:+.3f} s of {whole:.2f} s ({run / whole:+.1%})"])
        print(f"{algorithm}: best fitness {r['best']:.2f} after {args.generations} generations", file=sys.stderr, flush=True)
    print(f"`python benchmarks/network_cache.py --algorithm {args.algorithm} --generations {args.generations} --seed {args.seed}` "
          f"({ENV_ID}, batched backend, CPU ms, medians per generation over generations 1-{args.generations - 1}; every reused network "
          "checked equal to a fresh compile; 'saved over the run' is of build + evaluate)")
    print()
    print(markdown_table(header, rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
