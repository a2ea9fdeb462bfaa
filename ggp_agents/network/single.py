"""The one network type every algorithm compiles to: :class:`Network` (see the package docstring)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ggp_agents.network.activations import ACTIVATIONS, check_activation

__all__ = ["Network"]


@dataclass(frozen=True, eq=False)
class Network:
    """A compiled network (see the package docstring for the layout and the recurrent update).

    ``weights[l]`` has shape ``(n_inputs + sizes of layers before l, size_l)`` and ``biases[l]``
    shape ``(size_l,)``; ``recurrent`` is empty (feed-forward) or holds one ``(n_nodes, size_l)``
    array per layer, the weights from the previous step's node values. ``node_keys`` names every
    column of ``v`` after the inputs (genome node ids for NEAT, ``(layer, index)`` labels for
    CNE); it is for drawings, not for computing.

    A recurrent network's caller keeps its state: ``state = net.initial_state()`` at an episode's
    start, then ``net.activate(x, state)`` each step (the state is updated in place). Without a
    state, ``activate`` computes an episode's first step.
    """

    n_inputs: int
    n_outputs: int
    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    hidden_activation: str = "neat_sigmoid"
    output_activation: str = "neat_sigmoid"
    node_keys: tuple = field(default=())
    recurrent: tuple = field(default=())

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
        if self.recurrent:
            if len(self.recurrent) != len(self.weights):
                raise ValueError(f"a recurrent Network needs one recurrent array per layer ({len(self.weights)}), got {len(self.recurrent)}")
            for i, (r, w) in enumerate(zip(self.recurrent, self.weights)):
                if r.shape != (self.n_nodes, w.shape[1]):
                    raise ValueError(f"layer {i}: recurrent weights {r.shape} do not fit {self.n_nodes} state values and {w.shape[1]} nodes")

    @classmethod
    def prechecked(cls, n_inputs, n_outputs, weights, biases, hidden_activation, output_activation, node_keys, recurrent) -> "Network":
        """A Network from arrays that fit by construction, without :meth:`__post_init__`'s checks.

        For compilers that build every array themselves (:func:`ggp_agents.neat.genome.compile_genome`:
        the checks were a tenth of its time); anything else, above all data read from a file, goes
        through ``Network(...)``, which checks. The same fields as the constructor, all required."""
        net = object.__new__(cls)
        net.__dict__.update(
            n_inputs=n_inputs, n_outputs=n_outputs, weights=weights, biases=biases, hidden_activation=hidden_activation,
            output_activation=output_activation, node_keys=node_keys, recurrent=recurrent,
        )
        return net

    @property
    def is_recurrent(self) -> bool:
        """Whether the network has recurrent weights (and so a state between steps)."""
        return bool(self.recurrent)

    def initial_state(self) -> list[float] | None:
        """The state at an episode's start (every node 0.0), or None for a feed-forward network."""
        return [0.0] * self.n_nodes if self.recurrent else None

    @property
    def n_nodes(self) -> int:
        """Hidden plus output nodes."""
        return sum(w.shape[1] for w in self.weights)

    @property
    def n_connections(self) -> int:
        """Non-zero weights, recurrent ones included."""
        return int(sum(np.count_nonzero(w) for w in self.weights) + sum(np.count_nonzero(r) for r in self.recurrent))

    def _check_width(self, X: np.ndarray) -> None:
        if X.shape[-1] != self.n_inputs:
            raise ValueError(f"network expects {self.n_inputs} inputs, got an input of shape {X.shape}")

    @cached_property
    def plan(self) -> tuple:
        """Per layer, per node: ``(bias + 0.0, ((column, weight), ...))`` over its non-zero weights in column order.

        What :meth:`activate` computes with, in plain Python floats; the batched evaluators'
        plain-Python passes read it too (``ggp_agents.evaluation.rollout.activate_rows``).
        """
        layers = []
        for w, b in zip(self.weights, self.biases):
            nodes = []
            for k in range(w.shape[1]):
                col = w[:, k]
                nz = np.flatnonzero(col)
                nodes.append((float(b[k]) + 0.0, tuple(zip(nz.tolist(), col[nz].tolist()))))
            layers.append(tuple(nodes))
        return tuple(layers)

    @cached_property
    def recurrent_plan(self) -> tuple | None:
        """Per layer, per node: ``((state index, weight), ...)`` over its non-zero recurrent weights in
        state order (added after the :attr:`plan` terms); None for a feed-forward network."""
        if not self.recurrent:
            return None
        layers = []
        for r in self.recurrent:
            nodes = []
            for k in range(r.shape[1]):
                col = r[:, k]
                nz = np.flatnonzero(col)
                nodes.append(tuple(zip(nz.tolist(), col[nz].tolist())))
            layers.append(tuple(nodes))
        return tuple(layers)

    @cached_property
    def _rows(self) -> tuple:
        """Per layer, the columns with a non-zero weight (what :meth:`activate_batch` adds)."""
        return tuple(np.flatnonzero(np.any(w != 0, axis=1)).tolist() for w in self.weights)

    def __reduce__(self):
        """Pickled as its fields with every float64 array in one buffer: what a process or Ray worker
        receives each generation, 3-5x faster to pickle and 2-4x to unpickle than the arrays one by
        one (``benchmarks/scaling.py``). The cached plans are left out: rebuilt where they are used."""
        fields = (self.n_inputs, self.n_outputs, self.hidden_activation, self.output_activation, self.node_keys)
        arrays = self.weights + self.biases + self.recurrent
        if all(a.dtype == np.float64 for a in arrays):
            blob = b"".join(a.tobytes() for a in arrays)
            return _unpickle_packed, (*fields, tuple(a.shape for a in arrays), len(self.recurrent), blob)
        return _unpickle, (*fields, self.weights, self.biases, self.recurrent)

    def activate(self, x, state: list | None = None) -> np.ndarray:
        """Outputs for one input vector of length ``n_inputs``; a recurrent network reads and updates
        ``state`` (a list from :meth:`initial_state`), or, without one, computes an episode's first step."""
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (self.n_inputs,):
            if x.ndim != 1:
                raise ValueError(f"activate takes one input vector of length {self.n_inputs}; got shape {x.shape} (use activate_batch)")
            self._check_width(x)
        if self.recurrent:
            return self._activate_recurrent(x.tolist(), self.initial_state() if state is None else state)
        # A hot path (trainers call it once per env step): the sums in plain Python floats (the same
        # rounded multiplies and adds as numpy's), over the connections only; see the package docstring.
        plan = self.plan
        v = x.tolist()
        hidden = ACTIVATIONS[self.hidden_activation]
        for nodes in plan[:-1]:
            pre = []
            for s, conns in nodes:
                for j, w in conns:
                    s += v[j] * w
                pre.append(s)
            v += hidden(np.array(pre, dtype=np.float64)).tolist()
        pre = []
        for s, conns in plan[-1]:
            for j, w in conns:
                s += v[j] * w
            pre.append(s)
        return ACTIVATIONS[self.output_activation](np.array(pre, dtype=np.float64))

    def _activate_recurrent(self, v: list, state: list) -> np.ndarray:
        """:meth:`activate` of a recurrent network: the feed-forward terms, then the previous step's."""
        hidden = ACTIVATIONS[self.hidden_activation]
        plan, rplan = self.plan, self.recurrent_plan
        last = len(plan) - 1
        for d, (nodes, rnodes) in enumerate(zip(plan, rplan)):
            pre = []
            for (s, conns), rconns in zip(nodes, rnodes):
                for j, w in conns:
                    s += v[j] * w
                for j, w in rconns:
                    s += state[j] * w
                pre.append(s)
            if d == last:
                out = ACTIVATIONS[self.output_activation](np.array(pre, dtype=np.float64))
                state[:] = v[self.n_inputs :] + out.tolist()
                return out
            v += hidden(np.array(pre, dtype=np.float64)).tolist()
        raise AssertionError("unreachable")

    def activate_batch(self, X, state: np.ndarray | None = None) -> np.ndarray:
        """Outputs of shape ``(B, n_outputs)`` for inputs of shape ``(B, n_inputs)``; a recurrent
        network reads and updates ``state``, shape ``(B, n_nodes)`` (None: all 0.0, an episode's first step)."""
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2:
            raise ValueError(f"activate_batch takes inputs of shape (B, {self.n_inputs}); got {X.shape}")
        self._check_width(X)
        hidden = ACTIVATIONS[self.hidden_activation]
        B = X.shape[0]
        v = np.empty((B, self.n_inputs + self.n_nodes))
        v[:, : self.n_inputs] = X
        start, last = self.n_inputs, len(self.weights) - 1
        if self.recurrent and state is None:
            state = np.zeros((B, self.n_nodes))
        if self.recurrent and state.shape != (B, self.n_nodes):
            raise ValueError(f"activate_batch takes a state of shape ({B}, {self.n_nodes}); got {state.shape}")
        recurrent = zip(self.recurrent, self._recurrent_rows) if self.recurrent else ((None, ()) for _ in self.weights)
        for i, (w, b, rows, (r, rrows)) in enumerate(zip(self.weights, self.biases, self._rows, recurrent)):
            size = w.shape[1]
            if B * size > 1:  # the bias, then the products in column order, summed in order (see NetworkBatch._forward)
                terms = np.empty((len(rows) + len(rrows) + 1, B, size))
                terms[0] = b + 0.0
                np.multiply(v[:, rows].T[:, :, None], w[rows][:, None, :], out=terms[1 : len(rows) + 1])
                if rrows:
                    np.multiply(state[:, rrows].T[:, :, None], r[rrows][:, None, :], out=terms[len(rows) + 1 :])
                out = np.add.reduce(terms, axis=0)
            else:
                out = np.empty((B, size))
                out[:] = b + 0.0
                term = np.empty_like(out)
                for j in rows:
                    np.multiply(v[:, j, None], w[j], out=term)
                    out += term
                for j in rrows:
                    np.multiply(state[:, j, None], r[j], out=term)
                    out += term
            if i == last:
                out = ACTIVATIONS[self.output_activation](out)
                if self.recurrent:
                    state[:, :-size] = v[:, self.n_inputs : start]
                    state[:, -size:] = out
                return out
            v[:, start : start + w.shape[1]] = hidden(out)
            start += w.shape[1]
        raise AssertionError("unreachable")

    @cached_property
    def _recurrent_rows(self) -> tuple:
        """Per layer, the state values with a non-zero recurrent weight."""
        return tuple(np.flatnonzero(np.any(r != 0, axis=1)).tolist() for r in self.recurrent)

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
            **({"recurrent": [r.tolist() for r in self.recurrent]} if self.recurrent else {}),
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
            n_nodes = widths - n_in
            recurrent = tuple(np.asarray(r, dtype=np.float64).reshape(n_nodes, len(b)) for r, b in zip(d.get("recurrent", ()), d["biases"]))
            network = cls(
                n_inputs=n_in,
                n_outputs=int(d["n_outputs"]),
                weights=weights,
                biases=tuple(np.asarray(b, dtype=np.float64) for b in d["biases"]),
                hidden_activation=d.get("hidden_activation", "neat_sigmoid"),
                output_activation=d.get("output_activation", "neat_sigmoid"),
                node_keys=tuple(tuple(k) if isinstance(k, list) else k for k in d.get("node_keys", ())),
                recurrent=recurrent,
            )
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"not a valid network description: {e}") from e
        for part in ("weights", "biases", "recurrent"):
            for i, array in enumerate(getattr(network, part)):
                if not np.isfinite(array).all():
                    raise ValueError(f"field 'network.{part}[{i}]' holds NaN or infinite values; a network's weights must be finite numbers")
        return network


def _unpickle(n_inputs, n_outputs, hidden_activation, output_activation, node_keys, weights, biases, recurrent) -> Network:
    return Network.prechecked(n_inputs, n_outputs, weights, biases, hidden_activation, output_activation, node_keys, recurrent)


def _unpickle_packed(n_inputs, n_outputs, hidden_activation, output_activation, node_keys, shapes, n_recurrent, blob) -> Network:
    """A :class:`Network` from :meth:`Network.__reduce__`'s buffer: each array a view of one copy of it."""
    flat = np.frombuffer(blob, dtype=np.float64).copy()
    arrays, at = [], 0
    for shape in shapes:
        size = math.prod(shape)
        arrays.append(flat[at : at + size].reshape(shape))
        at += size
    layers = (len(shapes) - n_recurrent) // 2
    return _unpickle(n_inputs, n_outputs, hidden_activation, output_activation, node_keys, tuple(arrays[:layers]),
                     tuple(arrays[layers : 2 * layers]), tuple(arrays[2 * layers :]))
