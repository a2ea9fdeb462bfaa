"""The one network type every algorithm compiles to, and its stacked form for whole generations.

A :class:`Network` is a feed-forward net stored as *layers* in topological order. Node values
live in one row ``v`` whose first ``n_inputs`` columns are the inputs; layer ``l`` computes
``size_l`` new columns from every column before it::

    v[:, start_l : start_l + size_l] = act_l(v[:, :start_l] @ W_l + b_l)

so a connection may skip layers, as NEAT's do. The last layer is the output layer (outputs are
sinks: nothing reads from them). Hidden layers use ``hidden_activation``, the output layer
``output_activation``.

:func:`stack` pads the networks of a generation into one :class:`NetworkBatch` whose forward
pass is a handful of batched matrix products per step, whatever the topologies.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["ACTIVATIONS", "Network", "NetworkBatch", "stack"]


# Sigmoids are written through tanh, 1 / (1 + exp(-z)) = (1 + tanh(z / 2)) / 2: the same function,
# with no overflow for large |z| and no clipping (np.clip costs more than the rest on small arrays).
def _neat_sigmoid(x):
    # The NEAT paper's steepened sigmoid 1 / (1 + exp(-4.9 x)).
    return 0.5 + 0.5 * np.tanh(2.45 * x)


def _sigmoid(x):
    return 0.5 + 0.5 * np.tanh(0.5 * x)


#: Activation functions by name. ``neat_sigmoid`` is the NEAT paper's slope-4.9 sigmoid.
ACTIVATIONS = {
    "neat_sigmoid": _neat_sigmoid,
    "sigmoid": _sigmoid,
    "tanh": np.tanh,
    "relu": lambda x: np.maximum(x, 0.0),
    "identity": lambda x: x,
    "clamped": lambda x: np.clip(x, -1.0, 1.0),
}


def check_activation(name: str, field_name: str = "activation") -> str:
    if name not in ACTIVATIONS:
        raise ValueError(f"invalid {field_name}={name!r}: expected one of {', '.join(sorted(ACTIVATIONS))}")
    return name


@dataclass(frozen=True, eq=False)
class Network:
    """A compiled feed-forward network (see the module docstring for the layout).

    ``weights[l]`` has shape ``(n_inputs + sizes of layers before l, size_l)`` and ``biases[l]``
    shape ``(size_l,)``. ``node_keys`` names every column of ``v`` after the inputs (genome node
    ids for NEAT, ``(layer, index)`` labels for CNE); it is for drawings, not for computing.
    """

    n_inputs: int
    n_outputs: int
    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    hidden_activation: str = "neat_sigmoid"
    output_activation: str = "neat_sigmoid"
    node_keys: tuple = field(default=())

    def __post_init__(self):
        check_activation(self.hidden_activation, "hidden_activation")
        check_activation(self.output_activation, "output_activation")
        if len(self.weights) != len(self.biases) or not self.weights:
            raise ValueError("a Network needs one (weights, biases) pair per layer and at least the output layer")
        width = self.n_inputs
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            if w.ndim != 2 or w.shape[0] != width or b.shape != (w.shape[1],):
                raise ValueError(f"layer {i}: weights {w.shape} and biases {b.shape} do not fit {width} columns before it")
            width += w.shape[1]
        if self.weights[-1].shape[1] != self.n_outputs:
            raise ValueError(f"the last layer has {self.weights[-1].shape[1]} nodes, expected n_outputs={self.n_outputs}")

    @property
    def n_nodes(self) -> int:
        """Hidden plus output nodes."""
        return sum(w.shape[1] for w in self.weights)

    @property
    def n_connections(self) -> int:
        """Non-zero weights."""
        return int(sum(np.count_nonzero(w) for w in self.weights))

    def _check_width(self, X: np.ndarray) -> None:
        if X.shape[-1] != self.n_inputs:
            raise ValueError(f"network expects {self.n_inputs} inputs, got an input of shape {X.shape}")

    def activate(self, x) -> np.ndarray:
        """Outputs for one input vector of length ``n_inputs``."""
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (self.n_inputs,):
            if x.ndim != 1:
                raise ValueError(f"activate takes one input vector of length {self.n_inputs}; got shape {x.shape} (use activate_batch)")
            self._check_width(x)
        # The same computation as activate_batch on one row, without the batch axis (a hot path:
        # trainers call it once per env step).
        last = len(self.weights) - 1
        v = x
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            out = v @ w + b
            if i == last:
                return ACTIVATIONS[self.output_activation](out)
            v = np.concatenate((v, ACTIVATIONS[self.hidden_activation](out)))
        raise AssertionError("unreachable")

    def activate_batch(self, X) -> np.ndarray:
        """Outputs of shape ``(B, n_outputs)`` for inputs of shape ``(B, n_inputs)``."""
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2:
            raise ValueError(f"activate_batch takes inputs of shape (B, {self.n_inputs}); got {X.shape}")
        self._check_width(X)
        hidden = ACTIVATIONS[self.hidden_activation]
        last = len(self.weights) - 1
        v = X
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            out = v @ w + b
            if i == last:
                return ACTIVATIONS[self.output_activation](out)
            v = np.concatenate([v, hidden(out)], axis=1)
        raise AssertionError("unreachable")

    # --------------------------------------------------------------- plain data
    def to_dict(self) -> dict:
        """JSON-ready plain data; :meth:`from_dict` inverts it exactly (floats round-trip in JSON)."""
        return {
            "n_inputs": self.n_inputs,
            "n_outputs": self.n_outputs,
            "hidden_activation": self.hidden_activation,
            "output_activation": self.output_activation,
            "weights": [w.tolist() for w in self.weights],
            "biases": [b.tolist() for b in self.biases],
            "node_keys": [list(k) if isinstance(k, tuple) else k for k in self.node_keys],
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Network":
        try:
            n_in = int(d["n_inputs"])
            widths, ws = n_in, []  # rows of each layer: every column before it
            for w, b in zip(d["weights"], d["biases"]):
                ws.append(np.asarray(w, dtype=np.float64).reshape(widths, len(b)))
                widths += len(b)
            weights = tuple(ws)
            return cls(
                n_inputs=n_in,
                n_outputs=int(d["n_outputs"]),
                weights=weights,
                biases=tuple(np.asarray(b, dtype=np.float64) for b in d["biases"]),
                hidden_activation=d.get("hidden_activation", "neat_sigmoid"),
                output_activation=d.get("output_activation", "neat_sigmoid"),
                node_keys=tuple(tuple(k) if isinstance(k, list) else k for k in d.get("node_keys", ())),
            )
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"not a valid network description: {e}") from e


class NetworkBatch:
    """P networks padded to one layout; ``activate(X)`` maps ``(P, B, n_in)`` to ``(P, B, n_out)``.

    Layer ``l`` of the batch holds layer ``l`` of every network (zero-padded to the largest);
    a network with fewer hidden layers gets empty ones, and its output layer is moved to the
    end, which changes nothing since outputs read only from earlier columns. Padded columns have
    zero outgoing weights, so they never affect a real node.
    """

    def __init__(self, networks: list[Network]):
        if not networks:
            raise ValueError("stack needs at least one network")
        first = networks[0]
        for net in networks:
            if (net.n_inputs, net.n_outputs, net.hidden_activation, net.output_activation) != (
                first.n_inputs, first.n_outputs, first.hidden_activation, first.output_activation
            ):
                raise ValueError("stacked networks must share n_inputs, n_outputs and activations")
        self.n_inputs, self.n_outputs = first.n_inputs, first.n_outputs
        self.hidden_activation, self.output_activation = first.hidden_activation, first.output_activation
        P = len(networks)
        n_hidden_layers = max(len(n.weights) for n in networks) - 1
        sizes = [max((n.weights[l].shape[1] if l < len(n.weights) - 1 else 0) for n in networks) for l in range(n_hidden_layers)]
        sizes.append(self.n_outputs)
        starts = np.concatenate([[self.n_inputs], self.n_inputs + np.cumsum(sizes)])[:-1].astype(int)
        self.sizes = sizes
        self.weights = [np.zeros((P, int(starts[l]), sizes[l])) for l in range(len(sizes))]
        self.biases = [np.zeros((P, 1, sizes[l])) for l in range(len(sizes))]
        for p, net in enumerate(networks):
            # column map: network column -> batch column
            cols = list(range(self.n_inputs))
            k = len(net.weights)
            for l in range(k):
                size = net.weights[l].shape[1]
                L = l if l < k - 1 else len(sizes) - 1
                rows = np.asarray(cols, dtype=int)
                self.weights[L][p][rows, :size] = net.weights[l]
                self.biases[L][p, 0, :size] = net.biases[l]
                cols.extend(range(int(starts[L]), int(starts[L]) + size))
        self.P = P

    def activate(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 3 or X.shape[0] != self.P or X.shape[2] != self.n_inputs:
            raise ValueError(f"NetworkBatch.activate takes inputs of shape ({self.P}, B, {self.n_inputs}); got {X.shape}")
        hidden = ACTIVATIONS[self.hidden_activation]
        v = X
        last = len(self.weights) - 1
        for l, (w, b) in enumerate(zip(self.weights, self.biases)):
            out = np.matmul(v, w) + b
            if l == last:
                return ACTIVATIONS[self.output_activation](out)
            v = np.concatenate([v, hidden(out)], axis=2)
        raise AssertionError("unreachable")


def stack(networks: list[Network]) -> NetworkBatch:
    """Pad ``networks`` into one :class:`NetworkBatch` (see its docstring)."""
    return NetworkBatch(list(networks))
