"""Whole-generation evaluation: every candidate's K episodes in lockstep, one network pass per step.

:class:`BatchedBackend` keeps the backend contract (``name``, ``evaluate(networks, seeds) ->
EvalResult``, ``close()``) and gives the serial backend's fitnesses and step counts, bit for
bit. For a generation of P networks and K seeds it plays all P * K episodes at once:

1. **Vector phase** (envs with an exact vector form, :func:`ggp_agents.envs.exact_vector_class`).
   The P * K episodes (episode ``r = p * K + k``: network ``p`` from ``reset(seed=seeds[k])``)
   queue for the ``W = min(P * K, width)`` slots of one vector env (full occupancy): slot ``j``
   plays one episode after another, and when its episode ends the next queued one starts in it
   (``GameVectorEnv.restart`` with that episode's seed; its return and recurrent state start
   again from 0). Each step makes one forward pass over the slots, each computing its
   episode's network (:class:`~ggp_agents.network.NetworkRows`: the weights gathered per slot,
   a new episode rewrites its slot's column), fed the vector env's observations
   feature-major, and one ``advance`` of the vector env (the actions are in range by
   construction). Once the queue is empty, a slot whose episode ends is masked from then on
   (and not reset); when half the slots computed are finished, the pass is cut down to the
   live ones (:meth:`NetworkBatch.select`). The default :data:`WIDTH` is larger than a
   generation usually is, so all its episodes start at once: measured on Flappy Bird, a step
   costs ~100 us of numpy calls plus well under 1 us per slot, so fewer, wider steps win; the
   queue bounds the vector env's size (and memory) for generations of more than WIDTH episodes.
   With the compiled kernels (:mod:`ggp_envs.compiled`), the vector env's step, observation, the
   network's weighted sums and the argmax are numba kernels and numpy computes only the
   activations' ``np.tanh``, one call per layer and step: the same floats.
2. **Guessed rounds** (Flappy Bird's vector env with the compiled kernels, feed-forward networks).
   Once the queue is empty and at most :data:`GUESS_TAIL` episodes are left, they go on where they
   are in rounds of up to a hundred steps per call, each action guessed ahead by a compiled pass
   and played only once the exact forward pass agrees (:mod:`ggp_agents.evaluation.guess`); phase 3
   is then not needed.
3. **Single envs**, on the lockstep core (:func:`~ggp_agents.evaluation.rollout.lockstep`). A
   vector env costs about the same per step whether 450 or 5 of its sub-envs are still playing,
   so when at most ``tail`` episodes are left each goes on in a single env of its own, given the
   sub-env's whole state by ``GameVectorEnv.export`` (random generator included). One batched
   network pass per step while more than :data:`PER_ROW` rows play, plain-Python passes
   (:func:`~ggp_agents.evaluation.rollout.activate_rows`) below; envs whose wrappers are only
   ``gym.make``'s checks and time limit are stepped unwrapped, the time limit counted by the core.
4. **Slots of single envs** (envs without a vector form and a Discrete action space, more than
   :data:`PER_ROW` episodes). The P * K episodes queue for :data:`SLOTS` single envs made with
   ``gym.make`` (kept between generations), as in the vector phase: slot ``j`` plays one episode
   after another (``reset(seed=...)`` of the next queued one), each step one batched pass over
   the slots (:class:`~ggp_agents.network.NetworkRows`, a new episode rewrites its slot's
   column) and one step of each live slot's env; the last :data:`PER_ROW` episodes go on in
   phase 3. Not P * K envs at once: each env keeps memory of its own (a pymunk space for the
   platformer), and stepped in turn hundreds of them outgrow the cache (a platformer step costs
   about 3x more among 450 envs than among 32). Other envs without a vector form play phase 3
   from the start.

Every phase checks the run's time budget once per step
(:func:`~ggp_agents.evaluation.core.check_time`; the single envs through the lockstep core).

Why the fitnesses are exactly the serial ones: the vector env reproduces the single env bit for
bit (parity-tested in ``ggp_envs``); observations are the same float32 values, read as float64
as :meth:`SpaceAdapter.encode` does; the batched forward pass sums every node in the order of
:meth:`Network.activate` (``ggp_agents.network``); the argmax of the same floats is the same
action (the first largest); rewards are added to a float64 running total in step order; and a
candidate's fitness is ``math.fsum`` of its K episode fitnesses over K (:class:`Episodes`).

>>> from ggp_agents.evaluation.batched import BatchedBackend             # doctest: +SKIP
>>> backend = BatchedBackend(EnvTask("ggp/FlappyBird-v0"))               # doctest: +SKIP
>>> result = backend.evaluate(networks, seeds=[1, 2, 3])                 # doctest: +SKIP
>>> backend.close()                                                      # doctest: +SKIP
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ggp_agents.envs import exact_vector_class, make_vector_env, plain_time_limit
from ggp_agents.evaluation.core import EnvTask, EvalResult, EvaluationError, FitnessKeyError, check_time, episode_fitness, missing_fitness_key
from ggp_agents.evaluation.rollout import Episodes, activate_rows, argmax0, argmax_list, lockstep
from ggp_agents.network import Network, NetworkRows, stack
from ggp_agents.network.wire import Packed
from ggp_envs import compiled

__all__ = ["BatchedBackend", "GUESS_TAIL", "PER_ROW", "SLOTS", "TAIL", "WIDTH"]

#: Episodes left at which the vector phase hands the survivors to single envs (see the module
#: docstring): one vector step costs about as much as this many episodes stepped one by one in
#: Python (measured on Flappy Bird: 16 and 32 alike, 4 and 64 slower).
TAIL = 16

#: Episodes left at which the vector phase goes on in guessed rounds instead (see the module docstring), when
#: it can: the compiled kernels, Flappy Bird's vector env, feed-forward networks. Measured on the recorded
#: generations of benchmarks/batched_replay.py: 64 to 220 alike, 16 and all-at-once slower.
GUESS_TAIL = 128

#: Slots of the vector env (see the module docstring): a generation of N episodes plays on
#: min(N, WIDTH) sub-envs, each starting the next queued episode when its own ends. Measured on
#: Flappy Bird (benchmarks/RESULTS.md, "Full occupancy"): all episodes at once is as fast as or
#: faster than any narrower queue up to N = 4,500 (0.45x at 64 slots, 0.8x at 256 for N = 450;
#: 0.96x at 2,048 for N = 4,500), so the queue starts past 4,096 episodes.
WIDTH = 4096

#: Rows on single envs at or below which plain-Python network passes are cheaper than one
#: batched pass (the same floats either way).
PER_ROW = 16

#: Single envs an env without a vector form plays a generation on, each playing one queued
#: episode after another (measured on the platformer, benchmarks/RESULTS.md: a step of one of
#: 450 pymunk envs stepped in turn costs about 3x one of 32, as their memory outgrows the cache).
SLOTS = 32


class BatchedBackend:
    """Evaluate a whole generation in lockstep in this process (see the module docstring).

    ``workers`` is accepted for the common backend signature and ignored: the batched backend
    runs in one process. ``tail`` is the number of episodes left at which the vector phase hands
    them to guessed rounds where those apply, else to single envs (0: never; None:
    :data:`GUESS_TAIL` for guessed rounds, :data:`TAIL` for single envs, 0 without a vector form);
    ``width`` the vector env's slots at most (None: :data:`WIDTH`). A generation whose evaluation raises is
    evaluated once more on fresh envs (counted in ``retries``), then reported.
    """

    name = "batched"

    def __init__(self, task: EnvTask, workers: int | None = None, tail: int | None = None, width: int | None = None):
        if tail is not None and (isinstance(tail, bool) or not isinstance(tail, (int, np.integer)) or tail < 0):
            raise ValueError(f"invalid tail={tail!r}: expected an integer >= 0, or None for the default")
        if width is not None and (isinstance(width, bool) or not isinstance(width, (int, np.integer)) or width < 1):
            raise ValueError(f"invalid width={width!r}: expected an integer >= 1, or None for the default ({WIDTH})")
        self.width = WIDTH if width is None else int(width)
        self.slots = SLOTS
        self.task = task
        self.env, self.adapter = task.make()
        self._where = task.env_id if self.env.spec is None else self.env.spec.id
        adapter = self.adapter
        self.vectorized = task.env.vector and isinstance(adapter.observation_space, spaces.Box) and adapter.discrete
        # The tail needs a vector env that hands its sub-envs over, and single envs stepped unwrapped.
        self._unwrap, self._limit = plain_time_limit(self.env)
        exports = self.vectorized and self._unwrap and exact_vector_class(task.env_id).supports_export()
        self._default_tail = tail is None  # then GUESS_TAIL for generations that play the tail in guessed rounds
        if tail is None:
            tail = TAIL if exports else 0
        elif tail and self.vectorized and not exports:
            raise ValueError(f"tail={tail} needs a vector env with export and a plain gym.make wrapper stack; {task.env_id} has not")
        self.tail = int(tail)
        self._vectors = {}  # sub-env count -> vector env, the two most recently used
        self._singles = [self.env]  # single envs for the tail and for envs without a vector form
        self.retries = 0  # generations evaluated again after a failure, since the backend was made
        if compiled.ENABLED and adapter.discrete:
            self._prepare_kernels()

    def _prepare_kernels(self) -> None:
        """Load the compiled kernels now (or compile them, on a first run) rather than in the first
        generation (about 0.3 s from the cache, a whole short run's generation in a fresh process
        worker): with a vector env, two episodes of a zero network and a vector step; else a pass of
        two zero networks over two rows and its argmax (best effort: a failure shows again, with its
        cause, when evaluating)."""
        a = self.adapter
        zero = Network(a.n_inputs, a.n_outputs, (np.zeros((a.n_inputs, a.n_outputs)),), (np.zeros(a.n_outputs),))
        try:
            if self.vectorized:  # the vector phase's network pass and argmax, its step and observation
                self._evaluate([zero, zero], [0])
                self._vector_env(2).advance(np.full(2, a.start, dtype=np.int64))
            else:  # single envs in lockstep: the network pass and argmax alone
                rows = NetworkRows(stack([zero, zero]), [0, 1])
                argmax0(rows.activate_columns(np.zeros((a.n_inputs, 2)), rows.initial_state()))
        except Exception:
            pass

    # ------------------------------------------------------------------ contract
    def evaluate(self, networks: list[Network] | Packed, seeds: list[int]) -> EvalResult:
        """Each network's fitness over ``seeds`` (``networks``: a list, or a chunk :func:`~ggp_agents.network.wire.pack`
        made, as a process or Ray worker receives it)."""
        networks = networks if isinstance(networks, Packed) else list(networks)
        seeds = [int(s) for s in seeds]
        if not networks:
            return EvalResult(np.empty(0), 0)
        if not seeds:
            return EvalResult(np.full(len(networks), np.nan), 0)
        try:
            return self._evaluate(networks, seeds)
        except FitnessKeyError:
            raise
        except Exception as first:  # one retry on fresh envs, then report
            self.retries += 1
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
    def _evaluate(self, networks: list[Network] | Packed, seeds: list[int]) -> EvalResult:
        gen = Episodes(networks, seeds)
        batch = stack(networks)
        a = self.adapter
        if (batch.n_inputs, batch.n_outputs) != (a.n_inputs, a.n_outputs):
            raise ValueError(
                f"the networks have {batch.n_inputs} inputs and {batch.n_outputs} outputs; "
                f"{self.task.env_id} needs {a.n_inputs} and {a.n_outputs}"
            )
        if self.vectorized:
            rows, envs, obs, totals, elapsed, states = self._run_vector(gen, batch)
        elif a.discrete and gen.N > PER_ROW:
            rows, envs, obs, totals, elapsed, states = self._run_slots(gen, batch)
        else:
            rows = list(range(gen.N))
            envs = self._single_envs(gen.N)
            obs = [env.reset(seed=gen.seed_of[r])[0] for env, r in zip(envs, rows)]
            totals, elapsed, states = None, None, None
        if rows:
            self._run_singles(gen, batch, rows, envs, obs, totals, elapsed, states)
        return gen.result()

    def _run_vector(self, gen: Episodes, batch):
        """Play every episode on a vector env of ``min(N, width)`` slots, each slot starting the next
        queued episode when its own ends, until the queue is empty and at most ``tail`` are left;
        move those to single envs."""
        N = gen.N
        W = min(N, self.width)
        envs = self._vector_env(W)
        fitness_key, start = self.task.fitness_key, self.adapter.start
        seed_of, network_of = gen.seed_of, gen.network_of
        obs, _ = envs.reset(seed=seed_of[:W])
        episode = np.arange(W)  # the episode (row of gen) each slot plays
        queued = W  # the next episode to start
        rows = NetworkRows(batch, network_of[:W])  # slot j computes its episode's network
        totals = np.zeros(W)  # running returns; a finished slot's is recorded and then ignored
        alive = np.ones(W, dtype=np.bool_)  # slots whose episode is still on
        n_live = W
        net, computed = None, None  # once the queue is empty: the live slots' own batch and the slots it computes
        n_computed = W
        actions = np.full(W, start, dtype=np.int64)  # slots not computed keep a valid action
        S = rows.initial_state()  # recurrent networks' states, a column per slot computed; None if feed-forward
        guesses = self._guesses(envs, batch)
        tail = GUESS_TAIL if guesses and self._default_tail else self.tail
        while queued < N or n_live > tail:
            check_time()
            V = obs.T  # feature-major; float32 values, as SpaceAdapter.encode gives them
            if computed is None:
                np.add(argmax0(rows.activate_columns(V, S)), start, out=actions)
            else:
                actions[computed] = argmax0(net.activate_columns(V[:, computed], 1, S)) + start
            # actions in range by construction; finished slots are ignored, so not reset
            reward, terminated, truncated = envs.advance(actions)
            totals += reward  # the same float64 additions as a one-episode loop's for the slots alive
            gen.steps += n_live
            ended = alive & (terminated | truncated)
            if ended.any():
                ended = np.flatnonzero(ended)
                if fitness_key is None:
                    gen.fitness[episode[ended]] = totals[ended]
                else:
                    info = envs.current_info()
                    mask = info.get("_" + fitness_key)
                    if fitness_key not in info or mask is None or not np.all(mask[ended]):
                        raise missing_fitness_key(fitness_key, info, self._where)
                    gen.fitness[episode[ended]] = np.asarray(info[fitness_key], dtype=np.float64)[ended]
                if queued < N:  # the next episodes start in the first slots freed
                    new = ended[: N - queued]
                    ended = ended[new.size :]
                    episodes = np.arange(queued, queued + new.size)
                    queued += new.size
                    episode[new] = episodes
                    totals[new] = 0.0
                    envs.restart(new, [seed_of[e] for e in episodes.tolist()])
                    rows.assign(new, network_of[episodes])
                    if S is not None:
                        S[:, new] = 0.0  # a new episode's state
                if ended.size:
                    alive[ended] = False
                    n_live -= ended.size
                    if queued == N and 0 < n_live <= n_computed // 2:  # compute only the live slots
                        live = np.flatnonzero(alive)
                        if S is not None:  # their states come along
                            S = S[:, live if computed is None else np.searchsorted(computed, live)]
                        computed = live
                        net = batch.select(network_of[episode[computed]])
                        n_computed = n_live
            obs = envs.observation()
        live = np.flatnonzero(alive)
        if guesses and live.size:  # the tail in rounds of guessed steps (ggp_agents.evaluation.guess)
            self._run_guessed(gen, batch, envs, live, episode[live], totals[live])
            return [], [], [], [], [], None
        # the tail: each live slot's episode goes on in a single env given its state (GameVectorEnv.export)
        singles = self._single_envs(live.size)
        elapsed = [envs.export(j, env.unwrapped) for env, j in zip(singles, live.tolist())]
        states = None
        if S is not None:  # each episode's state, in its network's own layout
            at = live if computed is None else np.searchsorted(computed, live)
            states = [batch.row_state(S[:, j], p) for j, p in zip(at.tolist(), network_of[episode[live]].tolist())]
        return episode[live].tolist(), singles, list(obs[live]), totals[live].tolist(), elapsed, states

    def _guesses(self, envs, batch) -> bool:
        """Whether the tail plays in guessed rounds: compiled kernels, a vector env that replays, feed-forward networks."""
        return compiled.ENABLED and hasattr(envs, "replay") and batch.recurrent is None

    def _run_guessed(self, gen: Episodes, batch, envs, slots: np.ndarray, episodes: np.ndarray, totals: np.ndarray) -> None:
        from ggp_agents.evaluation.guess import guessed_rounds

        fitness_key = self.task.fitness_key

        def finish(j: int, terminated: bool, truncated: bool) -> None:
            if fitness_key is None:
                gen.fitness[episodes[j]] = totals[j]
                return
            info = envs.current_info()
            if fitness_key not in info or not info.get("_" + fitness_key, np.zeros(1, bool))[slots[j]]:
                raise missing_fitness_key(fitness_key, info, self._where)
            gen.fitness[episodes[j]] = float(np.asarray(info[fitness_key], dtype=np.float64)[slots[j]])

        net = batch.select(gen.network_of[episodes])
        gen.steps += guessed_rounds(envs, net, slots, totals, self.adapter.start, finish)

    def _run_slots(self, gen: Episodes, batch):
        """Envs without a vector form: play every episode on ``min(N, slots)`` single envs, each
        starting the next queued episode when its own ends, one batched network pass over the
        slots per step, until the queue is empty and at most :data:`PER_ROW` are left; those go on
        in :meth:`_run_singles`. (Hundreds of envs stepped in turn are slower per step than a few
        dozen: each keeps its own memory, a pymunk space for the platformer, and the cache does not
        hold them all; see :data:`SLOTS`.)"""
        N, adapter, fitness_key, where = gen.N, self.adapter, self.task.fitness_key, self._where
        W = min(N, self.slots)
        envs = self._single_envs(W)
        steppers = [env.unwrapped.step if self._unwrap else env.step for env in envs]
        limit, start, flat, encode = self._limit, adapter.start, adapter.flat_box, adapter.encode
        seed_of, network_of = gen.seed_of, gen.network_of
        obs = [env.reset(seed=seed_of[j])[0] for j, env in enumerate(envs)]
        X = np.empty((W, adapter.n_inputs))  # slot j's observation as encode gives it (float32 -> float64 is exact)
        for j, o in enumerate(obs):
            X[j] = o if flat and type(o) is np.ndarray and o.ndim == 1 else encode(o)
        episode = list(range(W))  # the episode (row of gen) each slot plays
        queued = W
        rows = NetworkRows(batch, network_of[:W])
        S = rows.initial_state()  # recurrent networks' states, a column per slot; None if feed-forward
        totals, elapsed = [0.0] * W, [0] * W
        live = list(range(W))
        while live and (queued < N or len(live) > PER_ROW):
            check_time()
            actions = (argmax0(rows.activate_columns(X.T, S)) + start).tolist()
            keep, new = [], []
            for j in live:
                o, reward, terminated, truncated, info = steppers[j](actions[j])
                totals[j] += float(reward)
                elapsed[j] += 1
                if limit is not None and elapsed[j] >= limit:
                    truncated = True  # as TimeLimit
                if terminated or truncated:
                    gen.fitness[episode[j]] = episode_fitness(totals[j], info, fitness_key, where)
                    if queued == N:
                        continue
                    episode[j], totals[j], elapsed[j] = queued, 0.0, 0
                    o = envs[j].reset(seed=seed_of[queued])[0]
                    queued += 1
                    new.append(j)
                obs[j] = o
                X[j] = o if flat and type(o) is np.ndarray and o.ndim == 1 else encode(o)
                keep.append(j)
            gen.steps += len(live)
            if new:
                rows.assign(new, network_of[[episode[j] for j in new]])
                if S is not None:
                    S[:, new] = 0.0  # a new episode's state
            live = keep
        states = None if S is None else [batch.row_state(S[:, j], network_of[episode[j]]) for j in live]
        return ([episode[j] for j in live], [envs[j] for j in live], [obs[j] for j in live],
                [totals[j] for j in live], [elapsed[j] for j in live], states)

    def _run_singles(self, gen: Episodes, batch, rows: list[int], envs: list, obs: list, totals, elapsed, states) -> None:
        """Play ``rows`` to their ends on their single envs ``envs`` from ``obs``, on the lockstep core.

        ``totals[i]``, ``elapsed[i]`` and ``states[i]``: the return so far, the steps row
        ``rows[i]``'s episode has run and its recurrent network's state (None: a new episode).
        A recurrent state lives in the batched pass's state array while that pass runs, and in
        per-row lists (the networks' own layout) for the plain-Python passes.
        """
        adapter, fitness_key, where = self.adapter, self.task.fitness_key, self._where
        encode, decode, discrete = adapter.encode, adapter.decode, adapter.discrete
        start = adapter.start if discrete else 0
        flat = adapter.flat_box
        steppers = [env.unwrapped.step if self._unwrap else env.step for env in envs]
        net_of = dict(zip(rows, gen.network_of[rows].tolist()))
        network_of = {r: gen.networks[p] for r, p in net_of.items()}
        recurrent = batch.recurrent is not None
        if recurrent:
            states = dict(zip(rows, states if states is not None else [[0.0] * network_of[r].n_nodes for r in rows]))
        # the batch over `computed` rows, remade when half have ended; S: its recurrent state
        cache = {"net": None, "computed": (), "position": None, "S": None}

        def as_list(o) -> list:  # what encode gives, as floats (a flat Box's float32 -> float64 is exact)
            return o.tolist() if flat and type(o) is np.ndarray and o.ndim == 1 else encode(o).tolist()

        def act(live: list, inputs: list) -> list:
            if len(live) > PER_ROW:
                if cache["net"] is None or len(live) <= len(cache["computed"]) // 2:
                    old, S = cache["position"], cache["S"]
                    cache["computed"] = list(live)
                    cache["net"] = batch.select(gen.network_of[cache["computed"]])
                    cache["position"] = {r: i for i, r in enumerate(cache["computed"])}
                    if recurrent and S is None:  # from the rows' own states
                        S = batch.initial_state(len(live))
                        for j, r in enumerate(live):
                            S[batch.node_index[net_of[r]], j] = states[r]
                    elif recurrent:
                        S = S[:, [old[r] for r in live]]
                    cache["S"] = S
                at = [cache["position"][r] for r in live]
                x = np.zeros((len(cache["computed"]), 1, adapter.n_inputs))
                x[at, 0] = inputs
                out = cache["net"].activate(x, cache["S"])[at, 0, :]
                return (out.argmax(axis=1) + start).tolist() if discrete else [decode(y) for y in out]
            if cache["S"] is not None:  # leaving the batched pass for good: its states go to the rows
                for r in live:
                    states[r] = batch.row_state(cache["S"][:, cache["position"][r]], net_of[r])
                cache["S"] = None
            out = activate_rows([network_of[r] for r in live], inputs, [states[r] for r in live] if recurrent else None)
            return [argmax_list(y) + start for y in out.tolist()] if discrete else [decode(y) for y in out]

        def finish(r: int, total: float, steps: int, info: dict) -> None:
            gen.fitness[r] = episode_fitness(total, info, fitness_key, where)

        gen.steps += lockstep(rows, steppers, obs, act, finish, totals=totals, elapsed=elapsed, limit=self._limit, convert=as_list)

    # --------------------------------------------------------------------- envs
    def _vector_env(self, n: int):
        """A vector env of ``n`` sub-envs; the last two sizes are kept (a generation's, and one-candidate evaluations')."""
        envs = self._vectors.pop(n, None)
        if envs is None:
            envs = make_vector_env(self.task.env, n)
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
