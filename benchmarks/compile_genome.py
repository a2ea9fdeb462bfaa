"""``compile_genome`` before and after issue 14's rewrite: the same networks bit for bit, and how fast.

    python benchmarks/compile_genome.py                  # 12 generations of each run below
    python benchmarks/compile_genome.py --generations 20

Collects every genome that ``ask`` hands out in short real NEAT runs (population 150, seed 0, the
batched backend, 3 episodes per genome):

* ``ggp/FlappyBird-v0`` and ``CartPole-v1``, feed-forward, default config;
* ``ggp/FlappyBird-v0``, ``network="recurrent"`` with ``add_connection_rate=0.7, add_node_rate=0.3``
  (as in tests/agents/test_recurrent.py), so self-loops, cycles and connections out of outputs.

Then compiles each genome with the frozen copy of the old implementation below (the code of commit
1e5f9d2, kept here only for this comparison) and with today's ``compile_genome``, checks that every
array is identical (same dtype, same shape, ``np.array_equal`` and the same bytes, so ``-0.0`` counts),
the node keys and activations equal, and prints the median microseconds per genome, old and new,
per run (CPU time of this process, each genome compiled ``--repeat`` times alternately by both).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from itertools import chain

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import numpy as np  # noqa: E402
from _tables import markdown_table  # noqa: E402  (benchmarks/ is on sys.path when run as a script)

from ggp_agents.evaluation import EnvTask  # noqa: E402
from ggp_agents.evaluation.batched import BatchedBackend  # noqa: E402
from ggp_agents.neat import NEAT, NEATConfig  # noqa: E402
from ggp_agents.neat.genome import compile_genome  # noqa: E402
from ggp_agents.network import Network  # noqa: E402
from ggp_agents.training import generation_seeds  # noqa: E402

RUNS = (
    ("ggp/FlappyBird-v0", "feed-forward", {}),
    ("CartPole-v1", "feed-forward", {}),
    ("ggp/FlappyBird-v0", "recurrent", {"network": "recurrent", "add_connection_rate": 0.7, "add_node_rate": 0.3}),
)


# ------------------------------------------------------------------- the old implementation, frozen
def _old_reaches(succ, start, target):
    seen = {start}
    stack = [start]
    while stack:
        for m in succ.get(stack.pop(), ()):
            if m == target:
                return True
            if m not in seen:
                seen.add(m)
                stack.append(m)
    return False


def _old_split_recurrent(genome, n_inputs, n_outputs):
    first_hidden = n_inputs + n_outputs
    forward, recurrent = [], []
    succ = {}
    for k in sorted(genome.conns):
        i, o, w, e = genome.conns[k]
        if not e:
            continue
        if i == o or n_inputs <= i < first_hidden or _old_reaches(succ, o, i):
            recurrent.append((i, o, w))
        else:
            forward.append((i, o, w))
            succ.setdefault(i, []).append(o)
    return forward, recurrent


def _old_has_cycle(edges):
    succ, indeg = {}, {}
    for i, o in edges:
        succ.setdefault(i, []).append(o)
        indeg[o] = indeg.get(o, 0) + 1
        indeg.setdefault(i, 0)
    ready = [n for n, d in indeg.items() if d == 0]
    seen = 0
    while ready:
        seen += 1
        for m in succ.get(ready.pop(), ()):
            indeg[m] -= 1
            if indeg[m] == 0:
                ready.append(m)
    return seen != len(indeg)


def old_compile_genome(genome, n_inputs, n_outputs, hidden_activation, output_activation):
    first_hidden = n_inputs + n_outputs
    preds, rpreds = {}, {}
    forward = [(i, o, w) for i, o, w, e in genome.conns.values() if e]
    if any(i == o or n_inputs <= i < first_hidden for i, o, _ in forward) or _old_has_cycle(
        [(i, o) for i, o, _ in forward if not n_inputs <= o < first_hidden]
    ):
        forward, backward = _old_split_recurrent(genome, n_inputs, n_outputs)
    else:
        backward = []
    for i, o, w in forward:
        preds.setdefault(o, []).append((i, w))
    for i, o, w in backward:
        rpreds.setdefault(o, []).append((i, w))
    outputs = list(range(n_inputs, first_hidden))
    needed = set()
    stack = list(outputs)
    while stack:
        n = stack.pop()
        for i, _ in chain(preds.get(n, ()), rpreds.get(n, ())):
            if i >= first_hidden and i not in needed:
                needed.add(i)
                stack.append(i)
    depth = {}
    if needed:
        succ, indeg = {}, {}
        for n in needed:
            ps = [i for i, _ in preds.get(n, ()) if i >= first_hidden]
            indeg[n] = len(ps)
            for i in ps:
                succ.setdefault(i, []).append(n)
        ready = [n for n in needed if indeg[n] == 0]
        for n in ready:
            depth[n] = 1
        while ready:
            n = ready.pop()
            for m in succ.get(n, ()):
                d = depth[n] + 1
                if d > depth.get(m, 0):
                    depth[m] = d
                indeg[m] -= 1
                if indeg[m] == 0:
                    ready.append(m)
        if len(depth) != len(needed):
            raise ValueError("genome has a cycle among its enabled connections; NEAT genomes must be feed-forward")
    n_layers = max(depth.values(), default=0)
    layers = [[] for _ in range(n_layers)]
    for n in sorted(depth):
        layers[depth[n] - 1].append(n)
    layers.append(outputs)
    col = {i: i for i in range(n_inputs)}
    weights, biases, keys = [], [], []
    width = n_inputs
    nodes = genome.nodes
    for layer in layers:
        m = len(layer)
        w = [0.0] * (width * m)
        for j, n in enumerate(layer):
            for i, wt in preds.get(n, ()):
                w[col[i] * m + j] += wt
        for j, n in enumerate(layer):
            col[n] = width + j
        width += m
        weights.append(np.array(w, dtype=np.float64).reshape(-1, m))
        biases.append(np.array([nodes[n] for n in layer], dtype=np.float64))
        keys.extend(layer)
    recurrent = []
    if backward:
        n_nodes = width - n_inputs
        for layer in layers:
            r = np.zeros((n_nodes, len(layer)))
            for j, n in enumerate(layer):
                for i, wt in rpreds.get(n, ()):
                    r[col[i] - n_inputs, j] += wt
            recurrent.append(r)
    return Network(n_inputs, n_outputs, tuple(weights), tuple(biases), hidden_activation, output_activation, tuple(keys), tuple(recurrent))


# ------------------------------------------------------------------------------------ comparing
def identical(a: Network, b: Network) -> str | None:
    """None when the two networks are the same bit for bit, else what differs."""
    if (a.n_inputs, a.n_outputs, a.hidden_activation, a.output_activation) != (b.n_inputs, b.n_outputs, b.hidden_activation, b.output_activation):
        return "sizes or activations"
    if a.node_keys != b.node_keys:
        return f"node_keys {a.node_keys} != {b.node_keys}"
    for part in ("weights", "biases", "recurrent"):
        xs, ys = getattr(a, part), getattr(b, part)
        if type(xs) is not type(ys) or len(xs) != len(ys):
            return f"{part}: {len(xs)} arrays != {len(ys)}"
        for k, (x, y) in enumerate(zip(xs, ys)):
            if x.dtype != y.dtype or x.shape != y.shape or not np.array_equal(x, y) or x.tobytes() != y.tobytes():
                return f"{part}[{k}] differs ({x.dtype} {x.shape} vs {y.dtype} {y.shape})"
    return None


def collect(env_id: str, overrides: dict, generations: int, seed: int):
    """Every genome ``ask`` returns in ``generations`` generations of a real run, and the run's sizes."""
    backend = BatchedBackend(EnvTask(env_id))
    n_in, n_out = backend.adapter.n_inputs, backend.adapter.n_outputs
    neat = NEAT(NEATConfig(**overrides), n_in, n_out, seed=seed)
    genomes = []
    try:
        for _ in range(generations):
            candidates = neat.ask()
            genomes.extend(c.copy() for c in candidates)  # copies: tell mutates genomes in place
            result = backend.evaluate([neat.network(c) for c in candidates], generation_seeds(seed, neat.generation, 3))
            neat.tell(result.fitnesses)
    finally:
        backend.close()
    cfg = neat.config
    return genomes, (n_in, n_out, cfg.hidden_activation, cfg.output_activation)


