"""The ``ggp`` command line: list envs, train by env id, resume a run, evaluate and watch champions.

::

    ggp envs [--all]                       the ids you can train on, with their spaces
    ggp train ENV_ID [options]             evolve a player (see ``ggp train --help``)
    ggp resume RUN_DIR [--generations N]   continue a run from its last checkpoint
    ggp eval CHAMPION [--episodes N]       fitness of a saved champion on seeds S, S+1, ...
    ggp play CHAMPION [--episodes N]       watch a champion play in a window
    ggp play ENV_ID [--versus OPPONENT]    play it yourself, from the keyboard
    ggp report RUN_DIR [RUN_DIR ...]       a report of one run, or one comparing several
    ggp runs [DIR]                         the runs under DIR (default runs/), one line each

CHAMPION is a champion.json, the run directory holding one, or the name of a champion ggp ships
(``flappy_bird``, ``pong``, ``snake``, ``platformer``: :mod:`ggp_agents.champions`).

Exit codes, the same for every subcommand: 0 done; 1 the work failed (a corrupt or foreign file,
an env that cannot be made, an evaluation that failed, a run directory in use); 2 the command
line is wrong (an unknown option, env id or choice, a value out of range, a malformed
``--env-arg``); 130 interrupted by Ctrl-C (SIGINT); 143 stopped by SIGTERM, which is handled as
Ctrl-C is (train and resume write a checkpoint first). An expected error is one line on stderr,
``ggp: error: <message>``, never a traceback; a run file passed over or kept aside is one line
``ggp: warning: <message>``.

``--allow-import MODULE`` (resume, eval, play, record, report; or ``GGP_ALLOW_IMPORT``) lets an
env id ``"MODULE:Id"`` read from a file import its module (:mod:`ggp_agents.allowed_imports`).

Help texts and defaults of the training options come from :class:`ggp_agents.TrainConfig`'s field
docs, so the command line and the Python API cannot drift apart.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
import signal
import sys
import time
import warnings
from pathlib import Path

import gymnasium as gym

from ggp_agents import __version__

__all__ = ["main", "parse_env_args"]


class UsageError(Exception):
    """The command line asks for something invalid (exit code 2)."""


class CommandError(Exception):
    """The work failed for a reason the message explains (exit code 1)."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C's KeyboardInterrupt would be, so it is handled the same way (exit code 143)."""


def _on_sigterm(signum, frame):
    raise Terminated


# ---------------------------------------------------------------------------- helpers


def parse_env_args(items: list[str] | None, option: str = "--env-arg") -> dict:
    """``["gap_size=120", "name=foo"]`` -> ``{"gap_size": 120, "name": "foo"}``.

    A value is read as JSON when it parses (numbers, ``true``/``false``, ``null``, lists,
    objects, quoted strings) and is kept as a plain string otherwise. An item without ``=``, with
    an empty key or a key given twice is a ValueError naming it.
    """
    kwargs: dict = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"{option} {item!r} is not KEY=VALUE (for example {option} gap_size=120)")
        if key in kwargs:
            raise ValueError(f"{option} {key} is given twice")
        try:
            kwargs[key] = json.loads(text)
        except ValueError:
            kwargs[key] = text
    return kwargs


