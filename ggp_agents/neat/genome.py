"""NEAT genomes: node and connection genes, mutation, crossover, distance, compiling to a Network.

A :class:`Genome` holds

* ``nodes``: node id -> bias, for every output and hidden node (inputs have no gene);
* ``conns``: innovation number -> ``(in_node, out_node, weight, enabled)``.

Node ids: inputs are ``0 .. n_inputs-1``, outputs ``n_inputs .. n_inputs+n_outputs-1``, hidden
nodes count on from there in order of first appearance (ids are historical markings too).
With ``network="feedforward"`` (the default) genomes are feed-forward: no connection closes a
cycle, counting disabled connections (so re-enabling one is always safe), nothing connects into
an input, and outputs are sinks (nothing reads from an output). With ``network="recurrent"`` a
new connection may also be a self-loop, close a cycle or leave an output (never enter an input).

**Which connections are recurrent** is decided when a genome is compiled (:func:`split_recurrent`):
the enabled connections are taken in innovation order (the order they first appeared in the
run), and one is *recurrent* if it is a self-loop, leaves an output, or would close a cycle of
the feed-forward ones taken before it; every other one is feed-forward. A recurrent connection
reads its source's value of the previous step (0.0 at an episode's start), a feed-forward one
this step's (:mod:`ggp_agents.network`). A genome without recurrent connections compiles to a
feed-forward network, whatever the setting.

Biases are per node rather than weights from a bias input, as in ggp_agents.network; they mutate like
weights (``bias_mutate_rate``) and, by default, count in the distance's W term (see
:func:`distance`).
"""

from __future__ import annotations

from itertools import chain
from operator import itemgetter

import numpy as np

from ggp_agents.network import Network

__all__ = ["Genome", "initial_genome", "mutate", "crossover", "distance", "compile_genome", "creates_cycle", "split_recurrent"]


class Genome:
    """Node genes and connection genes (see the module docstring)."""

    __slots__ = ("nodes", "conns")

    def __init__(self, nodes: dict[int, float], conns: dict[int, tuple[int, int, float, bool]]):
        self.nodes = nodes
        self.conns = conns

    def copy(self) -> "Genome":
        # Connection genes are immutable tuples, so copying the dicts copies the genome.
        return Genome(dict(self.nodes), dict(self.conns))

    def __eq__(self, other) -> bool:
        return isinstance(other, Genome) and self.nodes == other.nodes and self.conns == other.conns

    __hash__ = None

    def __repr__(self) -> str:
        return f"Genome({len(self.nodes)} nodes, {len(self.conns)} connections, {self.n_enabled} enabled)"

    @property
    def n_enabled(self) -> int:
        """Enabled connection genes."""
        return sum(1 for c in self.conns.values() if c[3])

    def n_hidden(self, n_inputs: int, n_outputs: int) -> int:
        return sum(1 for n in self.nodes if n >= n_inputs + n_outputs)

    # --------------------------------------------------------------- plain data
    def to_data(self) -> dict:
        """``{"nodes": [[id, bias], ...], "connections": [[innovation, in, out, weight, enabled], ...]}``."""
        return {
            "nodes": [[n, b] for n, b in self.nodes.items()],
            "connections": [[k, i, o, w, e] for k, (i, o, w, e) in self.conns.items()],
        }

    @classmethod
    def from_data(cls, data: dict) -> "Genome":
        try:
            nodes = {int(n): float(b) for n, b in data["nodes"]}
            conns = {int(k): (int(i), int(o), float(w), bool(e)) for k, i, o, w, e in data["connections"]}
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"not a valid NEAT genome: {e}") from e
        for k, (_, o, _, _) in conns.items():
            if o not in nodes:
                raise ValueError(f"not a valid NEAT genome: connection {k} leads to node {o}, which has no gene")
        return cls(nodes, conns)


# ------------------------------------------------------------------------------ creation
def initial_genome(n_inputs: int, n_outputs: int, cfg, rng: np.random.Generator) -> Genome:
    """The minimal start: every input connected to every output, no hidden node, random weights.

    The connection from input ``i`` to output ``j`` has innovation ``i * n_outputs + j`` in every
    genome of the population (they are the same genes).
    """
    biases = _clip(rng.normal(0.0, cfg.bias_init_stdev, n_outputs), cfg.weight_limit)
    weights = _clip(rng.normal(0.0, cfg.weight_init_stdev, n_inputs * n_outputs), cfg.weight_limit)
    nodes = {n_inputs + j: biases[j] for j in range(n_outputs)}
    conns = {}
    for i in range(n_inputs):
        for j in range(n_outputs):
            k = i * n_outputs + j
            conns[k] = (i, n_inputs + j, weights[k], True)
    return Genome(nodes, conns)