def compare(genomes, args, repeat: int):
    """Checks every genome's two compiles identical; median CPU microseconds per genome (old, new)."""
    old_t, new_t = [], []
    for g in genomes:
        problem = identical(old_compile_genome(g, *args), compile_genome(g, *args))
        if problem:
            raise SystemExit(f"compile_genome differs from the old implementation on {g!r}: {problem}\n{g.to_data()}")
        to, tn = [], []
        for _ in range(repeat):
            t = time.process_time_ns()
            old_compile_genome(g, *args)
            t1 = time.process_time_ns()
            compile_genome(g, *args)
            t2 = time.process_time_ns()
            to.append(t1 - t)
            tn.append(t2 - t1)
        old_t.append(min(to) / 1e3)
        new_t.append(min(tn) / 1e3)
    return statistics.median(old_t), statistics.median(new_t)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--generations", type=int, default=12, help="generations per run (default 12)")
    parser.add_argument("--repeat", type=int, default=5, help="timed compiles of each genome per implementation, the fastest kept (default 5)")
    parser.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    args = parser.parse_args(argv)
    if args.generations < 1 or args.repeat < 1:
        parser.error(f"--generations and --repeat must be at least 1, got {args.generations} and {args.repeat}")
    rows, total = [], 0
    for env_id, kind, overrides in RUNS:
        genomes, compile_args = collect(env_id, overrides, args.generations, args.seed)
        n_rec = sum(compile_genome(g, *compile_args).is_recurrent for g in genomes)
        old, new = compare(genomes, compile_args, args.repeat)
        total += len(genomes)
        conns = statistics.median(g.n_enabled for g in genomes)
        nodes = statistics.median(len(g.nodes) for g in genomes)
        rows.append([env_id, kind, f"{len(genomes):,}", str(n_rec), f"{conns:g} / {nodes:g}", f"{old:.1f}", f"{new:.1f}", f"{old / new:.2f}x"])
        print(f"{env_id} {kind}: {len(genomes)} genomes identical", file=sys.stderr, flush=True)
    print(f"`python benchmarks/compile_genome.py --generations {args.generations} --repeat {args.repeat} --seed {args.seed}` "
          f"({total:,} genomes, every network identical bit for bit; CPU us per genome, medians over genomes of the fastest of {args.repeat})")
    print()
    print(markdown_table(["run", "network", "genomes", "recurrent nets", "median enabled conns / nodes", "old us", "new us", "speed-up"], rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
