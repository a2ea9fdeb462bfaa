"""Flappy Bird batched in numpy: the rules of :class:`ggp_envs.flappy_bird.FlappyBirdEnv` over arrays."""

from __future__ import annotations

import numpy as np

from ggp_envs import compiled
from ggp_envs.flappy_bird import (
    ALIVE_REWARD,
    BIRD_R,
    BIRD_RIGHT,
    BIRD_X,
    DEATH_REWARD,
    FIRST_PIPE_X,
    GROUND_Y,
    MAX_FALL,
    PIPE_REWARD,
    PIPE_TOUCH_X,
    START_Y,
    VELOCITY_SCALE,
    WIDTH,
    FlappyBirdEnv,
)
from ggp_envs.vector._base import GameVectorEnv, UniformStreams, default_max_steps

__all__ = ["FlappyBirdVectorEnv"]


class FlappyBirdVectorEnv(GameVectorEnv):
    """``num_envs`` games of ``ggp/FlappyBird-v0`` stepped together, identical to as many single envs.

    Same game, spaces (batched), rewards, ``info["score"]`` and arguments as
    :class:`~ggp_envs.flappy_bird.FlappyBirdEnv`; see its docstring for the rules. Sub-env ``i``
    reset with seed ``s`` plays exactly as ``gym.make("ggp/FlappyBird-v0")`` reset with ``s``:
    same observations (float32, bit for bit), rewards, flags and scores for the same actions.

    ## Vector API

    - Observations: ``(num_envs, n)`` float32 arrays, a new one each step (Fortran-ordered, as
      CartPoleVectorEnv's); rewards float64, flags bool, ``info[key]`` arrays with all-True
      ``info["_" + key]`` masks, as ``SyncVectorEnv`` batches them.
    - Actions: an integer array of shape ``(num_envs,)``, each 0 (idle) or 1 (flap).
    - Autoreset: ``AutoresetMode.NEXT_STEP``: the step after a sub-env ended resets it, returning
      its first observation with reward 0, ``terminated = truncated = False`` and ignoring its action.
    - Seeding: ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i`` (as ``SyncVectorEnv``),
      ``reset(seed=[s0, s1, ...])`` with one seed each; ``options={"reset_mask": mask}`` resets
      only some sub-envs.
    - ``max_episode_steps`` (default 10,000, the registration's): truncation after that many
      steps of an episode, as the registered ``TimeLimit``; None for no limit.
    - ``render_mode``: None or ``"rgb_array"`` (a tuple of one frame per sub-env).
    - ``refills``: how many times a sub-env's drawn-ahead random numbers (``stream_size`` of
      them) were topped up so far (for tests and tuning).
    - Also :class:`~ggp_envs.vector._base.GameVectorEnv`'s ``step_unchecked``,
      ``current_info``, ``needs_reset``, ``episode_steps`` and ``export``.

    ## Example

    >>> import gymnasium as gym
    >>> import ggp_envs
    >>> envs = gym.make_vec("ggp/FlappyBird-v0", num_envs=4, vectorization_mode="vector_entry_point")
    >>> obs, info = envs.reset(seed=0)
    >>> obs.shape, info["score"].tolist()
    ((4, 8), [0, 0, 0, 0])
    """

    single_env_class = FlappyBirdEnv
    env_id = "ggp/FlappyBird-v0"
    info_keys = ("score",)
    stream_size = 512  #: doubles drawn ahead per sub-env (the pipe table adds 48 bytes per draw)

    def __init__(
        self,
        num_envs: int = 1,
        gap_size: float = 100.0,
        pipe_spacing: float = 180.0,
        scroll_speed: float = 4.0,
        gravity: float = 1.0,
        flap_strength: float = 9.0,
        max_episode_steps: int | None = default_max_steps("ggp/FlappyBird-v0"),
        render_mode: str | None = None,
    ):
        super().__init__(
            num_envs,
            max_episode_steps,
            render_mode,
            dict(gap_size=gap_size, pipe_spacing=pipe_spacing, scroll_speed=scroll_speed, gravity=gravity,
                 flap_strength=flap_strength),
        )
        t = self.template
        n = self.num_envs
        self._gap = t.gap_size
        self._spacing = t.pipe_spacing
        self._speed = t.scroll_speed
        self._gravity = t.gravity
        self._flap = -t.flap_strength
        self._low = t.gap_top_low
        self._span = t.gap_top_high - t.gap_top_low
        self._n_pipes = t.n_pipes
        self._dx2 = t.pipe_spacing / WIDTH
        size = self.stream_size
        # A table over each sub-env's draws j (made at each refill), so a new pipe is one lookup:
        # the gap's limits as the death test uses them (a death needs bird top <= lo or bird
        # bottom >= hi, the neighbouring doubles of the gap's edges: the same as the single
        # env's strict tests), then the pipe entries of the observation for pipes j and j + 1.
        # One table row per buffer row of the streams (the sub-envs' own rows, then the seed bank's).
        # The pipe queue (next pipe first) of sub-env i is its last n_pipes draws; one more is
        # kept for the pipe just passed, which is still drawn.
        self._table = np.zeros((n + UniformStreams.bank_rows, size, 6))
        self._table_flat = self._table.reshape(-1, 6)
        self._streams = UniformStreams(n, size, keep=self._n_pipes + 1, on_refill=self._tabulate)

        self._state = np.empty((3, n))  # rows: bird y, bird velocity, left edge x of the next pipe
        self._state[:] = _START[:, None]
        self._pipes = np.zeros((n, 2))  # the next pipe's (lo, hi) from the table
        self._score = np.zeros(n, dtype=np.int64)
        # The observation, transposed: one row per entry (the pipe rows change only with the
        # pipes). Returned as a transposed copy, (num_envs, 8) in Fortran order, as CartPole's.
        self._obs = np.zeros((8, n), dtype=np.float32)
        self._dx2_row = np.empty(n)
        # The step and the observation as compiled kernels (ggp_envs.compiled), the same floats as the numpy code below.
        self._kernels = (compiled.kernel(_advance_kernel), compiled.kernel(_observe_kernel)) if compiled.ENABLED else None
        self._passed = np.empty(n, dtype=np.intp)

    # -------------------------------------------------------------------- rules
    def _tabulate(self, b):
        top = self._low + self._span * self._streams.buf[b]
        bottom = top + self._gap
        table = self._table[b]
        table[:, 0] = np.nextafter(top, -np.inf)
        table[:, 1] = np.nextafter(bottom, np.inf)
        table[:, 2] = top / GROUND_Y
        table[:, 3] = bottom / GROUND_Y
        table[:-1, 4:] = table[1:, 2:4]

    @property
    def refills(self) -> int:
        """Rows of drawn-ahead random numbers topped up so far (see the class docstring)."""
        return self._streams.refills

    def _seed_envs(self, idx, seeds):
        self._streams.seed_many(idx, seeds)

    def _has_generator(self, i):
        return self._streams.gens[i] is not None

    def _reset_envs(self, idx):
        self._state[:, idx] = _START[:, None]
        self._score[idx] = 0
        self._streams.cur[idx] += self._n_pipes  # reset draws the whole queue
        self._new_pipes(idx)

    def _new_pipes(self, idx):
        """Look up the next pipes of the sub-envs ``idx`` (after a pass or a reset), then refill if due."""
        s = self._streams
        rows = self._table_flat.take(s.row[idx] * s.size + (s.cur[idx] - self._n_pipes), axis=0)
        self._pipes[idx] = rows[:, :2]
        self._obs[3:5, idx] = rows[:, 2:4].T
        self._obs[6:8, idx] = rows[:, 4:].T
        s.ensure(idx, self._n_pipes)  # room for the next reset or pass

    def _advance(self, actions, idx):
        if self._kernels is not None:
            s = self._streams
            reward, dead, passed = np.empty(self.num_envs), np.empty(self.num_envs, dtype=np.bool_), self._passed
            n = self._kernels[0](
                self._state, self._pipes, self._score, self._obs, self._needs_reset, s.cur, s.row, self._table_flat, s.size,
                self._n_pipes, self._gravity, self._flap, self._speed, self._spacing, actions, reward, dead, passed,
            )
            if n:
                s.ensure(passed[:n], self._n_pipes)  # room for the next reset or pass, as _new_pipes
            if idx.size:
                self._reset_envs(idx)
            return reward, dead, None
        y, vy, x = self._state
        # Bird: a flap sets the velocity, otherwise gravity accelerates the fall up to MAX_FALL.
        vy += self._gravity
        np.minimum(vy, MAX_FALL, out=vy)
        np.putmask(vy, actions.astype(np.bool_), self._flap)
        y += vy
        x -= self._speed  # pipes scroll left

        # Deaths: ground, ceiling, or the next pipe while it overlaps the bird horizontally
        # (only the next pipe can: pipe_spacing >= 100 > 52 + 24).
        overlap = x >= PIPE_TOUCH_X
        overlap &= x < BIRD_RIGHT
        lo = self._pipes[:, 0]
        hi = self._pipes[:, 1]
        bottom = y + BIRD_R
        dead = y - BIRD_R <= overlap * lo  # the ceiling is 0 where no pipe overlaps; lo > 0
        dead |= bottom >= GROUND_Y
        hit = bottom >= hi
        hit &= overlap
        dead |= hit
        reward = _REWARDS.take(dead.view(np.uint8))

        # Passes by birds alive that were not reset this step: next pipe, one new draw each.
        p = (x < PIPE_TOUCH_X).nonzero()[0]
        if p.size:
            p = p[~(dead[p] | self._needs_reset[p])]
            if p.size:
                self._score[p] += 1
                x[p] += self._spacing
                reward[p] = ALIVE_REWARD + PIPE_REWARD
                self._streams.cur[p] += 1
                self._new_pipes(p)
        if idx.size:
            self._reset_envs(idx)
        return reward, dead, None

    def _observe(self):
        o = self._obs
        if self._kernels is not None:
            self._kernels[1](self._state, o, self._dx2)
            return o.copy().T
        # bird_y, bird_vy and pipe1_dx as the single env computes them: (value - offset) / scale
        v = self._state - _OBS_OFFSET
        v /= _OBS_SCALE
        np.add(v[2], self._dx2, out=self._dx2_row)  # pipe2_dx, from the unclipped pipe1_dx
        np.minimum(self._dx2_row, 1.0, out=o[5])
        np.maximum(v, _OBS_LOW, out=v)
        np.minimum(v, 1.0, out=o[:3])
        return o.copy().T

    # ------------------------------------------------------- compiled callers
    def kernel_view(self) -> tuple:
        """The arrays and numbers a compiled caller reads to step birds itself (ggp_agents' batched
        backend guesses actions ahead with :func:`bird_step` and :func:`bird_observation`); read only.

        ``(state, pipes, obs, cur, row, table, size, n_pipes, gravity, flap, speed, spacing, dx2,
        elapsed, max_steps)``: ``state`` ``(3, num_envs)`` bird y, velocity and next pipe x;
        ``pipes`` each sub-env's next gap limits; ``obs`` ``(8, num_envs)`` float32 whose rows 3, 4,
        6, 7 are the pipes' entries; draw ``cur[i]`` of buffer row ``row[i]``; ``table`` the pipe
        table, one row per draw (``row * size + draw``); then the game's numbers; ``elapsed`` each
        episode's steps; ``max_steps`` the time limit (-1 for none).
        """
        s = self._streams
        return (self._state, self._pipes, self._obs, s.cur, s.row, self._table_flat, s.size, self._n_pipes, self._gravity,
                self._flap, self._speed, self._spacing, self._dx2, self._elapsed,
                -1 if self.max_episode_steps is None else self.max_episode_steps)

    def replay(self, idx: np.ndarray, actions: np.ndarray, observations: np.ndarray, lengths: np.ndarray, returns: np.ndarray):
        """Step sub-env ``idx[j]`` through ``actions[j, :lengths[j]]`` in one compiled call (kernels needed).

        Before step ``t`` the sub-env's observation must equal ``observations[j, t]`` (float32, the
        observation that action was chosen for): where it does not, the sub-env stops there. It
        also stops when its episode ends (it then needs a restart, as after :meth:`advance`) and after
        a pass that needs its drawn-ahead numbers topped up (done here). Each step's reward is added
        to ``returns[j]``, in step order. Returns ``(steps, terminated, truncated)`` per sub-env:
        the steps it took and the flags of its last one.
        """
        if self._kernels is None:
            raise RuntimeError("replay needs the compiled kernels (ggp_envs.compiled.ENABLED)")
        s = self._streams
        n = idx.size
        steps = np.zeros(n, dtype=np.int64)
        terminated, truncated, refill = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
        compiled.kernel(_replay_kernel)(
            self._state, self._pipes, self._score, self._obs, self._needs_reset, s.cur, s.row, self._table_flat, s.size,
            self._n_pipes, self._gravity, self._flap, self._speed, self._spacing, self._dx2, self._elapsed,
            -1 if self.max_episode_steps is None else self.max_episode_steps,
            idx, actions, observations, lengths, returns, steps, terminated, truncated, refill,
        )
        if refill.any():
            s.ensure(idx[refill], self._n_pipes)
        return steps, terminated, truncated

    def _info_values(self):
        return (self._score,)

    # ------------------------------------------------------------------ hand-off
    def _export(self, i, env):
        s = self._streams
        c, b = int(s.cur[i]) - self._n_pipes, int(s.row[i])
        bird_y, bird_vy, pipe_x = self._state[:, i].tolist()
        score = int(self._score[i])
        env.load_state(
            bird_y=bird_y,
            bird_vy=bird_vy,
            pipe_x=pipe_x,
            gap_tops=(self._low + self._span * s.buf[b, c : c + self._n_pipes]).tolist(),
            passed_gap_top=float(self._low + self._span * s.buf[b, c - 1]) if score > 0 else None,
            score=score,
            frame=int(self._elapsed[i]),
            np_random=None if env is self.template else s.generator_at(i),  # drawing needs no generator
        )


