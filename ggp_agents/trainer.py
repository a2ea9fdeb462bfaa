"""Train by env id: the one module that knows both environments and algorithms.

>>> from ggp_agents import train                                   # doctest: +SKIP
>>> result = train("CartPole-v1", algorithm="neat", generations=30, seed=0)   # doctest: +SKIP
>>> result.fitness, result.heldout_mean, result.run_dir            # doctest: +SKIP

The loop reads top to bottom: ask, compile, evaluate, tell, log, checkpoint, stop. Every candidate
of a generation faces the same K reset seeds, fresh each generation and derived from the run's
seed alone (so any backend, and a resumed run, sees the same ones). The champion is the best
candidate by training fitness; a later candidate that ties it (a fitness ceiling, such as
CartPole's 500 on every training episode) replaces it if it does better on
``validation_episodes`` validation seeds. At the end the champion is evaluated on held-out seeds.
Training, validation and held-out seeds are disjoint streams of the run's seed.

A run directory holds:

- ``config.json``: the resolved run: env id and arguments, training settings, algorithm config;
- ``log.jsonl``: one JSON object per generation (fitness best/mean/std/min, species, network
  size, evaluations, env steps, rates, elapsed time);
- ``checkpoints/checkpoint-GGGGGG.json``: the whole strategy and trainer state every
  ``checkpoint_every`` generations, at the end and on Ctrl-C (the last ``keep_checkpoints``
  kept), from which :func:`resume` continues exactly;
- ``champion.json``: the champion (see :mod:`ggp_agents.champion`);
- ``summary.json``: the result.

Every file is written to a temporary name and renamed (``log.jsonl`` is appended; a line cut off
by a crash is restored from the checkpoint on resume), so an interruption never leaves a
half-written file. A checkpoint holds the state after the last complete generation, so Ctrl-C in
the middle of one loses only that generation's work.

An evaluator (``backend``) may keep state of its own, such as self-play's hall of fame: the loop
calls its ``after_generation(strategy, result)`` (whose dict joins the log row), saves its
``state_dict()`` in every checkpoint and gives it back through ``load_state_dict`` on resume.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ggp_agents import __version__
from ggp_agents.champion import save_champion
from ggp_agents.config import Config, atomic_write_text, option, read_json_object
from ggp_agents.evaluation import EnvTask, SerialBackend, evaluate_candidate, make_env, resolve_env_id
from ggp_agents.spaces import SpaceAdapter

__all__ = [
    "ALGORITHMS", "TrainConfig", "algorithm_config", "TrainResult", "train", "resume", "generation_seeds", "heldout_seeds",
    "validation_seeds",
]

RUN_FORMAT = "ggp-run"
CHECKPOINT_FORMAT = "ggp-checkpoint"
FORMAT_VERSION = 1


def _algorithms():
    from ggp_agents.cne import CNE, CNEConfig
    from ggp_agents.neat import NEAT, NEATConfig

    return {"neat": (NEAT, NEATConfig), "cne": (CNE, CNEConfig)}


#: Algorithm names accepted by :func:`train`.
ALGORITHMS = ("neat", "cne")
BACKENDS = ("auto", "serial", "process", "ray", "batched")


@dataclass(frozen=True)
class TrainConfig(Config):
    """How to train; the algorithm's own settings are its config (``NEATConfig``, ``CNEConfig``)."""

    algorithm: str = option("neat", "the algorithm", choices=ALGORITHMS)
    generations: int | None = option(100, "stop after this many generations (None: no limit)", low=1)
    episodes: int = option(3, "episodes per candidate per generation (K); fitness is their mean", low=1)
    seed: int = option(0, "seed of the run: strategy, episode seeds, held-out seeds", low=0)
    fitness_threshold: float | None = option(None, "stop when a generation's best reaches this (None: the env's reward_threshold)")
    fitness_key: str | None = option(None, "use info[key] at the end of an episode as its fitness instead of the return")
    time_limit: float | None = option(None, "stop after this many seconds of training (None: no limit)", low=0.0, low_open=True)
    backend: str = option(
        "auto", "where candidates are evaluated ('auto': batched where the env has an exact vector form, else serial)", choices=BACKENDS
    )
    workers: int | None = option(None, "worker processes or actors for process and ray (None: every CPU)", low=1)
    address: str | None = option(None, "Ray cluster address for the ray backend ('auto', 'HOST:PORT'; None: a local instance)")
    heldout_episodes: int = option(20, "episodes on fresh seeds to evaluate the champion at the end", low=0)
    validation_episodes: int = option(
        5, "episodes on validation seeds that decide between candidates tied at the champion's training fitness "
        "(a ceiling such as CartPole's 500; 0: the first to reach it stays champion)", low=0,
    )
    checkpoint_every: int = option(10, "generations between checkpoints", low=1)
    keep_checkpoints: int = option(3, "checkpoints kept on disk (older ones are deleted)", low=1)


