"""The runs under a directory, one line each (``ggp runs``), and the facts of a run those lines show.

:func:`run_facts` reads a run directory into a :class:`RunFacts`: env, algorithm, seed,
generations, evaluations, the champion's training fitness, its held-out mean, whether it solved
the threshold, the training time, and the run's status:

- ``in progress``: a live ``ggp train`` or ``ggp resume`` holds the run's lock
  (:meth:`~ggp_agents.training.lock.RunLock.held`; a lock file left by a writer that was killed
  is no lock);
- ``finished``: not in progress, ``summary.json`` is there and no generation was logged after it;
- ``unfinished``: neither (interrupted or crashed: ``ggp resume RUN_DIR`` goes on).

Where locks cannot be told (no ``fcntl``, a file system without locks), ``in progress`` is a
guess from the files' times: not finished, and the log (or, before the first generation, the
config) written within the last :data:`ACTIVE_SECONDS` seconds or three of its generations,
whichever is longer.

:func:`find_runs` finds the run directories (folders holding ``config.json``) under a folder, at
any depth, without looking inside them. :func:`list_runs` reads them all, oldest first; a run
that cannot be read gets a line that says why instead of stopping the listing.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

from ggp_agents.config import read_json_object
from ggp_agents.reports._format import number
from ggp_agents.reports.report import RUN_FORMAT, RUN_FORMAT_VERSION, Run, load_run
from ggp_agents.training.lock import RunLock

__all__ = ["ACTIVE_SECONDS", "RunFacts", "add_runs_arguments", "find_runs", "list_runs", "run_facts", "run_runs", "runs_table"]

#: Where locks cannot be told: a run not finished whose files changed this recently (or within three of its
#: generations) is in progress.
ACTIVE_SECONDS = 120.0


@dataclass
class RunFacts:
    """One run's figures, as ``ggp runs`` and the comparison report show them (None: not known)."""

    path: Path
    env_id: str
    algorithm: str
    seed: int | None
    generations: int
    evaluations: int | None
    best: float | None  # the champion's training fitness (summary.json; before the end, the log's last row)
    heldout_mean: float | None
    heldout_std: float | None
    heldout_episodes: int
    threshold: float | None  # None: none, or one no run can reach (inf)
    solved: bool | None  # None: no threshold, no held-out figure, or not finished
    elapsed: float | None  # training seconds, across resumes
    stopped_by: str | None  # None until finished
    status: str  # "finished", "in progress" or "unfinished"
    updated: float  # when the run last wrote a file (seconds since the epoch)

    @property
    def verdict(self) -> str:
        """``yes``/``no`` once finished with a threshold and held-out figure; otherwise the status or ``n/a``."""
        if self.status != "finished":
            return self.status
        return "n/a" if self.solved is None else ("yes" if self.solved else "no")


def _mtime(path: Path) -> float | None:
    try:
        return path.stat().st_mtime
    except OSError:
        return None


def _finite(x) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else float(x)


def _status(run_dir: Path, finished: bool, last_row: dict | None, now: float) -> tuple[str, float]:
    log, config, summary = (_mtime(run_dir / name) for name in ("log.jsonl", "config.json", "summary.json"))
    updated = max(t for t in (log, config, summary, 0.0) if t is not None)
    held = RunLock(run_dir).held()
    if held:
        return "in progress", updated
    if finished and (log is None or summary >= log):
        return "finished", updated
    if held is not None:
        return "unfinished", updated
    seconds = float((last_row or {}).get("seconds") or 0.0)
    recent = (log if log is not None else config) or 0.0
    return ("in progress" if now - recent <= max(ACTIVE_SECONDS, 3 * seconds) else "unfinished"), updated


def run_facts(run: Run | str | os.PathLike, now: float | None = None) -> RunFacts:
    """The facts of a run (a :class:`~ggp_agents.reports.report.Run` or its directory).

    A directory whose config is readable but whose log holds no generation yet is a run of 0
    generations; anything else wrong is the error :func:`~ggp_agents.reports.report.load_run` raises.
    """
    now = time.time() if now is None else now
    if not isinstance(run, Run):
        path = Path(run)
        log = path / "log.jsonl"
        if path.is_dir() and (not log.exists() or not log.read_text(encoding="utf-8").strip()):
            config = read_json_object(path / "config.json", "run config", RUN_FORMAT, RUN_FORMAT_VERSION)
            status, updated = _status(path, False, None, now)
            train = config.get("train", {})
            return RunFacts(path, config.get("env_id", "?"), train.get("algorithm", "?"), train.get("seed"), 0, 0, None, None, None, 0,
                            _finite(config.get("fitness_threshold")), None, 0.0, None, status, updated)
        run = load_run(path)
    train, last, s = run.config["train"], run.log[-1], run.summary or {}
    held = (run.champion.data.get("heldout") or {}) if run.champion is not None else {}
    episodes = int(held.get("episodes") or 0)
    best = s.get("fitness", last.get("champion_fitness"))
    if best is None:
        best = max((r["best_so_far"] for r in run.log if r.get("best_so_far") is not None), default=None)
    status, updated = _status(run.path, run.summary is not None, last, now)
    finished = status == "finished"
    return RunFacts(
        path=run.path,
        env_id=run.config["env_id"],
        algorithm=run.algorithm,
        seed=train.get("seed"),
        generations=int(s["generations"] if finished and "generations" in s else last["generation"]),
        evaluations=s.get("evaluations", last.get("evaluations")) if finished else last.get("evaluations"),
        best=best,
        heldout_mean=_finite(held.get("mean")) if episodes else None,
        heldout_std=_finite(held.get("std")) if episodes else None,
        heldout_episodes=episodes,
        threshold=_finite(run.config.get("fitness_threshold")),
        solved=s.get("solved") if finished else None,
        elapsed=s.get("elapsed", last.get("elapsed")) if finished else last.get("elapsed"),
        stopped_by=s.get("stopped_by") if finished else None,
        status=status,
        updated=updated,
    )


