"""A run directory's files: ``config.json``, ``log.jsonl`` and ``checkpoints/``.

- ``config.json``: the resolved run: env id and arguments, training settings, algorithm config,
  and the run's identity: ``run_id`` (a random id made when ``train`` starts) and ``config_hash``
  (:func:`config_hash`: the SHA-256 of the settings that decide the run's course);
- ``log.jsonl``: one JSON object per generation (fitness best/mean/std/min, species, network
  size, evaluations, env steps, the evaluations retried after a failure, rates, elapsed time);
- ``checkpoints/checkpoint-GGGGGG.json``: the whole strategy, trainer and backend state every
  ``checkpoint_every`` generations, at the end and on Ctrl-C (the last ``keep_checkpoints``
  kept), from which a run continues exactly. Each names its run id, config hash and generation
  first (format version 2; version 1 had none of them).

Every file is written to a temporary name and renamed (``log.jsonl`` is appended; a line cut off
by a crash is restored from the checkpoint on resume), so an interruption never leaves a
half-written file. Everything written is strict JSON: a non-finite number is the string
``"NaN"``, ``"Infinity"`` or ``"-Infinity"`` (:func:`ggp_agents.config.strict_dumps`).
(``champion.json`` and ``summary.json`` are written at the end of a run:
:mod:`ggp_agents.champion`, :mod:`ggp_agents.training.trainer`.)

**What resume trusts.** A checkpoint is this run's when its name is exactly
``checkpoint-NNNNNN.json``, the generation inside it is ``NNNNNN`` and its run id and config hash
are this run's (a run whose config.json has no run id, written before ids, takes checkpoints
without one). Resume loads the newest such checkpoint; a newer one that cannot be read (empty,
truncated, not JSON, the wrong structure) is renamed ``checkpoint-NNNNNN.json.bad-<time>`` and the
run goes on from the newest intact one, with a :class:`RunFileWarning` naming both. Another
run's checkpoint and every other file (``checkpoint-keep.json``, ``checkpoint-000010-backup.json``)
is neither loaded nor deleted; rotation deletes only this run's checkpoints, and one of another
run in the way of a new checkpoint is renamed ``... .replaced-<time>`` first.

**The log is history.** Resume keeps every intact row up to the checkpoint's generation (the
later ones are computed again, identically). A line that is not a row (not JSON, not an object
with an integer ``generation``) is reported by its line number, and the log as it was is kept
in ``log.jsonl.bad-<time>``; it is never a reason to drop the rows after it. Only a last line
cut off by a crash (no newline at its end) is dropped without a word.

**Validated.** config.json, every checkpoint and every log row are checked after parsing: a
field of the wrong type is a ValueError naming the file and the field.
"""

from __future__ import annotations

import hashlib
import re
import time
import warnings
from pathlib import Path

from ggp_agents import __version__
from ggp_agents.config import atomic_write_text, loads_checked, read_json_object, strict_dumps

__all__ = ["CHECKPOINT_FORMAT", "CHECKPOINT_VERSION", "FORMAT_VERSION", "RUN_FORMAT", "RunFileWarning", "RunFiles", "config_hash"]

RUN_FORMAT = "ggp-run"
CHECKPOINT_FORMAT = "ggp-checkpoint"
#: config.json's version. run_id and config_hash are fields added without a new version: a reader
#: of version 1 ignores them, and a version-1 file without them is a run from before ids.
FORMAT_VERSION = 1
#: Checkpoints: 2 added the run id, the config hash and strict JSON; 1 is still read.
CHECKPOINT_VERSION = 2
CHECKPOINT_VERSIONS = (1, 2)
#: The settings resume may change, and where candidates are evaluated (every backend gives the same
#: result): left out of the config hash.
NOT_HASHED = ("generations", "time_limit", "fitness_threshold", "backend", "workers", "address", "memory_limit_gb", "worker_timeout")

_CHECKPOINT_NAME = re.compile(r"checkpoint-(\d{6})\.json")
_HEAD_RUN_ID = re.compile(r'"run_id": (null|"([^"\\]*)")')
_HEAD_HASH = re.compile(r'"config_hash": (null|"([^"\\]*)")')
_HEAD_GENERATION = re.compile(r'"generation": (\d+)')


