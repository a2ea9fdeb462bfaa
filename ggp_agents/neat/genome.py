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

from itertools import chain, compress
from operator import itemgetter

import numpy as np

from ggp_agents.network import ACTIVATIONS, Network, check_activation

__all__ = ["Genome", "initial_genome", "mutate", "mutate_values", "crossover", "distance", "compile_genome", "creates_cycle", "split_recurrent"]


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
    """Mutate the connection weights of ``weights_of`` and every bias of ``biases_of`` (in one draw).

    A genome of n connections has each weight mutated with chance min(1, k / n), k =
    ``cfg.weights_per_mutation`` (None: every weight). Only when some genome has more than k
    connections is that chance drawn (one uniform per weight of ``weights_of``, before the values' own
    draws), so generations of small genomes draw exactly as the paper's rule does.
    """
    n_weights = [len(g.conns) for g in weights_of]
    lengths = n_weights + [len(g.nodes) for g in biases_of]
    total = sum(lengths)
    if not total:
        return
    values = np.fromiter(
        chain(chain.from_iterable(map(itemgetter(2), g.conns.values()) for g in weights_of),
              chain.from_iterable(g.nodes.values() for g in biases_of)),
        dtype=np.float64,
        count=total,
    )
    k = cfg.weights_per_mutation
    if k is not None and n_weights and max(n_weights) > k:
        counts = np.asarray(n_weights, dtype=np.float64)
        chance = np.repeat(np.minimum(1.0, k / np.maximum(counts, 1.0)), n_weights)
        chosen = np.ones(total, dtype=np.bool_)
        chosen[: chance.size] = rng.random(chance.size) < chance
        mutated = values.copy()
        mutated[chosen] = _mutated_values(values[chosen], cfg, rng)
    else:
        mutated = _mutated_values(values, cfg, rng)
    new = iter(mutated.tolist())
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
    reached: set[int] = set()  # targets of the feed-forward ones so far: only those can close a cycle
    conns = genome.conns
    for k in sorted(conns):
        i, o, w, e = conns[k]
        if not e:
            continue
        if i == o or n_inputs <= i < first_hidden or (i in reached and o in succ and _reaches(succ, o, i)):
            recurrent.append((i, o, w))
        else:
            forward.append((i, o, w))
            succ.setdefault(i, []).append(o)
            reached.add(o)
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
    if hidden_activation not in ACTIVATIONS or output_activation not in ACTIVATIONS:
        check_activation(hidden_activation, "hidden_activation")
        check_activation(output_activation, "output_activation")
    first_hidden = n_inputs + n_outputs
    outputs = range(n_inputs, first_hidden)
    # The enabled connections as columns, in the genes' order (a hot path: C-level passes only).
    I, O, W, E = zip(*genome.conns.values()) if genome.conns else ((), (), (), ())
    if not all(E):
        I, O, W = tuple(compress(I, E)), tuple(compress(O, E)), tuple(compress(W, E))
    if I and min(I) >= 0 and max(I) < n_inputs and min(O) >= n_inputs and max(O) < first_hidden:
        # The commonest case, a first generation's: inputs straight to outputs, one layer.
        nodes = genome.nodes
        # row i, column o - n_inputs, at i * n_outputs + o - n_inputs: n_inputs too far, so cut off
        weights = np.bincount([i * n_outputs + o for i, o in zip(I, O)], W, n_inputs * n_outputs + n_inputs)[n_inputs:]
        return Network.prechecked(
            n_inputs, n_outputs, (weights.reshape(n_inputs, n_outputs),), (np.array([nodes[n] for n in outputs], dtype=np.float64),),
            hidden_activation, output_activation, tuple(outputs), (),
        )
    # Unless a connection leaves an output, the outputs are sinks, and a sink is on no cycle: only
    # the connections into other nodes (hidden ones, few) can close one, a self-loop included.
    sources = set(I)
    levels = None if not sources.isdisjoint(outputs) else _levels(_inner(I, O, n_inputs, first_hidden), n_inputs)
    if levels is not None:  # the common case: every enabled connection is feed-forward, in the genes' order
        level, order, succ = levels
        # Hidden nodes that lead to an output: those with a connection into an output (more
        # connections out than into other nodes) and, from the sinks back, those feeding a needed one.
        needed = {n for n in sources if n >= first_hidden and I.count(n) > len(succ.get(n, ()))}
        for n in reversed(order):
            if n >= first_hidden and n not in needed and not needed.isdisjoint(succ[n]):
                needed.add(n)
        RI = RO = RW = ()
    else:  # recurrent connections: split them off in innovation order
        forward, backward = split_recurrent(genome, n_inputs, n_outputs)
        I, O, W = zip(*forward) if forward else ((), (), ())
        RI, RO, RW = zip(*backward)
        levels = _levels(_inner(I, O, n_inputs, first_hidden), n_inputs)
        if levels is None:
            raise AssertionError("split_recurrent left a cycle")
        level = levels[0]
        # Hidden nodes that lead to an output, through any enabled connections (a recurrent one too).
        into: dict[int, list[int]] = {}
        needed = set()
        for i, o in chain(zip(I, O), zip(RI, RO)):
            if i >= first_hidden:
                if o >= first_hidden:
                    into.setdefault(o, []).append(i)
                elif o >= n_inputs:
                    needed.add(i)
        stack = list(needed)
        while stack:
            for i in into.get(stack.pop(), ()):
                if i not in needed:
                    needed.add(i)
                    stack.append(i)
    # Each needed hidden node's layer is its level (longest path from an input; 1 for one fed by
    # inputs or by nothing); within a layer in id order; the outputs last.
    keys = sorted(needed, key=lambda n: (level.get(n, 1), n))
    sizes = [0] * (level.get(keys[-1], 1) if keys else 0)
    for n in keys:
        sizes[level.get(n, 1) - 1] += 1
    keys += outputs
    sizes.append(n_outputs)
    n_nodes = len(keys)
    width = n_inputs + n_nodes
    target = dict(zip(keys, range(n_nodes)))
    # a source's offset in a row-major matrix of n_nodes columns, rows in column order of v
    source = dict(zip(chain(range(n_inputs), keys), range(0, width * n_nodes, n_nodes)))
    nodes = genome.nodes
    bias = np.array([nodes[n] for n in keys], dtype=np.float64)
    # One matrix of every node's feed-forward weights (column c: the node in column n_inputs + c of
    # v; no rows for the outputs, which are sinks), summed by bincount: 0.0, then the connections'
    # weights in order, one rounded add at a time (as one by one; -0.0 turns +0.0); then cut into layers.
    full = _summed(I, O, W, source, target, (width - n_outputs) * n_nodes).reshape(-1, n_nodes)
    if len(sizes) == 1:
        weights, biases = (full,), (bias,)
    else:
        weights, biases, start = [], [], 0
        for m in sizes:
            weights.append(full[: n_inputs + start, start : start + m].copy())
            biases.append(bias[start : start + m].copy())
            start += m
        weights, biases = tuple(weights), tuple(biases)
    recurrent = []
    if RI:  # the same for the previous step's values: rows for the nodes only
        state = _summed(RI, RO, RW, source, target, width * n_nodes)[n_inputs * n_nodes :].reshape(n_nodes, n_nodes)
        start = 0
        for m in sizes:
            recurrent.append(state[:, start : start + m].copy())
            start += m
    return Network.prechecked(n_inputs, n_outputs, weights, biases, hidden_activation, output_activation, tuple(keys), tuple(recurrent))