def find_runs(root: str | os.PathLike) -> list[Path]:
    """The run directories (holding ``config.json``) at or under ``root``, in name order; hidden folders skipped."""
    root = Path(root)
    if not root.exists():
        raise FileNotFoundError(f"no such directory: {root} (runs go in runs/ by default; give the folder that holds them)")
    if not root.is_dir():
        raise ValueError(f"{root} is a file; give the folder that holds the run directories")
    found = []
    for here, dirs, files in os.walk(root):
        if "config.json" in files:
            found.append(Path(here))
            dirs[:] = []  # nothing inside a run is a run
        else:
            dirs[:] = sorted(d for d in dirs if not d.startswith("."))
    return sorted(found)


def list_runs(root: str | os.PathLike) -> list[RunFacts | tuple[Path, str]]:
    """:func:`run_facts` of every run under ``root``, oldest first (by when each last wrote a file);
    a run that cannot be read is ``(path, why)`` instead."""
    now = time.time()
    rows: list[tuple[float, RunFacts | tuple[Path, str]]] = []
    for path in find_runs(root):
        try:
            facts = run_facts(path, now)
            rows.append((facts.updated, facts))
        except (OSError, ValueError, KeyError, TypeError) as e:
            rows.append((_mtime(path / "config.json") or 0.0, (path, f"{type(e).__name__}: {e}" if isinstance(e, KeyError) else str(e))))
    return [r for _, r in sorted(rows, key=lambda item: item[0])]


# ------------------------------------------------------------------------------ command line
def _heldout(f: RunFacts) -> str:
    if f.heldout_mean is None:
        return "n/a"
    return f"{number(f.heldout_mean, 4)} ± {number(f.heldout_std, 3)}"


def _text_table(header: list[str], rows: list[list[str]], right: set[int]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]

    def line(cells):
        return "  ".join(c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(cells, widths))).rstrip()

    return "\n".join([line(header), line(["-" * w for w in widths]), *map(line, rows)])


def runs_table(listed: list[RunFacts | tuple[Path, str]], root: Path) -> str:
    """The listing as a text table, paths relative to ``root``."""
    rows = []
    for item in listed:
        if isinstance(item, tuple):
            path, why = item
            rows.append([_name(path, root), "", "", "", "", "", "", "", f"unreadable: {why}", ""])
            continue
        f = item
        rows.append([
            _name(f.path, root), f.env_id, f.algorithm, number(f.seed), number(f.generations), number(f.best, 4), _heldout(f),
            "n/a" if f.threshold is None else number(f.threshold, 6), f.verdict, time.strftime("%Y-%m-%d %H:%M", time.localtime(f.updated)),
        ])
    header = ["run", "env", "algo", "seed", "generations", "best", "held-out", "threshold", "solved", "updated"]
    return _text_table(header, rows, right={3, 4, 5, 7})


def _name(path: Path, root: Path) -> str:
    try:
        name = path.relative_to(root).as_posix()
    except ValueError:
        return str(path)
    return name if name != "." else str(path)


def add_runs_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The arguments of ``ggp runs`` (for a subcommand parser)."""
    parser.add_argument("root", metavar="DIR", nargs="?", default="runs", help="the folder holding run directories (default: %(default)s)")
    return parser


def run_runs(args: argparse.Namespace) -> int:
    """Print the listing ``ggp runs`` asks for; returns the number of runs listed."""
    root = Path(args.root)
    listed = list_runs(root)
    if not listed:
        print(f"no run directories under {root} (a run directory holds the config.json `ggp train` writes)")
        return 0
    print(runs_table(listed, root))
    print(f"\n{len(listed)} run(s) under {root}, oldest first; best is the champion's training fitness, held-out its mean ± std "
          "on fresh seeds; solved: held-out mean ≥ threshold. `ggp report DIR ...` compares them.")
    return len(listed)
