"""What the batched ggp games share: spaces, seeding, action checks, autoreset, time limit, rendering.

A batched game subclasses :class:`GameVectorEnv` and writes only its rules over arrays:
``_reset_envs(idx)`` (start new episodes in the sub-envs ``idx``), ``_advance(actions, idx)``
(one step of every sub-env; the sub-envs ``idx`` ended on the previous step and are reset
instead of stepped), ``_observe()``, ``_info_values()`` and ``_export(i, env)`` (hand sub-env
``i``'s whole state, its random generator included, to a single env through the single env's
public ``load_state``: for drawing, and for :meth:`GameVectorEnv.export`, which lets a long
episode go on in a single env). Batched games read only the single envs' public fields.

Parity with the single envs is the contract: sub-env ``i`` seeded with ``s`` draws the same
random numbers, in the same order, as ``gym.make(id)`` reset with ``seed=s``, and computes the
same float64 arithmetic in the same order, so observations, rewards, flags and scores are
identical (``tests/envs/test_vector.py`` checks it).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ggp_envs import ENVS
from ggp_envs._base import GameEnv, check_range

__all__ = ["GameVectorEnv", "UniformStreams", "default_max_steps"]

_MAX_ENVS = 1 << 24
_NONE = np.zeros(0, dtype=np.intp)
_NONE.flags.writeable = False


def _read_only(a: np.ndarray) -> np.ndarray:
    view = a.view()
    view.flags.writeable = False
    return view


def default_max_steps(env_id: str) -> int | None:
    """The ``max_episode_steps`` that ``ggp_envs`` registers for ``env_id``."""
    return ENVS[env_id].get("max_episode_steps")


class UniformStreams:
    """Each sub-env's generator, with the doubles it will return from ``random()`` drawn ahead.

    ``gen.random(k)`` returns the same numbers as ``k`` calls of ``gen.random()``, so a game whose
    every draw is ``np_random.random()`` (Flappy Bird, Snake) can read its draws from buffer row
    ``row[i]`` of ``buf`` at column ``cur[i]`` and advance ``cur[i]``, for many sub-envs in one
    numpy operation. ``keep`` past values stay readable before ``cur`` after a refill (Flappy
    Bird's pipe queue is the last values drawn). :meth:`ensure` tops rows up before a step could
    run out; ``on_refill(b)`` is called whenever buffer row ``b`` changed (to update tables
    derived from it, which have one row per buffer row). :meth:`generator_at` gives a generator
    at sub-env ``i``'s next draw (to hand a sub-env to a single env).

    **The seed bank.** A generation's sub-envs are seeded with a few seeds many times over (its
    candidates share K seeds, and a full-occupancy evaluator starts every episode with one), so
    the first ``size`` draws of a seed are drawn once into a row of the bank (the ``bank`` rows
    after the ``num_envs`` own rows) and every sub-env seeded with it reads that row
    (``row[i]`` is the bank row) until its first refill, which copies what it still needs into
    its own row ``i``. Seeding a sub-env from a seed in the bank costs a few array writes.
    """

    #: rows of the seed bank: more seeds than this in use at once are each drawn into their sub-envs' own rows
    bank_rows = 32

    def __init__(self, num_envs: int, size: int, keep: int = 0, on_refill=None):
        self.num_envs, self.size, self.keep, self.on_refill = num_envs, size, keep, on_refill
        # a Generator, or the state of one not made yet (a sub-env reading a bank row)
        self.gens: list[np.random.Generator | dict | None] = [None] * num_envs
        self.buf = np.zeros((num_envs + self.bank_rows, size))  # own rows, then the bank's
        self.row = np.arange(num_envs)  # the buffer row each sub-env reads
        self.cur = np.full(num_envs, size, dtype=np.int64)
        # Where each sub-env's generator started (its state before the first draw) and the number
        # of that first draw in column 0 of its row (negative while the `keep` history is filler).
        self.start_states: list[dict | None] = [None] * num_envs
        self.origin = np.zeros(num_envs, dtype=np.int64)
        self.refills = 0  # rows topped up so far (for tests and tuning)
        self._bank: dict[int, tuple[int, dict, dict]] = {}  # seed -> (buffer row, state after its draws, start state), oldest first

    def seed(self, i: int, seed: int | None) -> None:
        """Give sub-env ``i`` the generator ``seeding.np_random(seed)``, as ``Env.reset(seed=seed)`` does."""
        self.seed_many([i], [seed])

    def seed_many(self, idx: list[int], seeds: list[int | None]) -> None:
        """:meth:`seed` for each pair, the sub-envs seeded alike pointed at their seed's bank row together."""
        groups: dict[int, list[int]] = {}
        for i, seed in zip(idx, seeds):
            if seed is None:
                self._seed_own(i, None)
            else:
                groups.setdefault(int(seed), []).append(i)
        for seed, rows in groups.items():
            entry = self._banked(seed)
            if entry is None:  # every bank row is in use by other seeds: each its own row
                for i in rows:
                    self._seed_own(i, seed)
                continue
            b, state, start = entry
            for i in rows:
                self.gens[i] = state  # made into a Generator only if the sub-env is ever refilled
                self.start_states[i] = start
            at = rows[0] if len(rows) == 1 else np.asarray(rows)
            self.row[at] = b
            self.cur[at] = self.keep
            self.origin[at] = -self.keep

    def _fill(self, b: int, gen: np.random.Generator) -> None:
        """Buffer row ``b`` from a freshly seeded ``gen``: filler history, then its first draws."""
        self.buf[b, : self.keep] = 0.5  # no history yet: any valid draw
        self.buf[b, self.keep :] = gen.random(self.size - self.keep)
        if self.on_refill is not None:
            self.on_refill(b)

    def _seed_own(self, i: int, seed: int | None) -> None:
        gen = self.gens[i] = seeding.np_random(seed)[0]
        self.start_states[i] = gen.bit_generator.state
        self.row[i] = i
        self.origin[i] = -self.keep
        self.cur[i] = self.keep
        self._fill(i, gen)

    def _banked(self, seed: int) -> tuple[int, dict, dict] | None:
        """The bank entry of ``seed``, drawn into a free bank row if it is not there; None if none is free."""
        entry = self._bank.pop(seed, None)
        if entry is None:
            if len(self._bank) < self.bank_rows:
                b = self.num_envs + len(self._bank)
            else:  # the oldest seed whose row no sub-env reads gives its row up
                in_use = set(np.unique(self.row[self.row >= self.num_envs]).tolist())
                old = next((s for s, e in self._bank.items() if e[0] not in in_use), None)
                if old is None:
                    return None
                b = self._bank.pop(old)[0]
            gen = seeding.np_random(seed)[0]
            start = gen.bit_generator.state
            self._fill(b, gen)
            entry = (b, gen.bit_generator.state, start)
        self._bank[seed] = entry  # the most recently used last
        return entry

    def ensure(self, idx: np.ndarray, need: int) -> None:
        """Make at least ``need`` draws readable for each sub-env in ``idx``."""
        low = idx[self.cur[idx] > self.size - need]
        for i in low.tolist():
            c = int(self.cur[i])
            rest = self.buf[self.row[i], c - self.keep :].copy()
            self.buf[i, : rest.size] = rest
            gen = self.gens[i]
            if isinstance(gen, dict):  # a bank row's generator state (see seed_many)
                state = gen
                gen = self.gens[i] = np.random.Generator(np.random.PCG64())
                gen.bit_generator.state = state
            self.buf[i, rest.size :] = gen.random(self.size - rest.size)
            self.row[i] = i
            self.cur[i] = self.keep
            self.origin[i] += c - self.keep
            self.refills += 1
            if self.on_refill is not None:
                self.on_refill(i)

    def generator_at(self, i: int) -> np.random.Generator:
        """A new generator that returns what sub-env ``i`` would draw next (``buf[row[i], cur[i]]`` first, then on)."""
        gen = np.random.Generator(np.random.PCG64())
        gen.bit_generator.state = self.start_states[i]
        gen.bit_generator.advance(int(self.origin[i] + self.cur[i]))  # random() takes one 64-bit output
        return gen

    def take(self, idx: np.ndarray) -> np.ndarray:
        """The next draw of each sub-env in ``idx`` (distinct indices), advancing them."""
        c = self.cur[idx]
        self.cur[idx] = c + 1
        return self.buf[self.row[idx], c]


