"""Networks stacked for whole generations: :class:`NetworkBatch` (see the package docstring; :func:`~ggp_agents.network.stacking.stack` makes one)."""

from __future__ import annotations

import numpy as np

from ggp_agents.network.activations import ACTIVATIONS, TANH_SIGMOIDS
from ggp_agents.network.single import Network
from ggp_envs import compiled

__all__ = ["NetworkBatch", "NetworkRows"]


class NetworkBatch:
    """P networks padded to one layout; ``activate(X)`` maps ``(P, B, n_in)`` to ``(P, B, n_out)``.

    Layer ``l`` of the batch holds layer ``l`` of every network (zero-padded to the largest);
    a network with fewer hidden layers gets empty ones, and its output layer is moved to the
    end, which changes nothing since outputs read only from earlier columns. Padded columns have
    zero outgoing weights, so they never affect a real node, and the forward pass sums in the
    order of :meth:`Network.activate` (package docstring): the outputs equal each network's own,
    bit for bit. :meth:`select` picks networks (with repeats) without re-stacking.

    If any network is recurrent the batch is (``recurrent`` holds the weights from the previous
    step's node values, in the batch's layout): the caller keeps a state array from
    :meth:`initial_state`, one column per row of the pass, passes it to every :meth:`activate` /
    :meth:`activate_columns` (it is updated in place), selects its columns when it selects rows,
    and reads one row's state in its network's own layout with :meth:`row_state`.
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
        recurrent = any(net.recurrent for net in networks)
        n_state = sum(sizes)
        self.recurrent = [np.zeros((P, n_state, size)) for size in sizes] if recurrent else None
        node_index = [None] * P  # per network: the batch state index of each of its own state values
        groups: dict[tuple, list[int]] = {}  # networks of one shape are placed together
        for p, net in enumerate(networks):
            groups.setdefault((tuple(w.shape for w in net.weights), bool(net.recurrent)), []).append(p)
        for (shapes, has_recurrent), ps in groups.items():
            members = [networks[p] for p in ps]
            # column map: network column -> batch column
            cols = list(range(self.n_inputs))
            k = len(shapes)
            for l, (_, size) in enumerate(shapes):
                L = l if l < k - 1 else len(sizes) - 1
                self.weights[L][np.ix_(ps, cols, range(size))] = np.stack([net.weights[l] for net in members])
                self.biases[L][ps, 0, :size] = np.stack([net.biases[l] for net in members])
                cols.extend(range(int(starts[L]), int(starts[L]) + size))
            index = np.asarray(cols[self.n_inputs :], dtype=np.intp) - self.n_inputs
            for p in ps:
                node_index[p] = index
            if has_recurrent:
                for l, (_, size) in enumerate(shapes):
                    L = l if l < k - 1 else len(sizes) - 1
                    self.recurrent[L][np.ix_(ps, index, range(size))] = np.stack([net.recurrent[l] for net in members])
        self.node_index = node_index if recurrent else None
        self._prepare()

    @classmethod
    def from_arrays(cls, n_inputs, n_outputs, hidden_activation, output_activation, sizes, weights, biases, recurrent, node_index) -> "NetworkBatch":
        """A batch from arrays already in its layout (the attributes of the same names), unchecked: for
        builders that place every value themselves (:func:`~ggp_agents.network.stacking.stack`, :meth:`select`)."""
        out = object.__new__(cls)
        out.n_inputs, out.n_outputs = n_inputs, n_outputs
        out.hidden_activation, out.output_activation = hidden_activation, output_activation
        out.sizes, out.weights, out.biases, out.recurrent, out.node_index = list(sizes), weights, biases, recurrent, node_index
        out._prepare()
        return out

    def _prepare(self) -> None:
        """Derived arrays: the number of networks, bias starts and the non-zero columns, feature-major."""
        self.P = self.weights[0].shape[0]
        self._starts = [w.shape[1] for w in self.weights]
        # Feature-major layout: a row per (network, input) pair on the last axis, so every
        # operation runs along one long contiguous axis. -0.0 biases become +0.0 (package docstring).
        self._bias0 = [np.ascontiguousarray(b[:, 0, :].T) + 0.0 for b in self.biases]  # (size, P)
        self._cols = []  # per layer: the columns with a non-zero weight in some network
        self._wt = []  # per layer: their weights, (n_cols, size, P)
        for w in self.weights:
            cols = np.flatnonzero(np.any(w != 0, axis=(0, 2)))
            # a slice where the columns are consecutive (a view, not a copy, of the values)
            self._cols.append(slice(int(cols[0]), int(cols[-1]) + 1) if cols.size and cols[-1] - cols[0] + 1 == cols.size else cols.tolist())
            self._wt.append(np.ascontiguousarray(w[:, cols, :].transpose(1, 2, 0)))
        self._rcols, self._rwt = [], []  # the same for the recurrent weights, over the state values
        for r in self.recurrent or ():
            rows = np.flatnonzero(np.any(r != 0, axis=(0, 2)))
            self._rcols.append(rows.tolist())
            self._rwt.append(np.ascontiguousarray(r[:, rows, :].transpose(1, 2, 0)))
        self._expanded = {}  # B -> (weights repeated B times along the row axis, term buffers): see _layout
        # The weighted sums as a compiled kernel (ggp_envs.compiled), the same floats as the numpy code of _forward:
        # per layer, its columns and recurrent sources as index arrays.
        self._sums = compiled.kernel(_layer_sums) if compiled.ENABLED else None
        self._col_index = [np.arange(c.start, c.stop) if isinstance(c, slice) else np.asarray(c, dtype=np.intp) for c in self._cols]
        self._rcol_index = [np.asarray(c, dtype=np.intp) for c in self._rcols]

    # Read by compiled callers (ggp_agents.evaluation.guess), feature-major as the forward pass lays them out.
    @property
    def layer_starts(self) -> list[int]:
        """Each layer's first node row (the node values before it are its possible inputs)."""
        return list(self._starts)

    @property
    def column_indices(self) -> list[np.ndarray]:
        """Per layer, the node rows it reads (those with a non-zero weight in some network), increasing."""
        return list(self._col_index)

    @property
    def column_weights(self) -> list[np.ndarray]:
        """Per layer, ``(n_cols, size, P)``: the weight of each column read into each node, per network."""
        return list(self._wt)

    @property
    def column_biases(self) -> list[np.ndarray]:
        """Per layer, ``(size, P)``: each node's bias per network (``-0.0`` made ``+0.0``)."""
        return list(self._bias0)

    def _layout(self, B: int) -> tuple:
        """Per layer for ``B`` inputs per network: the weights repeated B times along the row axis,
        and a buffer for the layer's terms whose first row holds the biases (see :meth:`_forward`)."""
        if B not in self._expanded:
            self._expanded.clear()  # one B at a time is what callers use
            weights = self._wt if B == 1 else [np.repeat(w, B, axis=-1) for w in self._wt]
            rweights = self._rwt if B == 1 else [np.repeat(r, B, axis=-1) for r in self._rwt]
            terms = []
            for l, (b, w) in enumerate(zip(self._bias0, weights)):
                n_rec = rweights[l].shape[0] if rweights else 0
                t = np.empty((w.shape[0] + n_rec + 1, *b.shape[:1], b.shape[1] * B))
                t[0] = b if B == 1 else np.repeat(b, B, axis=-1)
                terms.append(t)
            self._expanded[B] = (weights, rweights, terms)
        return self._expanded[B]

    def select(self, index) -> "NetworkBatch":
        """The batch of networks ``index`` (an int array; repeats allowed), in that order."""
        index = np.asarray(index, dtype=np.intp)
        if index.ndim != 1 or index.size == 0:
            raise ValueError(f"select takes a non-empty 1-D array of network indices, got shape {index.shape}")
        if index.min() < 0 or index.max() >= self.P:
            raise ValueError(f"select: network indices must be in 0..{self.P - 1}")
        return NetworkBatch.from_arrays(
            self.n_inputs, self.n_outputs, self.hidden_activation, self.output_activation, self.sizes,
            [w[index] for w in self.weights], [b[index] for b in self.biases],
            None if self.recurrent is None else [r[index] for r in self.recurrent],
            None if self.node_index is None else [self.node_index[i] for i in index.tolist()],
        )

    def initial_state(self, rows: int) -> np.ndarray | None:
        """The state of ``rows`` episodes at their start (every node 0.0), shape ``(n_nodes, rows)``
        in the batch's layout; None for a feed-forward batch."""
        return None if self.recurrent is None else np.zeros((sum(self.sizes), rows))

    def row_state(self, column: np.ndarray, p: int) -> list[float]:
        """One row's state (a column of a state array) in network ``p``'s own layout, for
        :meth:`Network.activate` or the plain-Python passes."""
        return column[self.node_index[p]].tolist()

    def _check_state(self, state, rows: int) -> None:
        if self.recurrent is not None and (state is None or state.shape != (sum(self.sizes), rows)):
            got = None if state is None else state.shape
            raise ValueError(f"a recurrent NetworkBatch needs a state of shape ({sum(self.sizes)}, {rows}) (initial_state); got {got}")

    def activate(self, X, state: np.ndarray | None = None) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 3 or X.shape[0] != self.P or X.shape[2] != self.n_inputs:
            raise ValueError(f"NetworkBatch.activate takes inputs of shape ({self.P}, B, {self.n_inputs}); got {X.shape}")
        P, B = X.shape[:2]
        self._check_state(state, P * B)
        v = np.empty((self.n_inputs + sum(self.sizes), P * B))  # row p * B + b: network p, input b
        v[: self.n_inputs] = X.reshape(P * B, self.n_inputs).T
        if self._sums is not None:
            return self._forward_compiled(v, self._wt, self._rwt, self._bias0, state, np.repeat(np.arange(P), B)).T.reshape(P, B, self.n_outputs)
        return self._forward(v, self._layout(B), state).T.reshape(P, B, self.n_outputs)

    def activate_columns(self, V, B: int, state: np.ndarray | None = None) -> np.ndarray:
        """:meth:`activate` with inputs and outputs feature-major: ``V`` of shape ``(n_inputs, P * B)``
        (column ``p * B + b``: network ``p``, input ``b``) gives outputs ``(n_outputs, P * B)``.

        The same floats as :meth:`activate`, without transposing the inputs and outputs.
        """
        V = np.asarray(V)
        if V.shape != (self.n_inputs, self.P * B):
            raise ValueError(f"NetworkBatch.activate_columns takes inputs of shape ({self.n_inputs}, {self.P * B}); got {V.shape}")
        self._check_state(state, self.P * B)
        v = np.empty((self.n_inputs + sum(self.sizes), self.P * B))
        v[: self.n_inputs] = V
        if self._sums is not None:
            return self._forward_compiled(v, self._wt, self._rwt, self._bias0, state, np.repeat(np.arange(self.P), B))
        return self._forward(v, self._layout(B), state)

    def _forward(self, v: np.ndarray, layout: tuple, state: np.ndarray | None = None) -> np.ndarray:
        """Fill the node rows of ``v`` (inputs in its first rows) layer by layer; the outputs ``(n_outputs, R)``.

        ``layout``: per layer, the weights of every row of the pass, ``(n_cols, size, R)``, the
        recurrent ones, and the term buffers whose first row holds the biases (:meth:`_layout`,
        :class:`NetworkRows`). A recurrent batch adds each node's recurrent terms after its
        feed-forward ones, from ``state`` (the previous step's node values), and writes this
        step's into it at the end.
        """
        hidden = ACTIVATIONS[self.hidden_activation]
        weights, rweights, buffers = layout
        R = v.shape[1]
        last = len(self.weights) - 1
        for l, (start, size, cols, wt, terms) in enumerate(zip(self._starts, self.sizes, self._cols, weights, buffers)):
            if rweights:
                n_ff = wt.shape[0]
                if size * R > 1:
                    np.multiply(state[self._rcols[l]][:, None, :], rweights[l], out=terms[1 + n_ff :])
                    np.multiply(v[cols][:, None, :], wt, out=terms[1 : 1 + n_ff])
                    out = np.add.reduce(terms, axis=0)
                else:
                    out = terms[0].copy()
                    for term in v[cols][:, None, :] * wt:
                        out += term
                    for term in state[self._rcols[l]][:, None, :] * rweights[l]:
                        out += term
                if l == last:
                    out = ACTIVATIONS[self.output_activation](out, out=out)
                    state[:-size] = v[self.n_inputs : start]
                    state[-size:] = out
                    return out
                v[start : start + size] = hidden(out)
                continue
            if size * R > 1:
                # The bias (row 0 of the buffer), then every value * weight product of the layer,
                # rounded once each; then one sum over the first axis, which numpy adds in order,
                # term after term, since it is not the fast axis (pairwise summation is used only
                # along the fast axis): the order of Network.activate (package docstring;
                # tests/agents/test_batched.py checks it).
                np.multiply(v[cols][:, None, :], wt, out=terms[1:])
                if l == last:
                    out = np.add.reduce(terms, axis=0)
                    return ACTIVATIONS[self.output_activation](out, out=out)
                node = v[start : start + size]
                np.add.reduce(terms, axis=0, out=node)
                hidden(node, out=node)
            else:  # one value: the first axis would be the fast one, so add term by term
                out = terms[0].copy()
                for term in v[cols][:, None, :] * wt:
                    out += term
                if l == last:
                    return ACTIVATIONS[self.output_activation](out)
                v[start : start + size] = hidden(out)
        raise AssertionError("unreachable")

    def activate_owned(self, V, owner) -> np.ndarray:
        """Outputs ``(n_outputs, C)`` for inputs ``V`` of shape ``(n_inputs, C)``, column ``c`` by network
        ``owner[c]`` (any count of columns per network, in any order): the floats of :meth:`activate_columns`."""
        owner = np.asarray(owner, dtype=np.intp)
        V = np.asarray(V)
        if V.ndim != 2 or V.shape[0] != self.n_inputs or owner.shape != (V.shape[1],):
            raise ValueError(f"NetworkBatch.activate_owned takes inputs ({self.n_inputs}, C) and C network indices; got {V.shape}, {owner.shape}")
        if self.recurrent is not None:
            raise ValueError("activate_owned is for feed-forward batches (a recurrent one needs each row's state)")
        if self._sums is None:
            return self.select(owner).activate_columns(V, 1)
        v = np.empty((self.n_inputs + sum(self.sizes), owner.size))
        v[: self.n_inputs] = V
        return self._forward_compiled(v, self._wt, self._rwt, self._bias0, None, owner)

    def _forward_compiled(self, v, weights, rweights, biases, state, owner: np.ndarray) -> np.ndarray:
        """:meth:`_forward` with each layer's weighted sums made by one compiled kernel, the activations by numpy.

        ``weights``, ``rweights`` and ``biases`` (``(size, P)`` per layer) hold one column per network;
        column ``c`` of ``v`` is network ``owner[c]``'s.

        A sigmoid written through tanh (:data:`~ggp_agents.network.activations.TANH_SIGMOIDS`) is split: the
        kernel multiplies the sums by the slope, ``np.tanh`` runs in place, and the next layer's kernel
        finishes those rows (``* 0.5 + 0.5``) before reading them (the output layer's are finished here):
        the same operations as the numpy activation, one numpy call per layer.
        """
        R = v.shape[1]
        last = len(self.weights) - 1
        done = self.n_inputs  # rows of v below which every value is final (the inputs are)
        for l, (start, size, wt, bias) in enumerate(zip(self._starts, self.sizes, weights, biases)):
            if rweights:
                rstate, rcols, rw = state, self._rcol_index[l], rweights[l]
            else:
                rstate, rcols, rw = _FEED_FORWARD
            name = self.output_activation if l == last else self.hidden_activation
            slope = TANH_SIGMOIDS.get(name)
            out = np.empty((size, R)) if l == last else v[start : start + size]
            self._sums(v, done, start, self._col_index[l], wt, bias, rstate, rcols, rw, out, slope is not None,
                       1.0 if slope is None else slope, owner)
            done = start
            if slope is None:
                ACTIVATIONS[name](out, out=out)
            else:
                np.tanh(out, out=out)
                if l == last:
                    out *= 0.5
                    out += 0.5
            if l == last:
                if rweights:
                    state[:-size] = v[self.n_inputs : start]
                    state[-size:] = out
                return out
            if slope is None:
                done = start + size
        raise AssertionError("unreachable")