def _clip(values: np.ndarray, limit: float) -> list[float]:
    return np.minimum(np.maximum(values, -limit), limit).tolist()


# ------------------------------------------------------------------------------ mutation
def _mutated_values(values: np.ndarray, cfg, rng: np.random.Generator) -> np.ndarray:
    """Each value perturbed (probability ``weight_perturb_rate``) or replaced by a new random one."""
    n = len(values)
    if cfg.perturbation == "gaussian":
        delta = rng.standard_normal(n) * cfg.perturb_power
    else:
        delta = (rng.random(n) * 2.0 - 1.0) * cfg.perturb_power
    fresh = rng.standard_normal(n) * cfg.weight_init_stdev
    perturb = rng.random(n) < cfg.weight_perturb_rate
    return np.minimum(np.maximum(np.where(perturb, values + delta, fresh), -cfg.weight_limit), cfg.weight_limit)


def mutate_values(weights_of: list[Genome], biases_of: list[Genome], cfg, rng: np.random.Generator) -> None:
    """Mutate every connection weight of ``weights_of`` and every bias of ``biases_of`` (in one draw)."""
    lengths = [len(g.conns) for g in weights_of] + [len(g.nodes) for g in biases_of]
    total = sum(lengths)
    if not total:
        return
    values = np.fromiter(
        chain(chain.from_iterable(map(itemgetter(2), g.conns.values()) for g in weights_of),
              chain.from_iterable(g.nodes.values() for g in biases_of)),
        dtype=np.float64,
        count=total,
    )
    new = iter(_mutated_values(values, cfg, rng).tolist())
    for g in weights_of:
        g.conns = {k: (i, o, next(new), e) for k, (i, o, _, e) in g.conns.items()}
    for g in biases_of:
        g.nodes = {n: next(new) for n in g.nodes}


def add_node(genome: Genome, rng: np.random.Generator, tracker) -> bool:
    """Split a random enabled connection ``in -> out`` into ``in -> new`` (weight 1) and
    ``new -> out`` (the old weight); the old connection is disabled and the new node's bias is 0."""
    enabled = [k for k, c in genome.conns.items() if c[3]]
    if not enabled:
        return False
    k = enabled[int(rng.integers(len(enabled)))]
    i, o, w, _ = genome.conns[k]
    node, k_in, k_out = tracker.split(k, i, o)
    if node in genome.nodes:  # this genome already made the same split this generation
        return False
    genome.conns[k] = (i, o, w, False)
    genome.conns[k_in] = (i, node, 1.0, True)
    genome.conns[k_out] = (node, o, w, True)
    genome.nodes[node] = 0.0
    return True


def _successors(conns) -> dict[int, list[int]]:
    succ: dict[int, list[int]] = {}
    for c in conns.values():
        succ.setdefault(c[0], []).append(c[1])
    return succ


def _reaches(succ: dict[int, list[int]], start: int, target: int) -> bool:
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


def creates_cycle(conns: dict, in_node: int, out_node: int) -> bool:
    """True when a connection ``in_node -> out_node`` would close a cycle (all genes counted)."""
    return in_node == out_node or _reaches(_successors(conns), out_node, in_node)


def add_connection(genome: Genome, cfg, rng: np.random.Generator, tracker, n_inputs: int, n_outputs: int) -> bool:
    """Connect a random pair of unconnected nodes, never into an input; feed-forward genomes also
    never out of an output, never closing a cycle (recurrent ones may). The new weight is random
    like an initial weight."""
    first_hidden = n_inputs + n_outputs
    recurrent = cfg.network == "recurrent"
    hidden = [n for n in genome.nodes if n >= first_hidden]
    sources = list(range(n_inputs)) + hidden + (list(range(n_inputs, first_hidden)) if recurrent else [])
    targets = hidden + list(range(n_inputs, first_hidden))
    existing = {(c[0], c[1]) for c in genome.conns.values()}
    pairs = [(i, o) for i in sources for o in targets if (i != o or recurrent) and (i, o) not in existing]
    if not pairs:
        return False
    succ = _successors(genome.conns) if hidden and not recurrent else {}
    for p in rng.permutation(len(pairs)):
        i, o = pairs[p]
        if recurrent or o < first_hidden or not _reaches(succ, o, i):  # into an output: never a cycle
            w = float(np.clip(rng.normal(0.0, cfg.weight_init_stdev), -cfg.weight_limit, cfg.weight_limit))
            genome.conns[tracker.connection(i, o)] = (i, o, w, True)
            return True
    return False


