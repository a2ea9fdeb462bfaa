"""What ggp knows about an env id, in one place, resolved once.

:func:`resolve` turns what a user types (``"CartPole-v1"``, ``"module:Id"``, ``"ggp/pong_v0"``)
and its keyword arguments into an :class:`EnvRef`: a small, picklable value that every later
stage (the trainer, an evaluation backend, a worker process, a champion file) carries instead
of asking again. It holds:

- the id as given and its arguments (what files record);
- whether it is a **two-player** id (in PettingZoo's registry) that ggp trains by self-play, and
  then the single-player Gymnasium id of the same game against the built-in computer
  (:data:`TWO_PLAYER`), with the arguments translated for it;
- the Gymnasium id and arguments that :func:`make_env` builds for one-player episodes;
- whether the id has an **exact vector form** (:func:`exact_vector_class`) and its
  ``reward_threshold``;
- the **step cap** (``step_cap``): for a one-player env with no step limit of its own (its spec
  has no ``max_episode_steps`` and the arguments set none, as ``CliffWalking-v1``), the
  ``max_episode_steps`` given to :func:`resolve` (training's ``TrainConfig.max_episode_steps``)
  goes to ``gym.make``, whose ``TimeLimit`` truncates (not terminates) an episode at that many
  steps; every backend counts it the same way (:func:`plain_time_limit`).

:func:`level_set` reads an env's **level set** (the levels its episodes play, and which one a
reset seed plays), where the env describes one (the platformers: :mod:`ggp_envs.platformer.level_set`).

An unknown id is a ``ValueError`` that suggests the nearest registered ids (or, for an id
written PettingZoo's way, the self-play ids); arguments the env refuses are a ``ValueError``
naming the env.
"""

from __future__ import annotations

import difflib
import importlib
import json
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import pettingzoo
from gymnasium.envs.registration import load_env_creator
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, TimeLimit
from pettingzoo.env_registry.exceptions import PettingZooRegistryError

import ggp_envs  # noqa: F401  (registers ggp/ ids with Gymnasium and PettingZoo)
from ggp_envs.vector import GameVectorEnv

__all__ = [
    "TWO_PLAYER",
    "EnvRef",
    "TwoPlayerGame",
    "LevelSet",
    "agent_spaces",
    "exact_vector_class",
    "level_set",
    "make_env",
    "plain_time_limit",
    "resolve",
    "resolve_env_id",
    "versus_computer_kwargs",
]


@dataclass(frozen=True)
class TwoPlayerGame:
    """A two-player id self-play trains on, and the same game against the built-in computer.

    ``versus_computer`` is a Gymnasium id whose agent is the two-player env's ``paddle_0`` (the
    same rules object, observation and actions); ``kwargs`` maps a two-player argument to the
    argument of ``gym.make(versus_computer)`` that means the same (arguments not named there
    have no meaning against the computer and are dropped).
    """

    versus_computer: str
    kwargs: dict


#: Two-player ids ggp trains by self-play (our spelling), and their versus-computer games.
TWO_PLAYER = {
    "ggp/pong_v0": TwoPlayerGame("ggp/Pong-v0", {"target_score": "target_score", "max_cycles": "max_episode_steps"}),
}

_PETTINGZOO_STYLE = re.compile(r"_v\d+$")


@dataclass(frozen=True)
class EnvRef:
    """An env id resolved once (see the module docstring); plain, picklable data.

    ``make_id`` and ``make_kwargs`` are what :func:`make_env` passes to ``gym.make``: the id
    itself and its arguments for a one-player id, the versus-computer game for a two-player one.
    """

    env_id: str
    env_kwargs: dict = field(default_factory=dict)
    make_id: str = ""
    make_kwargs: dict = field(default_factory=dict)
    two_player: bool = False
    vector: bool = False
    reward_threshold: float | None = None
    step_cap: int | None = None