@compiled.helper
def bird_step(y, vy, x, lo, hi, flap_pressed, gravity, flap, speed):
    """One step of one bird, as :meth:`FlappyBirdVectorEnv._advance`'s numpy code computes it (the same
    operations in the same order), for compiled kernels: ``(y, vy, x, dead)`` after the step from bird
    height ``y``, velocity ``vy``, next pipe ``x`` and its gap limits ``lo``, ``hi`` (a table row's 0, 1)."""
    vy = vy + gravity
    if vy > MAX_FALL:
        vy = MAX_FALL
    if flap_pressed:
        vy = flap
    y = y + vy
    x = x - speed
    overlap = x >= PIPE_TOUCH_X and x < BIRD_RIGHT
    bottom = y + BIRD_R
    ceiling = lo if overlap else 0.0
    dead = y - BIRD_R <= ceiling or bottom >= GROUND_Y or (bottom >= hi and overlap)
    return y, vy, x, dead


@compiled.helper
def bird_observation(y, vy, x, dx2):
    """Observation entries 0, 1, 2 and 5 (float64, to be stored as float32) of a bird, as
    :meth:`FlappyBirdVectorEnv._observe`'s numpy code computes them, for compiled kernels."""
    y = (y - 0.0) / GROUND_Y
    vy = (vy - 0.0) / VELOCITY_SCALE
    dx1 = (x - BIRD_X) / WIDTH
    d2 = dx1 + dx2
    y = y if y >= 0.0 else 0.0
    vy = vy if vy >= -1.0 else -1.0
    return y if y <= 1.0 else 1.0, vy if vy <= 1.0 else 1.0, dx1 if dx1 <= 1.0 else 1.0, d2 if d2 <= 1.0 else 1.0