def _toggle(genome: Genome, rng: np.random.Generator, to: bool) -> bool:
    keys = [k for k, c in genome.conns.items() if c[3] != to]
    if not keys:
        return False
    k = keys[int(rng.integers(len(keys)))]
    i, o, w, _ = genome.conns[k]
    genome.conns[k] = (i, o, w, to)
    return True


def mutate(genome: Genome, cfg, rng: np.random.Generator, tracker, n_inputs: int, n_outputs: int, defer=None) -> None:
    """Apply each mutation of table 6.1 with its own probability, in place.

    With ``defer = (weights_of, biases_of)`` (two lists), weight and bias mutations are not done
    now: the genome is appended to the lists, for one :func:`mutate_values` over a whole
    generation (the strategy's way; structural mutations never read weights, so the outcome
    is distributed the same).
    """
    r = rng.random(6)
    if r[0] < cfg.add_node_rate:
        add_node(genome, rng, tracker)
    if r[1] < cfg.add_connection_rate:
        add_connection(genome, cfg, rng, tracker, n_inputs, n_outputs)
    if r[4] < cfg.enable_rate:
        _toggle(genome, rng, True)
    if r[5] < cfg.disable_rate:
        _toggle(genome, rng, False)
    weights, biases = ([], []) if defer is None else defer
    if r[2] < cfg.weight_mutate_rate:
        weights.append(genome)
    if r[3] < cfg.bias_mutate_rate:
        biases.append(genome)
    if defer is None:
        mutate_values(weights, biases, cfg, rng)


# ------------------------------------------------------------------------------ crossover
def crossover(a: Genome, fitness_a: float, b: Genome, fitness_b: float, cfg, rng: np.random.Generator) -> Genome:
    """Child of ``a`` and ``b``, genes aligned by innovation number.

    Matching genes come from a random parent each; disjoint and excess genes from the fitter
    parent, or from both when the fitnesses are equal (then the second parent's genes are taken
    in innovation order, skipping any that would duplicate a connection or close a cycle). A
    gene disabled in either parent is disabled in the child with probability
    ``disabled_inherit_rate``, otherwise enabled. Node biases follow the same rule as weights.
    """
    if fitness_b > fitness_a:
        a, b = b, a
    equal = fitness_a == fitness_b
    ca, cb = a.conns, b.conns
    keep = cfg.disabled_inherit_rate
    r = rng.random((len(ca), 2))
    child: dict[int, tuple] = {}
    for row, (k, ga) in zip(r, ca.items()):
        gb = cb.get(k)
        if gb is None:
            g, disabled = ga, not ga[3]
        else:
            g = ga if row[0] < 0.5 else gb
            disabled = not (ga[3] and gb[3])
        child[k] = (g[0], g[1], g[2], not (disabled and row[1] < keep))
    nodes_b = b.nodes
    rn = rng.random(len(a.nodes))
    nodes = {n: (bias if (n not in nodes_b or x < 0.5) else nodes_b[n]) for (n, bias), x in zip(a.nodes.items(), rn)}
    if equal:
        pairs = {(c[0], c[1]) for c in child.values()}
        extra = sorted(k for k in cb if k not in ca)
        if extra:
            rx = rng.random(len(extra))
            for k, x in zip(extra, rx):
                i, o, w, e = cb[k]
                if (i, o) in pairs or (cfg.network != "recurrent" and creates_cycle(child, i, o)):
                    continue
                child[k] = (i, o, w, not (not e and x < keep))
                pairs.add((i, o))
                for n in (i, o):
                    if n in nodes_b and n not in nodes:
                        nodes[n] = nodes_b[n]
    return Genome(nodes, child)


# ------------------------------------------------------------------------------ distance
def distance(a: Genome, b: Genome, cfg) -> float:
    """Compatibility distance ``c1 E / N + c2 D / N + c3 W`` of the paper's equation (1).

    E and D count excess and disjoint connection genes; N is the number of connection genes
    of the larger genome, or 1 when both have fewer than ``normalize_min_genes``; W is the mean
    absolute weight difference of matching connection genes, disabled ones included, and, when
    ``distance_includes_bias``, of the biases of nodes both genomes have (the paper's biases
    were weights of connections from a bias input, so they counted in W there).
    """
    ca, cb = a.conns, b.conns
    common = ca.keys() & cb.keys()
    m = len(common)
    na, nb = len(ca), len(cb)
    total = 0.0
    for k in common:
        total += abs(ca[k][2] - cb[k][2])
    count = m
    if cfg.distance_includes_bias:
        na_, nb_ = a.nodes, b.nodes
        shared = na_.keys() & nb_.keys()
        for n in shared:
            total += abs(na_[n] - nb_[n])
        count += len(shared)
    w = total / count if count else 0.0
    max_a = max(ca) if ca else -1
    max_b = max(cb) if cb else -1
    if max_a > max_b:
        excess = sum(1 for k in ca if k > max_b)
    elif max_b > max_a:
        excess = sum(1 for k in cb if k > max_a)
    else:
        excess = 0
    disjoint = na + nb - 2 * m - excess
    n = max(na, nb)
    if n < cfg.normalize_min_genes or n == 0:
        n = 1
    return (cfg.c1 * excess + cfg.c2 * disjoint) / n + cfg.c3 * w