@dataclass
class TrainResult:
    """What a run produced."""

    champion: Any
    network: Any
    fitness: float
    heldout_mean: float
    heldout_std: float
    generations: int
    evaluations: int
    env_steps: int
    elapsed: float
    stopped_by: str
    run_dir: Path

    def summary(self) -> dict:
        return {
            "fitness": self.fitness,
            "heldout_mean": self.heldout_mean,
            "heldout_std": self.heldout_std,
            "generations": self.generations,
            "evaluations": self.evaluations,
            "env_steps": self.env_steps,
            "elapsed": self.elapsed,
            "stopped_by": self.stopped_by,
        }


def generation_seeds(seed: int, generation: int, k: int) -> list[int]:
    """The K reset seeds every candidate of ``generation`` faces (from the run seed only)."""
    return [int(s) for s in np.random.SeedSequence(seed, spawn_key=(0, generation)).generate_state(k)]


def heldout_seeds(seed: int, k: int) -> list[int]:
    """Seeds for the final evaluation of the champion, apart from every training seed."""
    return [int(s) for s in np.random.SeedSequence(seed, spawn_key=(1,)).generate_state(k)]


def validation_seeds(seed: int, k: int) -> list[int]:
    """Seeds that break ties for champion, apart from the training and the held-out seeds."""
    return [int(s) for s in np.random.SeedSequence(seed, spawn_key=(2,)).generate_state(k)]


def _make_backend(task: EnvTask, cfg: TrainConfig):
    from ggp_agents.selfplay import SelfPlayBackend, SelfPlayTask

    if isinstance(task, SelfPlayTask):  # a two-player env: matches against a hall of fame and the computer
        if cfg.backend not in ("auto", "serial"):
            raise ValueError(f"self-play ({task.env_id}) evaluates serially: use backend='serial', not {cfg.backend!r}")
        return SelfPlayBackend(task, workers=cfg.workers)
    name = cfg.backend
    if name == "auto":
        from ggp_agents.batched import exact_vector_class

        name = "batched" if exact_vector_class(task.env_id) is not None else "serial"
    if name == "serial":
        return SerialBackend(task)
    from ggp_agents.backends import make_backend

    return make_backend(name, task, workers=cfg.workers, address=cfg.address)


def algorithm_config(algorithm: str, config=None, pop_size: int | None = None):
    """The algorithm's validated config from a config object, a dict of fields or a .toml/.json path."""
    if algorithm not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algorithm!r}: expected one of {', '.join(ALGORITHMS)}")
    cls = _algorithms()[algorithm][1]
    cfg = cls() if config is None else cls.coerce(config, f"config for {algorithm}")
    if pop_size is not None:
        cfg = cfg.replace(pop_size=pop_size)
    return cfg


def _selfplay_config(value):
    """A SelfPlayConfig from an instance, a dict of fields or a .toml/.json path; None stays None."""
    if value is None:
        return None
    from ggp_agents.selfplay import SelfPlayConfig

    return SelfPlayConfig.coerce(value, "selfplay")


def _default_run_dir(env_id: str, algorithm: str, seed: int) -> Path:
    name = re.sub(r"[^A-Za-z0-9_.-]+", "-", env_id.split(":")[-1]).strip("-")
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{name}-{algorithm}-seed{seed}-{stamp}"