def _advance_kernel(state, pipes, score, obs, needs_reset, cur, row, table, size, n_pipes, gravity, flap, speed, spacing,
                    actions, reward, dead, passed):
    """:meth:`FlappyBirdVectorEnv._advance`'s numpy code, sub-env by sub-env (compiled by ggp_envs.compiled).
    The passes' pipes are looked up here; the indices of the sub-envs that passed go to ``passed``, their
    count is returned (the caller tops their draws up)."""
    n_passed = 0
    for i in range(state.shape[1]):
        y, vy, x, d = bird_step(state[0, i], state[1, i], state[2, i], pipes[i, 0], pipes[i, 1], actions[i] != 0, gravity, flap, speed)
        r = DEATH_REWARD if d else ALIVE_REWARD
        if x < PIPE_TOUCH_X and not d and not needs_reset[i]:
            score[i] += 1
            x += spacing
            r = ALIVE_REWARD + PIPE_REWARD
            cur[i] += 1
            _next_pipe(pipes, obs, i, table, row[i] * size + (cur[i] - n_pipes))
            passed[n_passed] = i
            n_passed += 1
        state[0, i] = y
        state[1, i] = vy
        state[2, i] = x
        reward[i] = r
        dead[i] = d
    return n_passed


@compiled.helper
def _next_pipe(pipes, obs, i, table, k):
    pipes[i, 0] = table[k, 0]
    pipes[i, 1] = table[k, 1]
    obs[3, i] = table[k, 2]
    obs[4, i] = table[k, 3]
    obs[6, i] = table[k, 4]
    obs[7, i] = table[k, 5]


