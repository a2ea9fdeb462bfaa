"""Whole-generation evaluation: every candidate's K episodes in lockstep, one network pass per step.

:class:`BatchedBackend` keeps the evaluator contract of
:class:`~ggp_agents.evaluation.SerialBackend` (``name``, ``evaluate(networks, seeds) ->
EvalResult``, ``close()``) and gives the same fitnesses and step counts, bit for bit. For a
generation of P networks and K seeds it plays all P * K episodes at once:

1. **Vector phase.** One vector env of P * K sub-envs; sub-env ``r = p * K + k`` plays network
   ``p`` from ``reset(seed=seeds[k])``. Each step makes one forward pass of a
   :class:`~ggp_agents.network.NetworkBatch` over all P networks, fed the vector env's
   observations feature-major (:meth:`NetworkBatch.activate_columns`), and one step of the
   vector env (its unchecked ``_step``: the actions are in range by construction). A sub-env
   whose episode ends is masked from then on (and not autoreset); it never counts a second
   episode. When half the rows computed are finished, the batch is cut down to the live ones
   (:meth:`NetworkBatch.select`), so the network costs what the live episodes need.
2. **Tail.** A vector env costs about the same per step whether 450 or 5 of its sub-envs are
   still playing, so when at most ``tail`` episodes are left (a few long survivors) each goes on
   in a single env of its own, given the sub-env's whole state by ``GameVectorEnv.export``
   (random generator included), and is played to its end as
   :func:`~ggp_agents.evaluation.run_episode` does, but unwrapped (the time limit counted here)
   and with the networks' sums in plain Python floats, one activation call per layer for all
   rows (:func:`_activate_rows`).

Why the fitnesses are exactly the serial ones: the vector env reproduces the single env bit for
bit (ggp's batched games are tested for parity; see ``ggp_envs.vector``); observations are the
same float32 values, encoded to float64 as :meth:`SpaceAdapter.encode` does; the batched forward
pass sums every node in the same order as :meth:`Network.activate` (``ggp_agents.network``); the
argmax of the same floats is the same action (:func:`_argmax0`: the first largest); rewards are
added to a float64 running total in step order, as ``total += float(reward)``; and a candidate's
fitness is ``math.fsum`` of its K episode fitnesses over K, as in
:func:`~ggp_agents.evaluation.evaluate_candidate`.

**Which envs have a vector form.** Only vector envs that reproduce the single env exactly and seed
each sub-env on its own: subclasses of ggp's ``GameVectorEnv`` (Flappy Bird, Pong, Snake),
registered as the id's ``vector_entry_point``, with a Box observation and a Discrete action
space. Gymnasium's ``CartPoleVectorEnv`` is not one: its ``reset`` takes one seed for all
sub-envs, so no sub-env can start as ``gym.make("CartPole-v1").reset(seed=s)`` does. Every other
env runs **on single envs in lockstep**: P * K envs made with ``gym.make`` (kept between
generations), stepped one after another but only while their episode lasts (a
``SyncVectorEnv`` would keep stepping the finished ones), with the same batched network pass
per step (plain-Python passes once :data:`PER_ROW` or fewer are left) and per-row action
decoding by the env's :class:`SpaceAdapter`; unwrapped where the wrappers are only
``gym.make``'s checks and time limit.

>>> from ggp_agents.batched import BatchedBackend                   # doctest: +SKIP
>>> backend = BatchedBackend(EnvTask("ggp/FlappyBird-v0"))          # doctest: +SKIP
>>> result = backend.evaluate(networks, seeds=[1, 2, 3])            # doctest: +SKIP
>>> backend.close()                                                 # doctest: +SKIP
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, TimeLimit

from ggp_agents.evaluation import EnvTask, EvalResult, EvaluationError, FitnessKeyError, resolve_env_id
from ggp_agents.network import ACTIVATIONS, Network, stack

__all__ = ["BatchedBackend", "TAIL", "exact_vector_class"]

#: Episodes left at which the vector phase hands the survivors to single envs (see the module
#: docstring): one vector step costs about as much as this many episodes stepped one by one in
#: Python (measured on Flappy Bird: 16 and 32 alike, 4 and 64 slower).
TAIL = 16

#: Rows on single envs at or below which plain-Python network passes (:func:`_activate_rows`)
#: are cheaper than one batched pass (the same floats either way).
PER_ROW = 16


def exact_vector_class(env_id: str):
    """The vector env class of ``env_id`` if it reproduces the single env exactly, else None.

    That is ggp's ``GameVectorEnv`` subclasses (parity-tested, one seed per sub-env); see the
    module docstring for why Gymnasium's own vector envs do not qualify.
    """
    spec = resolve_env_id(env_id)
    entry = spec.vector_entry_point
    if entry is None:
        return None
    from gymnasium.envs.registration import load_env_creator

    from ggp_envs.vector._base import GameVectorEnv

    cls = load_env_creator(entry) if isinstance(entry, str) else entry
    return cls if isinstance(cls, type) and issubclass(cls, GameVectorEnv) else None


def _argmax0(out: np.ndarray) -> np.ndarray:
    """``out.argmax(axis=0)`` for outputs ``(n_outputs, R)``: the first largest, or the first NaN."""
    if out.shape[0] > 8 or np.isnan(out).any():
        return out.argmax(axis=0)
    best, index = out[0], np.zeros(out.shape[1], dtype=np.int64)
    for k in range(1, out.shape[0]):
        better = out[k] > best  # strictly: a tie keeps the first
        index[better] = k
        best = np.maximum(best, out[k])
    return index


def _argmax_list(values: list) -> int:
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


def _plain_time_limit(env) -> tuple[bool, int | None]:
    """``(True, max_episode_steps or None)`` if ``env``'s wrappers are only Gymnasium's checks and time limit.

    Such an env can be stepped unwrapped with the time limit counted by the caller: the same
    values, without three wrapper calls per step. Any other wrapper: ``(False, None)``.
    """
    limit = None
    while isinstance(env, gym.Wrapper):
        if type(env) is TimeLimit:
            limit = env._max_episode_steps
        elif type(env) not in (OrderEnforcing, PassiveEnvChecker):
            return False, None
        env = env.env
    return True, limit


def _activate_rows(plans: list, inputs: list, hidden_activation: str, output_activation: str) -> np.ndarray:
    """Outputs ``(rows, n_outputs)`` of networks given by their ``Network._plan``, one input each.

    ``inputs``: one list of floats per row. The sums of :meth:`Network.activate` in plain Python floats, row by row, with each layer's
    activation applied once to all rows' values (elementwise, so the same floats as row by row).
    """
    hidden, output = ACTIVATIONS[hidden_activation], ACTIVATIONS[output_activation]
    values = [list(x) for x in inputs]  # extended with each row's hidden values
    depth = max(len(plan) for plan in plans) - 1  # hidden layers of the deepest network
    for d in range(depth):
        pre, counts = [], []
        for plan, v in zip(plans, values):
            if d < len(plan) - 1:
                for s, conns in plan[d]:
                    for j, w in conns:
                        s += v[j] * w
                    pre.append(s)
                counts.append(len(plan[d]))
            else:
                counts.append(0)
        act = hidden(np.array(pre, dtype=np.float64)).tolist()
        k = 0
        for v, n in zip(values, counts):
            if n:
                v += act[k : k + n]
                k += n
    pre = []
    for plan, v in zip(plans, values):
        for s, conns in plan[-1]:
            for j, w in conns:
                s += v[j] * w
            pre.append(s)
    return output(np.array(pre, dtype=np.float64).reshape(len(plans), -1))


def _missing_key(fitness_key: str, keys, where: str) -> FitnessKeyError:
    # the message of run_episode's
    return FitnessKeyError(f"fitness_key={fitness_key!r} is not in the final info of {where}: it has {sorted(keys) or 'no keys'}")


class _Generation:
    """One generation's bookkeeping: per-row running totals, steps and episode fitnesses.

    Row ``r = p * K + k`` is network ``p`` on seed ``seeds[k]``.
    """

    def __init__(self, networks: list[Network], seeds: list[int]):
        self.networks, self.seeds = networks, seeds
        self.P, self.K = len(networks), len(seeds)
        self.N = self.P * self.K
        self.network_of = np.repeat(np.arange(self.P), self.K)
        self.seed_of = [seeds[k] for k in np.tile(np.arange(self.K), self.P).tolist()]
        self.fitness = np.full(self.N, np.nan)  # each episode's fitness, once it has ended
        self.steps = 0

    def result(self) -> EvalResult:
        per_episode = self.fitness.reshape(self.P, self.K)
        # as evaluate_candidate: math.fsum over the K episodes in seed order, divided by K
        fitnesses = np.array([math.fsum(row) / self.K for row in per_episode.tolist()])
        return EvalResult(fitnesses, self.steps)


class BatchedBackend:
    """Evaluate a whole generation in lockstep in this process (see the module docstring).

    ``workers`` is accepted for the common backend signature and ignored: the batched backend
    runs in one process. ``tail`` is the number of episodes left at which the vector phase hands
    them to single envs (0: never; None: :data:`TAIL` for a vector form, else 0).
    """

    name = "batched"

    def __init__(self, task: EnvTask, workers: int | None = None, tail: int | None = None):
        if tail is not None and (isinstance(tail, bool) or not isinstance(tail, (int, np.integer)) or tail < 0):
            raise ValueError(f"invalid tail={tail!r}: expected an integer >= 0, or None for the default")
        self.task = task
        self.env, self.adapter = task.make()
        self._where = task.env_id if self.env.spec is None else self.env.spec.id
        adapter = self.adapter
        cls = exact_vector_class(task.env_id)
        if not (isinstance(adapter.observation_space, spaces.Box) and isinstance(adapter.action_space, spaces.Discrete)):
            cls = None
        self.vector_class = cls
        # The tail needs a vector env that hands its sub-envs over, and single envs stepped unwrapped.
        self._unwrap, self._limit = _plain_time_limit(self.env)
        exports = cls is not None and cls.supports_export() and self._unwrap
        if tail is None:
            tail = TAIL if exports else 0
        elif tail and cls is not None and not exports:
            raise ValueError(f"tail={tail} needs a vector env with export and a plain gym.make wrapper stack; {task.env_id} has not")
        self.tail = int(tail)
        self._vectors = {}  # sub-env count -> vector env, the two most recently used
        self._singles = [self.env]  # single envs for the tail and for envs without a vector form

    @property
    def vectorized(self) -> bool:
        """Whether this env is evaluated on its vector form (else on single envs in lockstep)."""
        return self.vector_class is not None

    # ------------------------------------------------------------------ contract
    def evaluate(self, networks: list[Network], seeds: list[int]) -> EvalResult:
        networks, seeds = list(networks), [int(s) for s in seeds]
        if not networks:
            return EvalResult(np.empty(0), 0)
        if not seeds:
            return EvalResult(np.full(len(networks), np.nan), 0)
        try:
            return self._evaluate(networks, seeds)
        except FitnessKeyError:
            raise
        except Exception as first:  # one retry on fresh envs, then report
            self._remake()
            try:
                return self._evaluate(networks, seeds)
            except FitnessKeyError:
                raise
            except Exception as e:
                raise EvaluationError(
                    f"evaluating a generation of {len(networks)} candidates on {self.task.env_id} with the batched backend "
                    f"failed twice: {e!r} (first: {first!r}); backend='serial' evaluates one candidate at a time and "
                    "names the one that fails"
                ) from e

    def close(self) -> None:
        """Close the envs (idempotent)."""
        envs, self._singles = self._singles, []
        envs, self._vectors = envs + list(self._vectors.values()), {}
        for env in envs:
            try:
                env.close()
            except Exception:
                pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------- phases
    def _evaluate(self, networks: list[Network], seeds: list[int]) -> EvalResult:
        gen = _Generation(networks, seeds)
        batch = stack(networks)
        a = self.adapter
        if (batch.n_inputs, batch.n_outputs) != (a.n_inputs, a.n_outputs):
            raise ValueError(
                f"the networks have {batch.n_inputs} inputs and {batch.n_outputs} outputs; "
                f"{self.task.env_id} needs {a.n_inputs} and {a.n_outputs}"
            )
        if self.vector_class is not None:
            rows, envs, obs, totals, elapsed = self._run_vector(gen, batch)
        else:
            rows = np.arange(gen.N)
            envs = self._single_envs(gen.N)
            obs = [env.reset(seed=gen.seed_of[r])[0] for env, r in zip(envs, rows.tolist())]
            totals, elapsed = [0.0] * gen.N, [0] * gen.N
        self._run_singles(gen, batch, rows.tolist(), envs, obs, totals, elapsed)
        return gen.result()

    def _run_vector(self, gen: _Generation, batch):
        """Play every row on the vector env until at most ``tail`` are left; move those to single envs."""
        envs = self._vector_env(gen.N)
        fitness_key, start = self.task.fitness_key, self.adapter._start
        obs, _ = envs.reset(seed=gen.seed_of)
        N, n_in = gen.N, self.adapter.n_inputs
        totals = np.zeros(N)  # running returns; a finished row's is recorded and then ignored
        alive = np.ones(N, dtype=np.bool_)  # rows whose episode is still on
        n_live = N
        net, computed = batch, None  # computed: the rows `net` computes (None: all, as (P, K))
        n_computed = N
        actions = np.full(N, start, dtype=np.int64)  # rows not computed keep a valid action
        t = 0
        while n_live > self.tail:
            V = obs.reshape(N, n_in).T  # feature-major; float32 values, as SpaceAdapter.encode gives them
            if computed is None:
                np.add(_argmax0(net.activate_columns(V, gen.K)), start, out=actions)
            else:
                actions[computed] = _argmax0(net.activate_columns(V[:, computed], 1)) + start
            t += 1
            # actions in range by construction; finished rows are ignored, so not reset
            obs, reward, terminated, truncated = envs._step(actions, autoreset=False)
            totals += reward  # the same float64 additions as run_episode's for the rows alive
            gen.steps += n_live
            ended = alive & (terminated | truncated)
            if ended.any():
                ended = np.flatnonzero(ended)
                if fitness_key is None:
                    gen.fitness[ended] = totals[ended]
                else:
                    info = envs._info()
                    mask = info.get("_" + fitness_key)
                    if fitness_key not in info or mask is None or not np.all(mask[ended]):
                        raise _missing_key(fitness_key, [k for k in info if not k.startswith("_")], self._where)
                    gen.fitness[ended] = np.asarray(info[fitness_key], dtype=np.float64)[ended]
                alive[ended] = False
                n_live -= ended.size
                if 0 < n_live <= n_computed // 2:  # compute only the live rows
                    computed = np.flatnonzero(alive)
                    net = batch.select(gen.network_of[computed])
                    n_computed = n_live
        # the tail: each live row goes on in a single env given its state (GameVectorEnv.export)
        live = np.flatnonzero(alive)
        singles = self._single_envs(live.size)
        for env, r in zip(singles, live.tolist()):
            envs.export(r, env.unwrapped)
        return live, singles, list(obs[live]), totals[live].tolist(), [t] * live.size

    def _run_singles(self, gen: _Generation, batch, rows: list[int], envs: list, obs: list, totals: list[float], elapsed: list[int]) -> None:
        """Play ``rows`` to their ends on their single envs ``envs`` from ``obs``, in lockstep.

        ``elapsed[i]``: the steps row ``rows[i]``'s episode has run. With more than
        :data:`PER_ROW` rows left, one batched network pass per step; with fewer, each row's
        network runs in plain Python floats (:func:`_activate_rows`). Envs whose wrappers are
        only Gymnasium's checks and time limit are stepped unwrapped, the time limit counted
        here: the same values, without the wrappers' cost per step.
        """
        adapter, fitness_key = self.adapter, self.task.fitness_key
        encode, decode = adapter.encode, adapter.decode
        discrete = isinstance(adapter.action_space, spaces.Discrete)
        start = adapter._start if discrete else 0
        limit = self._limit
        steppers = [env.unwrapped.step if self._unwrap else env.step for env in envs]
        flat = adapter._flat_box

        def as_list(o) -> list:  # what encode gives, as floats (a flat Box's float32 -> float64 is exact)
            return o.tolist() if flat and type(o) is np.ndarray and o.ndim == 1 else encode(o).tolist()

        obs = [as_list(o) for o in obs]
        plans = [gen.networks[gen.network_of[r]]._plan for r in rows]
        net, computed = None, []  # the batch over `computed` rows, remade when half have ended
        while rows:
            if len(rows) > PER_ROW:
                if net is None or len(rows) <= len(computed) // 2:
                    computed = list(rows)
                    net = batch.select(gen.network_of[computed])
                    position = [0] * gen.N
                    for i, r in enumerate(computed):
                        position[r] = i
                x = np.zeros((len(computed), 1, adapter.n_inputs))
                x[[position[r] for r in rows], 0] = obs
                out = net.activate(x)[[position[r] for r in rows], 0, :]
                actions = (out.argmax(axis=1) + start).tolist() if discrete else [decode(y) for y in out]
            else:
                out = _activate_rows(plans, obs, batch.hidden_activation, batch.output_activation)
                actions = [_argmax_list(y) + start for y in out.tolist()] if discrete else [decode(y) for y in out]
            keep = []
            for i, (r, step, a) in enumerate(zip(rows, steppers, actions)):
                o, reward, terminated, truncated, info = step(a)
                totals[i] += float(reward)
                elapsed[i] += 1
                gen.steps += 1
                if limit is not None and elapsed[i] >= limit:
                    truncated = True  # as TimeLimit
                if terminated or truncated:
                    if fitness_key is None:
                        gen.fitness[r] = totals[i]
                    elif fitness_key not in info:
                        raise _missing_key(fitness_key, info, self._where)
                    else:
                        gen.fitness[r] = float(info[fitness_key])
                else:
                    obs[i] = as_list(o)
                    keep.append(i)
            if len(keep) < len(rows):
                rows, steppers, obs, totals, elapsed, plans = (
                    [seq[i] for i in keep] for seq in (rows, steppers, obs, totals, elapsed, plans)
                )

    # --------------------------------------------------------------------- envs
    def _vector_env(self, n: int):
        """A vector env of ``n`` sub-envs; the last two sizes are kept (a generation's, and one-candidate evaluations')."""
        envs = self._vectors.pop(n, None)
        if envs is None:
            try:
                envs = gym.make_vec(
                    self.task.env_id.split(":")[-1], num_envs=n, vectorization_mode="vector_entry_point", **self.task.env_kwargs
                )
            except (TypeError, ValueError) as e:
                raise ValueError(f"cannot make the vector form of {self.task.env_id} with arguments {self.task.env_kwargs!r}: {e}") from None
        while len(self._vectors) > 1:
            self._vectors.pop(next(iter(self._vectors))).close()
        self._vectors[n] = envs  # the most recent last
        return envs

    def _single_envs(self, n: int) -> list:
        while len(self._singles) < n:
            self._singles.append(self.task.make()[0])
        return self._singles[:n]

    def _remake(self) -> None:
        """Close every env and start again from one fresh single env."""
        self.close()
        self.env, self.adapter = self.task.make()
        self._singles = [self.env]
