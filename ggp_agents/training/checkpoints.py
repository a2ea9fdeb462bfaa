"""A run's checkpoints as the trainer takes and writes them: the state after the last complete generation.

The trainer takes a snapshot after every complete generation (:meth:`Checkpoints.take`: the
checkpoint's text, made at once) and writes the last one every ``checkpoint_every`` generations, on
Ctrl-C and at the end (:meth:`Checkpoints.write`), so a Ctrl-C in the middle of a generation never
saves half of one, and a generation cut by the time limit goes back to the snapshot
(:meth:`Checkpoints.last`). The files themselves (names, format, atomic writes, which to keep) are
:class:`~ggp_agents.training.files.RunFiles`'.
"""

from __future__ import annotations

from pathlib import Path

from ggp_agents.config import loads_checked
from ggp_agents.training.files import RunFiles
from ggp_agents.training.run_dir import os_error, os_reason

__all__ = ["Checkpoints"]


class Checkpoints:
    """The snapshots and checkpoint writes of one run (module docstring); ``keep`` is ``keep_checkpoints``."""

    def __init__(self, files: RunFiles, keep: int):
        self.files, self.keep = files, keep
        self._snapshot: tuple | None = None  # (generation, checkpoint text) after the last complete generation
        self.written: int | None = None  # the generation of the last checkpoint written or loaded

    def take(self, generation: int, state: dict) -> None:
        """Remember ``state``, the run's after its complete generation ``generation`` (what a checkpoint writes)."""
        self._snapshot = (generation, self.files.checkpoint_text(generation, state))

    def last(self) -> dict:
        """The state of the last snapshot, read back."""
        return loads_checked(self._snapshot[1], "the last complete generation's state", "checkpoint")

    def write(self) -> Path:
        """Write the last snapshot. A write that fails (a full disk) is an OSError saying which checkpoint the run can resume from."""
        generation, text = self._snapshot
        try:
            path = self.files.write_checkpoint(generation, text, self.keep)
        except OSError as e:
            if self.written is None:
                raise  # a new run's first checkpoint: first() says what to do
            raise os_error(e, f"cannot write the checkpoint of generation {generation} in {self.files.checkpoint_dir} ({os_reason(e)}); "
                            f"the run is saved up to its checkpoint of generation {self.written}: make room and continue with "
                            f"`ggp resume {self.files.run_dir}`") from None
        self.written = generation
        return path

    def first(self, write_config, generation: int, state: dict) -> None:
        """A new run's first files, config.json (``write_config()``) and the generation-0 checkpoint of ``state`` (so a
        run that fails in its first generation can still be resumed), or neither: if one cannot be written (a full
        disk), what was written is removed, and the OSError says to start again."""
        try:
            write_config()
            self.take(generation, state)
            self.write()
        except OSError as e:
            for path in (self.files.checkpoint_dir / "checkpoint-000000.json", self.files.config_path):
                try:
                    path.unlink()
                except OSError:
                    pass
            raise os_error(e, f"cannot write the run's first files in {self.files.run_dir} ({os_reason(e)}); no checkpoint was written, "
                            "so there is nothing to resume: make room (or fix the permissions) and start again with the same "
                            "`ggp train` command") from None
