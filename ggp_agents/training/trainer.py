"""Train by env id: the one module that knows both environments and algorithms.

>>> from ggp_agents import train                                   # doctest: +SKIP
>>> result = train("CartPole-v1", algorithm="neat", generations=30, seed=0)   # doctest: +SKIP
>>> result.fitness, result.heldout_mean, result.run_dir            # doctest: +SKIP

The loop reads top to bottom: ask, compile, evaluate, tell, champion, confirm, log, checkpoint,
stop. The env id is resolved once (:func:`ggp_agents.envs.resolve`) and the resolved value
travels in the evaluation task. Seeds: :mod:`~ggp_agents.training.seeds`; the champion (chosen on
validation seeds) and the confirmation of the fitness threshold on fresh seeds before the run
stops on it: :mod:`~ggp_agents.training.champion_policy`; the run directory's files:
:mod:`~ggp_agents.training.files`. At the end (:mod:`~ggp_agents.training.finish`) the champion is written to
``champion.json`` (:mod:`ggp_agents.champion`), evaluated on held-out seeds (:mod:`~ggp_agents.training.heldout`), and
the result written to ``summary.json``; the run is *solved* only if the held-out mean reaches the threshold, whatever stopped it. On an env
that plays a set of levels, the held-out episodes play the held-out levels and the files record
both sets (:mod:`~ggp_agents.training.levels`).

A backend may keep state of its own, such as self-play's hall of fame: the loop calls its
``after_generation(strategy, result)`` (whose dict joins the log row), saves its
``state_dict()`` in every checkpoint and gives it back through ``load_state_dict`` on resume.
A checkpoint holds the state after the last complete generation, so Ctrl-C in the middle of one
loses only that generation's work.

``time_limit`` is honoured within a generation: the generation's evaluations run in a
:func:`~ggp_agents.evaluation.core.time_budget` whose clock is the run's training time, and one
still running at the limit is cut between two env steps (process and Ray workers are stopped) and
discarded. The run goes back to the state after the last complete generation, writes its
checkpoint and stops with ``stopped_by="time_limit"``, so a resume with a longer limit gives the
uninterrupted run's result. The champion's held-out episodes at the end are not cut (they are its
judgement, and finish in their own time). A run cut before its first generation finishes has no
champion: :class:`NoChampionError`, saying how to resume.

:func:`train` and :func:`resume` hold the run directory's lock while they write
(:mod:`~ggp_agents.training.lock`: one writer per directory); ``train`` gives the run its id, and
``resume`` loads only that run's checkpoints (:mod:`~ggp_agents.training.files`). The champion is
saved before the held-out episodes, which retry a failing episode once on a fresh env as training
does. The evaluations a backend tried again are counted: each generation's in its log row
(``retries``), the run's in ``summary.json`` (``retries``; the held-out run's,
``heldout_retries``). A candidate whose fitness is NaN counts as the worst (the strategies'
rule); a generation whose every fitness is NaN or infinite is an
:class:`~ggp_agents.evaluation.EvaluationError` naming the env and the generation.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
import uuid
from pathlib import Path

import numpy as np

from ggp_agents.allowed_imports import check_env_id
from ggp_agents.config import decode_nonfinite, strict_dumps
from ggp_agents.envs import TWO_PLAYER, agent_spaces, resolve
from ggp_agents.evaluation.backends import make_backend, resolve_backend_name
from ggp_agents.evaluation.core import EnvTask, EvaluationError, OutOfTime, time_budget
from ggp_agents.selfplay import SelfPlayConfig, SelfPlayTask
from ggp_agents.spaces import SpaceAdapter
from ggp_agents.training.bounds import check_memory, check_workers, check_workers_backend
from ggp_agents.training.callback import Progress, check_callback
from ggp_agents.training.champion_policy import ChampionPolicy, top_candidates
from ggp_agents.training.checkpoints import Checkpoints
from ggp_agents.training.config import ALGORITHMS, EARLIER_TRAIN_SETTINGS, TrainConfig, algorithm_config, saved_algorithm_config
from ggp_agents.training.files import RunFiles
from ggp_agents.training.finish import finish_run
from ggp_agents.training.init_from import check_algorithm, check_spaces, read_source
from ggp_agents.training.levels import RunLevels
from ggp_agents.training.lock import RunLock
from ggp_agents.training.progress import progress_bar
from ggp_agents.training.result import NoChampionError, TrainResult, log_row
from ggp_agents.training.run_dir import check_same_levels, default_run_dir, refuse_existing

__all__ = ["NoChampionError", "TrainResult", "resume", "train"]


def _selfplay_config(value):
    """A SelfPlayConfig from an instance, a dict of fields or a .toml/.json path; None stays None."""
    return None if value is None else SelfPlayConfig.coerce(value, "selfplay")


class _Run:
    """One training run's state (shared by :func:`train` and :func:`resume`)."""

    def __init__(self, files: RunFiles, env_id: str, env_kwargs: dict, cfg: TrainConfig, algo_cfg, progress: bool, selfplay_cfg=None,
                 heldout_env_kwargs: dict | None = None, callback=None):
        self.files = files
        self.callback, self.stop_asked = callback, False  # the user's function after each generation; it asked to stop
        run_dir = files.run_dir
        self.run_dir, self.cfg, self.algo_cfg, self.progress = run_dir, cfg, algo_cfg, progress
        env = resolve(env_id, env_kwargs, cfg.max_episode_steps)
        self.env_id, self.env_kwargs = env.env_id, env.env_kwargs
        if selfplay_cfg is not None and not env.two_player:
            raise ValueError(f"selfplay settings are for two-player ids ({', '.join(TWO_PLAYER)}); {env_id} is a one-player env")
        self.selfplay_cfg = (selfplay_cfg or SelfPlayConfig()) if env.two_player else None
        self.adapter = SpaceAdapter(*agent_spaces(env), algo_cfg.output_activation)
        self.threshold = cfg.fitness_threshold if cfg.fitness_threshold is not None else env.reward_threshold
        if cfg.generations is None and cfg.time_limit is None and self.threshold is None:
            raise ValueError(
                f"{env_id} has no reward_threshold, so the run needs a stop: set generations, time_limit or fitness_threshold"
            )
        check_memory(cfg.algorithm, algo_cfg, self.adapter.n_inputs, self.adapter.n_outputs, cfg.memory_limit_gb, env_id,
                     cfg.episodes)
        self.strategy = ALGORITHMS[cfg.algorithm][0](algo_cfg, self.adapter.n_inputs, self.adapter.n_outputs, seed=cfg.seed)
        if env.two_player:
            self.task = SelfPlayTask(env, fitness_key=cfg.fitness_key, output_activation=algo_cfg.output_activation,
                                     selfplay=self.selfplay_cfg.to_dict())
        else:
            self.task = EnvTask(env, fitness_key=cfg.fitness_key, output_activation=algo_cfg.output_activation)
            if cfg.workers is not None:  # (resolving auto reads the CPUs busy, 0.2 s; make_backend does it again)
                check_workers(resolve_backend_name(cfg.backend, self.task), cfg.workers)
        self.levels = RunLevels(self.task, heldout_env_kwargs, cfg.cover_levels)  # the level sets, and the held-out task
        self.streams = self.levels.streams(cfg.seed)
        self.level_record = self.levels.record(self.streams, cfg.validation_episodes, cfg.heldout_episodes)
        self.evaluations = 0
        self.env_steps = 0
        self.elapsed = 0.0
        self.retries = 0  # evaluations the backend tried again, over the run (resumes included)
        self.last_best = -math.inf
        self.champions = ChampionPolicy(self.strategy, cfg.seed, cfg.validation_episodes, cfg.validation_top, cfg.confirmation_episodes,
                                        validate=not env.two_player, streams=self.streams)
        self._last_row = None
        self.backend = None  # made by generations(); may carry state of its own (state_dict/load_state_dict)
        self._generation_start = time.perf_counter()  # when the generation running now started
        self.checkpoints = Checkpoints(files, cfg.keep_checkpoints)
        self._backend_state = None
        self.init_from = None  # the record of the run whose population this one started from (init_from.py)

    # ------------------------------------------------------------------ files
    def write_config(self) -> None:
        self.files.write_config({
            "env_id": self.env_id,
            "env_kwargs": self.env_kwargs,
            "heldout_env_kwargs": self.levels.heldout_env_kwargs,
            "levels": self.level_record,
            "train": self.cfg.to_dict(),
            "algorithm_config": self.algo_cfg.to_dict(),
            "selfplay_config": None if self.selfplay_cfg is None else self.selfplay_cfg.to_dict(),
            "fitness_threshold": self.threshold,
            "spaces": self.adapter.signature(),
            **({"init_from": self.init_from} if self.init_from is not None else {}),
        })

    def start_from(self, source) -> None:
        """Begin from ``source``'s population (:mod:`~ggp_agents.training.init_from`), before :meth:`start`."""
        check_spaces(source, self.adapter.signature(), self.env_id)  # (train checked the algorithm)
        where = f"init_from={str(source.run_dir)!r}"
        try:
            self.strategy.start_from(source.strategy)
        except ValueError as e:
            raise ValueError(f"{where}: {e}") from None
        except (KeyError, TypeError, IndexError, AttributeError) as e:
            raise ValueError(f"{where}: its checkpoint's field 'strategy' is not a {self.cfg.algorithm} state this ggp reads: {e!r}") from None
        self.init_from = source.record()

    def state(self) -> dict:
        """The run's state after a complete generation: what a checkpoint holds."""
        return {
            "trainer": {"evaluations": self.evaluations, "env_steps": self.env_steps, "elapsed": self.elapsed, "last_best": self.last_best,
                        "retries": self.retries, **self.champions.state()},
            "log_row": self._last_row,  # restores the log's last line if a crash cut it off
            "backend": self.backend.state_dict() if hasattr(self.backend, "state_dict") else None,
            "strategy": self.strategy.state_dict(),
        }

    def snapshot(self) -> None:
        """Remember the state after a complete generation (:meth:`Checkpoints.take`)."""
        self.checkpoints.take(self.strategy.generation, self.state())

    def start(self) -> None:
        """A new run's first files: config.json and the generation-0 checkpoint, or neither (:meth:`Checkpoints.first`)."""
        self.checkpoints.first(self.write_config, self.strategy.generation, self.state())

    def restore(self, data: dict) -> None:
        """The state of a checkpoint (validated by :meth:`RunFiles.read_checkpoint`); a part the
        strategy or the champion cannot take is a ValueError naming the file and the field."""
        where = self.files.loaded_from
        try:
            self.strategy.load_state_dict(data["strategy"])
        except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
            raise ValueError(f"{where}: field 'strategy' is not a {self.cfg.algorithm} state this ggp reads: {e!r}") from None
        if self.strategy.generation != data["generation"]:
            raise ValueError(f"{where}: field 'strategy' is at generation {self.strategy.generation}, the checkpoint at {data['generation']}")
        t = data["trainer"]
        self.evaluations, self.env_steps, self.elapsed = int(t["evaluations"]), int(t["env_steps"]), float(t["elapsed"])
        self.last_best = float(t["last_best"])
        self.retries = int(t.get("retries", 0))  # a checkpoint written before retries were counted: none counted
        try:
            self.champions.restore(t)
            if self.champions.champion is not None:
                self.champions.final()  # the champion's candidate must load
        except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
            raise ValueError(f"{where}: field 'trainer.champion' is not a champion this ggp reads: {e!r}") from None
        self._last_row = data.get("log_row")
        if self._last_row is not None and not isinstance(self._last_row.get("generation"), int):
            raise ValueError(f"{where}: field 'log_row.generation' must be an integer")
        self._backend_state = data.get("backend")
        self.checkpoints.written = data["generation"]
        self.files.truncate_log(self.strategy.generation, self._last_row)

    # ------------------------------------------------------------------- loop
    def threshold_reached(self) -> bool:
        """The champion's confirmation mean reaches the threshold (without confirmation: the last
        generation's best training fitness does)."""
        if self.champions.confirming:
            return self.champions.confirmed(self.threshold)
        return self.last_best >= self.threshold

    def stop_reason(self) -> str | None:
        cfg = self.cfg
        if self.threshold is not None and self.threshold_reached():
            return "fitness_threshold"
        if cfg.generations is not None and self.strategy.generation >= cfg.generations:
            return "generations"
        if cfg.time_limit is not None and self.elapsed >= cfg.time_limit:
            return "time_limit"
        return "callback" if self.stop_asked else None

    def loop(self) -> TrainResult:
        """Generations until a stop (a generation still running at ``time_limit`` is cut: :meth:`cut`),
        then the champion's held-out episodes, which are outside the time budget: never cut."""
        with time_budget(self.cfg.time_limit, self.training_time):
            stopped_by = self.generations()
        return finish_run(self, stopped_by)

    def training_time(self) -> float:
        """Seconds of training so far, the generation running now included (the time budget's clock)."""
        return self.elapsed + (time.perf_counter() - self._generation_start)

    def cut(self) -> str:
        """The time limit passed in the middle of a generation: back to the state after the last
        complete one (what its checkpoint holds, so a resume goes on exactly as an uninterrupted run),
        the time spent on the unfinished one counted in this run's figures; the stop reason."""
        spent = time.perf_counter() - self._generation_start
        data = self.checkpoints.last()
        self.strategy.load_state_dict(data["strategy"])
        t = data["trainer"]
        self.evaluations, self.env_steps, self.last_best = int(t["evaluations"]), int(t["env_steps"]), float(t["last_best"])
        self.champions.restore(t)
        self.elapsed = float(t["elapsed"]) + spent
        return "time_limit"

    def start_backend(self):
        """The run's backend, with the state a checkpoint saved for it (self-play's hall of fame)."""
        cfg = self.cfg
        try:
            backend = make_backend(cfg.backend, self.task, workers=cfg.workers, address=cfg.address, timeout=cfg.worker_timeout)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM while workers or Ray start: the checkpoints on disk are the run's
            print(f"\ninterrupted while the {cfg.backend} backend started: nothing was lost (the checkpoint of generation "
                  f"{self.strategy.generation} is on disk); continue with:\n  ggp resume {self.run_dir}")
            raise
        if self._backend_state is not None and hasattr(backend, "load_state_dict"):
            try:
                backend.load_state_dict(self._backend_state)
            except ValueError as e:
                backend.close()
                raise ValueError(f"{self.files.loaded_from}: field 'backend' is not a {backend.name} state this ggp reads: {e}") from None
        return backend

    def generations(self) -> str:
        """Ask, evaluate, tell, log and checkpoint until :meth:`stop_reason` gives one; the reason."""
        cfg, strategy = self.cfg, self.strategy
        backend = self.backend = self.start_backend()
        self.snapshot()
        bar = progress_bar(cfg, self.progress, strategy.generation)
        stopped_by = None
        try:
            while (stopped_by := self.stop_reason()) is None:
                row = self.generation(backend)
                self.snapshot()
                if bar is not None:
                    bar.update(row, self.elapsed)
                if strategy.generation % cfg.checkpoint_every == 0:
                    self.checkpoints.write()
                if self.callback is not None:
                    self.stop_asked = bool(self.callback(Progress(strategy.generation, dict(row), self.elapsed, self.run_dir, self)))
        except KeyboardInterrupt:
            path = self.checkpoints.write()
            if bar is not None:
                bar.close()
            print(f"\ninterrupted: checkpoint {path} written; continue with:\n  ggp resume {self.run_dir}")
            raise
        except OutOfTime:
            stopped_by = self.cut()
        finally:
            backend.close()
        if bar is not None:
            bar.close()
        self.checkpoints.write()
        return stopped_by

    def generation(self, backend) -> dict:
        """One generation: ask, compile, evaluate, tell, champion, confirm, log; its log row."""
        cfg, strategy = self.cfg, self.strategy
        start = self._generation_start = time.perf_counter()
        retries_before = backend.retries
        candidates = strategy.ask()
        networks = [strategy.network(c) for c in candidates]
        seeds = self.streams.generation(strategy.generation, cfg.episodes)
        result = backend.evaluate(networks, seeds)
        if not np.isfinite(np.asarray(result.fitnesses, dtype=np.float64)).any():
            raise EvaluationError(
                f"every candidate's fitness on {self.env_id} in generation {strategy.generation + 1} is NaN or infinite: "
                "the env's rewards (or its fitness_key values) are not finite numbers. A candidate whose fitness is "
                "not finite counts as the worst; when all are, the env needs fixing"
            )
        top = top_candidates(strategy, candidates, result.fitnesses, self.champions.shortlist)
        metrics = strategy.tell(result.fitnesses)
        result.steps += self.champions.update(top, networks, backend)
        result.steps += self.champions.confirm(self.threshold, backend)
        seconds = time.perf_counter() - start
        self.elapsed += seconds
        self.evaluations += len(candidates)
        self.env_steps += result.steps
        retried = backend.retries - retries_before
        self.retries += retried
        row = log_row(strategy.generation, networks, result, seconds, metrics, {
            "best_so_far": strategy.best_fitness, **self.champions.figures(self.threshold),
            "evaluations": self.evaluations, "env_steps": self.env_steps, "elapsed": self.elapsed, "retries": retried,
        })
        if (levels := self.levels.labels(seeds)) is not None:
            row["levels"] = levels  # the level each training episode played
        if hasattr(backend, "after_generation"):  # a stateful evaluator (self-play's hall of fame)
            row.update(backend.after_generation(strategy, result) or {})
        self.last_best = row["best"]
        self.files.append_log(row)
        self._last_row = row
        return row

