"""The one lockstep rollout core: rows of episodes played side by side, one policy call per step.

Every evaluator that plays more than one episode at a time is a thin layer over :func:`lockstep`:
the batched backend's single envs and its tail (:mod:`ggp_agents.evaluation.batched`), the
serial episode as its one-row case (:func:`ggp_agents.evaluation.serial.run_episode`) and
self-play's matches (:mod:`ggp_agents.selfplay.matches`). The core fixes, once, what makes their
results agree bit for bit:

- **rows**: each row is one episode, named by an integer the caller chose; only the rows still
  playing are stepped (a finished row is never stepped again, nor reset);
- **the policy**: one call per step for all rows still playing, ``act(rows, observations)``,
  which returns one action per row (a batched network pass, or plain-Python passes);
- **the order of the sums**: each row's return is a float64 total to which every reward is
  added in step order (``total += float(reward)``), as a one-episode loop adds them;
- **the time limit**: a row whose episode has run ``limit`` steps is truncated, as Gymnasium's
  ``TimeLimit`` does (for envs stepped unwrapped);
- **the end**: ``finish(row, total, steps, info)`` when a row's episode ends, where the caller
  records its fitness (:func:`~ggp_agents.evaluation.core.episode_fitness`);
- **the time budget**: before each step, :func:`~ggp_agents.evaluation.core.check_time` (a run's
  ``time_limit`` cuts a generation between two steps).

It also holds the pieces the batched policies share: :func:`argmax0` and :func:`argmax_list`
(the first largest, as ``np.argmax``) and :func:`activate_rows` (networks' sums in plain Python
floats, for a few rows, recurrent ones with their states), and :class:`Episodes`, a
generation's per-episode bookkeeping.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ggp_agents.evaluation.core import EvalResult, check_time
from ggp_agents.network import ACTIVATIONS, Network
from ggp_agents.network.wire import Packed, unpack
from ggp_envs import compiled

__all__ = ["Episodes", "activate_rows", "argmax0", "argmax_list", "lockstep"]


def lockstep(
    rows: Sequence[int],
    steps: Sequence[Callable],
    observations: Sequence,
    act: Callable[[list, list], list],
    finish: Callable[[int, float, int, dict], None],
    *,
    totals: Sequence[float] | None = None,
    elapsed: Sequence[int] | None = None,
    limit: int | None = None,
    convert: Callable | None = None,
) -> int:
    """Play ``rows`` to their ends in lockstep; the env steps taken.

    ``steps[i]`` steps row ``rows[i]``'s episode (``env.step``: an action to ``(obs, reward,
    terminated, truncated, info)``); ``observations[i]`` is its current observation; ``totals``
    and ``elapsed`` its return so far and the steps it has run (default: 0). Each step calls
    ``act(rows, observations)`` for the rows still playing, then steps each of them in order.
    ``convert``, if given, is applied to every observation once, before ``act`` sees it.
    """
    rows, steps = list(rows), list(steps)
    obs = list(observations) if convert is None else [convert(o) for o in observations]
    totals = [0.0] * len(rows) if totals is None else list(totals)
    elapsed = [0] * len(rows) if elapsed is None else list(elapsed)
    taken = 0
    while rows:
        check_time()
        actions = act(rows, obs)
        keep = []
        for i, (r, step, a) in enumerate(zip(rows, steps, actions)):
            o, reward, terminated, truncated, info = step(a)
            totals[i] += float(reward)
            elapsed[i] += 1
            if limit is not None and elapsed[i] >= limit:
                truncated = True  # as TimeLimit
            if terminated or truncated:
                finish(r, totals[i], elapsed[i], info)
            else:
                obs[i] = o if convert is None else convert(o)
                keep.append(i)
        taken += len(rows)
        if len(keep) < len(rows):
            rows, steps, obs, totals, elapsed = ([seq[i] for i in keep] for seq in (rows, steps, obs, totals, elapsed))
    return taken


# ----------------------------------------------------------------------------- policies
def argmax0(out: np.ndarray) -> np.ndarray:
    """``out.argmax(axis=0)`` for outputs ``(n_outputs, R)``: the first largest, or the first NaN."""
    if compiled.ENABLED:
        index = np.empty(out.shape[1], dtype=np.int64)
        compiled.kernel(_argmax0_kernel)(out, index)
        return index
    if out.shape[0] > 8 or np.isnan(out).any():
        return out.argmax(axis=0)
    best, index = out[0], np.zeros(out.shape[1], dtype=np.int64)
    for k in range(1, out.shape[0]):
        better = out[k] > best  # strictly: a tie keeps the first
        index[better] = k
        best = np.maximum(best, out[k])
    return index


def _argmax0_kernel(out, index):
    """:func:`argmax0` compiled (ggp_envs.compiled): per column the first largest, or the first NaN."""
    for j in range(out.shape[1]):
        best, at = out[0, j], 0
        if best == best:
            for k in range(1, out.shape[0]):
                x = out[k, j]
                if x != x:  # NaN
                    at = k
                    break
                if x > best:
                    best, at = x, k
        index[j] = at


def argmax_list(values: list) -> int:
    """``np.argmax`` of a list of floats: the index of the first largest, or of the first NaN."""
    best, index = values[0], 0
    if best != best:
        return 0
    for k in range(1, len(values)):
        v = values[k]
        if v != v:
            return k
        if v > best:
            best, index = v, k
    return index


def activate_rows(networks: list[Network], inputs: list, states: list | None = None) -> np.ndarray:
    """Outputs ``(rows, n_outputs)`` of ``networks``, one input each, as their :meth:`Network.activate` gives them.

    ``inputs``: one list of floats per row; ``states``: per row the state list of a recurrent
    network (updated in place) or None, or None for feed-forward rows only. The sums in plain
    Python floats, row by row, over :attr:`Network.plan` (then :attr:`Network.recurrent_plan`),
    with each layer's activation applied once to all rows' values (elementwise, so the same
    floats as row by row). The networks share their activations.
    """
    first = networks[0]
    hidden, output = ACTIVATIONS[first.hidden_activation], ACTIVATIONS[first.output_activation]
    plans = [n.plan for n in networks]
    rplans = [None] * len(networks) if states is None else [n.recurrent_plan for n in networks]
    values = [list(x) for x in inputs]  # extended with each row's hidden values
    depth = max(len(plan) for plan in plans) - 1  # hidden layers of the deepest network
    for d in range(depth + 1):
        pre, counts = [], []
        for plan, rplan, v, state in zip(plans, rplans, values, states or values):
            layer = d if d < len(plan) - 1 else len(plan) - 1 if d == depth else None
            if layer is None:
                counts.append(0)
                continue
            if rplan is None:
                for s, conns in plan[layer]:
                    for j, w in conns:
                        s += v[j] * w
                    pre.append(s)
            else:
                for (s, conns), rconns in zip(plan[layer], rplan[layer]):
                    for j, w in conns:
                        s += v[j] * w
                    for j, w in rconns:
                        s += state[j] * w
                    pre.append(s)
            counts.append(len(plan[layer]))
        if d == depth:
            out = output(np.array(pre, dtype=np.float64).reshape(len(plans), -1))
            if states is not None:
                for x, v, state, y, rplan in zip(inputs, values, states, out.tolist(), rplans):
                    if rplan is not None:
                        state[:] = v[len(x) :] + y
            return out
        act = hidden(np.array(pre, dtype=np.float64)).tolist()
        k = 0
        for v, n in zip(values, counts):
            if n:
                v += act[k : k + n]
                k += n
    raise AssertionError("unreachable")


# ------------------------------------------------------------------------- bookkeeping
class Episodes:
    """A generation's episodes: row ``r = p * K + k`` is network ``p`` on seed ``seeds[k]``.

    ``fitness[r]`` is set when row ``r``'s episode ends; ``steps`` counts the env steps taken.
    """

    def __init__(self, networks: list[Network] | Packed, seeds: list[int]):
        self._networks, self.seeds = networks, seeds
        self.P, self.K = len(networks), len(seeds)
        self.N = self.P * self.K
        self.network_of = np.repeat(np.arange(self.P), self.K)
        self.seed_of = [seeds[k] for k in np.tile(np.arange(self.K), self.P).tolist()]
        self.fitness = np.full(self.N, np.nan)
        self.steps = 0

    @property
    def networks(self) -> list[Network]:
        """The networks, unpacked on first use where they came as a packed chunk (:mod:`ggp_agents.network.wire`)."""
        if isinstance(self._networks, Packed):
            self._networks = unpack(self._networks)
        return self._networks

    def result(self) -> EvalResult:
        """Each network's fitness as ``evaluate_candidate`` gives it: ``math.fsum`` of its K
        episode fitnesses in seed order, divided by K."""
        per_episode = self.fitness.reshape(self.P, self.K)
        return EvalResult(np.array([math.fsum(row) / self.K for row in per_episode.tolist()]), self.steps)