def _summed(I, O, W, source: dict, target: dict, size: int) -> np.ndarray:
    """The weights ``W`` of connections ``I -> O`` summed in order at ``source[i] + target[o]``
    of ``size`` zeros; connections into nodes that are not targets (pruned, or inputs) left out."""
    if not target.keys() >= set(O):
        kept = [(i, o, w) for i, o, w in zip(I, O, W) if o in target]
        I, O, W = zip(*kept) if kept else ((), (), ())
    if not I:
        return np.zeros(size)
    return np.bincount([source[i] + target[o] for i, o in zip(I, O)], W, size)


def _inner(I, O, n_inputs: int, first_hidden: int) -> list[tuple[int, int]]:
    """The connections ``I -> O`` that matter for levels and cycles: into a hidden node from a
    hidden node (one from an input only makes its target's level at least 1, the default) or,
    in an invalid genome with connections into inputs, every connection into a non-output."""
    targets = set(O).difference(range(n_inputs, first_hidden))
    if not targets:
        return []
    if min(targets) >= n_inputs:
        return [(i, o) for i, o in zip(I, O) if i >= first_hidden and o in targets]
    return [(i, o) for i, o in zip(I, O) if o in targets]


def _levels(edges: list[tuple[int, int]], n_inputs: int):
    """Over the ``(in, out)`` edges: ``(level, order, succ)``, each node's level (0 for an input,
    else 1 + its sources' highest), a topological order and the successors; or None when they
    close a cycle (Kahn's algorithm: a cycle leaves nodes unsorted)."""
    succ: dict[int, list[int]] = {}
    indeg: dict[int, int] = {}
    for i, o in edges:
        succ.setdefault(i, []).append(o)
        succ.setdefault(o, [])
        indeg[o] = indeg.get(o, 0) + 1
        indeg.setdefault(i, 0)
    ready = [n for n, d in indeg.items() if d == 0]
    level = {n: 0 if n < n_inputs else 1 for n in ready}
    order = []
    while ready:
        n = ready.pop()
        order.append(n)
        d = level.get(n, 0) + 1  # an input reached late (a connection into it) keeps level 0
        for m in succ[n]:
            if m >= n_inputs and d > level.get(m, 0):
                level[m] = d
            indeg[m] -= 1
            if indeg[m] == 0:
                ready.append(m)
    return None if len(order) != len(indeg) else (level, order, succ)