class RunFileWarning(UserWarning):
    """A run file was passed over or kept aside (a corrupt checkpoint, a foreign one, a bad log line)."""


def _warn(message: str) -> None:
    warnings.warn(message, RunFileWarning, stacklevel=3)


def _stamp() -> str:
    return time.strftime("%Y%m%d-%H%M%S")


def config_hash(config: dict) -> str:
    """SHA-256 of what decides a run's course in ``config``: the env, its arguments and spaces, the
    training settings but the stop settings and the backend (:data:`NOT_HASHED`), the algorithm and
    self-play configs, and the run it started from, if any. Two runs with the same hash and seed give the same result."""
    train = {k: v for k, v in config["train"].items() if k not in NOT_HASHED}
    keyed = {k: config.get(k) for k in ("env_id", "env_kwargs", "algorithm_config", "selfplay_config", "spaces")}
    if config.get("heldout_env_kwargs"):  # only when set, so that the hash of a run from before them is unchanged
        keyed["heldout_env_kwargs"] = config["heldout_env_kwargs"]
    if config.get("init_from"):  # the population it started from, by its identity (not by where it lay)
        keyed["init_from"] = {k: config["init_from"].get(k) for k in ("run_id", "config_hash", "generation")}
    return hashlib.sha256(strict_dumps({**keyed, "train": train}, sort_keys=True).encode()).hexdigest()


# ------------------------------------------------------------------- validation
def _kind(value) -> str:
    return "null" if value is None else type(value).__name__


def check_field(data: dict, name: str, types: tuple, path, optional: bool = False, where: str = ""):
    """``data[name]`` if it is one of ``types`` (``float`` takes ints, never bools); else a ValueError
    naming ``path`` and the field (``where`` is the enclosing field, ``"trainer."``)."""
    if name not in data:
        if optional:
            return None
        raise ValueError(f"{path}: field {where + name!r} is missing")
    value = data[name]
    if value is None and type(None) in types:
        return value
    ok = any(
        isinstance(value, t) and not (isinstance(value, bool) and t in (int, float)) for t in types if t is not type(None)
    ) or (float in types and isinstance(value, int) and not isinstance(value, bool))
    if not ok:
        names = " or ".join("null" if t is type(None) else {"float": "number", "dict": "object", "list": "array", "str": "string",
                                                               "int": "integer"}.get(t.__name__, t.__name__) for t in types)
        shown = "" if value is None else f" {value!r:.80}"
        raise ValueError(f"{path}: field {where + name!r} must be {names}, found {_kind(value)}{shown}")
    return value


def _check_config(data: dict, path) -> dict:
    check_field(data, "env_id", (str,), path)
    check_field(data, "env_kwargs", (dict,), path)
    check_field(data, "train", (dict,), path)
    check_field(data, "algorithm_config", (dict,), path)
    check_field(data, "selfplay_config", (dict, type(None)), path, optional=True)
    check_field(data, "heldout_env_kwargs", (dict, type(None)), path, optional=True)
    check_field(data, "levels", (dict, type(None)), path, optional=True)
    check_field(data, "init_from", (dict, type(None)), path, optional=True)
    check_field(data, "fitness_threshold", (float, type(None)), path, optional=True)
    check_field(data, "run_id", (str, type(None)), path, optional=True)
    check_field(data, "config_hash", (str, type(None)), path, optional=True)
    return data


def _check_checkpoint(data: dict, path) -> dict:
    generation = check_field(data, "generation", (int,), path)
    if generation < 0:
        raise ValueError(f"{path}: field 'generation' must be >= 0, found {generation}")
    trainer = check_field(data, "trainer", (dict,), path)
    for name, types in (("evaluations", (int,)), ("env_steps", (int,)), ("elapsed", (float,)), ("last_best", (float,))):
        check_field(trainer, name, types, path, where="trainer.")
    check_field(trainer, "champion", (dict, type(None)), path, optional=True, where="trainer.")
    check_field(trainer, "confirmation_attempts", (int,), path, optional=True, where="trainer.")
    check_field(trainer, "retries", (int,), path, optional=True, where="trainer.")
    check_field(data, "strategy", (dict,), path)
    check_field(data, "log_row", (dict, type(None)), path, optional=True)
    check_field(data, "backend", (dict, type(None)), path, optional=True)
    return data


