"""Where a run writes: the default run directory, the rule that a new run's directory is new or empty,
the check that a resumed run still plays the levels it started with, and the OSError a full disk becomes."""

from __future__ import annotations

import re
import time
from pathlib import Path

from ggp_agents.training.lock import LOCK_NAME

__all__ = ["check_same_levels", "default_run_dir", "os_error", "os_reason", "refuse_existing"]


def default_run_dir(env_id: str, algorithm: str, seed: int) -> Path:
    """Where a run goes without ``out``: ``runs/<env>-<algorithm>-seed<seed>-<time>``."""
    name = re.sub(r"[^A-Za-z0-9_.-]+", "-", env_id.split(":")[-1]).strip("-")
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{name}-{algorithm}-seed{seed}-{stamp}"


def refuse_existing(run_dir: Path) -> None:
    """A run directory must be new or empty: a FileExistsError for one holding a run (or what is left
    of one), a file, or a directory with other things in it (config.json, log.jsonl and the rest
    would be written among, or over, someone else's files)."""
    if run_dir.exists() and not run_dir.is_dir():
        raise FileExistsError(f"{run_dir} is a file, not a directory: choose a new directory with --out (out=)")
    if not (run_dir / "config.json").exists():
        own = lambda p: p.name == LOCK_NAME or (p.name == "checkpoints" and p.is_dir() and not any(p.iterdir()))  # noqa: E731
        others = sorted(p.name for p in run_dir.iterdir() if not own(p)) if run_dir.is_dir() else []  # ggp's own leftovers aside
        if others:
            shown = ", ".join(repr(n) for n in others[:3]) + (f" and {len(others) - 3} more" if len(others) > 3 else "")
            raise FileExistsError(f"{run_dir} is not empty ({shown}) and holds no ggp run: a run writes config.json, log.jsonl, "
                                  f"summary.json, champion.json and checkpoints/ into its directory, so choose a new or empty one "
                                  f"with --out (out=)")
        return
    if not any((run_dir / "checkpoints").glob("checkpoint-*.json")):
        raise FileExistsError(f"{run_dir} holds a config.json but no checkpoint (the run stopped before it wrote one): there is "
                              f"nothing to resume; remove {run_dir} or choose another --out, and start again")
    raise FileExistsError(f"{run_dir} already holds a run; continue it with `ggp resume {run_dir}` or choose another --out")


def os_reason(e: OSError) -> str:
    """What an OSError says, without its file name (the message names the place)."""
    return e.strerror or str(e)


def os_error(e: OSError, message: str) -> OSError:
    """An OSError with ``message`` and ``e``'s errno (``str`` of it is the message alone)."""
    error = OSError(message)
    error.errno = e.errno
    return error


def check_same_levels(recorded, now: dict | None, where: Path) -> None:
    """A ValueError if the levels the env plays now are not the ones config.json recorded when the run
    started (a level file edited, moved or replaced since): the resumed run would not be the same run.
    A config.json from before level sets records none, and is not checked."""
    if not isinstance(recorded, dict):
        return
    now = now or {}
    for part in ("training", "heldout"):
        before, after = recorded.get(part), now.get(part)
        if before == after:
            continue
        def named(d) -> str:
            if not isinstance(d, dict):
                return "no level set"
            items = d.get("levels")
            if isinstance(items, list):
                return "; ".join(f"{i.get('level')!r} sha256 {i.get('sha256')}" if isinstance(i, dict) else repr(i) for i in items)
            return str(d.get("summary", "?"))
        raise ValueError(
            f"{where}: the {part} levels are not the ones this run started with: it recorded {named(before)}, the env now plays "
            f"{named(after)}. A level file was changed, moved or replaced since, so a resume would not continue the same run: "
            f"put the run's levels back, or start a new run with `ggp train`"
        )