# ------------------------------------------------------------------------------ compiling
def split_recurrent(genome: Genome, n_inputs: int, n_outputs: int) -> tuple[list, list]:
    """The enabled connections as ``(feed_forward, recurrent)`` lists of ``(in, out, weight)``, in
    innovation order (the rule is in the module docstring)."""
    first_hidden = n_inputs + n_outputs
    forward, recurrent = [], []
    succ: dict[int, list[int]] = {}
    for k in sorted(genome.conns):
        i, o, w, e = genome.conns[k]
        if not e:
            continue
        if i == o or n_inputs <= i < first_hidden or _reaches(succ, o, i):
            recurrent.append((i, o, w))
        else:
            forward.append((i, o, w))
            succ.setdefault(i, []).append(o)
    return forward, recurrent


def compile_genome(genome: Genome, n_inputs: int, n_outputs: int, hidden_activation: str, output_activation: str) -> Network:
    """The genome's network (pure: the genome is not changed).

    Only enabled connections count. Hidden nodes that lead to no output, through any enabled
    connections, are pruned (they cannot change an output); a hidden node without enabled
    inputs is kept, computing ``act(bias)``. Each kept hidden node sits in layer ``depth`` =
    longest feed-forward path from an input (a node fed only by inputs, or by nothing, has depth
    1); the outputs form the last layer. Within a layer nodes are in id order, and ``node_keys``
    lists the node ids column by column. Recurrent connections (:func:`split_recurrent`) become
    the network's recurrent weights; without any, the network is feed-forward.
    """
    first_hidden = n_inputs + n_outputs
    preds: dict[int, list[tuple[int, float]]] = {}
    rpreds: dict[int, list[tuple[int, float]]] = {}
    forward = [(i, o, w) for i, o, w, e in genome.conns.values() if e]
    # Unless a connection is a self-loop or leaves an output, the outputs are sinks, and a sink is
    # on no cycle: only the connections into other nodes (few: hidden ones) can close one.
    if any(i == o or n_inputs <= i < first_hidden for i, o, _ in forward) or _has_cycle(
        [(i, o) for i, o, _ in forward if not n_inputs <= o < first_hidden]
    ):
        forward, backward = split_recurrent(genome, n_inputs, n_outputs)
    else:  # the common case: every enabled connection is feed-forward, in the genes' order
        backward = []
    for i, o, w in forward:
        preds.setdefault(o, []).append((i, w))
    for i, o, w in backward:
        rpreds.setdefault(o, []).append((i, w))
    outputs = list(range(n_inputs, first_hidden))
    # hidden nodes that lead to an output
    needed: set[int] = set()
    stack = list(outputs)
    while stack:
        n = stack.pop()
        for i, _ in chain(preds.get(n, ()), rpreds.get(n, ())):
            if i >= first_hidden and i not in needed:
                needed.add(i)
                stack.append(i)
    # depth by Kahn's algorithm over the needed hidden nodes
    depth: dict[int, int] = {}
    if needed:
        succ: dict[int, list[int]] = {}
        indeg = {}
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
    layers: list[list[int]] = [[] for _ in range(n_layers)]
    for n in sorted(depth):
        layers[depth[n] - 1].append(n)
    layers.append(outputs)
    col = {i: i for i in range(n_inputs)}
    weights, biases, keys = [], [], []
    width = n_inputs
    nodes = genome.nodes
    for layer in layers:
        m = len(layer)
        w = [0.0] * (width * m)  # row-major (width, m), filled as Python floats (the same sums as in numpy)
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
                for i, wt in rpreds.get(n, ()):  # a source is a kept node: it leads to n, which is needed
                    r[col[i] - n_inputs, j] += wt
            recurrent.append(r)
    return Network(n_inputs, n_outputs, tuple(weights), tuple(biases), hidden_activation, output_activation, tuple(keys), tuple(recurrent))


def _has_cycle(edges: list[tuple[int, int]]) -> bool:
    """Whether the ``(in, out)`` edges close a cycle (Kahn's algorithm: a cycle leaves nodes unsorted)."""
    succ: dict[int, list[int]] = {}
    indeg: dict[int, int] = {}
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
