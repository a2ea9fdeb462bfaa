"""Episodes played many steps per call: actions guessed ahead, checked by the exact forward pass.

A lockstep step costs a few numpy and kernel calls per network layer however few episodes are
left, and late in training a few long episodes of deep networks are most of the steps. Played
one step at a time, each step waits for numpy's ``np.tanh`` (whose SIMD results differ from libm's,
so a kernel cannot compute them itself). So the last episodes of a generation on Flappy Bird's
vector env go by rounds of up to :data:`ROUND` steps each:

1. **Guess** (one compiled call): each episode goes on from its sub-env's state, on copies,
   with the game's own compiled step (:func:`ggp_envs.vector.flappy_bird.bird_step`) and a
   forward pass whose activations are libm's; it records each step's observation and action.
2. **Check** (one exact forward pass over every recorded observation at once,
   :meth:`NetworkBatch.activate_owned`, the serial backend's floats): the exact action of each
   recorded step. An episode's guesses are right up to its first wrong one, whose exact action is
   now known.
3. **Play** (one compiled call, :meth:`FlappyBirdVectorEnv.replay`): each sub-env takes the exact
   actions up to and including its first wrong guess, each only if the sub-env's observation
   before it is the one the action was computed for (so a guess from a diverging step can never be
   played); rewards are added to the returns in step order.

Every action played is the exact network's on the true observation, so the episodes are the
serial backend's, bit for bit; the guesses decide only how many steps a round plays. Feed-forward
networks only (a recurrent state would carry a guessed activation into later steps).
"""

from __future__ import annotations

import math

import numpy as np

from ggp_agents.evaluation.core import check_time
from ggp_agents.evaluation.rollout import argmax0
from ggp_agents.network import NetworkBatch
from ggp_agents.network.activations import TANH_SIGMOIDS
from ggp_envs import compiled
from ggp_envs.vector.flappy_bird import PIPE_TOUCH_X, bird_observation, bird_step

__all__ = ["ROUND", "guessed_rounds"]

#: Steps an episode goes at most per round.
ROUND = 128

_KINDS = {"identity": 0, "tanh": 2, "relu": 3, "clamped": 4}  # else 1: a tanh sigmoid (TANH_SIGMOIDS)


def guessed_rounds(envs, net: NetworkBatch, slots: np.ndarray, totals: np.ndarray, start: int, finish) -> int:
    """Play sub-envs ``slots`` of the Flappy Bird vector env ``envs`` to their episodes' ends, slot ``j``
    with network ``j`` of the feed-forward batch ``net`` (see the module docstring); ``totals[j]`` is its
    return so far (updated in place). ``finish(j, terminated, truncated)`` is called when slot ``j``'s
    episode ends. Returns the steps played."""
    slots = np.asarray(slots, dtype=np.intp).copy()
    layers = _pack(net)
    guess = compiled.kernel(_guess_kernel)
    view = envs.kernel_view()
    live = np.arange(slots.size)  # positions in slots (and rows of net) still playing
    played = 0
    while live.size:
        check_time()  # a run's time budget (ggp_agents.evaluation.core), once a round
        n = live.size
        G = np.zeros((n, ROUND, net.n_inputs), dtype=np.float32)
        A = np.zeros((n, ROUND), dtype=np.int64)
        L = np.zeros(n, dtype=np.int64)
        guess(*view, slots[live], live, *layers, start, G, A, L)
        T = int(L.max())
        recorded = np.arange(T) < L[:, None]  # (n, T): the steps guessed
        V = G[:, :T][recorded].T.astype(np.float64)  # row by row, step by step
        E = np.zeros((n, T), dtype=np.int64)
        E[recorded] = argmax0(net.activate_owned(V, np.repeat(live, L))) + start
        wrong = (A[:, :T] != E) & recorded
        lengths = np.where(wrong.any(axis=1), wrong.argmax(axis=1) + 1, L)
        returns = totals[live].copy()
        steps, terminated, truncated = envs.replay(slots[live], np.ascontiguousarray(E), G, lengths, returns)
        totals[live] = returns
        played += int(steps.sum())
        if not steps.all():
            raise RuntimeError("guessed rounds: a sub-env's observation differs from the compiled guess's on the first step "
                               "(a stale numba cache? delete the __pycache__ folders of ggp_envs and ggp_agents)")
        ended = terminated | truncated
        for k in np.flatnonzero(ended).tolist():
            finish(int(live[k]), bool(terminated[k]), bool(truncated[k]))
        live = live[~ended]
    return played