class GameVectorEnv(VectorEnv):
    """Base class of the batched ggp games (not registered itself).

    Subclasses set ``single_env_class`` (the single env whose rules they batch), ``env_id`` and
    ``info_keys`` (the keys of the single env's ``info``), and call ``super().__init__`` with the
    game's arguments, which are checked by building one single env (``template``, also used
    for rendering).

    Beyond Gymnasium's ``reset``/``step``/``render``/``close``:

    - :meth:`step_unchecked` and :meth:`current_info`: ``step`` in two parts, without the
      action check and with the info only when asked for (for callers that make their own
      actions, such as ggp_agents' batched backend).
    - :meth:`advance`, :meth:`restart` and :meth:`observation`: a step without autoreset or
      observation, new episodes from given seeds in some sub-envs, then the observation (for a
      caller that keeps every sub-env busy with a queue of episodes).
    - :attr:`needs_reset`: which sub-envs ended on the last step; :attr:`episode_steps`: the
      steps of each sub-env's episode so far (both read-only views).
    - :meth:`export`: hand one sub-env's episode to a single env, which goes on exactly.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30, "autoreset_mode": AutoresetMode.NEXT_STEP}
    single_env_class: type[GameEnv]
    env_id: str
    info_keys: tuple[str, ...] = ("score",)

    def __init__(self, num_envs: int, max_episode_steps: int | None, render_mode: str | None, game_kwargs: dict):
        self.num_envs = check_range("num_envs", num_envs, 1, _MAX_ENVS, integer=True)
        if max_episode_steps is not None:
            max_episode_steps = check_range("max_episode_steps", max_episode_steps, 1, 1 << 62, integer=True)
        self.max_episode_steps = max_episode_steps
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"invalid render_mode={render_mode!r} for {type(self).__name__}: expected None or one of "
                f"{self.metadata['render_modes']} (for 'human', use the single env gym.make({self.env_id!r}))"
            )
        self.render_mode = render_mode
        # The single env checks the game's arguments, gives the spaces and draws the frames.
        self.template = self.single_env_class(render_mode=render_mode, **game_kwargs)
        self._game_args = tuple(game_kwargs)
        self.metadata = dict(self.metadata, render_fps=self.template.metadata["render_fps"])
        self.single_observation_space = self.template.observation_space
        self.single_action_space = self.template.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._n_actions = int(self.single_action_space.n)
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)  # steps since each sub-env's reset
        self._needs_reset = np.zeros(self.num_envs, dtype=np.bool_)  # ended on the last step
        self._started = False
        self._all = np.ones(self.num_envs, dtype=np.bool_)
        self._all.flags.writeable = False

    # ------------------------------------------------------------ per-game rules
    def _seed_env(self, i: int, seed: int | None) -> None:  # pragma: no cover - a game overrides it or _seed_envs
        raise NotImplementedError

    def _seed_envs(self, idx: list[int], seeds: list[int | None]) -> None:
        """Seed the sub-envs ``idx``; one at a time through ``_seed_env`` unless a game does them together."""
        for i, seed in zip(idx, seeds):
            self._seed_env(i, seed)

    def _has_generator(self, i: int) -> bool:  # pragma: no cover - every game overrides it
        raise NotImplementedError

    def _reset_envs(self, idx: np.ndarray) -> None:  # pragma: no cover - every game overrides it
        raise NotImplementedError

    def _advance(self, actions: np.ndarray, idx: np.ndarray):  # pragma: no cover - every game overrides it
        raise NotImplementedError

    def _observe(self) -> np.ndarray:  # pragma: no cover - every game overrides it
        raise NotImplementedError

    def _info_values(self) -> tuple[np.ndarray, ...]:  # pragma: no cover - every game overrides it
        raise NotImplementedError

    def _export(self, i: int, env: GameEnv) -> None:  # pragma: no cover - every game overrides it
        raise NotImplementedError

    def _load_template(self, i: int) -> None:
        self._export(i, self.template)

    # ------------------------------------------------------------------- gym API
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        """Reset every sub-env (or those in ``options["reset_mask"]``).

        ``seed``: None (keep each sub-env's generator; random ones on first use), an int ``s``
        (sub-env ``i`` gets ``s + i``, as ``SyncVectorEnv`` seeds) or a list of ``num_envs``
        ints or Nones.
        """
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            super().reset(seed=int(seed))
            seeds = [int(seed) + i for i in range(n)]
        elif isinstance(seed, (list, tuple)) and len(seed) == n:
            seeds = list(seed)
        else:
            raise ValueError(
                f"invalid seed={seed!r}: expected None, an int or a list of num_envs={n} ints or Nones"
            )
        mask = None if options is None else options.get("reset_mask")
        if mask is None:
            idx = np.arange(n)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(
                    f"invalid options['reset_mask']: expected a bool array of shape ({n},) with at least one True"
                )
            if not self._started and not mask.all():
                raise ValueError("the first reset must reset every sub-env: leave out options['reset_mask']")
            idx = np.flatnonzero(mask)
        todo = [i for i in idx.tolist() if seeds[i] is not None or not self._has_generator(i)]
        self._seed_envs(todo, [seeds[i] for i in todo])
        self._reset_envs(idx)
        self._elapsed[idx] = 0
        self._needs_reset[idx] = False
        self._started = True
        obs = self._observe()
        if mask is None:
            return obs, self.current_info()
        info = {}
        for key, value in zip(self.info_keys, self._info_values()):
            info[key] = np.where(mask, value, 0)
            info["_" + key] = mask.copy()
        return obs, info

    def step(self, actions):
        """Step every sub-env; a sub-env that ended on the previous step is reset instead (next-step autoreset).

        ``_advance`` returns ``(reward, terminated, truncated)`` for every sub-env (``truncated``
        may be None: the game never truncates by itself); here the reset sub-envs get reward 0 and
        no flags, and the time limit is applied.
        """
        if not self._started:
            raise RuntimeError(f"{type(self).__name__}: call reset() before step()")
        return (*self.step_unchecked(self._check_actions(actions)), self.current_info())

    def step_unchecked(self, actions: np.ndarray, autoreset: bool = True):
        """:meth:`step` for valid actions, unchecked, without the info: ``(obs, reward, terminated, truncated)``.

        ``actions`` must be an int64 array of shape ``(num_envs,)`` with every entry in the
        action space, and ``reset`` must have been called: nothing is checked. :meth:`current_info`
        gives the info. For callers that make their actions themselves and read the info rarely
        (ggp_agents' batched backend). ``autoreset=False`` steps the sub-envs that ended on as
        they are instead of resetting them, for a caller that ignores them until its next
        ``reset`` (what they return is then meaningless).
        """
        reward, terminated, truncated = self._step(actions, np.flatnonzero(self._needs_reset) if autoreset else _NONE)
        return self._observe(), reward, terminated, truncated

    def advance(self, actions: np.ndarray):
        """``step_unchecked(actions, autoreset=False)`` without the observation: ``(reward, terminated, truncated)``.

        For a caller that starts new episodes in some sub-envs (:meth:`restart`) before it reads
        the observation (:meth:`observation`), so that it is made once per step.
        """
        return self._step(actions, _NONE)

    def restart(self, idx: np.ndarray, seeds: list[int | None]) -> None:
        """Start new episodes in the sub-envs ``idx``, sub-env ``idx[j]`` as ``reset(seed=seeds[j])`` starts it.

        ``reset(seed=..., options={"reset_mask": ...})`` for those sub-envs, without making the
        observation and info (:meth:`observation` and :meth:`current_info` give them), after the
        first ``reset``; nothing is checked. For a caller that keeps every sub-env busy, starting
        the next episode of a queue in a sub-env whose episode ended (ggp_agents' batched backend).
        """
        idx = np.asarray(idx, dtype=np.intp)
        self._seed_envs(idx.tolist(), list(seeds))
        self._reset_envs(idx)
        self._elapsed[idx] = 0
        self._needs_reset[idx] = False

    def observation(self) -> np.ndarray:
        """Every sub-env's observation now, as :meth:`step` returns it (a new array)."""
        return self._observe()

    def _step(self, actions: np.ndarray, idx: np.ndarray):
        """One step of every sub-env, the sub-envs ``idx`` reset instead: ``(reward, terminated, truncated)``."""
        reward, terminated, truncated = self._advance(actions, idx)
        elapsed = self._elapsed
        elapsed += 1
        if idx.size:
            elapsed[idx] = 0
            reward[idx] = 0.0
            terminated[idx] = False
        if self.max_episode_steps is None:
            if truncated is None:
                truncated = np.zeros(self.num_envs, dtype=np.bool_)
        elif truncated is None:
            truncated = elapsed >= self.max_episode_steps  # reset sub-envs are at 0 < the limit
        else:
            truncated |= elapsed >= self.max_episode_steps
        if idx.size:
            truncated[idx] = False
        self._needs_reset = terminated | truncated
        return reward, terminated, truncated

    def current_info(self) -> dict:
        """Every sub-env's info now (as ``SyncVectorEnv`` batches it); the ``_key`` masks are all True, read-only."""
        info = {}
        for key, value in zip(self.info_keys, self._info_values()):
            info[key] = value.copy()
            info["_" + key] = self._all
        return info


    @property
    def needs_reset(self) -> np.ndarray:
        """Read-only bool array ``(num_envs,)``: the sub-envs that ended on the last step (the next ``step`` resets them)."""
        return _read_only(self._needs_reset)

    @property
    def episode_steps(self) -> np.ndarray:
        """Read-only int64 array ``(num_envs,)``: the steps each sub-env took since its episode began."""
        return _read_only(self._elapsed)

    def _check_actions(self, actions) -> np.ndarray:
        """The actions as an int64 array of shape ``(num_envs,)``; a clear ValueError otherwise."""
        a = actions if type(actions) is np.ndarray else np.asarray(actions)
        n = self._n_actions
        if a.shape == (self.num_envs,) and a.dtype.kind in "iu":
            # Viewed unsigned, negative actions are huge: one reduction checks both ends.
            if int(a.view(f"u{a.dtype.itemsize}").max()) < n:
                return a if a.dtype == np.int64 else a.astype(np.int64)
        names = ", ".join(f"{i} = {name}" for i, name in enumerate(self.template.action_names))
        raise ValueError(
            f"invalid actions {actions!r} for {type(self).__name__}: expected an integer array of shape "
            f"({self.num_envs},) with every entry in Discrete({n}): {names}"
        )

    # ------------------------------------------------------------------ hand-off
    @classmethod
    def supports_export(cls) -> bool:
        """Whether this game implements :meth:`export`."""
        return cls._export is not GameVectorEnv._export

    def export(self, i: int, env: GameEnv) -> int:
        """Put sub-env ``i``'s whole state into the single env ``env``; return its episode's steps so far.

        ``env`` must be an unwrapped ``single_env_class`` made with this vector env's arguments
        (``gym.make(id, ...).unwrapped``). From then on ``env.step`` gives what sub-env ``i``
        would give for the same actions, bit for bit, its random draws included (the vector env
        itself is left as it was). For the time limit of the registered id, add the returned
        count of steps to those ``env`` takes. Sub-env ``i``'s episode must not have ended.
        """
        if type(env) is not self.single_env_class:
            raise TypeError(f"export needs an unwrapped {self.single_env_class.__name__} (gym.make(...).unwrapped), got {type(env).__name__}")
        i = check_range("i", i, 0, self.num_envs - 1, integer=True)
        if not self._started or self._needs_reset[i]:
            raise ValueError(f"sub-env {i} has no episode going on (reset it first, or it ended on the last step)")
        differ = [k for k in self._game_args if getattr(env, k) != getattr(self.template, k)]
        if differ:
            raise ValueError(f"export: the single env's {', '.join(differ)} differ from this vector env's")
        self._export(i, env)
        return int(self._elapsed[i])

    # ----------------------------------------------------------------- rendering
    def render(self) -> tuple[np.ndarray, ...] | None:
        """In ``rgb_array`` mode, one ``(height, width, 3)`` frame per sub-env, drawn by the single env."""
        if self.render_mode is None:
            from gymnasium import logger

            logger.warn(
                "You are calling render method without specifying any render mode. "
                f'You can specify the render_mode at initialization, e.g. gym.make_vec("{self.env_id}", '
                'num_envs=..., vectorization_mode="vector_entry_point", render_mode="rgb_array")'
            )
            return None
        frames = []
        for i in range(self.num_envs):
            self._load_template(i)
            frames.append(self.template.render())
        return tuple(frames)

    def close_extras(self, **kwargs: Any) -> None:
        self.template.close()