def _num(x: float) -> str:
    """A fitness for people: integers without decimals, others with two."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    x = float(x)
    if x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return f"{x:.2f}"


def _plural(n, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _table(header: list[str], rows: list[list[str]], right: set[int] = frozenset()) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]

    def line(cells):
        return "  ".join(str(c).rjust(w) if i in right else str(c).ljust(w) for i, (c, w) in enumerate(zip(cells, widths))).rstrip()

    return "\n".join([line(header), line(["-" * w for w in widths]), *map(line, rows)])


def _space(space: gym.Space) -> str:
    """A one-cell description of a space (Gymnasium's own str spells out every Box bound)."""
    import numpy as np
    from gymnasium import spaces

    if isinstance(space, spaces.Box):
        lo, hi = np.unique(space.low), np.unique(space.high)
        if lo.size == 1 and hi.size == 1:
            return f"Box({_num(lo[0])}, {_num(hi[0])}, {tuple(space.shape)}, {space.dtype})"
        return f"Box({tuple(space.shape)}, {space.dtype})"
    if isinstance(space, spaces.Discrete):
        return f"Discrete({space.n})" if space.start == 0 else f"Discrete({space.n}, start={space.start})"
    if isinstance(space, spaces.MultiDiscrete):
        return f"MultiDiscrete({space.nvec.tolist()})"
    if isinstance(space, spaces.Dict):
        return "Dict(" + ", ".join(f"{k}: {_space(v)}" for k, v in space.spaces.items()) + ")"
    if isinstance(space, spaces.Tuple):
        return "Tuple(" + ", ".join(_space(s) for s in space.spaces) + ")"
    return str(space)


# ------------------------------------------------------------------------------ envs


def _listed(spec, everything: bool) -> bool:
    if everything:
        return True
    entry = spec.entry_point if isinstance(spec.entry_point, str) else ""
    return spec.id.startswith("ggp/") or entry.startswith("gymnasium.envs.classic_control")


def cmd_envs(args) -> int:
    import ggp_envs  # noqa: F401  (registers our games)
    from ggp_agents.envs import make_env
    from ggp_agents.spaces import SpaceAdapter, UnsupportedSpace

    rows, skipped = [], []
    for env_id in sorted(gym.registry, key=lambda i: (not i.startswith("ggp/"), i.lower())):
        spec = gym.registry[env_id]
        if not _listed(spec, args.all):
            continue
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                env = make_env(env_id)
        except Exception as e:  # a missing extra (box2d, mujoco, jax...) or a broken third-party env
            skipped.append((env_id, f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"))
            continue
        try:
            adapter = SpaceAdapter(env.observation_space, env.action_space)
            sizes = [str(adapter.n_inputs), str(adapter.n_outputs)]
        except UnsupportedSpace:
            sizes = ["unsupported", ""]
        threshold = "" if spec.reward_threshold is None else _num(spec.reward_threshold)
        rows.append([env_id, _space(env.observation_space), _space(env.action_space), *sizes, threshold])
        env.close()
    from ggp_agents.envs import TWO_PLAYER, agent_spaces, resolve

    for env_id in TWO_PLAYER:  # PettingZoo ids, trained by self-play: one agent's spaces
        obs, act = agent_spaces(resolve(env_id))
        adapter = SpaceAdapter(obs, act)
        rows.append([f"{env_id} (two-player)", _space(obs), _space(act), str(adapter.n_inputs), str(adapter.n_outputs), ""])
    print(_table(["id", "observation", "action", "inputs", "outputs", "threshold"], rows, right={3, 4, 5}))
    if not args.all:
        print("\n(ours and Gymnasium's classic control; `ggp envs --all` lists every registered id)")
    print("(two-player ids train by self-play against the computer and a hall of fame; the spaces are one player's)")
    by_reason: dict[str, list[str]] = {}
    for env_id, why in skipped:
        by_reason.setdefault(why, []).append(env_id)
    for why, ids in by_reason.items():
        print(f"note: skipped {len(ids)} id(s) that cannot be made here ({why}): {', '.join(ids)}", file=sys.stderr)
    return 0


# ----------------------------------------------------------------------------- train


def _train_fields() -> dict:
    from ggp_agents.training import TrainConfig

    return {f.name: f for f in dataclasses.fields(TrainConfig)}


def _add_setting(parser, name: str, metavar: str | None = None, **kw) -> None:
    """The option ``_FLAGS[name]`` for the TrainConfig field ``name``, its help and default from the field."""
    field = _train_fields()[name]
    doc, default = field.metadata.get("doc", ""), field.default
    # "... (None: no limit)" says what None means; on the command line None is only ever the default
    if m := re.search(r"(\s*\(|;\s*)None: ([^()]*)\)$", doc):
        doc = doc[: m.start()] + ("" if m.group(1).strip() == "(" else ")")
        if default is None:
            default = m.group(2)
    help_text = f"{doc} (default: {default})".replace("%", "%%")
    parser.add_argument(_FLAGS[name], dest=name, metavar=metavar, default=None, help=help_text, **kw)


def _checked_settings(args, names) -> dict:
    """The TrainConfig fields given on the command line, each validated (a bad one is a usage error)."""
    from ggp_agents.training import TrainConfig

    settings = {n: getattr(args, n) for n in names if getattr(args, n, None) is not None}
    for name, value in settings.items():
        try:
            TrainConfig.from_dict({name: value})
        except ValueError as e:
            raise UsageError(f"argument {_FLAGS[name]}: {e}") from None
    return settings


def _algorithm_config(algorithm: str, path: str | None, pop_size: int | None):
    """The algorithm's config from ``--config`` (a file problem is a runtime error) and ``--pop-size``."""
    from ggp_agents.training import algorithm_config

    cfg = algorithm_config(algorithm, path)
    if pop_size is not None:
        try:
            cfg = cfg.replace(pop_size=pop_size)
        except ValueError as e:
            raise UsageError(f"argument --pop-size: {e}") from None
    return cfg


#: The TrainConfig fields ``ggp train`` sets, and their options.
_FLAGS = {
    "algorithm": "--algo", "generations": "--generations", "episodes": "--episodes", "seed": "--seed",
    "workers": "--workers", "backend": "--backend", "address": "--address", "worker_timeout": "--worker-timeout", "time_limit": "--time-limit",
    "fitness_threshold": "--threshold", "fitness_key": "--fitness-key", "heldout_episodes": "--heldout-episodes",
    "validation_episodes": "--validation-episodes", "validation_top": "--validation-top", "confirmation_episodes": "--confirmation-episodes",
    "checkpoint_every": "--checkpoint-every", "keep_checkpoints": "--keep-checkpoints", "memory_limit_gb": "--memory-limit",
    "max_episode_steps": "--max-episode-steps",
    "cover_levels": "--cover-levels",
}


def _on_off(text: str) -> bool:
    """``true``/``false`` (also ``yes``/``no``, ``on``/``off``, ``1``/``0``) for a yes-or-no option."""
    value = {"true": True, "yes": True, "on": True, "1": True, "false": False, "no": False, "off": False, "0": False}.get(text.lower())
    if value is None:
        raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")
    return value


def cmd_train(args) -> int:
    from ggp_agents import train
    from ggp_agents.envs import resolve
    from ggp_agents.training.bounds import check_workers_backend

    try:
        env_kwargs = parse_env_args(args.env_arg)
        heldout_env_kwargs = None if args.heldout_env_arg is None else parse_env_args(args.heldout_env_arg, "--heldout-env-arg")
        resolve(args.env_id)  # an unknown id is a usage error (its arguments are checked with the env)
    except ValueError as e:
        raise UsageError(str(e)) from None
    settings = _checked_settings(args, _FLAGS)
    try:
        check_workers_backend(settings.get("backend", "auto"), settings.get("workers"))
    except ValueError as e:
        raise UsageError(f"argument --workers: {e}") from None
    if args.time_limit is not None and args.generations is None:
        settings["generations"] = None  # a time budget alone: no generation limit
    algorithm = settings.pop("algorithm", "neat")
    pop_size = None
    if args.init_from is not None and args.config is None:  # the source run's config (train checks --pop-size against it)
        config, pop_size = None, args.pop_size
    else:
        config = _algorithm_config(algorithm, args.config, args.pop_size)
    out = args.out
    if out is None:  # say where the run goes before it starts (the summary says it again at the end)
        from ggp_agents.training.run_dir import default_run_dir

        out = default_run_dir(args.env_id, algorithm, settings.get("seed", _train_fields()["seed"].default))
        print(f"run directory: {out} (--out DIR chooses another)", flush=True)
    start = time.perf_counter()
    result = train(
        args.env_id, algorithm, config=config, pop_size=pop_size, env_kwargs=env_kwargs, out=out, progress=not args.quiet,
        selfplay=args.selfplay_config, heldout_env_kwargs=heldout_env_kwargs, init_from=args.init_from, **settings
    )
    _print_summary(result, time.perf_counter() - start)
    return 0


def cmd_resume(args) -> int:
    from ggp_agents import resume

    overrides = _checked_settings(args, ("generations", "time_limit", "fitness_threshold"))
    start = time.perf_counter()
    result = resume(args.run_dir, progress=not args.quiet, **overrides)
    _print_summary(result, time.perf_counter() - start)
    return 0


def _threshold_lines(result, train: dict) -> tuple[str | None, str, str | None]:
    """The threshold row (solved only when the held-out mean reaches it), the stopped-by row, and a
    note when the held-out mean falls short of a threshold the run stopped on."""
    stopped = result.stopped_by.replace("_", " ")
    if result.threshold is None:
        return None, stopped, None
    t, held = _num(result.threshold), _num(result.heldout_mean)
    if result.solved is None:
        verdict = f"{t}: not checked on held-out seeds"
    else:
        verdict = f"{t}: solved (held-out {held} ≥ {t})" if result.solved else f"{t}: not solved (held-out {held} < {t})"
    if result.stopped_by != "fitness_threshold":
        return verdict, stopped, None
    if result.confirmation is not None:
        seeds = _plural(train["confirmation_episodes"], "fresh confirmation seed") if "confirmation_episodes" in train else "fresh confirmation seeds"
        stopped += f" (confirmed: the champion's {_num(result.confirmation)} on {seeds} ≥ {t})"
        figure = f"its confirmation mean {_num(result.confirmation)}"
    else:
        figure = f"the training fitness {_num(result.fitness)}"
    note = None
    if result.solved is False:
        note = f"held-out {held} is below the threshold {t} the run stopped on: {figure} overstated the champion"
    return verdict, stopped, note


def _level_rows(levels: dict | None) -> list[tuple[str, str]]:
    """The summary's rows on a level set: the levels trained on and the ones held out."""
    if not levels:
        return []
    from ggp_agents.training.levels import heldout_summary

    return [("training levels", (levels.get("training") or {}).get("summary", "?")), ("held-out levels", heldout_summary(levels))]


def _print_summary(result, wall: float) -> None:
    run_dir = Path(result.run_dir)
    try:
        meta = json.loads((run_dir / "config.json").read_text(encoding="utf-8"))
        title = f"{meta['env_id']} with {meta['train']['algorithm']}, seed {meta['train']['seed']}"
        train = meta["train"]
    except (OSError, ValueError, KeyError):
        title, train = str(run_dir), {}
    heldout_n, time_limit = train.get("heldout_episodes"), train.get("time_limit")
    if heldout_n:
        heldout = f"{_num(result.heldout_mean)} ± {_num(result.heldout_std)} over {heldout_n} episodes on fresh seeds"
    else:
        heldout = "not evaluated (--heldout-episodes 0)"
    champion = run_dir / "champion.json"
    threshold, stopped, note = _threshold_lines(result, train)
    rows = [
        ("generations", f"{result.generations}"),
        ("evaluations", f"{result.evaluations:,} ({result.env_steps:,} env steps)"),
        *([("retries", f"{result.retries + result.heldout_retries} (evaluations that raised and were played again on a fresh env; "
                       f"{result.heldout_retries} in the held-out run)")] if result.retries or result.heldout_retries else []),
        ("wall time", f"{wall:.1f} s"),
        ("training time", f"{result.elapsed:.1f} s (all generations, across resumes)"),
        ("training fitness", f"{_num(result.fitness)} (the champion's, on its training episodes)"),
        *([("validation fitness", f"{_num(result.validation)} on {train.get('validation_episodes', 'the')} validation seeds "
                                  "(the champion was chosen on them)")] if result.validation is not None else []),
        ("held-out fitness", heldout),
        *([("threshold", threshold)] if threshold is not None else []),
        *_level_rows(result.levels),
        ("stopped by", stopped),
        ("run directory", str(run_dir)),
        ("champion", str(champion)),
    ]
    width = max(len(k) for k, _ in rows)
    print(f"\ntrained {title}")
    for key, value in rows:
        print(f"  {key.ljust(width)}  {value}")
    if note is not None:
        print(f"\nnote: {note}")
    print("\nnext:")
    print(f"  ggp eval {champion}")
    print(f"  ggp play {champion}")
    if result.stopped_by == "generations":
        print(f"  ggp resume {run_dir} --generations {2 * result.generations}    (train on)")
    elif result.stopped_by == "time_limit" and time_limit:
        print(f"  ggp resume {run_dir} --time-limit {_num(2 * time_limit)}    (train on)")


# ------------------------------------------------------------------------ eval, play


class _EpisodeRecorder(gym.Wrapper):
    """Keeps the current episode's return and last ``info``, for the per-episode table."""

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.episode_return, self.last_info = 0.0, info
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.episode_return += float(reward)
        self.last_info = info
        return obs, reward, terminated, truncated, info


def _find_champion(text: str):
    """The champion ``text`` names (a path or a shipped name); an unknown name is a usage error listing the shipped ones."""
    from ggp_agents.champions import UnknownChampion, find_champion

    try:
        return find_champion(text)
    except UnknownChampion as e:
        raise UsageError(str(e)) from None


def _played_env_kwargs(args, champion) -> dict | None:
    """The env arguments ``ggp eval`` plays a champion with: its own (None), ``--env-arg`` changes to
    them, or its recorded held-out levels (``--heldout-levels``)."""
    changes, heldout = getattr(args, "env_arg", None), getattr(args, "heldout_levels", False)
    if changes and heldout:
        raise UsageError("--env-arg and --heldout-levels are two ways to choose the env: give one")
    if heldout:
        held = ((champion.data.get("levels") or {}).get("heldout") or {}).get("env_kwargs")
        if held is None:
            raise UsageError(f"argument --heldout-levels: {champion.path} records no held-out levels (its run trained on an env "
                             "without a level set, or before level sets); give the levels with --env-arg")
        return dict(held)
    if not changes:
        return None
    try:
        return {**champion.env_kwargs, **parse_env_args(changes)}
    except ValueError as e:
        raise UsageError(f"argument --env-arg: {e}") from None


def _play_episodes(args, render_mode: str | None, champion=None) -> tuple[list[float], list[list[str]], list[str]]:
    """Play ``args.episodes`` episodes of ``args.champion``: the fitnesses and a table of them.

    The fitness of an episode is :func:`ggp_agents.evaluation.serial.run_episode`'s, with the
    champion's training ``fitness_key``: the same figure training and ``Champion.evaluate`` use.
    """
    from ggp_agents.evaluation.serial import RetryingEnv, run_episode

    if args.episodes < 1:
        raise UsageError(f"argument --episodes: expected at least 1, got {args.episodes}")
    if args.seed < 0:
        raise UsageError(f"argument --seed: expected a seed >= 0, got {args.seed}")
    champion = champion or _find_champion(args.champion)
    d = champion.data
    fitness_key = (d.get("heldout") or {}).get("fitness_key")
    kwargs = f" {champion.env_kwargs}" if champion.env_kwargs else ""
    print(f"{champion.path}: {d['algorithm']} champion for {champion.env_id}{kwargs}, "
          f"trained {_plural(d.get('generation', '?'), 'generation')}, training fitness {_num(d['fitness'])}")
    env_kwargs = _played_env_kwargs(args, champion)
    if env_kwargs is not None:
        print(f"playing {champion.env_id} with {env_kwargs}")

    def make():
        env, adapter = champion.make_env(render_mode=render_mode, env_kwargs=env_kwargs)
        return _EpisodeRecorder(env), adapter

    try:
        runner = RetryingEnv(make)  # as training does: an episode that raises is played once more on a fresh env, then reported
    except ValueError as e:  # the env is made here: bad arguments, or spaces the champion cannot play, before any episode
        if env_kwargs is None:
            raise
        raise UsageError(f"{'argument --heldout-levels' if args.heldout_levels else 'argument --env-arg'}: {e}") from None
    fitnesses, rows = [], []
    try:
        for i in range(args.episodes):
            seed, retries = args.seed + i, runner.retries
            fitness, steps = runner.run(f"episode {i + 1} (seed {seed}) on {champion.env_id}", run_episode, champion.network, seed, fitness_key)
            if runner.retries > retries:
                print(f"ggp: warning: episode {i + 1} (seed {seed}) raised {runner.last_error!r}; played again on a fresh env (1 retry)",
                      file=sys.stderr)
            fitnesses.append(fitness)
            env = runner.env
            score = env.last_info.get("score")
            rows.append([str(i + 1), str(seed), _num(fitness), _num(env.episode_return), str(steps), "" if score is None else _num(score)])
            if render_mode is not None:
                print(f"episode {i + 1} (seed {seed}): fitness {_num(fitness)} in {steps} steps", flush=True)
    finally:
        runner.close()
    header = ["episode", "seed", f"fitness ({fitness_key})" if fitness_key else "fitness", "return", "steps", "score"]
    drop = set()
    if not fitness_key:
        drop.add(3)  # the return is the fitness
    if not any(r[5] for r in rows):
        drop.add(5)  # the env reports no score
    keep = [c for c in range(len(header)) if c not in drop]
    return fitnesses, [[r[c] for c in keep] for r in rows], [header[c] for c in keep]


def _print_mean(fitnesses: list[float], seed: int) -> None:
    import numpy as np

    f = np.asarray(fitnesses, dtype=np.float64)
    seeds = f"1 episode (seed {seed})" if f.size == 1 else f"{f.size} episodes (seeds {seed}..{seed + f.size - 1})"
    print(f"mean fitness {_num(f.mean())} ± {_num(f.std())} over {seeds}")


def cmd_eval(args) -> int:
    fitnesses, rows, header = _play_episodes(args, render_mode=None)
    print(_table(header, rows, right=set(range(len(header)))))
    _print_mean(fitnesses, args.seed)
    return 0


def cmd_play(args) -> int:
    import pygame

    from ggp_agents import keyboard
    from ggp_agents.champions import UnknownChampion

    try:
        target = keyboard.what_to_play(args.champion)
    except UnknownChampion as e:
        raise UsageError(str(e)) from None
    try:
        if isinstance(target, str):
            return _play_keyboard(args, target)
        if args.versus is not None or args.env_arg:
            raise UsageError("--versus and --env-arg are for playing an env id yourself; a champion plays the env it was trained on")
        fitnesses, _, _ = _play_episodes(args, render_mode="human", champion=target)
    except pygame.error as e:
        raise CommandError(
            f"cannot open a window: pygame says {e!s}; play needs a display (set DISPLAY), "
            "or set SDL_VIDEODRIVER=dummy to run without showing anything"
        ) from None
    _print_mean(fitnesses, args.seed)
    return 0


def _play_keyboard(args, env_id: str) -> int:
    """``ggp play ENV_ID``: the keyboard loop of :mod:`ggp_agents.keyboard`, and what it did."""
    from ggp_agents import keyboard
    from ggp_agents.champions import UnknownChampion
    from ggp_agents.envs import TWO_PLAYER

    if args.seed < 0:
        raise UsageError(f"argument --seed: expected a seed >= 0, got {args.seed}")
    if args.versus is not None and env_id not in TWO_PLAYER:
        raise UsageError(f"argument --versus: --versus is for two-player ids ({', '.join(TWO_PLAYER)}); {env_id} is played alone")
    try:
        env_kwargs = parse_env_args(args.env_arg)
    except ValueError as e:
        raise UsageError(str(e)) from None
    try:
        result = keyboard.play_env(env_id, versus=args.versus, env_kwargs=env_kwargs, seed=args.seed)
    except UnknownChampion as e:
        raise UsageError(f"argument --versus: expected 'computer' or a champion; {e}") from None
    scores = "; ".join(f"{i}: {s}" for i, s in enumerate(result.scores, 1) if s)
    print(f"{env_id}: {_plural(result.episodes, 'episode')}, {result.steps} steps, {result.frames} frames, "
          f"ended by {result.ended_by}" + (f"; scores {scores}" if scores else ""))
    return 0


def cmd_record(args) -> int:
    """``ggp record``: its numbers checked as usage errors (exit 2), as eval's are, then the recording."""
    from ggp_agents.reports.record import check_format, run_record

    if args.episodes < 1:
        raise UsageError(f"argument --episodes: expected at least 1, got {args.episodes}")
    if args.seed < 0:
        raise UsageError(f"argument --seed: expected a seed >= 0, got {args.seed}")
    if args.max_steps is not None and args.max_steps < 0:
        raise UsageError(f"argument --max-steps: expected 0 (no limit) or more, got {args.max_steps}")
    if args.fps is not None and not (math.isfinite(args.fps) and args.fps > 0):
        raise UsageError(f"argument --fps: expected a positive number, got {args.fps}")
    if args.out is not None:
        try:
            check_format(args.out)
        except ValueError as e:
            raise UsageError(f"argument --out: {e}") from None
    run_record(args)
    return 0


#: The subcommands that read an env id from a file, so take --allow-import.
_READ_ENV_IDS = ("resume", "eval", "play", "record", "report")


# ------------------------------------------------------------------------------ main


def build_parser() -> argparse.ArgumentParser:
    from ggp_agents.evaluation.backends import CHOICES as BACKENDS
    from ggp_agents.training import ALGORITHMS

    parser = argparse.ArgumentParser(
        prog="ggp",
        description="General game playing by neuroevolution: evolve a player for any Gymnasium env id with NEAT or CNE.",
        epilog="Start with `ggp envs`, then `ggp train CartPole-v1`. `ggp COMMAND --help` explains each command.",
    )
    parser.add_argument("--version", action="version", version=f"ggp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("envs", help="list the env ids you can train on, with their spaces",
                       description="List registered env ids with their observation and action spaces, the network "
                       "inputs and outputs they imply, and the reward threshold a run stops at by default.")
    p.add_argument("--all", action="store_true", help="every registered id that can be made (default: ours and Gymnasium's classic control)")
    p.set_defaults(func=cmd_envs)

    p = sub.add_parser("train", help="evolve a player for an env id",
                       description="Evolve a player for ENV_ID and save the run (config.json, log.jsonl, checkpoints, "
                       "champion.json) in a run directory.",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="example:\n  ggp train ggp/FlappyBird-v0 --algo neat --generations 50 --env-arg gap_size=120")
    p.add_argument("env_id", metavar="ENV_ID", help="a registered Gymnasium id (`ggp envs`), or MODULE:ID to import a third-party package first")
    _add_setting(p, "algorithm", choices=tuple(ALGORITHMS))
    _add_setting(p, "generations", "N", type=int)
    p.add_argument("--pop-size", type=int, metavar="N", help="candidates per generation (default: the algorithm config's pop_size)")
    _add_setting(p, "episodes", "K", type=int)
    _add_setting(p, "seed", "S", type=int)
    _add_setting(p, "workers", "N", type=int)
    _add_setting(p, "backend", choices=BACKENDS)
    _add_setting(p, "address", "ADDR")
    _add_setting(p, "worker_timeout", "SECONDS", type=float)
    _add_setting(p, "time_limit", "SECONDS", type=float)
    _add_setting(p, "fitness_threshold", "F", type=float)
    _add_setting(p, "fitness_key", "KEY")
    _add_setting(p, "heldout_episodes", "N", type=int)
    _add_setting(p, "validation_episodes", "N", type=int)
    _add_setting(p, "validation_top", "N", type=int)
    _add_setting(p, "confirmation_episodes", "N", type=int)
    _add_setting(p, "checkpoint_every", "N", type=int)
    _add_setting(p, "keep_checkpoints", "N", type=int)
    _add_setting(p, "memory_limit_gb", "GB", type=float)
    _add_setting(p, "max_episode_steps", "N", type=int)
    _add_setting(p, "cover_levels", "true|false", type=_on_off)
    p.add_argument("--out", metavar="DIR", help="the run directory (default: runs/<env>-<algo>-seed<S>-<time>)")
    p.add_argument("--env-arg", action="append", metavar="KEY=VALUE",
                   help="a keyword argument for gym.make, repeatable; VALUE is read as JSON when it parses "
                   "(gap_size=120 is a number, name=foo a string)")
    p.add_argument("--heldout-env-arg", action="append", metavar="KEY=VALUE",
                   help="an env argument overriding --env-arg for the champion's held-out episodes, repeatable: levels it never "
                   "trained on (e.g. --env-arg 'level=[1, 2]' --heldout-env-arg 'level=[3]'); default: the env's unseen levels "
                   "where it names them (ggp/PlatformerGen-v0 with num_levels=N: from start_level+N on), else the training env")
    p.add_argument("--config", metavar="FILE", help="the algorithm's config, a .toml or .json file of NEATConfig or CNEConfig fields")
    p.add_argument("--init-from", metavar="RUN_DIR",
                   help="start from the population of another run (its newest checkpoint) on this env, with this run's seed: a "
                   "staged curriculum, e.g. a practice level first; the same algorithm and spaces; its algorithm config unless --config")
    p.add_argument("--selfplay-config", metavar="FILE",
                   help="for a two-player id (ggp/pong_v0): a .toml or .json file of SelfPlayConfig fields (match length, opponents, hall of fame)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (the summary is still printed)")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("resume", help="continue a run from its last checkpoint",
                       description="Continue the run in RUN_DIR from its last checkpoint; the result is the one an "
                       "uninterrupted run would have given. Raise --generations (or --time-limit) to train a finished run on.")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a run directory written by `ggp train`")
    _add_setting(p, "generations", "N", type=int)
    _add_setting(p, "time_limit", "SECONDS", type=float)
    _add_setting(p, "fitness_threshold", "F", type=float)
    p.add_argument("--quiet", action="store_true", help="no progress bar (the summary is still printed)")
    p.set_defaults(func=cmd_resume)

    from ggp_agents.champions import shipped

    for name, func, what in (
        ("eval", cmd_eval, "evaluate a champion on seeds S, S+1, ... and print each episode's fitness and the mean"),
        ("play", cmd_play, "watch a champion play in a window (render_mode='human'), or play an env id yourself from the keyboard"),
    ):
        p = sub.add_parser(name, help=what.split(" and print")[0], description=what[0].upper() + what[1:] + ".")
        champion_help = f"a champion.json, a run directory holding one, or a shipped champion's name ({', '.join(shipped())})"
        if name == "play":
            p.add_argument("champion", metavar="CHAMPION|ENV_ID", help=f"{champion_help}; or an env id to play yourself "
                           "(keys on screen; R restarts, P pauses, Esc or Q quits)")
        else:
            p.add_argument("champion", metavar="CHAMPION", help=champion_help)
        p.add_argument("--episodes", type=int, metavar="N", default=10 if name == "eval" else 3,
                       help="episodes a champion plays (default: %(default)s)")
        p.add_argument("--seed", type=int, metavar="S", default=0, help="reset seed of the first episode (default: %(default)s)")
        if name == "play":
            p.add_argument("--versus", metavar="OPPONENT", help="for a two-player id (ggp/pong_v0): 'computer' or a champion takes "
                           "the right paddle (default: two people, W/S and the arrows)")
            p.add_argument("--env-arg", action="append", metavar="KEY=VALUE", help="a keyword argument for the env you play, repeatable")
        else:
            p.add_argument("--env-arg", action="append", metavar="KEY=VALUE",
                           help="play the champion on its env with this argument changed (e.g. level=2: a level it never trained "
                           "on), repeatable; the spaces must stay the champion's")
            p.add_argument("--heldout-levels", action="store_true",
                           help="play the champion's held-out levels, as its run recorded them (champion.json's levels.heldout)")
        p.set_defaults(func=func)

    from ggp_agents.reports import compare, listing
    from ggp_agents.reports.record import add_record_arguments

    p = sub.add_parser("record", help="record a champion playing to MP4 or GIF, headless",
                       description="Play CHAMPION in rgb_array mode with no display and write an MP4 or a GIF with the "
                       "score and episode number on every frame (needs the report extra: pip install 'ggp[report]').")
    add_record_arguments(p)
    p.set_defaults(func=lambda args: _with_champion_names(cmd_record, args))

    p = sub.add_parser("report", help="write report.html and report.md for a run directory, or one comparing several runs",
                       description="One RUN_DIR: write a self-contained report.html and a report.md into it: summary table, "
                       "fitness curve, species and network size over time, the champion's network and a GIF of it "
                       "playing. Several (or a glob pattern matching several): write one report comparing them into --out: "
                       "a summary table, fitness curves overlaid (mean and min-max band over the seeds of runs that differ only "
                       "in the seed), time to threshold, held-out scores, network sizes and species. Needs the report extra: "
                       "pip install 'ggp[report]'.",
                       epilog="examples:\n  ggp report runs/flappy\n  ggp report runs/flappy-a runs/flappy-b\n"
                       "  ggp report 'runs/flappy-*' --out runs/flappy-compare",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    compare.add_arguments(p)
    p.set_defaults(func=lambda args: compare.run_command(args) and 0)

    p = sub.add_parser("runs", help="list the run directories under DIR, one line each",
                       description="List the run directories under DIR (default runs/), oldest first: env, algorithm, seed, "
                       "generations, the champion's training fitness, its held-out mean, the threshold and whether it was solved; "
                       "runs still training or interrupted are shown as such.")
    listing.add_runs_arguments(p)
    p.set_defaults(func=lambda args: listing.run_runs(args) and 0)

    for name in _READ_ENV_IDS:
        sub.choices[name].add_argument(
            "--allow-import", action="append", metavar="MODULE", default=[],
            help="let an env id MODULE:ID read from a file import MODULE (repeatable; also the GGP_ALLOW_IMPORT "
            "environment variable, comma-separated); without it such an id is refused",
        )
    return parser


def _with_champion_names(run, args):
    """``run(args)``, an unknown champion name a usage error (listing the shipped names)."""
    from ggp_agents.champions import UnknownChampion

    try:
        return run(args)
    except UnknownChampion as e:
        raise UsageError(str(e)) from None


def _expected_errors() -> tuple[type[BaseException], ...]:
    from gymnasium.error import DependencyNotInstalled

    from ggp_agents.evaluation.core import EvaluationError

    # ValueError covers UnsupportedSpace and config errors; OSError missing, existing or unwritable
    # files and directories; ImportError a missing extra (ray...)
    return (ValueError, OSError, ImportError, EvaluationError, DependencyNotInstalled, CommandError)


def main(argv: list[str] | None = None) -> int:
    """Run the ``ggp`` command line; returns the exit code."""
    from ggp_agents.allowed_imports import allow_imports

    parser = build_parser()
    args = parser.parse_args(argv)
    allow_imports(getattr(args, "allow_import", None))
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # main() called from another thread: signals stay as they are
        previous = None
    show = warnings.showwarning
    warnings.showwarning = _warning_printer(show)
    try:
        return args.func(args)
    except KeyboardInterrupt as e:
        terminated = isinstance(e, Terminated)
        print("ggp: terminated (SIGTERM)" if terminated else "ggp: interrupted", file=sys.stderr)
        return 143 if terminated else 130
    except BrokenPipeError:  # `ggp eval ... | head`: stop quietly, as other tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except UsageError as e:
        print(f"ggp: error: {e}", file=sys.stderr)
        return 2
    except _expected_errors() as e:
        print(f"ggp: error: {e}", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        warnings.showwarning = show


def _warning_printer(fallback):
    """A ``warnings.showwarning`` that prints ggp's warnings about run files and settings as one line,
    ``ggp: warning: ...``, and hands others to ``fallback``."""
    from ggp_agents.training.bounds import BoundsWarning
    from ggp_agents.training.files import RunFileWarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, (RunFileWarning, BoundsWarning)):
            print(f"ggp: warning: {message}", file=sys.stderr)
        else:
            fallback(message, category, filename, lineno, file, line)

    return show


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