class _Run:
    """One training run's state and files (shared by :func:`train` and :func:`resume`)."""

    def __init__(self, run_dir: Path, env_id: str, env_kwargs: dict, cfg: TrainConfig, algo_cfg, progress: bool, selfplay_cfg=None):
        self.run_dir, self.env_id, self.env_kwargs, self.cfg, self.algo_cfg = run_dir, env_id, env_kwargs, cfg, algo_cfg
        self.progress = progress
        from ggp_agents import selfplay

        two_player = selfplay.is_two_player(env_id)  # a PettingZoo id: self-play, no Gymnasium spec
        if selfplay_cfg is not None and not two_player:
            raise ValueError(f"selfplay settings are for two-player ids ({', '.join(selfplay.SELFPLAY_IDS)}); {env_id} is a one-player env")
        self.selfplay_cfg = (selfplay_cfg or selfplay.SelfPlayConfig()) if two_player else None
        spec = None if two_player else resolve_env_id(env_id)
        if two_player:
            spaces = selfplay.agent_spaces(env_id, env_kwargs)  # one agent's; both paddles share them
        else:
            probe = make_env(env_id, env_kwargs)
            spaces = probe.observation_space, probe.action_space
            probe.close()
        self.adapter = SpaceAdapter(*spaces, algo_cfg.output_activation)
        reward_threshold = None if spec is None else spec.reward_threshold
        self.threshold = cfg.fitness_threshold if cfg.fitness_threshold is not None else reward_threshold
        if cfg.generations is None and cfg.time_limit is None and self.threshold is None:
            raise ValueError(
                f"{env_id} has no reward_threshold, so the run needs a stop: set generations, time_limit or fitness_threshold"
            )
        strategy_cls = _algorithms()[cfg.algorithm][0]
        self.strategy = strategy_cls(algo_cfg, self.adapter.n_inputs, self.adapter.n_outputs, seed=cfg.seed)
        if two_player:
            self.task = selfplay.SelfPlayTask(env_id, dict(env_kwargs), cfg.fitness_key, algo_cfg.output_activation, self.selfplay_cfg.to_dict())
        else:
            self.task = EnvTask(env_id, dict(env_kwargs), cfg.fitness_key, algo_cfg.output_activation)
        self.evaluations = 0
        self.env_steps = 0
        self.elapsed = 0.0
        self.last_best = -math.inf
        # The champion: the strategy's best-so-far, except that a candidate tied with it on
        # training fitness replaces it when it does better on the validation seeds (self-play
        # keeps the strategy's best: its fitness is against a changing hall of fame).
        self.validate = cfg.validation_episodes > 0 and not two_player
        self.champion = None  # {"candidate": data, "fitness": float, "validation": float | None}
        self._last_row = None
        self.backend = None  # made by loop(); may carry state of its own (state_dict/load_state_dict)
        self._backend_state = None

    # ------------------------------------------------------------------ files
    @property
    def checkpoint_dir(self) -> Path:
        return self.run_dir / "checkpoints"

    def write_config(self) -> None:
        self.run_dir.mkdir(parents=True, exist_ok=True)
        data = {
            "format": RUN_FORMAT,
            "format_version": FORMAT_VERSION,
            "ggp_version": __version__,
            "env_id": self.env_id,
            "env_kwargs": self.env_kwargs,
            "train": self.cfg.to_dict(),
            "algorithm_config": self.algo_cfg.to_dict(),
            "selfplay_config": None if self.selfplay_cfg is None else self.selfplay_cfg.to_dict(),
            "fitness_threshold": self.threshold,
            "spaces": self.adapter.signature(),
        }
        atomic_write_text(self.run_dir / "config.json", json.dumps(data, indent=2) + "\n")

    def snapshot(self) -> None:
        """Remember the state after a complete generation (what a checkpoint writes)."""
        data = {
            "format": CHECKPOINT_FORMAT,
            "format_version": FORMAT_VERSION,
            "ggp_version": __version__,
            "generation": self.strategy.generation,
            "trainer": {"evaluations": self.evaluations, "env_steps": self.env_steps, "elapsed": self.elapsed, "last_best": self.last_best,
                        "champion": self.champion},
            "log_row": self._last_row,  # restores the log's last line if a crash cut it off
            "backend": self.backend.state_dict() if hasattr(self.backend, "state_dict") else None,
            "strategy": self.strategy.state_dict(),
        }
        self._snapshot = (self.strategy.generation, json.dumps(data) + "\n")

    def checkpoint(self) -> Path:
        """Write the last snapshot: a Ctrl-C in the middle of a generation never saves half of one."""
        generation, text = self._snapshot
        self.checkpoint_dir.mkdir(parents=True, exist_ok=True)
        path = self.checkpoint_dir / f"checkpoint-{generation:06d}.json"
        atomic_write_text(path, text)
        for old in sorted(self.checkpoint_dir.glob("checkpoint-*.json"))[: -self.cfg.keep_checkpoints]:
            old.unlink()
        return path

    def restore(self, data: dict) -> None:
        self.strategy.load_state_dict(data["strategy"])
        t = data["trainer"]
        self.evaluations, self.env_steps, self.elapsed = int(t["evaluations"]), int(t["env_steps"]), float(t["elapsed"])
        self.last_best = float(t["last_best"])
        self.champion = t.get("champion")
        if "champion" not in t and self.strategy.best is not None:  # a checkpoint of an earlier version
            best = self.strategy.best
            self.champion = {"candidate": self.strategy.candidate_to_data(best), "fitness": self.strategy.best_fitness, "validation": None}
        self._last_row = data.get("log_row")
        self._backend_state = data.get("backend")
        # drop log lines past the checkpoint: they are recomputed, identically
        log = self.run_dir / "log.jsonl"
        if log.exists():
            keep, last = [], 0
            for line in log.read_text(encoding="utf-8").splitlines():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    break  # a line cut off by a crash can only be the last one
                if row["generation"] <= self.strategy.generation:
                    keep.append(line)
                    last = row["generation"]
            row = data.get("log_row")
            if row is not None and row["generation"] == self.strategy.generation and last < row["generation"]:
                keep.append(json.dumps(row))
            atomic_write_text(log, "".join(k + "\n" for k in keep))

    def append_log(self, row: dict) -> None:
        with open(self.run_dir / "log.jsonl", "a", encoding="utf-8") as f:
            f.write(json.dumps(row) + "\n")

    # ------------------------------------------------------------------- loop
    def stop_reason(self) -> str | None:
        cfg = self.cfg
        if self.threshold is not None and self.last_best >= self.threshold:
            return "fitness_threshold"
        if cfg.generations is not None and self.strategy.generation >= cfg.generations:
            return "generations"
        if cfg.time_limit is not None and self.elapsed >= cfg.time_limit:
            return "time_limit"
        return None

    def loop(self) -> TrainResult:
        cfg, strategy = self.cfg, self.strategy
        backend = self.backend = _make_backend(self.task, cfg)
        if self._backend_state is not None and hasattr(backend, "load_state_dict"):
            backend.load_state_dict(self._backend_state)
        self.snapshot()
        bar = _progress(cfg, self.progress, strategy.generation)
        stopped_by = None
        try:
            while (stopped_by := self.stop_reason()) is None:
                start = time.perf_counter()
                candidates = strategy.ask()
                networks = [strategy.network(c) for c in candidates]
                seeds = generation_seeds(cfg.seed, strategy.generation, cfg.episodes)
                result = backend.evaluate(networks, seeds)
                species = getattr(strategy, "species", None)  # the species these candidates were in
                species_sizes = None if species is None else {str(sp.key): len(sp.members) for sp in species}
                top = self._top_candidate(candidates, result.fitnesses)  # as data before tell: it may reuse their storage
                strategy.tell(result.fitnesses)
                validation_steps = self.update_champion(top, networks, backend)
                result.steps += validation_steps
                seconds = time.perf_counter() - start
                self.elapsed += seconds
                self.evaluations += len(candidates)
                self.env_steps += result.steps
                row = self.log_row(networks, result, seconds, species_sizes)
                if hasattr(backend, "after_generation"):  # a stateful evaluator (self-play's hall of fame)
                    row.update(backend.after_generation(strategy, result) or {})
                self.last_best = row["best"]
                self.append_log(row)
                self._last_row = row
                self.snapshot()
                if bar is not None:
                    bar.update(row, self)
                if strategy.generation % cfg.checkpoint_every == 0:
                    self.checkpoint()
        except KeyboardInterrupt:
            path = self.checkpoint()
            if bar is not None:
                bar.close()
            print(f"\ninterrupted: checkpoint {path} written; continue with:\n  ggp resume {self.run_dir}")
            raise
        finally:
            backend.close()
        if bar is not None:
            bar.close()
        self.checkpoint()
        return self.finish(stopped_by)

    def _top_candidate(self, candidates: list, fitnesses) -> tuple | None:
        """``(index, fitness, data)`` of the generation's best finite fitness (the first of ties), or None."""
        f = np.asarray(fitnesses, dtype=np.float64)
        finite = np.where(np.isfinite(f), f, -np.inf)
        i = int(np.argmax(finite))
        if not np.isfinite(f[i]):
            return None
        return i, float(f[i]), self.strategy.candidate_to_data(candidates[i])

    def _validation(self, network, backend) -> tuple[float, int]:
        seeds = validation_seeds(self.cfg.seed, self.cfg.validation_episodes)
        result = backend.evaluate([network], seeds)
        return float(result.fitnesses[0]), result.steps

    def update_champion(self, top: tuple | None, networks: list, backend) -> int:
        """Keep the champion (see ``__init__``); the env steps spent on validation episodes."""
        if top is None:
            return 0
        i, fitness, data = top
        champion = self.champion
        if champion is None or fitness > champion["fitness"]:
            self.champion = {"candidate": data, "fitness": fitness, "validation": None}
            return 0
        if not self.validate or fitness < champion["fitness"]:
            return 0
        steps = 0  # a tie at the top: the validation seeds decide
        if champion["validation"] is None:
            network = self.strategy.network(self.strategy.candidate_from_data(champion["candidate"]))
            champion["validation"], steps = self._validation(network, backend)
        score, more = self._validation(networks[i], backend)
        if score > champion["validation"]:
            self.champion = {"candidate": data, "fitness": fitness, "validation": score}
        return steps + more

    def log_row(self, networks, result, seconds: float, species_sizes: dict | None) -> dict:
        f = np.asarray(result.fitnesses, dtype=np.float64)
        finite = f[np.isfinite(f)]
        nodes = [n.n_nodes - n.n_outputs for n in networks]
        conns = [n.n_connections for n in networks]
        return {
            "generation": self.strategy.generation,
            "best": float(np.max(finite)) if finite.size else float("nan"),
            "mean": float(np.mean(finite)) if finite.size else float("nan"),
            "std": float(np.std(finite)) if finite.size else float("nan"),
            "min": float(np.min(finite)) if finite.size else float("nan"),
            "best_so_far": self.strategy.best_fitness,
            "champion_validation": None if self.champion is None else self.champion["validation"],
            "species": len(species_sizes) if species_sizes is not None else None,
            "species_sizes": species_sizes,
            "hidden_nodes_mean": float(np.mean(nodes)),
            "connections_mean": float(np.mean(conns)),
            "evaluations": self.evaluations,
            "env_steps": self.env_steps,
            "evals_per_s": len(networks) / seconds if seconds > 0 else None,
            "steps_per_s": result.steps / seconds if seconds > 0 else None,
            "seconds": seconds,
            "elapsed": self.elapsed,
        }

    def finish(self, stopped_by: str) -> TrainResult:
        strategy, cfg = self.strategy, self.cfg
        if self.champion is None:  # no finite fitness yet
            champion, fitness = strategy.best, strategy.best_fitness
        else:
            champion, fitness = strategy.candidate_from_data(self.champion["candidate"]), self.champion["fitness"]
        network = strategy.network(champion)
        heldout = []
        if cfg.heldout_episodes:
            env, adapter = self.task.make()
            for s in heldout_seeds(cfg.seed, cfg.heldout_episodes):
                heldout.append(evaluate_candidate(env, adapter, network, [s], cfg.fitness_key)[0])
            env.close()
        mean = float(np.mean(heldout)) if heldout else float("nan")
        std = float(np.std(heldout)) if heldout else float("nan")
        result = TrainResult(
            champion=champion,
            network=network,
            fitness=fitness,
            heldout_mean=mean,
            heldout_std=std,
            generations=strategy.generation,
            evaluations=self.evaluations,
            env_steps=self.env_steps,
            elapsed=self.elapsed,
            stopped_by=stopped_by,
            run_dir=self.run_dir,
        )
        save_champion(
            self.run_dir / "champion.json",
            algorithm=cfg.algorithm,
            env_id=self.env_id,
            env_kwargs=self.env_kwargs,
            adapter=self.adapter,
            network=network,
            genome=strategy.candidate_to_data(champion),
            fitness=fitness,
            heldout={"episodes": cfg.heldout_episodes, "mean": mean, "std": std, "fitness_key": cfg.fitness_key},
            seed=cfg.seed,
            generation=strategy.generation,
        )
        atomic_write_text(self.run_dir / "summary.json", json.dumps(result.summary(), indent=2) + "\n")
        return result