def train(
    env_id: str,
    algorithm: str = "neat",
    *,
    config=None,
    pop_size: int | None = None,
    env_kwargs: dict | None = None,
    out: str | os.PathLike | None = None,
    progress: bool = False,
    selfplay=None,
    heldout_env_kwargs: dict | None = None,
    init_from: str | os.PathLike | None = None,
    callback=None,
    **settings,
) -> TrainResult:
    """Evolve a player for ``env_id`` (any registered Gymnasium id, or ``"module:Id"``).

    ``config`` is the algorithm's config (a ``NEATConfig``/``CNEConfig``, a dict of its fields or
    a .toml/.json path); ``pop_size`` overrides its population size; ``env_kwargs`` go to
    ``gym.make``; ``settings`` are :class:`TrainConfig` fields (``generations``, ``episodes``,
    ``seed``, ``fitness_threshold``, ``fitness_key``, ``time_limit``, ``backend``, ``workers``,
    ``address``, ``heldout_episodes``, ``validation_episodes``, ``validation_top``,
    ``confirmation_episodes``, ``cover_levels``, ``checkpoint_every``, ``keep_checkpoints``). ``out`` is the run
    directory (default ``runs/<env>-<algorithm>-seed<seed>-<time>``). ``selfplay``: for a two-player id, the
    :class:`~ggp_agents.selfplay.SelfPlayConfig` (an instance, a dict of its fields or a
    .toml/.json path): match length, opponents, hall of fame. ``heldout_env_kwargs``: env arguments
    overriding ``env_kwargs`` for the champion's held-out episodes, e.g. levels it never trained on
    (None: the env's unseen levels where it names them, as ``ggp/PlatformerGen-v0`` with
    ``num_levels`` does, else the training env; see :mod:`~ggp_agents.training.levels`). ``init_from``: the
    directory of another run whose population (at its newest checkpoint) this run starts from, on this
    env and with its own seed: a staged curriculum (:mod:`~ggp_agents.training.init_from`); the
    algorithm config is then the source's unless ``config`` is given. ``callback``: a function called with a
    :class:`~ggp_agents.training.callback.Progress` after each generation; a true return stops the run
    (``stopped_by="callback"``), as :mod:`~ggp_agents.training.callback` tells.
    """
    unknown = sorted(set(settings) - {f.name for f in dataclasses.fields(TrainConfig)} - {"algorithm"})
    if unknown:
        known = ", ".join(f.name for f in dataclasses.fields(TrainConfig) if f.name != "algorithm")
        raise TypeError(f"train() got unknown setting(s) {', '.join(unknown)}; known: {known}")
    cfg = TrainConfig.from_dict({**settings, "algorithm": algorithm})
    check_workers_backend(cfg.backend, cfg.workers)
    check_callback(callback)
    source = None
    if init_from is not None:
        source = read_source(init_from)
        check_algorithm(source, cfg.algorithm)
        if config is None:
            config = source.algorithm_config
    algo_cfg = algorithm_config(cfg.algorithm, config, pop_size)
    env_kwargs = _as_written(dict(env_kwargs or {}))
    if heldout_env_kwargs is not None:
        if not isinstance(heldout_env_kwargs, dict):
            raise ValueError(f"heldout_env_kwargs must be a dict of env arguments overriding env_kwargs (or None), got {heldout_env_kwargs!r:.80}")
        heldout_env_kwargs = _as_written(heldout_env_kwargs)
    run_dir = Path(out) if out is not None else default_run_dir(env_id, cfg.algorithm, cfg.seed)
    refuse_existing(run_dir)
    run = _Run(RunFiles(run_dir, uuid.uuid4().hex), env_id, env_kwargs, cfg, algo_cfg, progress, _selfplay_config(selfplay),
               heldout_env_kwargs, callback)
    if source is not None:
        run.start_from(source)
    with RunLock(run_dir):
        refuse_existing(run_dir)  # again, under the lock: another train may have started it meanwhile
        run.start()  # config.json and the generation-0 checkpoint, or neither
        return run.loop()