def _pack(net: NetworkBatch) -> tuple:
    """The batch's layers as flat arrays for :func:`_guess_kernel`: per layer its first node row, size,
    column count and offsets into the concatenated columns, weights (network-major: ``(P, n_cols, size)``,
    so one network's are together) and biases ``(P, size)``; then the hidden and output activations
    (kind, slope)."""
    cols = [np.asarray(c, dtype=np.int64) for c in net.column_indices]
    weights = [w.transpose(2, 0, 1) for w in net.column_weights]
    biases = [b.T for b in net.column_biases]
    meta = np.zeros((len(cols), 6), dtype=np.int64)
    c_off = w_off = b_off = 0
    for l, (c, w, b) in enumerate(zip(cols, weights, biases)):
        meta[l] = (net.layer_starts[l], net.sizes[l], c.size, c_off, w_off, b_off)
        c_off, w_off, b_off = c_off + c.size, w_off + w.size, b_off + b.size
    flat = lambda arrays, dtype: np.concatenate([a.ravel() for a in arrays]).astype(dtype) if arrays else np.zeros(0, dtype)  # noqa: E731
    kinds = []
    for name in (net.hidden_activation, net.output_activation):
        kinds += [_KINDS.get(name, 1), TANH_SIGMOIDS.get(name, 1.0)]
    return (meta, flat(cols, np.int64), flat(weights, np.float64), flat(biases, np.float64), net.n_inputs + sum(net.sizes), net.P,
            int(kinds[0]), float(kinds[1]), int(kinds[2]), float(kinds[3]))


@compiled.helper
def _activation(x, kind, slope):
    if kind == 1:
        return math.tanh(x * slope) * 0.5 + 0.5
    if kind == 2:
        return math.tanh(x)
    if kind == 3:
        return x if x > 0.0 else 0.0
    if kind == 4:
        return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)
    return x


def _guess_kernel(state, pipes, obs, cur, row, table, size, n_pipes, gravity, flap, speed, spacing, dx2, elapsed, max_steps,
                  slots, nets, meta, cols, weights, biases, n_values, P, hidden_kind, hidden_slope, out_kind, out_slope,
                  start, G, A, L):
    """Step 1 of a round (module docstring), compiled: slot ``slots[j]`` plays network ``nets[j]`` on copies of its state."""
    n_layers = meta.shape[0]
    n_in = G.shape[2]
    v = np.zeros(n_values)
    for j in range(slots.size):
        i, p = slots[j], nets[j]
        y, vy, x, lo, hi = state[0, i], state[1, i], state[2, i], pipes[i, 0], pipes[i, 1]
        o3, o4, o6, o7 = obs[3, i], obs[4, i], obs[6, i], obs[7, i]
        c, el = cur[i], elapsed[i]
        length = G.shape[1]
        for t in range(G.shape[1]):
            o0, o1, o2, o5 = bird_observation(y, vy, x, dx2)
            g = G[j, t]
            g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7] = o0, o1, o2, o3, o4, o5, o6, o7
            for k in range(n_in):
                v[k] = g[k]
            best, action = 0.0, 0
            for l in range(n_layers):
                first, n_nodes, n_cols, c_off, w_off, b_off = meta[l, 0], meta[l, 1], meta[l, 2], meta[l, 3], meta[l, 4], meta[l, 5]
                kind, slope = (out_kind, out_slope) if l == n_layers - 1 else (hidden_kind, hidden_slope)
                for q in range(n_nodes):
                    s = biases[b_off + p * n_nodes + q]
                    w0 = w_off + p * n_cols * n_nodes + q
                    for k in range(n_cols):
                        s += v[cols[c_off + k]] * weights[w0 + k * n_nodes]
                    value = _activation(s, kind, slope)
                    v[first + q] = value
                    if l == n_layers - 1 and (q == 0 or value > best or (value != value and best == best)):
                        best, action = value, q
            A[j, t] = action + start
            y, vy, x, dead = bird_step(y, vy, x, lo, hi, action + start != 0, gravity, flap, speed)
            el += 1
            if dead or (max_steps >= 0 and el >= max_steps):
                length = t + 1
                break
            if x < PIPE_TOUCH_X:
                x += spacing
                c += 1
                k = row[i] * size + (c - n_pipes)
                lo, hi, o3, o4, o6, o7 = table[k, 0], table[k, 1], table[k, 2], table[k, 3], table[k, 4], table[k, 5]
                if c > size - n_pipes:
                    length = t + 1
                    break
        L[j] = length