def _is_row(row) -> bool:
    return isinstance(row, dict) and isinstance(row.get("generation"), int) and not isinstance(row["generation"], bool)


class RunFiles:
    """The files of the run in ``run_dir``; ``run_id``/``hash`` are the run's identity (None: a run
    from before ids), set by :meth:`write_config` and :meth:`read_config`."""

    def __init__(self, run_dir: str | Path, run_id: str | None = None, hash: str | None = None):
        self.run_dir = Path(run_dir)
        self.run_id, self.hash = run_id, hash
        self.loaded_from: Path | None = None  # the checkpoint latest_checkpoint returned

    @property
    def config_path(self) -> Path:
        return self.run_dir / "config.json"

    @property
    def log_path(self) -> Path:
        return self.run_dir / "log.jsonl"

    @property
    def checkpoint_dir(self) -> Path:
        return self.run_dir / "checkpoints"

    # ------------------------------------------------------------------ config
    def write_config(self, data: dict) -> None:
        """``config.json``: ``data`` with the format, its version, ggp's version and the run's identity
        (the hash is made once, when the run starts: a resume that changes a stop setting keeps it)."""
        self.run_dir.mkdir(parents=True, exist_ok=True)
        if self.hash is None and self.run_id is not None:
            self.hash = config_hash(data)
        data = {"format": RUN_FORMAT, "format_version": FORMAT_VERSION, "ggp_version": __version__, "run_id": self.run_id,
                "config_hash": self.hash, **data}
        atomic_write_text(self.config_path, strict_dumps(data, indent=2) + "\n")

    def read_config(self) -> dict:
        data = _check_config(read_json_object(self.config_path, "run config", RUN_FORMAT, FORMAT_VERSION), self.config_path)
        self.run_id, self.hash = data.get("run_id"), data.get("config_hash")
        return data

    # ------------------------------------------------------------- checkpoints
    def checkpoint_text(self, generation: int, state: dict) -> str:
        """A checkpoint of the state after ``generation`` complete generations, as the text written
        (the identity first, so :meth:`_identity` reads it from the file's head)."""
        data = {"format": CHECKPOINT_FORMAT, "format_version": CHECKPOINT_VERSION, "ggp_version": __version__, "run_id": self.run_id,
                "config_hash": self.hash, "generation": generation, **state}
        return strict_dumps(data) + "\n"

    def _numbered(self) -> list[tuple[int, Path]]:
        """``(generation, path)`` of every file named exactly ``checkpoint-NNNNNN.json``, newest first."""
        if not self.checkpoint_dir.is_dir():
            return []
        found = [(int(m.group(1)), p) for p in self.checkpoint_dir.iterdir() if (m := _CHECKPOINT_NAME.fullmatch(p.name)) and p.is_file()]
        return sorted(found, reverse=True)

    def _identity(self, path: Path) -> tuple | None:
        """``(run_id, config_hash, generation)`` from a checkpoint's first bytes, None if they are not a checkpoint's."""
        try:
            with open(path, "rb") as f:
                head = f.read(1024).decode("utf-8", "replace")
        except OSError:
            return None
        if not head.startswith("{") or CHECKPOINT_FORMAT not in head or not (g := _HEAD_GENERATION.search(head)):
            return None
        run_id, hashed = _HEAD_RUN_ID.search(head), _HEAD_HASH.search(head)
        return (run_id.group(2) if run_id else None), (hashed.group(2) if hashed else None), int(g.group(1))

    def _ours(self, identity: tuple | None, generation: int) -> bool:
        return identity is not None and identity == (self.run_id, self.hash, generation)

    def write_checkpoint(self, generation: int, text: str, keep: int) -> Path:
        """Write a checkpoint's ``text``; delete all but the newest ``keep`` of this run's."""
        self.checkpoint_dir.mkdir(parents=True, exist_ok=True)
        path = self.checkpoint_dir / f"checkpoint-{generation:06d}.json"
        if path.exists() and not self._ours(self._identity(path), generation):
            aside = path.with_name(f"{path.name}.replaced-{_stamp()}")
            path.rename(aside)
            _warn(f"{path} was not written by this run; kept as {aside.name}")
        atomic_write_text(path, text)
        ours = [p for g, p in self._numbered() if self._ours(self._identity(p), g)]
        for old in ours[keep:]:
            old.unlink()
        return path

    def read_checkpoint(self, path: Path, generation: int) -> dict:
        """A checkpoint's data, validated; a ValueError naming the file and what is wrong."""
        data = _check_checkpoint(read_json_object(path, "checkpoint", CHECKPOINT_FORMAT, CHECKPOINT_VERSIONS), path)
        if data["generation"] != generation:
            raise ValueError(f"{path}: field 'generation' is {data['generation']}, but the file is named for generation {generation}")
        return data

    def latest_checkpoint(self, set_aside: bool = True) -> dict:
        """The newest checkpoint of this run that reads (see the module docstring); FileNotFoundError
        when there is none. ``set_aside=False`` leaves unreadable newer ones where they are (for a
        reader that does not own the run, as another run started from its population)."""
        unreadable, foreign = [], []
        for generation, path in self._numbered():
            try:
                data = self.read_checkpoint(path, generation)
            except (OSError, ValueError) as e:
                unreadable.append((path, e))
                continue
            identity = (data.get("run_id"), data.get("config_hash"))
            if identity != (self.run_id, self.hash):
                foreign.append(path)
                _warn(f"{path} is not this run's checkpoint (run id {identity[0]}, config hash {str(identity[1])[:12]}; "
                      f"this run: {self.run_id}, {str(self.hash)[:12]}); not loaded, left as it is")
                continue
            for bad, error in unreadable:
                if not set_aside:
                    _warn(f"the newest checkpoint {bad} cannot be read ({error}); reading {path}")
                    continue
                aside = bad.with_name(f"{bad.name}.bad-{_stamp()}")
                bad.rename(aside)
                _warn(f"the newest checkpoint {bad} cannot be read ({error}); kept as {aside.name}; resuming from {path}")
            self.loaded_from = path
            return data
        what = "; ".join(f"{p.name}: {e}" for p, e in unreadable)
        more = f" (unreadable: {what})" if unreadable else ""
        more += f" (not this run's: {', '.join(p.name for p in foreign)})" if foreign else ""
        if not unreadable and not foreign:
            more += (f"; the run stopped before it wrote one, so nothing of it is saved: remove {self.run_dir} and start again with "
                     "`ggp train` and the same settings")
        raise FileNotFoundError(f"{self.run_dir} has no checkpoint of this run to resume from (checkpoints/checkpoint-NNNNNN.json){more}")

    # --------------------------------------------------------------------- log
    def append_log(self, row: dict) -> None:
        with open(self.log_path, "a", encoding="utf-8") as f:
            f.write(strict_dumps(row) + "\n")

    def truncate_log(self, generation: int, last_row: dict | None) -> None:
        """Keep the intact log rows up to ``generation`` (later ones are recomputed, identically);
        restore the checkpoint's ``last_row`` if a crash cut it off. A bad line is reported and the
        log as it was kept aside (see the module docstring)."""
        if not self.log_path.exists():
            return
        text = self.log_path.read_text(encoding="utf-8", errors="replace")
        lines = text.splitlines()
        keep, last, bad = [], 0, []
        for number, line in enumerate(lines, 1):
            if not line.strip():
                continue
            torn = number == len(lines) and not text.endswith("\n")
            try:
                row = loads_checked(line, f"{self.log_path}, line {number}", "log row")
            except ValueError as e:
                if not torn:  # a line cut off by a crash can only be the last one, without its newline
                    bad.append((number, str(e)))
                continue
            if not _is_row(row):
                bad.append((number, f"{self.log_path}, line {number}: not an object with an integer 'generation'"))
                continue
            if row["generation"] <= generation:
                keep.append(line)
                last = max(last, row["generation"])
        if bad:
            aside = self.log_path.with_name(f"{self.log_path.name}.bad-{_stamp()}")
            atomic_write_text(aside, text)
            numbers = ", ".join(str(n) for n, _ in bad)
            _warn(f"{self.log_path}: line(s) {numbers} are not log rows ({bad[0][1]}); they are left out, the intact rows "
                  f"kept, and the log as it was is in {aside.name}")
        if last_row is not None and last_row["generation"] == generation and last < last_row["generation"]:
            keep.append(strict_dumps(last_row))
        atomic_write_text(self.log_path, "".join(k + "\n" for k in keep))