def _layer_sums(v, done, start, cols, w, bias, rstate, rcols, rw, out, scaled, slope, owner):
    """One layer's sums, compiled (ggp_envs.compiled); column ``c`` of ``v`` is network ``owner[c]``'s.

    First rows ``done`` to ``start`` of ``v`` (the layers before, tanh values of a tanh sigmoid) are
    finished: ``* 0.5``, then ``+ 0.5``. Then ``out[i, c] = bias[i, p]``, ``+= v[cols[k], c] * w[k, i, p]``
    for k in order, then ``+= rstate[rcols[k], c] * rw[k, i, p]`` (``p = owner[c]``): each product and sum
    rounded once, in the order of the numpy code's ``np.add.reduce`` over the terms (the package
    docstring); then, if ``scaled``, ``out *= slope`` (the start of a tanh sigmoid).
    """
    R = v.shape[1]
    for r in range(done, start):
        row = v[r]
        for c in range(R):
            row[c] = row[c] * 0.5 + 0.5
    n, size = w.shape[0], w.shape[1]
    for i in range(size):
        o = out[i]
        b = bias[i]
        for c in range(R):
            o[c] = b[owner[c]]
        for k in range(n):
            src = v[cols[k]]
            wk = w[k, i]
            for c in range(R):
                o[c] += src[c] * wk[owner[c]]
        for k in range(rcols.size):
            src = rstate[rcols[k]]
            wk = rw[k, i]
            for c in range(R):
                o[c] += src[c] * wk[owner[c]]
        if scaled:
            for c in range(R):
                o[c] *= slope


