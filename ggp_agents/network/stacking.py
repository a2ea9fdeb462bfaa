"""A generation's networks stacked into one :class:`~ggp_agents.network.batch.NetworkBatch`: :func:`stack`.

:class:`NetworkBatch` itself places its networks one shape at a time (a fancy assignment per shape
and layer, with ``np.ix_``). :func:`stack` packs them first (:func:`~ggp_agents.network.wire.pack`:
one array of every value, a few integers per network) and places every value with a few array
operations over the whole generation (:func:`from_packed`): 1.6x faster on Flappy Bird's first
generations (1-5 shapes of 150 networks) and 2.6x on late ones (8-15 shapes; ``benchmarks/stacking.py``),
and the same arrays, bit for bit
(tests/agents/test_wire.py). A process or Ray worker stacks the packed chunk it receives as it is.
"""

from __future__ import annotations

import numpy as np

from ggp_agents.network.batch import NetworkBatch
from ggp_agents.network.wire import Packed, pack

__all__ = ["from_packed", "stack"]


def stack(networks) -> NetworkBatch:
    """Pad ``networks`` (a list, or a chunk :func:`~ggp_agents.network.wire.pack` made) into one
    :class:`NetworkBatch` (see its docstring).

    Networks that pack (the same inputs, outputs and activations, float64 arrays: every compiled
    genome) are placed by a few array operations over all their values at once
    (:func:`from_packed`), faster than one placement per network shape (module docstring); the
    same arrays, bit for bit."""
    chunk = networks if isinstance(networks, Packed) else pack(networks)
    return from_packed(chunk) if isinstance(chunk, Packed) else NetworkBatch(list(chunk))


def _offsets(lengths: np.ndarray) -> np.ndarray:
    """Where each of consecutive blocks of ``lengths`` starts: the sum of the lengths before it."""
    return np.cumsum(lengths) - lengths


def _ranges(starts, lengths: np.ndarray) -> np.ndarray:
    """``concatenate([arange(s, s + n) for s, n in zip(starts, lengths)])``, in a few array operations."""
    return np.repeat(starts - _offsets(lengths), lengths) + np.arange(int(lengths.sum()))


def _before(x: np.ndarray, first: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Per element of ``x`` (segments of ``counts`` elements starting at ``first``), the sum of its segment's earlier elements."""
    total = _offsets(x)
    return total - np.repeat(total[first], counts)


def from_packed(chunk: Packed) -> NetworkBatch:
    """The :class:`NetworkBatch` of ``NetworkBatch(unpack(chunk))``, built from the chunk's arrays alone.

    Per layer of every network (``T`` of them, network by network): its network, position, batch
    layer (a network's last layer goes to the batch's last), source width and where its weights,
    biases and recurrent weights start in ``chunk.values``; per column of every network (``colmap``)
    its batch column. Then each kind of value goes to its place in one fancy assignment into one
    zeroed buffer, whose slices are the batch's arrays."""
    P, n_in, n_out = chunk.count, chunk.n_inputs, chunk.n_outputs
    counts, size, flat = chunk.layers, chunk.sizes, chunk.values
    T = size.size
    first = _offsets(counts)  # each network's first layer
    net = np.repeat(np.arange(P), counts)  # each layer's network
    pos = np.arange(T) - first[net]
    is_out = pos == counts[net] - 1
    H = int(counts.max()) - 1  # the batch's hidden layers
    L = np.where(is_out, H, pos)
    sizes = np.zeros(H + 1, dtype=np.intp)
    np.maximum.at(sizes, L[~is_out], size[~is_out])
    sizes[H] = n_out
    starts = n_in + _offsets(sizes)
    before = _before(size, first, counts)  # nodes of the network's earlier layers
    width = n_in + before
    nodes = np.add.reduceat(size, first)  # per network
    rec = chunk.recurrent.astype(np.intp)
    wlen = width * size
    w_total = np.add.reduceat(wlen, first)
    per_net = w_total + nodes + rec * nodes * nodes  # values: weights, biases, recurrent weights
    net_start = _offsets(per_net)
    if int(per_net.sum()) != flat.size:
        raise ValueError(f"a packed chunk of {P} networks holds {flat.size} values, which its layer sizes do not account for")
    w_start = net_start[net] + _before(wlen, first, counts)
    b_start = (net_start + w_total)[net] + before
    # colmap: network p's column j is batch column colmap[base[p] + j]
    base = _offsets(n_in + nodes)
    colmap = np.empty(int(base[-1] + n_in + nodes[-1]), dtype=np.intp)
    colmap[_ranges(base, np.full(P, n_in))] = np.tile(np.arange(n_in), P)
    colmap[_ranges(base[net] + width, size)] = _ranges(starts[L], size)

    def place(begin, rows, n_rows, out_rows, total):
        """Values of blocks ``rows x size`` per layer from ``begin`` into a zeroed buffer whose layer ``L``
        is ``(P, out_rows[L], sizes[L])``; ``n_rows(layer, r)`` is the row each value goes to."""
        offsets = _offsets(P * out_rows * sizes)
        buffer = np.zeros(total)
        lengths = rows * size
        layer = np.repeat(np.arange(T), lengths)
        within = _ranges(0, lengths)  # each value's place in its block
        r, c = np.divmod(within, size[layer])
        Ls = L[layer]
        buffer[offsets[Ls] + ((net[layer] * out_rows[Ls] + n_rows(layer, r)) * sizes[Ls] + c)] = flat[begin[layer] + within]
        return [buffer[o : o + P * k * n].reshape(P, k, n) for o, k, n in zip(offsets.tolist(), out_rows.tolist(), sizes.tolist())]

    weights = place(w_start, width, lambda layer, r: colmap[base[net[layer]] + r], starts, int(P * (starts * sizes).sum()))
    biases = place(b_start, np.ones(T, dtype=np.intp), lambda layer, r: r, np.ones(H + 1, dtype=np.intp), int(P * sizes.sum()))
    recurrent, node_index = None, None
    if chunk.recurrent.any():
        n_state = int(sizes.sum())
        state_of = colmap - n_in  # a node column's state index
        r_start = (net_start + w_total + nodes)[net] + nodes[net] * before
        rows = nodes[net] * chunk.recurrent[net]  # a feed-forward network has no recurrent block
        recurrent = place(r_start, rows, lambda layer, r: state_of[base[net[layer]] + n_in + r], np.full(H + 1, n_state),
                          int(P * n_state * n_state))
        node_index = [state_of[b + n_in : b + n_in + k] for b, k in zip(base.tolist(), nodes.tolist())]
    return NetworkBatch.from_arrays(n_in, n_out, chunk.hidden_activation, chunk.output_activation, sizes.tolist(), weights, biases,
                                    recurrent, node_index)
