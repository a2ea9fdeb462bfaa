"""Networks on their way to a worker: a chunk of a generation as a few integers per network and one array.

A process or Ray worker receives a chunk of a generation's networks every generation. Pickled one
by one (:meth:`Network.__reduce__`), each network cost about 12 us to dump and 17 us to load
(Flappy Bird's 150 networks a generation: 1.9 ms and 2.6 ms, as much as the pool's whole cost
per generation; benchmarks/RESULTS.md, "Networks packed for the workers"). :func:`pack` puts a
chunk's float64 arrays in one array (their buffers joined) and each network's shape in a few
integers (its layer sizes: every array's shape follows from them and the inputs); :func:`unpack`
gives the networks back, every array a view of that one array, with the same values, so an
evaluation is bit for bit the one the networks themselves would give. A worker usually needs no
networks at all: it stacks the chunk as it is (:func:`~ggp_agents.network.stacking.stack`).

What does not travel: ``node_keys``, the labels drawings use (``Network.node_keys``), which a worker
never reads; the unpacked networks have none. Networks that do not share their inputs, outputs
and activations, or hold an array that is not float64, are not packed: :func:`pack` returns them
as a list, which :func:`unpack` passes through, so the caller need not tell the two apart.

>>> chunk = pack(networks)          # doctest: +SKIP
>>> same = unpack(chunk)            # in the worker  # doctest: +SKIP
"""

from __future__ import annotations

import numpy as np

from ggp_agents.network.single import Network

__all__ = ["Packed", "pack", "unpack"]


class Packed:
    """A chunk of networks as :func:`pack` makes it: the fields they share, then per network its layer
    count (``layers``) and whether it is recurrent (``recurrent``), every layer's size in network order
    (``sizes``), and every weight, bias and recurrent weight in ``values`` (per network: its weights,
    biases and recurrent weights, each layer by layer, C order). Every array's shape follows from the
    sizes and ``n_inputs``."""

    __slots__ = ("count", "n_inputs", "n_outputs", "hidden_activation", "output_activation", "layers", "recurrent", "sizes", "values")

    def __init__(self, count, n_inputs, n_outputs, hidden_activation, output_activation, layers, recurrent, sizes, values):
        self.count, self.n_inputs, self.n_outputs = count, n_inputs, n_outputs
        self.hidden_activation, self.output_activation = hidden_activation, output_activation
        self.layers, self.recurrent, self.sizes, self.values = layers, recurrent, sizes, values

    def __len__(self) -> int:
        return self.count

    def __reduce__(self):
        return Packed, (self.count, self.n_inputs, self.n_outputs, self.hidden_activation, self.output_activation, self.layers,
                        self.recurrent, self.sizes, self.values)


def pack(networks) -> Packed | list:
    """``networks`` as one :class:`Packed` chunk, or as a list where they cannot be packed (module docstring)."""
    networks = list(networks)
    if not networks:
        return networks
    first = networks[0]
    n_in, n_out, hidden, output = first.n_inputs, first.n_outputs, first.hidden_activation, first.output_activation
    layers, recurrent, sizes, arrays = [], [], [], []
    for net in networks:
        if net.n_inputs != n_in or net.n_outputs != n_out or net.hidden_activation != hidden or net.output_activation != output:
            return networks
        biases = net.biases
        layers.append(len(biases))
        recurrent.append(bool(net.recurrent))
        sizes += map(len, biases)
        arrays += net.weights
        arrays += biases
        arrays += net.recurrent
    if {a.dtype for a in arrays} != {np.dtype(np.float64)}:
        return networks
    try:  # the arrays' own buffers joined: 7x faster than np.concatenate over hundreds of small arrays
        values = np.frombuffer(b"".join(arrays), dtype=np.float64)
    except (BufferError, TypeError):  # an array that is not C-contiguous
        values = np.concatenate(arrays, axis=None)
    return Packed(len(networks), n_in, n_out, hidden, output, np.array(layers, dtype=np.intp), np.array(recurrent, dtype=np.bool_),
                  np.array(sizes, dtype=np.intp), values)


def unpack(chunk) -> list[Network]:
    """The networks of a :func:`pack` chunk (a list passes through unchanged)."""
    if not isinstance(chunk, Packed):
        return list(chunk)
    n_inputs, n_outputs, hidden, output = chunk.n_inputs, chunk.n_outputs, chunk.hidden_activation, chunk.output_activation
    flat, all_sizes = chunk.values, chunk.sizes.tolist()
    make = Network.prechecked
    networks, pos, at = [], 0, 0
    for n_layers, recurrent in zip(chunk.layers.tolist(), chunk.recurrent.tolist()):
        sizes = all_sizes[pos : pos + n_layers]
        pos += n_layers
        weights, width = [], n_inputs
        for size in sizes:
            end = at + width * size
            weights.append(flat[at:end].reshape(width, size))
            at, width = end, width + size
        biases = []
        for size in sizes:
            biases.append(flat[at : at + size])
            at += size
        rec = []
        if recurrent:
            n_nodes = width - n_inputs
            for size in sizes:
                end = at + n_nodes * size
                rec.append(flat[at:end].reshape(n_nodes, size))
                at = end
        networks.append(make(n_inputs, n_outputs, tuple(weights), tuple(biases), hidden, output, (), tuple(rec)))
    if len(networks) != chunk.count or pos != len(all_sizes) or at != flat.size:
        raise ValueError(f"a packed chunk of {chunk.count} networks does not fit its layout ({len(all_sizes)} layers, {flat.size} values)")
    return networks
