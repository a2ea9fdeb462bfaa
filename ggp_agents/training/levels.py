"""A run's level sets: the levels it trains on, the ones its champion is judged on, and the record of both.

On an env that describes its levels (:func:`ggp_agents.envs.level_set`: the platformers), a run
trains, validates and confirms on the env made with ``env_kwargs`` (the *training* levels), and
plays its held-out episodes, the final judgement, on the env made with ``env_kwargs`` overridden
by ``heldout_env_kwargs`` (the *held-out* levels). Left unset, ``heldout_env_kwargs`` is the
training env's ``unseen_kwargs``: for ``ggp/PlatformerGen-v0`` with ``num_levels=N`` the levels
from ``start_level + N`` on; for other envs (hand-made levels, files) nothing, so the held-out
episodes play the training levels unless the user gives others (``{}`` asks for that explicitly).
The arguments are checked, and the held-out env's spaces compared with the training env's, when
the run starts.

:meth:`RunLevels.record` is what ``config.json``, ``champion.json`` and ``summary.json`` say: the
training levels (the env's description), the levels the validation episodes play, and the
held-out levels with the arguments that make them; each log row lists the levels of its
generation's training episodes. An env without a level set records none, and trains as before.
"""

from __future__ import annotations

import dataclasses
import json

from ggp_agents.envs import LevelSet, level_set, resolve
from ggp_agents.training.seeds import SeedStreams

__all__ = ["RunLevels", "heldout_summary"]


def _read_levels(task, where: str) -> LevelSet | None:
    env, _ = task.make()
    try:
        return level_set(env, where)
    finally:
        env.close()


class RunLevels:
    """The training and held-out level sets of a run (None each for an env without one), the task
    the held-out episodes play and the held-out arguments as config.json records them."""

    def __init__(self, task, heldout_env_kwargs: dict | None, cover: bool):
        ref = task.env
        self.training = None if ref.two_player else _read_levels(task, ref.env_id)
        if heldout_env_kwargs is not None and not isinstance(heldout_env_kwargs, dict):
            raise ValueError(f"heldout_env_kwargs must be a dict of env arguments overriding env_kwargs (or None), "
                             f"got {type(heldout_env_kwargs).__name__}")
        if heldout_env_kwargs is None:
            unseen = None if self.training is None else self.training.description.get("unseen_kwargs")
            heldout_env_kwargs = dict(unseen or {})
        if heldout_env_kwargs and ref.two_player:
            raise ValueError(f"heldout_env_kwargs are for one-player envs; {ref.env_id} is a two-player id (its held-out "
                             "episodes play the computer opponent)")
        self.heldout_env_kwargs = json.loads(json.dumps(heldout_env_kwargs))
        self.heldout_task, self.heldout = task, self.training
        if self.heldout_env_kwargs:
            kwargs = {**ref.env_kwargs, **self.heldout_env_kwargs}
            try:
                self.heldout_task = dataclasses.replace(task, env_id=resolve(ref.env_id, kwargs, ref.step_cap))
                self.heldout = _read_levels(self.heldout_task, f"{ref.env_id} with the held-out arguments")
            except ValueError as e:
                raise ValueError(f"heldout_env_kwargs={self.heldout_env_kwargs!r}: {e}") from None
            self._check_spaces(task)
        self.streams_levels = (self.training, self.heldout) if cover else (None, None)

    def _check_spaces(self, task) -> None:
        signatures = []
        for t in (task, self.heldout_task):
            env, adapter = t.make()
            env.close()
            signatures.append(adapter.signature())
        if signatures[0] != signatures[1]:
            raise ValueError(f"heldout_env_kwargs={self.heldout_env_kwargs!r} make {task.env_id} with spaces {signatures[1]}, "
                             f"but training has {signatures[0]}: the champion could not play them")

    def streams(self, seed: int) -> SeedStreams:
        """The run's seed streams, spread over the level sets (unless the run does not cover levels)."""
        return SeedStreams(seed, *self.streams_levels)

    def labels(self, seeds: list[int]) -> list | None:
        """The training levels the episodes of ``seeds`` play (None: no level set)."""
        return None if self.training is None else [self.training.seed_level(s) for s in seeds]

    def record(self, streams: SeedStreams, validation_episodes: int, heldout_episodes: int) -> dict | None:
        """What the run files record (None: no level set): ``training`` and ``heldout``, the two envs'
        descriptions (the held-out one with the ``env_kwargs`` that make it), the levels the
        ``validation`` episodes and the ``heldout_played`` episodes play, and whether the held-out
        episodes play the training env (``heldout_on_training_levels``)."""
        if self.training is None and self.heldout is None:
            return None
        heldout = None if self.heldout is None else {**self.heldout.description, "env_kwargs": self.heldout_task.env_kwargs}
        return {
            "training": None if self.training is None else self.training.description,
            "validation": self.labels(streams.validation(validation_episodes)) or [],
            "heldout": heldout,
            "heldout_played": [] if self.heldout is None else [self.heldout.seed_level(s) for s in streams.heldout(heldout_episodes)],
            "heldout_on_training_levels": not self.heldout_env_kwargs,
        }


def heldout_summary(record: dict) -> str:
    """One line on a record's held-out levels (:meth:`RunLevels.record`), for summaries and reports."""
    text = (record.get("heldout") or {}).get("summary", "?")
    if record.get("heldout_on_training_levels"):
        unlimited = (record.get("training") or {}).get("count", 0) is None
        text += (" (the training env; its levels are unlimited, so nearly every held-out episode plays a level never trained on)"
                 if unlimited else " (the training levels: no held-out levels given)")
    return text