_FEED_FORWARD = (np.zeros((1, 1)), np.zeros(0, dtype=np.intp), np.zeros((0, 1, 1)))  # a feed-forward layer's recurrent arguments


class NetworkRows:
    """The rows of a pass, row ``j`` computing network ``index[j]`` of ``batch``; which network a row
    computes can change between passes (:meth:`assign`).

    For an evaluator that keeps a fixed number of slots busy, each playing one episode after
    another, of any candidate: the weights are gathered per row once (``(n_cols, size, R)`` per
    layer, as :meth:`NetworkBatch.activate_columns` lays them out) and a new episode in a slot
    rewrites only that slot's column. The forward pass is the batch's, term for term, so every
    row's outputs are its network's own, bit for bit, whatever the other rows compute.
    """

    def __init__(self, batch: NetworkBatch, index):
        index = np.array(index, dtype=np.intp)
        if index.ndim != 1 or index.size == 0 or index.min() < 0 or index.max() >= batch.P:
            raise ValueError(f"NetworkRows takes a non-empty 1-D array of network indices in 0..{batch.P - 1}")
        self.batch, self.index, self.R = batch, index, index.size
        self._v = np.empty((batch.n_inputs + sum(batch.sizes), self.R))
        # Gathered per row for the numpy pass; a compiled pass reads the batch's own through index.
        gather = batch._sums is None
        self._weights = [w[:, :, index] for w in batch._wt] if gather else []
        self._rweights = [r[:, :, index] for r in batch._rwt] if gather else []
        self._terms = []
        for l, (b, w) in enumerate(zip(batch._bias0, self._weights)):
            n_rec = self._rweights[l].shape[0] if self._rweights else 0
            t = np.empty((w.shape[0] + n_rec + 1, b.shape[0], self.R))
            t[0] = b[:, index]
            self._terms.append(t)

    def assign(self, rows, networks) -> None:
        """Rows ``rows`` (distinct) compute networks ``networks`` from now on."""
        rows, networks = np.asarray(rows, dtype=np.intp), np.asarray(networks, dtype=np.intp)
        self.index[rows] = networks
        for w, src in zip(self._weights, self.batch._wt):
            w[:, :, rows] = src[:, :, networks]
        for r, src in zip(self._rweights, self.batch._rwt):
            r[:, :, rows] = src[:, :, networks]
        for t, b in zip(self._terms, self.batch._bias0):
            t[0][:, rows] = b[:, networks]

    def initial_state(self) -> np.ndarray | None:
        """Every row's state at an episode's start (:meth:`NetworkBatch.initial_state`); None if feed-forward."""
        return self.batch.initial_state(self.R)

    def activate_columns(self, V, state: np.ndarray | None = None) -> np.ndarray:
        """Outputs ``(n_outputs, R)`` for inputs ``V`` of shape ``(n_inputs, R)``, row ``j`` by network ``index[j]``."""
        batch = self.batch
        if V.shape != (batch.n_inputs, self.R):
            raise ValueError(f"NetworkRows.activate_columns takes inputs of shape ({batch.n_inputs}, {self.R}); got {V.shape}")
        batch._check_state(state, self.R)
        v = self._v
        v[: batch.n_inputs] = V
        if batch._sums is not None:
            return batch._forward_compiled(v, batch._wt, batch._rwt, batch._bias0, state, self.index)
        return batch._forward(v, (self._weights, self._rweights, self._terms), state)