# ------------------------------------------------------------------------------ resolve
def _import_module_of(env_id: str) -> str:
    """The registry name of ``env_id``; a ``"module:Id"`` id imports ``module`` first."""
    if ":" not in env_id:
        return env_id
    module, name = env_id.split(":", 1)
    try:
        importlib.import_module(module)
    except ImportError as e:
        raise ValueError(f"cannot import module {module!r} for env id {env_id!r}: {e}") from None
    return name


def resolve_env_id(env_id: str) -> gym.envs.registration.EnvSpec:
    """The Gymnasium registry spec of a one-player ``env_id`` (``"module:Id"`` imports ``module`` first).

    An unknown id is a ValueError that suggests the nearest registered ids.
    """
    if not isinstance(env_id, str) or not env_id:
        raise ValueError(f"invalid env id {env_id!r}: expected a registered Gymnasium id such as 'CartPole-v1'")
    name = _import_module_of(env_id)
    if name not in gym.registry:
        close = difflib.get_close_matches(name, list(gym.registry), n=5, cutoff=0.5)
        hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        raise ValueError(f"unknown env id {name!r}{hint} (`ggp envs` lists the registered ids)")
    return gym.spec(name)


def _pettingzoo_spec(env_id: str):
    """PettingZoo's parallel-registry spec of ``env_id``, or None when it has none."""
    try:
        return pettingzoo.spec("parallel", env_id)
    except PettingZooRegistryError:
        return None


def _selfplay_keys() -> dict:
    """PettingZoo's spelling of each self-play id ("ggp/pong-v0") -> ours ("ggp/pong_v0")."""
    return {pettingzoo.EnvSpec(id=i).id: i for i in TWO_PLAYER}


def _unknown_two_player(env_id: str) -> str:
    keys = _selfplay_keys()
    names = {k: keys.get(k, k) for k in pettingzoo.parallel_registry}
    close = difflib.get_close_matches(env_id.replace("_v", "-v"), list(names), n=3, cutoff=0.6)
    hint = f"; did you mean {', '.join(repr(names[c]) for c in close)}?" if close else ""
    return (
        f"unknown two-player env id {env_id!r}{hint} Self-play trains on: {', '.join(TWO_PLAYER)} "
        "(`ggp envs` lists the single-player ids)"
    )


def _two_player_id(env_id) -> str | None:
    """Our spelling of ``env_id`` if it is a two-player id self-play trains on, None if it is a one-player id.

    A Gymnasium id (``"ggp/Pong-v0"``, ``"module:Id"``) is None. A PettingZoo env self-play does
    not know is refused with the ones it does (self-play needs the game's rules for its computer
    opponent); an id in neither registry written PettingZoo's way (``name_vN``) or naming an
    unknown version of a PettingZoo env is a ValueError listing the self-play ids, since a
    Gymnasium suggestion would mislead.
    """
    if not isinstance(env_id, str) or not env_id or ":" in env_id or env_id in gym.registry:
        return None
    spec = _pettingzoo_spec(env_id)
    if spec is not None:
        ours = _selfplay_keys().get(spec.id)
        if ours is None:
            raise ValueError(
                f"{env_id!r} is a PettingZoo env, but self-play trains only on {', '.join(TWO_PLAYER)} "
                "(it plays their rules directly, against their built-in computer opponent)"
            )
        return ours
    key = pettingzoo.EnvSpec(id=env_id).id if re.fullmatch(r"[\w.-]+(/[\w:.-]+)?", env_id) else env_id
    same_name = key.rsplit("-v", 1)[0] in {k.rsplit("-v", 1)[0] for k in pettingzoo.parallel_registry}
    if _PETTINGZOO_STYLE.search(env_id) or same_name:
        raise ValueError(_unknown_two_player(env_id))
    return None


_TWO_PLAYER_SPACES: dict = {}  # (id, arguments as JSON) -> one agent's spaces: each made once per process