class _Progress:
    """A tqdm bar: generation, best and mean fitness, species, evaluations per second."""

    def __init__(self, cfg: TrainConfig, start: int):
        from tqdm.auto import tqdm

        total = cfg.generations
        self.bar = tqdm(total=total, initial=start, unit="gen", dynamic_ncols=True, leave=True)
        self.cfg = cfg

    def update(self, row: dict, run: _Run) -> None:
        post = {"best": f"{row['best']:.4g}", "mean": f"{row['mean']:.4g}", "evals/s": f"{row['evals_per_s'] or 0:.0f}"}
        if row["species"] is not None:
            post["species"] = row["species"]
        if self.cfg.time_limit is not None:
            post["left"] = f"{max(0.0, self.cfg.time_limit - run.elapsed):.0f}s"
        self.bar.set_postfix(post, refresh=False)
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


def _progress(cfg: TrainConfig, enabled: bool, start: int):
    if not enabled:
        return None
    try:
        return _Progress(cfg, start)
    except ImportError:  # tqdm is a dependency; without it, train quietly
        return None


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
    **settings,
) -> TrainResult:
    """Evolve a player for ``env_id`` (any registered Gymnasium id, or ``"module:Id"``).

    ``config`` is the algorithm's config (a ``NEATConfig``/``CNEConfig``, a dict of its fields or
    a .toml/.json path); ``pop_size`` overrides its population size; ``env_kwargs`` go to
    ``gym.make``; ``settings`` are :class:`TrainConfig` fields (``generations``, ``episodes``,
    ``seed``, ``fitness_threshold``, ``fitness_key``, ``time_limit``, ``backend``, ``workers``,
    ``address``, ``heldout_episodes``, ``validation_episodes``, ``checkpoint_every``,
    ``keep_checkpoints``). ``out`` is the run directory (default
    ``runs/<env>-<algorithm>-seed<seed>-<time>``). ``selfplay``: for a two-player id, the
    :class:`~ggp_agents.selfplay.SelfPlayConfig` (an instance, a dict of its fields or a
    .toml/.json path): match length, opponents, hall of fame.
    """
    unknown = sorted(set(settings) - {f.name for f in dataclasses.fields(TrainConfig)} - {"algorithm"})
    if unknown:
        known = ", ".join(f.name for f in dataclasses.fields(TrainConfig) if f.name != "algorithm")
        raise TypeError(f"train() got unknown setting(s) {', '.join(unknown)}; known: {known}")
    cfg = TrainConfig.from_dict({**settings, "algorithm": algorithm})
    algo_cfg = algorithm_config(cfg.algorithm, config, pop_size)
    env_kwargs = dict(env_kwargs or {})
    run_dir = Path(out) if out is not None else _default_run_dir(env_id, cfg.algorithm, cfg.seed)
    if (run_dir / "config.json").exists():
        raise FileExistsError(f"{run_dir} already holds a run; continue it with `ggp resume {run_dir}` or choose another --out")
    run = _Run(run_dir, env_id, env_kwargs, cfg, algo_cfg, progress, _selfplay_config(selfplay))
    run.write_config()
    run.snapshot()
    run.checkpoint()  # generation 0: a run that fails in its first generation can still be resumed
    return run.loop()


