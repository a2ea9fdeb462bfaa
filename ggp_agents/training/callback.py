"""A function called after every generation of :func:`~ggp_agents.training.train` (``callback=``), which may stop the run.

>>> def stop_on_level_2(progress):                               # doctest: +SKIP
...     if progress.generation % 10:
...         return False                                         # check every 10th generation
...     champion = progress.champion()                           # the champion as champion.json would hold it now
...     return min(champion.evaluate(episodes=5, seed=1000)) > 130  # True: stop after this generation
>>> train("ggp/Platformer-v1", env_kwargs={"level": 2}, callback=stop_on_level_2)   # doctest: +SKIP

The call comes after the generation's log row and checkpoint (if one is due), so a callback that
raises loses nothing saved. A true return stops the run as any other stop does: the last checkpoint
written, the champion saved and played on its held-out seeds, ``stopped_by="callback"``. The
callback's own time is not training time (``elapsed``, ``time_limit``). It is not saved with the run:
:func:`~ggp_agents.training.resume` takes one again.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from ggp_agents.champion import Champion, champion_data
from ggp_agents.config import decode_nonfinite, strict_dumps
from ggp_agents.network import Network
from ggp_agents.training.finish import champion_fields

__all__ = ["Progress", "check_callback"]


def check_callback(callback) -> None:
    """A TypeError unless ``callback`` is None or callable."""
    if callback is not None and not callable(callback):
        raise TypeError(f"callback must be a function taking a Progress and returning True to stop (or None), got {callback!r:.80}")


@dataclass(frozen=True)
class Progress:
    """What a callback sees after a generation: its number, its log row, the training seconds so far."""

    generation: int  # generations done
    row: dict  # the generation's log.jsonl row (a copy)
    elapsed: float  # seconds of training so far (the time budget's clock)
    run_dir: Path
    _run: object = field(repr=False, compare=False)

    def champion(self) -> Champion:
        """The run's champion now, as :func:`~ggp_agents.champion.load_champion` would read it from the
        ``champion.json`` the run would write if it stopped here (no held-out figures yet); nothing is written."""
        run = self._run
        candidate, fitness = run.champions.final()
        network = run.strategy.network(candidate)
        fields = champion_fields(run, network, run.strategy.candidate_to_data(candidate), fitness, None)
        data = decode_nonfinite(json.loads(strict_dumps(champion_data(**fields))))  # the file's data, as a load reads it
        return Champion(data, Network.from_dict(data["network"]), self.run_dir / "champion.json")