def _two_player_spaces(env_id: str, env_kwargs: dict) -> tuple:
    """``(observation_space, action_space)`` of one agent, the same for both (self-play needs one
    policy for either side), from the two-player env made with ``env_kwargs``; a ValueError naming
    the env if it refuses them (render_mode is not a training argument)."""
    try:
        key = (env_id, json.dumps(env_kwargs, sort_keys=True))
    except TypeError:  # arguments that are not JSON data are checked every time
        key = None
    if key in _TWO_PLAYER_SPACES:
        return _TWO_PLAYER_SPACES[key]
    if "render_mode" in env_kwargs:
        raise ValueError(f"cannot make {env_id} with arguments {env_kwargs!r}: render_mode is not a training argument")
    try:
        env = pettingzoo.make("parallel", env_id, **env_kwargs)
    except (TypeError, ValueError) as e:
        raise ValueError(f"cannot make {env_id} with arguments {env_kwargs!r}: {e}") from None
    try:
        first, *others = env.possible_agents
        obs, act = env.observation_space(first), env.action_space(first)
        for agent in others:
            if env.observation_space(agent) != obs or env.action_space(agent) != act:
                raise ValueError(f"{env_id}: agents {first} and {agent} have different spaces; self-play needs one policy for both")
    finally:
        env.close()
    if key is not None:
        _TWO_PLAYER_SPACES[key] = (obs, act)
    return obs, act


def exact_vector_class(env_id: str):
    """The vector env class of a one-player ``env_id`` if it reproduces the single env exactly, else None.

    That is ggp's ``GameVectorEnv`` subclasses (parity-tested, one seed per sub-env), registered
    as the id's ``vector_entry_point``. Gymnasium's ``CartPoleVectorEnv`` is not one: its
    ``reset`` takes one seed for all sub-envs, so no sub-env can start as
    ``gym.make("CartPole-v1").reset(seed=s)`` does.
    """
    entry = resolve_env_id(env_id).vector_entry_point
    if entry is None:
        return None
    cls = load_env_creator(entry) if isinstance(entry, str) else entry
    return cls if isinstance(cls, type) and issubclass(cls, GameVectorEnv) else None


def versus_computer_kwargs(env_id: str, env_kwargs: dict) -> dict:
    """The arguments of the versus-computer game that mean what two-player ``env_kwargs`` mean."""
    names = TWO_PLAYER[env_id].kwargs
    return {names[k]: v for k, v in env_kwargs.items() if k in names}


def resolve(env_id: str, env_kwargs: dict | None = None, max_episode_steps: int | None = None) -> EnvRef:
    """``env_id`` and its arguments resolved into an :class:`EnvRef` (see the module docstring).

    The arguments of a two-player id are checked by making the two-player env (once per process
    for the same arguments); a one-player id's arguments are checked when the env is first made.
    ``max_episode_steps`` caps the episodes of a one-player env that has no step limit of its own
    (None: no cap); an env with a limit keeps its own.
    """
    kwargs = dict(env_kwargs or {})
    two = _two_player_id(env_id)
    if two is not None:
        _two_player_spaces(two, kwargs)  # checks the arguments
        game = TWO_PLAYER[two]
        return EnvRef(two, kwargs, game.versus_computer, versus_computer_kwargs(two, kwargs), two_player=True)
    spec = resolve_env_id(env_id)
    vector = exact_vector_class(env_id) is not None
    cap = None
    if max_episode_steps is not None and spec.max_episode_steps is None and kwargs.get("max_episode_steps") is None:
        cap = int(max_episode_steps)
        vector = False  # a vector form counts its own limit only; single envs count the cap (plain_time_limit)
    make_kwargs = kwargs if cap is None else {**kwargs, "max_episode_steps": cap}
    return EnvRef(env_id, kwargs, env_id, make_kwargs, two_player=False, vector=vector, reward_threshold=spec.reward_threshold,
                  step_cap=cap)