def resume(run_dir: str | os.PathLike, progress: bool = False, **overrides) -> TrainResult:
    """Continue a run from its last checkpoint; the result equals an uninterrupted run's.

    ``overrides`` may change the stop settings (``generations``, ``time_limit``,
    ``fitness_threshold``) to extend a finished run.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"run directory not found: {run_dir}")
    meta = read_json_object(run_dir / "config.json", "run config", RUN_FORMAT, FORMAT_VERSION)
    allowed = {"generations", "time_limit", "fitness_threshold"}
    bad = sorted(set(overrides) - allowed)
    if bad:
        raise TypeError(f"resume() can only change {', '.join(sorted(allowed))}; got {', '.join(bad)}")
    cfg = TrainConfig.from_dict({**meta["train"], **overrides})
    algo_cfg = algorithm_config(cfg.algorithm, meta["algorithm_config"], None)
    checkpoints = sorted((run_dir / "checkpoints").glob("checkpoint-*.json"))
    if not checkpoints:
        raise FileNotFoundError(f"{run_dir} has no checkpoint to resume from (checkpoints/checkpoint-*.json)")
    run = _Run(run_dir, meta["env_id"], meta["env_kwargs"], cfg, algo_cfg, progress, _selfplay_config(meta.get("selfplay_config")))
    if "fitness_threshold" not in overrides:
        run.threshold = meta.get("fitness_threshold", run.threshold)
    run.restore(read_json_object(checkpoints[-1], "checkpoint", CHECKPOINT_FORMAT, FORMAT_VERSION))
    if overrides:
        run.write_config()
    return run.loop()
