"""``champion.json``: a trained player as versioned data, and loading it back safely.

Schema (``format_version`` 3)::

    {
      "format": "ggp-champion", "format_version": 3, "ggp_version": "0.1.0",
      "run_id": <the run's id>, "config_hash": <its config's hash>,   # see ggp_agents.training.files
      "algorithm": "neat" | "cne",
      "env_id": "ggp/FlappyBird-v0", "env_kwargs": {...},
      "spaces": {"observation": <signature>, "action": <signature>},
      "network": <Network.to_dict()>,   # what plays
      "genome": <the algorithm's candidate as data>,
      "fitness": <training fitness>, "heldout": {"episodes", "mean", "std", "fitness_key"},
      "seed": <run seed>, "generation": <generations trained>,
      "max_episode_steps": <the step cap training applied to an env with no limit of its own, or null>,
      "levels": {"training", "validation", "heldout", ...} | null   # the run's level sets (ggp_agents.training.levels)
    }

``max_episode_steps`` and ``levels`` were added to version 3 without a new version (a file without ``levels`` is a run on an env
without a level set, or from before level sets). Version 3 added the run's identity and strict JSON (a non-finite figure, such as the held-out
mean of a run without held-out episodes, is the string ``"NaN"``; see
:func:`ggp_agents.config.strict_dumps`); version 2 recurrent networks (the network's
``"recurrent"`` weights); version 1 files, which hold only feed-forward networks, load and play as
before. ``max_episode_steps`` was added to version 3 without a new version (a file without it has
no cap: its env has a limit of its own, or it was trained before caps); the champion plays its env
with that cap, as in training. A file that is missing, truncated, not JSON, nested too deeply, of another format or
version, with a field of the wrong type, with weights that are not finite numbers, or whose env's
spaces differ from the ones it was trained on is refused with an error that says which file and
which field. An env id ``"module:Id"`` whose module the user has not allowed is refused too
(:mod:`ggp_agents.allowed_imports`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ggp_agents import __version__
from ggp_agents.allowed_imports import check_env_id
from ggp_agents.config import atomic_write_text, read_json_object, strict_dumps
from ggp_agents.envs import make_env, resolve
from ggp_agents.evaluation.serial import RetryingEnv, evaluate_candidate
from ggp_agents.network import Network
from ggp_agents.spaces import SpaceAdapter

__all__ = ["Champion", "champion_data", "load_champion", "save_champion"]

FORMAT = "ggp-champion"
FORMAT_VERSION = 3
#: Versions :func:`load_champion` reads (1: feed-forward networks only; 2: no run identity).
READABLE_VERSIONS = (1, 2, 3)
_REQUIRED = ("algorithm", "env_id", "env_kwargs", "spaces", "network", "fitness", "seed")
#: The type each field must have: JSON's names for what a message prints.
_TYPES = {"algorithm": (str, "a string"), "env_id": (str, "a string"), "env_kwargs": (dict, "an object"), "spaces": (dict, "an object"),
          "network": (dict, "an object"), "fitness": ((int, float), "a number"), "seed": (int, "an integer"),
          "heldout": ((dict, type(None)), "an object or null"), "generation": ((int, type(None)), "an integer or null"),
          "max_episode_steps": ((int, type(None)), "an integer or null"),
          "levels": ((dict, type(None)), "an object or null")}


def save_champion(path, **fields) -> None:
    """Write ``champion.json`` at ``path`` (to a temporary name, then renamed): :func:`champion_data` of ``fields``."""
    atomic_write_text(path, strict_dumps(champion_data(**fields)) + "\n")


def champion_data(
    *, algorithm, env_id, env_kwargs, adapter: SpaceAdapter, network: Network, genome, fitness, heldout, seed, generation,
    run_id: str | None = None, config_hash: str | None = None, max_episode_steps: int | None = None, levels: dict | None = None,
) -> dict:
    """The fields of a champion file (the schema above), as JSON data."""
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "ggp_version": __version__,
        "run_id": run_id,
        "config_hash": config_hash,
        "algorithm": algorithm,
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "spaces": adapter.signature(),
        "network": network.to_dict(),
        "genome": genome,
        "fitness": fitness,
        "heldout": heldout,
        "seed": seed,
        "generation": generation,
        "max_episode_steps": max_episode_steps,
        "levels": levels,
    }


@dataclass
class Champion:
    """A loaded champion: its network, what it was trained on, and a policy for that env."""

    data: dict
    network: Network
    path: Path

    @property
    def env_id(self) -> str:
        return self.data["env_id"]

    @property
    def env_kwargs(self) -> dict:
        return dict(self.data["env_kwargs"])

    def make_env(self, render_mode: str | None = None, check: bool = True, env_kwargs: dict | None = None):
        """The env it was trained on (or its id with ``env_kwargs`` instead, such as the held-out
        levels of ``data["levels"]["heldout"]["env_kwargs"]``), with an adapter; its spaces are
        checked against the file's."""
        env_kwargs = self.env_kwargs if env_kwargs is None else dict(env_kwargs)
        env = make_env(resolve(self.env_id, env_kwargs, self.data.get("max_episode_steps")), render_mode=render_mode)
        adapter = SpaceAdapter(env.observation_space, env.action_space, self.network.output_activation)
        if check and adapter.signature() != self.data["spaces"]:
            env.close()
            raise ValueError(
                f"{self.path}: the env {self.env_id} with {env_kwargs} now has spaces "
                f"{adapter.signature()}, but the champion was trained on {self.data['spaces']}"
            )
        return env, adapter

    def policy(self, adapter: SpaceAdapter):
        """A fresh player for one episode: ``act = champion.policy(adapter)``, then ``act(obs)`` each
        step (a recurrent network keeps its state in it, from 0.0; make a new one per episode)."""
        network, encode, decode = self.network, adapter.encode, adapter.decode
        state = network.initial_state()
        return lambda obs: decode(network.activate(encode(obs), state))

    def evaluate(self, episodes: int = 10, seed: int = 0, fitness_key: str | None = "default") -> list[float]:
        """Fitness of one episode per seed ``seed, seed+1, ...`` (the training fitness_key by default).

        An episode that raises is played once more on a fresh env, as in training
        (:class:`~ggp_agents.evaluation.serial.RetryingEnv`), then reported."""
        if fitness_key == "default":
            fitness_key = (self.data.get("heldout") or {}).get("fitness_key")
        runner = RetryingEnv(self.make_env)
        try:
            return [runner.run(f"episode {i + 1} (seed {seed + i}) on {self.env_id}", evaluate_candidate, self.network, [seed + i],
                               fitness_key)[0] for i in range(episodes)]
        finally:
            runner.close()


def load_champion(path: str | os.PathLike) -> Champion:
    path = Path(path)
    if path.is_dir():
        path = path / "champion.json"
    data = read_json_object(path, "champion file", FORMAT, READABLE_VERSIONS)
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise ValueError(f"{path} is missing field(s) {', '.join(missing)}")
    for name, (types, what) in _TYPES.items():
        value = data.get(name)
        if name in data and (not isinstance(value, types) or isinstance(value, bool)):
            raise ValueError(f"{path}: field {name!r} must be {what}, found {type(value).__name__} {value!r:.80}")
    if isinstance(data.get("max_episode_steps"), int) and data["max_episode_steps"] < 1:
        raise ValueError(f"{path}: field 'max_episode_steps' must be an integer >= 1 or null, found {data['max_episode_steps']!r}")
    check_env_id(data["env_id"], path)  # a "module:Id" from a file imports only what the user allowed
    try:
        network = Network.from_dict(data["network"])  # finite weights only
    except ValueError as e:
        raise ValueError(f"{path}: {e}" if str(e).startswith("field ") else f"{path}: field 'network': {e}") from None
    return Champion(data, network, path)