def _observe_kernel(state, obs, dx2):
    """:meth:`FlappyBirdVectorEnv._observe`'s numpy code for the state rows, sub-env by sub-env (compiled)."""
    for i in range(state.shape[1]):
        obs[0, i], obs[1, i], obs[2, i], obs[5, i] = bird_observation(state[0, i], state[1, i], state[2, i], dx2)


def _replay_kernel(state, pipes, score, obs, needs_reset, cur, row, table, size, n_pipes, gravity, flap, speed, spacing, dx2,
                   elapsed, max_steps, idx, actions, observations, lengths, returns, steps, terminated, truncated, refill):
    """:meth:`FlappyBirdVectorEnv.replay` (compiled): each sub-env's steps as :func:`_advance_kernel` and
    the base class's time limit make them."""
    for j in range(idx.size):
        i = idx[j]
        for t in range(lengths[j]):
            o0, o1, o2, o5 = bird_observation(state[0, i], state[1, i], state[2, i], dx2)
            seen = observations[j, t]
            if (np.float32(o0) != seen[0] or np.float32(o1) != seen[1] or np.float32(o2) != seen[2] or obs[3, i] != seen[3]
                    or obs[4, i] != seen[4] or np.float32(o5) != seen[5] or obs[6, i] != seen[6] or obs[7, i] != seen[7]):
                break
            y, vy, x, d = bird_step(state[0, i], state[1, i], state[2, i], pipes[i, 0], pipes[i, 1], actions[j, t] != 0,
                                    gravity, flap, speed)
            r = DEATH_REWARD if d else ALIVE_REWARD
            passed = x < PIPE_TOUCH_X and not d
            if passed:
                score[i] += 1
                x += spacing
                r = ALIVE_REWARD + PIPE_REWARD
                cur[i] += 1
                _next_pipe(pipes, obs, i, table, row[i] * size + (cur[i] - n_pipes))
            state[0, i] = y
            state[1, i] = vy
            state[2, i] = x
            returns[j] += r
            elapsed[i] += 1
            steps[j] = t + 1
            cut = max_steps >= 0 and elapsed[i] >= max_steps
            if d or cut:
                terminated[j] = d
                truncated[j] = cut
                needs_reset[i] = True
                break
            if passed and cur[i] > size - n_pipes:
                refill[j] = True
                break
        obs[0, i], obs[1, i], obs[2, i], obs[5, i] = bird_observation(state[0, i], state[1, i], state[2, i], dx2)


_START = np.array([START_Y, 0.0, float(FIRST_PIPE_X)])
# Observation rows 0-2 from the state rows: (y - 0) / 400, (vy - 0) / 20, (x - 60) / 288, then
# clipped below at 0, -1 and not at all, and above at 1.
_OBS_OFFSET = np.array([[0.0], [0.0], [float(BIRD_X)]])
_OBS_SCALE = np.array([[float(GROUND_Y)], [VELOCITY_SCALE], [float(WIDTH)]])
_OBS_LOW = np.array([[0.0], [-1.0], [-np.inf]])  # bird y, velocity, next pipe x at reset
_REWARDS = np.array([ALIVE_REWARD, DEATH_REWARD])  # by death