# --------------------------------------------------------------------------------- make
def make_env(env: EnvRef | str, env_kwargs: dict | None = None, render_mode: str | None = None) -> gym.Env:
    """``gym.make`` of a resolved env (or of an id and arguments, resolved here) with our errors.

    A two-player id gives the game against the built-in computer paddle (the agent is ``paddle_0``).
    """
    ref = env if isinstance(env, EnvRef) else resolve(env, env_kwargs)
    name = _import_module_of(ref.make_id)  # a worker process imports a "module:Id" module here
    kwargs = dict(ref.make_kwargs)
    if render_mode is not None:
        kwargs["render_mode"] = render_mode
    try:
        return gym.make(name, disable_env_checker=True, **kwargs)
    except (TypeError, ValueError) as e:
        raise ValueError(f"cannot make {ref.env_id} with arguments {ref.env_kwargs!r}: {e}") from None


def make_vector_env(ref: EnvRef, num_envs: int) -> GameVectorEnv:
    """The exact vector form of a one-player ``ref`` with ``num_envs`` sub-envs."""
    if not ref.vector:
        raise ValueError(f"{ref.env_id} has no exact vector form (see exact_vector_class)")
    try:
        return gym.make_vec(_import_module_of(ref.make_id), num_envs=num_envs, vectorization_mode="vector_entry_point", **ref.make_kwargs)
    except (TypeError, ValueError) as e:
        raise ValueError(f"cannot make the vector form of {ref.env_id} with arguments {ref.env_kwargs!r}: {e}") from None


def agent_spaces(ref: EnvRef) -> tuple:
    """``(observation_space, action_space)`` of the agent: one agent of a two-player env (the same
    for both: self-play needs one policy for either side), else the env's own."""
    if ref.two_player:
        return _two_player_spaces(ref.env_id, ref.env_kwargs)
    env = make_env(ref)
    try:
        return env.observation_space, env.action_space
    finally:
        env.close()


def plain_time_limit(env) -> tuple[bool, int | None]:
    """``(True, max_episode_steps or None)`` if ``env``'s wrappers are only Gymnasium's checks and time limit.

    Such an env can be stepped unwrapped with the time limit counted by the caller: the same
    values, without three wrapper calls per step. Any other wrapper: ``(False, None)``.
    """
    limit = None
    while isinstance(env, gym.Wrapper):
        if type(env) is TimeLimit:
            if env.spec is None:  # its limit is read from its spec
                return False, None
            limit = env.spec.max_episode_steps
        elif type(env) not in (OrderEnforcing, PassiveEnvChecker):
            return False, None
        env = env.env
    return True, limit


# ---------------------------------------------------------------------------- level sets
@dataclass(frozen=True)
class LevelSet:
    """The levels an env's episodes play, as the env describes them (``env.level_set()``: JSON data
    with ``count``, ``summary`` and ``unseen_kwargs``), and ``seed_level(seed)``: the label of the
    level ``env.reset(seed=seed)`` plays (the env's own method)."""

    description: dict
    seed_level: Callable[[int], Any]

    @property
    def count(self) -> int | None:
        """How many distinct levels the episodes draw from (None: unlimited)."""
        return self.description.get("count")

    @property
    def summary(self) -> str:
        return str(self.description.get("summary", ""))


def level_set(env: gym.Env, where: str = "the env") -> LevelSet | None:
    """The level set of ``env`` if its unwrapped env offers ``level_set()`` and ``seed_level(seed)``
    (the protocol of :mod:`ggp_envs.platformer.level_set`), else None. A description that is not a
    JSON object with an integer ``count`` >= 1 (or null) is a ValueError naming ``where``."""
    base = env.unwrapped
    describe, seed_level = getattr(base, "level_set", None), getattr(base, "seed_level", None)
    if not callable(describe) or not callable(seed_level):
        return None
    description = describe()
    try:
        description = json.loads(json.dumps(description, allow_nan=False))
    except (TypeError, ValueError) as e:
        raise ValueError(f"{where}: level_set() must return JSON data: {e}") from None
    count = description.get("count") if isinstance(description, dict) else None
    if not isinstance(description, dict) or not (count is None or (isinstance(count, int) and not isinstance(count, bool) and count >= 1)):
        raise ValueError(f"{where}: level_set() must return a JSON object whose 'count' is an integer >= 1 or null, got {description!r:.200}")
    return LevelSet(description, seed_level)