def _as_written(env_kwargs: dict) -> dict:
    """``env_kwargs`` as config.json holds them (numpy numbers as Python's), so that the run and a
    resume of it use the same values; arguments that are not JSON data are a ValueError."""
    try:
        return decode_nonfinite(json.loads(strict_dumps(env_kwargs)))
    except (TypeError, ValueError) as e:
        raise ValueError(f"env_kwargs must be JSON data (numbers, strings, booleans, lists, objects) to be saved with the run: {e}") from None


def resume(run_dir: str | os.PathLike, progress: bool = False, callback=None, **overrides) -> TrainResult:
    """Continue a run from its last checkpoint; the result equals an uninterrupted run's.

    ``overrides`` may change the stop settings (``generations``, ``time_limit``,
    ``fitness_threshold``) to extend a finished run; ``callback`` is :func:`train`'s (a run does not save it). A run whose config.json predates
    ``validation_top`` and ``confirmation_episodes`` goes on by the rules it started with (both 0),
    and one that predates ``max_episode_steps`` without a step cap, as it started.

    The run directory is locked while it runs (another writer is a
    :class:`~ggp_agents.training.lock.RunInUseError`); only this run's checkpoints are loaded, a
    corrupt newest one is passed over for the newest intact one, and a bad log line is kept aside,
    each with a :class:`~ggp_agents.training.files.RunFileWarning`. An env id ``"module:Id"`` in
    config.json is refused unless the module is allowed (:mod:`ggp_agents.allowed_imports`).
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"run directory not found: {run_dir}")
    if not (run_dir / "config.json").exists():
        raise FileNotFoundError(f"{run_dir} holds no run to resume (no config.json): start one with `ggp train ENV_ID --out {run_dir}`")
    allowed = {"generations", "time_limit", "fitness_threshold"}
    bad = sorted(set(overrides) - allowed)
    if bad:
        raise TypeError(f"resume() can only change {', '.join(sorted(allowed))}; got {', '.join(bad)}")
    check_callback(callback)
    with RunLock(run_dir):
        files = RunFiles(run_dir)
        meta = files.read_config()
        where = files.config_path
        check_env_id(meta["env_id"], where)  # a "module:Id" from a file imports only what the user allowed
        cfg = _from_file(lambda: TrainConfig.from_dict({**EARLIER_TRAIN_SETTINGS, **meta["train"], **overrides}), where, "train")
        algo_cfg = _from_file(lambda: algorithm_config(cfg.algorithm, saved_algorithm_config(cfg.algorithm, meta["algorithm_config"]), None),
                              where, "algorithm_config")
        selfplay_cfg = _from_file(lambda: _selfplay_config(meta.get("selfplay_config")), where, "selfplay_config")
        checkpoint = files.latest_checkpoint()
        run = _Run(files, meta["env_id"], meta["env_kwargs"], cfg, algo_cfg, progress, selfplay_cfg,
                   meta.get("heldout_env_kwargs") or {}, callback)  # none recorded: a run from before level sets, held out on its training env
        check_same_levels(meta.get("levels"), run.level_record, where)
        run.init_from = meta.get("init_from")  # kept in config.json when a resume rewrites it
        if "fitness_threshold" not in overrides:
            run.threshold = meta.get("fitness_threshold", run.threshold)
        run.restore(checkpoint)
        if overrides:
            run.write_config()
        return run.loop()


def _from_file(make, path: Path, field: str):
    """``make()``, a ValueError in it naming the file and the field it was read from."""
    try:
        return make()
    except ValueError as e:
        raise ValueError(f"{path}: field {field!r}: {e}") from None
