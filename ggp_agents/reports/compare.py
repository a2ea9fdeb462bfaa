"""A report that compares runs: ``write_comparison(run_dirs)`` writes ``report.html`` and ``report.md``.

``ggp report A B ...`` (run directories, or glob patterns such as ``'runs/flappy-*'``); one run
directory gets :func:`~ggp_agents.reports.report.write_report`'s report of one run instead. Both
files go in one folder (``out``, by default ``compare-<time>`` beside the runs) and hold the same
things, their images as PNG files in ``report_files/`` beside them, linked by relative paths:

- a summary table, one row per run: env, algorithm, seed, generations, the champion's training
  fitness, its held-out mean ± std, solved (held-out mean ≥ threshold), training time, why it stopped;
- a table of the *groups*: runs that share env, env arguments, algorithm, algorithm config and
  training settings and threshold apart from the seed (and apart from the budgets and where
  candidates are evaluated: :data:`NOT_THE_EXPERIMENT`) form a group, whose curves are drawn as the mean over
  its runs with a min-max band; the table says in which settings groups of one env differ;
- per env (runs of different envs are compared env by env, with a note): the best and mean
  fitness of each generation against generations and against evaluations; the time to the
  threshold (generation, evaluations, seconds) at which a generation's best first reached it and
  at which the champion's mean on fresh confirmation seeds confirmed it; the held-out scores; the
  network sizes (the champion's, and the population mean over generations); the species counts.

A band at generation (or evaluation count) x spans the runs of the group that got that far: a run
that stopped earlier drops out of it, and the table of groups says how many runs each has.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ggp_agents.config import atomic_write_text
from ggp_agents.reports._format import Document, column, duration, figure, generation_axis, integer_axis, number, save_figure
from ggp_agents.reports.listing import RunFacts, run_facts
from ggp_agents.reports.report import Run, heldout, load_run, write_report

__all__ = ["NOT_THE_EXPERIMENT", "Group", "add_arguments", "band", "expand_runs", "group_runs", "overlay", "run_command", "write_comparison"]

FILES = "report_files"
#: Training settings in which runs of one group may differ: the seed, the budgets (generations, time
#: limit; the fitness threshold does split groups), where candidates are evaluated (every backend
#: gives the same fitnesses) and the checkpoints.
NOT_THE_EXPERIMENT = ("seed", "generations", "time_limit", "backend", "workers", "address", "checkpoint_every", "keep_checkpoints")
_GLOB = re.compile(r"[*?\[]")


# ------------------------------------------------------------------------------ which runs
def expand_runs(patterns: list[str]) -> tuple[list[Path], list[Path]]:
    """The run directories ``patterns`` name (paths and glob patterns), in order, each once, and the
    paths a pattern matched that are not run directories (skipped).

    A pattern that matches nothing, or only folders that are not runs, is an error; so is a path
    (not a pattern) that is not a run directory (:func:`~ggp_agents.reports.report.load_run`'s errors).
    """
    found: list[Path] = []
    skipped: list[Path] = []
    for pattern in patterns:
        if not _GLOB.search(pattern):
            path = Path(pattern)
            if path.is_dir() and not (path / "config.json").exists():
                raise ValueError(f"{path} is not a run directory: it holds no config.json (the file `ggp train` writes first)")
            found.append(path)
            continue
        matches = sorted(Path(m) for m in glob.glob(os.path.expanduser(pattern)))
        if not matches:
            raise FileNotFoundError(f"no file or directory matches {pattern!r}")
        runs = [m for m in matches if m.is_dir() and (m / "config.json").is_file()]
        if not runs:
            shown = ", ".join(str(m) for m in matches[:3]) + (", ..." if len(matches) > 3 else "")
            raise ValueError(f"{pattern!r} matches {len(matches)} path(s) but no run directory (a folder holding the config.json "
                             f"that `ggp train` writes): {shown}")
        found += runs
        skipped += [m for m in matches if m not in runs]
    unique, seen = [], set()
    for path in found:
        key = path.resolve()
        if key not in seen:
            seen.add(key)
            unique.append(path)
    return unique, skipped


# ------------------------------------------------------------------------------ groups
@dataclass
class Entry:
    """One run of a comparison: its files, its facts, its label (its path relative to the runs' common folder)."""

    run: Run
    facts: RunFacts
    label: str


@dataclass
class Group:
    """Runs that differ only in the seed (and :data:`NOT_THE_EXPERIMENT`)."""

    key: str
    label: str
    entries: list[Entry]
    settings: dict  # the experiment, flattened: "train.episodes", "algorithm_config.pop_size", "env_kwargs.gap_size", ...

    @property
    def env_id(self) -> str:
        return self.entries[0].run.config["env_id"]


def _flatten(data: dict, prefix: str = "") -> dict:
    flat = {}
    for key, value in data.items():
        if isinstance(value, dict) and value:
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def experiment(run: Run) -> dict:
    """What a run's group is made of: env, env arguments (and the held-out ones, if any), algorithm,
    its config, the training settings apart from :data:`NOT_THE_EXPERIMENT`, the self-play config,
    the fitness threshold."""
    c = run.config
    train = {k: v for k, v in c["train"].items() if k not in NOT_THE_EXPERIMENT}
    return {"env_id": c["env_id"], "env_kwargs": c["env_kwargs"], "heldout_env_kwargs": c.get("heldout_env_kwargs") or {}, "train": train,
            "algorithm_config": c["algorithm_config"], "selfplay_config": c.get("selfplay_config"), "fitness_threshold": c.get("fitness_threshold")}


def group_runs(entries: list[Entry]) -> list[Group]:
    """The entries' groups in order of first appearance; labels ``NEAT``, or ``NEAT 1``, ``NEAT 2`` when
    one env has several groups of one algorithm."""
    groups: dict[str, Group] = {}
    for e in entries:
        data = experiment(e.run)
        key = json.dumps(data, sort_keys=True)
        if key not in groups:
            groups[key] = Group(key, e.run.algorithm.upper(), [], _flatten(data))
        groups[key].entries.append(e)
    out = list(groups.values())
    for env_id, algorithm in {(g.env_id, g.label) for g in out}:
        same = [g for g in out if g.env_id == env_id and g.label == algorithm]
        if len(same) > 1:
            for i, g in enumerate(same, 1):
                g.label = f"{algorithm} {i}"
    return out


def differences(group: Group, others: list[Group]) -> str:
    """The settings in which ``group`` differs from the other groups of its env and algorithm, as ``key=value``
    (a group alone with its algorithm differs in the algorithm: ``-``)."""
    keys = set()
    for other in others:
        if other is not group and other.label.split()[0] == group.label.split()[0]:
            keys |= {k for k in set(other.settings) & set(group.settings) if other.settings[k] != group.settings[k]}

    def name(key: str) -> str:
        section, _, field = key.partition(".")
        names = {"train": field, "algorithm_config": field, "env_kwargs": f"env.{field}", "heldout_env_kwargs": f"heldout env.{field}"}
        return names.get(section, key)

    return ", ".join(f"{name(k)}={json.dumps(group.settings[k])}" for k in sorted(keys)) or "-"


# ------------------------------------------------------------------------------ numbers
def band(series: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mean, min and max over several curves ``(x, y)``: ``(grid, mean, low, high, count)``.

    ``grid`` is every x of any curve; a curve counts at a grid point inside its own x range
    (linearly interpolated between its points), so one that stopped earlier drops out; ``count``
    is how many curves count there.
    """
    xs = [np.asarray(x, dtype=np.float64) for x, _ in series]
    grid = np.unique(np.concatenate([x[np.isfinite(x)] for x in xs])) if xs else np.zeros(0)
    ys = np.full((len(series), grid.size), np.nan)
    for i, (x, y) in enumerate(series):
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        ok = np.isfinite(x) & np.isfinite(y)
        if ok.any():
            inside = (grid >= x[ok].min()) & (grid <= x[ok].max())
            ys[i, inside] = np.interp(grid[inside], x[ok], y[ok])
    count = np.isfinite(ys).sum(axis=0)
    mean = np.where(count > 0, np.nansum(ys, axis=0) / np.maximum(count, 1), np.nan)
    return grid, mean, np.fmin.reduce(ys, axis=0), np.fmax.reduce(ys, axis=0), count


def reached(run: Run, threshold: float | None, key: str) -> dict | None:
    """The first log row where ``key`` reached the threshold (``best``: ``best >= threshold``; ``threshold_confirmed``: True)."""
    if threshold is None:
        return None
    for row in run.log:
        value = row.get(key)
        if (key == "threshold_confirmed" and value is True) or (key != "threshold_confirmed" and value is not None and value >= threshold):
            return row
    return None


def _when(row: dict | None, run: Run, confirmation: bool) -> str:
    if row is None:
        if confirmation and not any(r.get("threshold_confirmed") is not None for r in run.log):
            return "not measured (no confirmation seeds)"
        return f"not reached in {number(run.log[-1]['generation'])} generations"
    return f"generation {number(row['generation'])}, {number(row.get('evaluations'))} evaluations, {duration(row.get('elapsed'))}"


# ------------------------------------------------------------------------------ plots
_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")


def overlay(ax, groups: list[Group], x_key: str, y_key: str) -> None:
    """Each group's curve of ``y_key`` against ``x_key`` on ``ax``: one line for a run alone; for several, a min-max
    band and their mean, solid while every run goes on and dashed past the end of one."""
    for i, group in enumerate(groups):
        color = _COLORS[i % len(_COLORS)]
        series = [(column(e.run.log, x_key), column(e.run.log, y_key)) for e in group.entries]
        series = [(x, y) for x, y in series if np.isfinite(y).any()]
        if not series:
            continue
        if len(series) == 1:
            ax.plot(*series[0], color=color, label=f"{group.label}: {group.entries[0].label}")
            continue
        grid, mean, low, high, count = band(series)
        ax.fill_between(grid, low, high, color=color, alpha=0.2, linewidth=0)
        every = count == len(series)
        ax.plot(grid, np.where(every, mean, np.nan), color=color, label=f"{group.label}: mean of {len(series)} runs (band: min-max)")
        if not every.all():  # past the end of a run the mean is over fewer runs: dashed, so it is not read as the group's
            fewer = ~every | np.r_[~every[1:], False]  # joined to the solid line's last point
            ax.plot(grid, np.where(fewer, mean, np.nan), color=color, linestyle="--", linewidth=1.0,
                    label=f"{group.label}: mean of the runs still going")


def _panels(groups: list[Group], x_key: str, panels: list[tuple[str, str]], title: str, path: Path, integer_y: bool = False) -> Path:
    fig = figure(9.0, 3.8)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (y_key, label) in zip(axes, panels):
        overlay(ax, groups, x_key, y_key)
        if x_key == "generation":
            generation_axis(ax)
        else:
            ax.set_xlabel(x_key)
            ax.grid(alpha=0.3)
        if integer_y:
            integer_axis(ax.yaxis)
        ax.set_ylabel(label)
    fig.suptitle(title)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", fontsize=8, ncols=min(2, len(handles)))
    return save_figure(fig, path)


def _plot_heldout(entries: list[Entry], groups: list[Group], path: Path) -> Path:
    color = {id(e): _COLORS[i % len(_COLORS)] for i, g in enumerate(groups) for e in g.entries}
    shown = [e for e in entries if e.facts.heldout_mean is not None]
    fig = figure(9.0, 0.8 + 0.35 * len(shown))
    ax = fig.subplots()
    y = np.arange(len(shown))
    ax.barh(y, [e.facts.heldout_mean for e in shown], xerr=[e.facts.heldout_std or 0.0 for e in shown],
            color=[color[id(e)] for e in shown], alpha=0.8, capsize=3)
    threshold = {e.facts.threshold for e in shown} - {None}
    for t in threshold:
        ax.axvline(t, color="#444", linestyle="--", linewidth=1)
    ax.set_yticks(y, [e.label for e in shown], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("held-out fitness (mean ± std over fresh seeds)" + ("; dashed: threshold" if threshold else ""))
    ax.grid(alpha=0.3, axis="x")
    return save_figure(fig, path)


# ------------------------------------------------------------------------------ documents
def _heldout_cell(f: RunFacts) -> str:
    if f.heldout_mean is None:
        return "not measured" if f.status == "finished" else "n/a (not finished)"
    return f"{number(f.heldout_mean, 4)} ± {number(f.heldout_std, 3)} ({f.heldout_episodes} seeds)"


def _summary_row(e: Entry) -> list[str]:
    f = e.facts
    return [e.label, f.env_id, f.algorithm.upper(), number(f.seed), number(f.generations), number(f.best, 4), _heldout_cell(f),
            "n/a" if f.threshold is None else number(f.threshold), f.verdict, duration(f.elapsed), f.stopped_by or f.status]


SUMMARY_HEADER = ["run", "env", "algorithm", "seed", "generations", "best", "held-out", "threshold", "solved", "wall time", "stopped by"]


def _group_row(group: Group, others: list[Group]) -> list[str]:
    facts = [e.facts for e in group.entries]
    held = [f.heldout_mean for f in facts if f.heldout_mean is not None]
    judged = [f for f in facts if f.solved is not None and f.status == "finished"]
    held_text = "n/a" if not held else f"{number(float(np.mean(held)), 4)} (min {number(min(held), 4)}, max {number(max(held), 4)})"
    return [group.label, group.env_id, str(len(facts)), ", ".join(number(f.seed) for f in facts),
            f"{sum(bool(f.solved) for f in judged)}/{len(judged)}" if judged else "n/a", held_text,
            number(float(np.median([f.generations for f in facts]))), duration(float(np.median([f.elapsed or 0.0 for f in facts]))),
            differences(group, [g for g in others if g is not group])]


def _network_row(e: Entry) -> list[str]:
    last = e.run.log[-1]
    champion = "n/a (no champion.json)"
    if e.run.champion is not None:
        net = e.run.champion.network
        champion = f"{net.n_inputs} in, {net.n_nodes - net.n_outputs} hidden, {net.n_outputs} out, {net.n_connections} connections"
    return [e.label, champion, number(last.get("hidden_nodes_mean"), 3), number(last.get("connections_mean"), 3), number(last.get("species"))]


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-") or "env"


def _env_section(doc: Document, env_id: str, groups: list[Group], files: Path, base: Path) -> None:
    entries = [e for g in groups for e in g.entries]
    slug = _slug(env_id)

    def image(path: Path, alt: str) -> None:
        doc.image(path.relative_to(base).as_posix(), alt)

    doc.heading(env_id)
    doc.heading("Fitness", 3)
    doc.paragraph("Best and mean fitness of each generation, against generations and against evaluations (candidates "
                  "evaluated so far). A group of several runs is drawn as the mean over its runs, the band from their min to their max.")
    fitness = [("best", "best fitness of the generation"), ("mean", "mean fitness of the generation")]
    image(_panels(groups, "generation", fitness, f"{env_id}: fitness per generation", files / f"fitness-generations-{slug}.png"),
          f"{env_id}: fitness per generation")
    image(_panels(groups, "evaluations", fitness, f"{env_id}: fitness against evaluations", files / f"fitness-evaluations-{slug}.png"),
          f"{env_id}: fitness against evaluations")

    doc.heading("Time to threshold", 3)
    doc.paragraph("When a generation's best training fitness first reached the run's threshold, and when the champion's mean on "
                  "fresh confirmation seeds confirmed it (the run stops there); seconds are training time.")
    rows = []
    for e in entries:
        t = e.facts.threshold
        if t is None:
            rows.append([e.label, "none", "-", "-"])
        else:
            rows.append([e.label, number(t), _when(reached(e.run, t, "best"), e.run, False),
                         _when(reached(e.run, t, "threshold_confirmed"), e.run, True)])
    doc.table(["run", "threshold", "a generation's best reached it", "confirmed on fresh seeds"], rows)

    doc.heading("Held-out scores", 3)
    if any(e.facts.heldout_mean is not None for e in entries):
        doc.paragraph("Each champion's mean ± std on fresh held-out seeds, never used in training.")
        image(_plot_heldout(entries, groups, files / f"heldout-{slug}.png"), f"{env_id}: held-out scores")
    doc.table(["run", "held-out", "solved"], [[e.label, _heldout_cell(e.facts), e.facts.verdict] for e in entries])

    doc.heading("Network sizes", 3)
    doc.table(["run", "champion network", "hidden nodes (population mean, last generation)", "connections (same)", "species (last)"],
              [_network_row(e) for e in entries])
    sizes = [("hidden_nodes_mean", "hidden nodes (population mean)"), ("connections_mean", "connections (population mean)")]
    image(_panels(groups, "generation", sizes, f"{env_id}: network size per generation", files / f"network-size-{slug}.png"),
          f"{env_id}: network size per generation")

    if any(r.get("species") is not None for e in entries for r in e.run.log):
        doc.heading("Species", 3)
        doc.paragraph("Number of species per generation (runs of an algorithm without species are left out).")
        image(_panels(groups, "generation", [("species", "species")], f"{env_id}: species per generation", files / f"species-{slug}.png",
                      integer_y=True), f"{env_id}: species per generation")


def default_out(run_dirs: list[Path]) -> Path:
    """``compare-<time>`` in the runs' common folder (``-2``, ``-3``, ... when it exists)."""
    common = Path(os.path.commonpath([str(p.absolute().parent) for p in run_dirs]))
    if common.is_relative_to(Path.cwd()):
        common = common.relative_to(Path.cwd())
    base = common / f"compare-{time.strftime('%Y%m%d-%H%M%S')}"
    out, n = base, 1
    while out.exists():
        n += 1
        out = base.with_name(f"{base.name}-{n}")
    return out


def write_comparison(run_dirs: list[str | os.PathLike], out: str | os.PathLike | None = None,
                     heldout_episodes: int | None = None) -> tuple[Path, Path]:
    """Write ``report.html`` and ``report.md`` comparing the runs in ``run_dirs`` (at least two) into ``out``.

    ``out`` defaults to :func:`default_out`; ``heldout_episodes`` measures every champion again on
    that many of its run's held-out seeds (default: champion.json's figures). Returns the two paths.
    """
    from ggp_agents import __version__

    paths = [Path(p) for p in run_dirs]
    if len(paths) < 2:
        raise ValueError(f"a comparison needs at least two run directories, got {len(paths)}; `ggp report RUN_DIR` reports on one")
    runs = [load_run(p) for p in paths]
    common = Path(os.path.commonpath([str(p.absolute()) for p in paths]))
    now = time.time()
    entries = []
    for run in runs:
        facts = run_facts(run, now)
        if heldout_episodes is not None:
            held = heldout(run, heldout_episodes)
            if held is not None:
                facts.heldout_mean, facts.heldout_std, facts.heldout_episodes = held["mean"], held["std"], held["episodes"]
                facts.solved = None if facts.threshold is None else bool(held["mean"] >= facts.threshold)
        label = run.path.absolute().relative_to(common).as_posix() if run.path.absolute() != common else run.path.name
        entries.append(Entry(run, facts, label or run.path.name))
    out = Path(out) if out is not None else default_out(paths)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file; give a folder for report.html, report.md and {FILES}/")
    files = out / FILES
    files.mkdir(parents=True, exist_ok=True)
    groups = group_runs(entries)
    envs = list(dict.fromkeys(g.env_id for g in groups))

    doc = Document(f"Comparison of {len(entries)} runs: {', '.join(envs)}")
    if len(envs) > 1:
        doc.paragraph(f"These runs train {len(envs)} different envs ({', '.join(envs)}): fitness scales differ, so each env "
                      "has its own section below; only the tables at the top hold every run.")
    doc.heading("Summary")
    doc.paragraph("best: the champion's training fitness; held-out: its mean ± std on fresh seeds; solved: the held-out mean "
                  "reaches the threshold; wall time: training time, across resumes.")
    doc.table(SUMMARY_HEADER, [_summary_row(e) for e in entries])
    doc.heading("Groups")
    doc.paragraph("Runs that share env, env arguments, algorithm and its config, threshold and the training settings apart from "
                  f"{', '.join(NOT_THE_EXPERIMENT)} form a group; a group's curves are the mean over its runs with a min-max band. "
                  "'differs in' names the settings in which a group differs from the other groups of its env.")
    doc.table(["group", "env", "runs", "seeds", "solved", "held-out (mean of the runs)", "generations (median)",
               "wall time (median)", "differs in"], [_group_row(g, [o for o in groups if o.env_id == g.env_id]) for g in groups])
    for env_id in envs:
        _env_section(doc, env_id, [g for g in groups if g.env_id == env_id], files, out)
    md_path, html_path = out / "report.md", out / "report.html"
    atomic_write_text(md_path, doc.markdown())
    atomic_write_text(html_path, doc.page(__version__))
    return html_path, md_path


# ------------------------------------------------------------------------------ command line
def add_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The arguments of ``ggp report`` (one run directory or several, for a subcommand parser)."""
    parser.add_argument("run_dirs", metavar="RUN_DIR", nargs="+",
                        help="run directories written by ggp train, or glob patterns ('runs/flappy-*'); one gets the report of one run")
    parser.add_argument("--heldout-episodes", type=int, default=None, metavar="N",
                        help="measure the champions again on N held-out seeds (default: the numbers in champion.json)")
    parser.add_argument("--no-video", dest="video", action="store_false", help="leave out the GIF of the champion playing (one run)")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="where a comparison of several runs goes (default: compare-<time> in the runs' common folder)")
    return parser


def run_command(args: argparse.Namespace) -> tuple[Path, Path]:
    """Do what parsed ``ggp report`` arguments ask: one run's report, or a comparison; prints where they went."""
    run_dirs, skipped = expand_runs(args.run_dirs)
    for path in skipped:
        print(f"note: skipped {path}: not a run directory (no config.json)")
    if len(run_dirs) == 1:
        if args.out is not None:
            raise ValueError(f"--out is for a comparison of several runs; the report of one run goes in its directory ({run_dirs[0]})")
        html_path, md_path = write_report(run_dirs[0], heldout_episodes=args.heldout_episodes, video=args.video)
    else:
        html_path, md_path = write_comparison(run_dirs, args.out, args.heldout_episodes)
        print(f"compared {len(run_dirs)} runs in {html_path.parent}:")
    print(html_path)
    print(md_path)
    return html_path, md_path
