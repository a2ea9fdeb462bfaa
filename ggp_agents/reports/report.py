"""A training run's report: ``write_report(run_dir)`` writes ``report.html`` and ``report.md``.

Both go inside the run directory and hold the same things:

- a summary table: env id and arguments, algorithm, population, generations, evaluations, env
  steps, wall time, why the run stopped (with the confirmation figure of a threshold stop), the
  champion's training fitness and validation mean, its held-out mean and spread (standard
  deviation) over N fresh seeds (from ``champion.json``, or measured again on the run's held-out
  seeds when ``heldout_episodes`` is given; on its held-out levels), the levels trained on,
  validated on and held out (on an env with a level set), and the threshold: solved only when that held-out
  mean reaches it, with a word when it falls short of a threshold the run stopped on;
- the fitness per generation: best, mean, a mean ± std band, and the best so far (log.jsonl);
- for NEAT, the species over time (a stacked plot of species sizes when the log has
  ``species_sizes``, the species count otherwise; with the compatibility threshold on a second
  axis when the log has it) and the network size over time (mean hidden
  nodes and connections of the population);
- a drawing of the champion's network (:mod:`ggp_agents.reports.drawing`);
- a GIF of the champion playing one episode from reset seed 0 (:func:`~ggp_agents.reports.record.record`,
  at most ``video_max_steps`` steps), when its env has an ``rgb_array`` render mode.

``report.md`` refers to image files in ``report_files/`` beside it; ``report.html`` is one
self-contained file, its images embedded as base64 ``data:`` URIs. A run that was interrupted
before it finished (no ``summary.json`` / ``champion.json``) still gets a report from its log,
without the champion's sections.
"""

from __future__ import annotations

import argparse
import base64
import html
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ggp_agents.champion import Champion, load_champion
from ggp_agents.config import atomic_write_text, read_json_object
from ggp_agents.envs import level_set
from ggp_agents.evaluation.serial import RetryingEnv, evaluate_candidate
from ggp_agents.reports._format import CSS, column, duration, figure, generation_axis, integer_axis, md_cell, number, save_figure
from ggp_agents.reports.drawing import draw_network, network_graph
from ggp_agents.reports.record import record, render_modes
from ggp_agents.training.levels import heldout_summary
from ggp_agents.training.seeds import SeedStreams

__all__ = ["Run", "load_run", "write_report", "main_report", "add_report_arguments", "run_report"]

RUN_FORMAT = "ggp-run"
RUN_FORMAT_VERSION = 1
FILES = "report_files"
#: Steps after which the report's GIF stops (GIFs of long episodes get large).
VIDEO_MAX_STEPS = 1000
_LOG_KEYS = ("generation", "best", "mean", "std")


# ------------------------------------------------------------------------------ reading a run
@dataclass
class Run:
    """What a run directory holds: its config, its log rows, and (once finished) summary and champion."""

    path: Path
    config: dict
    log: list[dict]
    summary: dict | None
    champion: Champion | None

    @property
    def algorithm(self) -> str:
        return self.config["train"]["algorithm"]


def _read_log(path: Path) -> list[dict]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"training log not found: {path} (has the run trained a generation yet?)") from None
    except UnicodeDecodeError as e:
        raise ValueError(f"{path} is not a valid training log: {e}") from None
    rows = []
    for line_no, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}, line {line_no}, is not valid JSON ({e}): the training log is corrupt") from None
        missing = [k for k in _LOG_KEYS if not isinstance(row, dict) or k not in row]
        if missing:
            raise ValueError(f"{path}, line {line_no}, lacks field(s) {', '.join(missing)}: not a ggp training log")
        rows.append(row)
    if not rows:
        raise ValueError(f"{path} holds no generation yet: train the run first")
    return rows


def load_run(run_dir: str | os.PathLike) -> Run:
    """Read a run directory; a missing or corrupt one is an error that names the file."""
    path = Path(run_dir)
    if not path.exists():
        raise FileNotFoundError(f"run directory not found: {path}")
    if not path.is_dir():
        raise ValueError(f"{path} is not a run directory (it is a file); give the folder that holds config.json")
    config = read_json_object(path / "config.json", "run config")
    if config.get("format") != RUN_FORMAT:
        raise ValueError(f"{path / 'config.json'} is not a ggp run config: expected format {RUN_FORMAT!r}, found {config.get('format')!r}")
    if config.get("format_version") != RUN_FORMAT_VERSION:
        raise ValueError(f"{path / 'config.json'} has format_version {config.get('format_version')!r}; this ggp reads version {RUN_FORMAT_VERSION}")
    for key in ("env_id", "env_kwargs", "train", "algorithm_config"):
        if key not in config:
            raise ValueError(f"{path / 'config.json'} lacks the field {key!r}: corrupt run config")
    log = _read_log(path / "log.jsonl")
    summary = read_json_object(path / "summary.json", "run summary") if (path / "summary.json").exists() else None
    champion = load_champion(path / "champion.json") if (path / "champion.json").exists() else None
    return Run(path, config, log, summary, champion)


# ------------------------------------------------------------------------------ numbers
def heldout(run: Run, episodes: int | None) -> dict | None:
    """``{"episodes", "mean", "std", "measured"}`` of the champion on fresh seeds, or None.

    With ``episodes``, the champion plays the run's first ``episodes`` held-out seeds
    (:func:`ggp_agents.training.seeds.heldout_seeds`, spread over the held-out levels as the trainer
    does) now, on its held-out levels if it has some; otherwise champion.json's numbers are used.
    """
    if run.champion is None:
        return None
    saved = run.champion.data.get("heldout") or {}
    if episodes is None:
        n = int(saved.get("episodes") or 0)
        return {"episodes": n, "mean": saved.get("mean"), "std": saved.get("std"), "measured": False} if n else None
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"invalid heldout_episodes={episodes!r}: expected an integer >= 1 (or None for champion.json's numbers)")
    levels = run.champion.data.get("levels") or {}
    heldout_kwargs = (levels.get("heldout") or {}).get("env_kwargs")  # the held-out levels, if any
    runner = RetryingEnv(lambda: run.champion.make_env(env_kwargs=heldout_kwargs))  # as training does: a failing episode is played again
    try:
        key = saved.get("fitness_key", run.config["train"].get("fitness_key"))
        spread = level_set(runner.env) if run.config["train"].get("cover_levels") else None  # the trainer's held-out seeds
        seeds = SeedStreams(int(run.config["train"]["seed"]), heldout_levels=spread).heldout(episodes)
        f = [runner.run(f"the champion's held-out episode on {run.champion.env_id} (seed {s})", evaluate_candidate, run.champion.network,
                        [s], key)[0] for s in seeds]
    finally:
        runner.close()
    return {"episodes": episodes, "mean": float(np.mean(f)), "std": float(np.std(f)), "measured": True}


def _stopped_by(summary: dict, train: dict) -> str:
    if "stopped_by" not in summary:
        return "not finished (no summary.json)"
    confirmation = summary.get("champion_confirmation")
    if summary["stopped_by"] == "fitness_threshold" and confirmation is not None:
        return f"fitness_threshold (confirmed: {number(confirmation)} on {number(train.get('confirmation_episodes'))} fresh confirmation seeds)"
    return summary["stopped_by"]


def _verdict(threshold: float, held: dict | None, summary: dict) -> str:
    """Solved only when the held-out mean reaches the threshold; says when it falls short of a threshold the run stopped on."""
    t = number(threshold)
    if held is None or held["mean"] is None or math.isnan(held["mean"]):
        return f"{t}: not checked on held-out seeds"
    mean = number(held["mean"])
    if held["mean"] >= threshold:
        return f"{t}: solved (held-out {mean} ≥ {t})"
    text = f"{t}: not solved (held-out {mean} < {t})"
    if summary.get("stopped_by") == "fitness_threshold":
        confirmation = summary.get("champion_confirmation")
        if confirmation is not None:
            what = f"its confirmation mean {number(confirmation)}"
        else:
            what = f"its training fitness {number(summary.get('fitness'))}"
        text += f"; the run stopped on it: {what} overstated the champion"
    return text


def _played(labels: list) -> str:
    """The levels some episodes played, each once in order of first play, with how many episodes played it."""
    counts: dict = {}
    for label in labels:
        counts[label] = counts.get(label, 0) + 1
    shown = [f"{k} (x{n})" if n > 1 else str(k) for k, n in list(counts.items())[:12]]
    return ", ".join(shown) + (f", ... ({len(counts)} levels)" if len(counts) > 12 else "")


def level_rows(levels: dict | None) -> list[tuple[str, str]]:
    """The rows on a run's level sets (config.json's ``levels``; none for a run on an env without one,
    or from before level sets): the levels trained on, validated on and held out."""
    if not levels:
        return []
    training, heldout = levels.get("training") or {}, levels.get("heldout") or {}
    rows = [("Training levels", training.get("summary", "?"))]
    if levels.get("validation"):
        rows.append(("Validation levels", f"{_played(levels['validation'])} (training levels the champion was chosen on)"))
    held = heldout_summary(levels)
    if not levels.get("heldout_on_training_levels") and heldout.get("env_kwargs") is not None:
        held += f" (env arguments {json.dumps(heldout['env_kwargs'], sort_keys=True)})"
    if levels.get("heldout_played"):
        held += f"; played: {_played(levels['heldout_played'])}"
    rows.append(("Held-out levels", held))
    return rows


def _retries_row(run: Run) -> list[tuple[str, str]]:
    """A "Retries" row where the run retried any evaluation (the log's ``retries``, the summary's
    ``heldout_retries``); none otherwise, nor for a run logged before retries were counted."""
    def count(x) -> int:
        return x if isinstance(x, int) and not isinstance(x, bool) and x > 0 else 0

    training = sum(count(r.get("retries")) for r in run.log)
    heldout = count((run.summary or {}).get("heldout_retries"))
    if not training and not heldout:
        return []
    where = f"{number(training)} in training" + (f", {number(heldout)} in the held-out run" if heldout else "")
    return [("Retries", f"{number(training + heldout)} ({where}: evaluations that raised and were played again on a fresh env)")]


def _started_from(source: dict) -> str:
    """The run a run started from (``config.json``'s ``init_from``), in words."""
    env = source.get("env_id", "?") + (f" {json.dumps(source['env_kwargs'], sort_keys=True)}" if source.get("env_kwargs") else "")
    return f"the population of {source.get('run_dir', '?')} at generation {source.get('generation', '?')} (trained on {env})"


def summary_rows(run: Run, held: dict | None) -> list[tuple[str, str]]:
    """The summary table as (label, value) pairs."""
    train, last = run.config["train"], run.log[-1]
    s = run.summary or {}
    generations = s.get("generations", last["generation"])
    evaluations = s.get("evaluations", last.get("evaluations"))
    env_steps = s.get("env_steps", last.get("env_steps"))
    elapsed = s.get("elapsed", last.get("elapsed"))
    if "fitness" in s:
        best = s["fitness"]
    else:
        best = max((r.get("best_so_far", r["best"]) for r in run.log if r.get("best_so_far", r["best"]) is not None), default=None)
    rows = [
        ("Environment", run.config["env_id"]),
        ("Env arguments", json.dumps(run.config["env_kwargs"], sort_keys=True) if run.config["env_kwargs"] else "(defaults)"),
        *([("Held-out env arguments", json.dumps(run.config["heldout_env_kwargs"], sort_keys=True) + " (overriding them for the held-out episodes)")]
          if run.config.get("heldout_env_kwargs") else []),
        *([("Started from", _started_from(run.config["init_from"]))] if run.config.get("init_from") else []),
        ("Algorithm", run.algorithm.upper()),
        ("Population", number(run.config["algorithm_config"].get("pop_size"))),
        ("Episodes per candidate", number(train.get("episodes"))),
        ("Fitness", f"info[{train['fitness_key']!r}] at episode end" if train.get("fitness_key") else "episode return"),
        ("Seed", number(train.get("seed"))),
        ("Generations", number(generations)),
        ("Evaluations", number(evaluations)),
        ("Env steps", number(env_steps)),
        *_retries_row(run),
        ("Wall time", duration(elapsed)),
        ("Stopped by", _stopped_by(s, train)),
        ("Best training fitness", number(best)),
    ]
    rows += level_rows(run.config.get("levels"))
    validation = s.get("champion_validation", last.get("champion_validation"))
    if validation is not None:
        rows.append(("Champion validation", f"{number(validation)} (mean over {number(train.get('validation_episodes'))} validation seeds, "
                                            "the ones it was chosen on)"))
    if held is None:
        rows.append(("Held-out fitness", "not measured"))
    else:
        how = "measured for this report" if held["measured"] else "from champion.json"
        rows.append(("Held-out fitness", f"{number(held['mean'])} ± {number(held['std'])} (mean ± std over {held['episodes']} fresh seeds, {how})"))
    threshold = run.config.get("fitness_threshold")
    if threshold is not None:
        rows.append(("Threshold", _verdict(threshold, held, s)))
    if run.champion is not None:
        net = run.champion.network
        sizes = f"{net.n_inputs} inputs, {net.n_nodes - net.n_outputs} hidden nodes, {net.n_outputs} outputs, {net.n_connections} connections"
        rows.append(("Champion network", sizes))
    return rows


# ------------------------------------------------------------------------------ plots








def plot_fitness(rows: list[dict], path: Path) -> Path:
    g = column(rows, "generation")
    best, mean, std = column(rows, "best"), column(rows, "mean"), column(rows, "std")
    fig = figure()
    ax = fig.add_subplot()
    ax.fill_between(g, mean - std, mean + std, color="#9ecae1", alpha=0.5, label="mean ± std", linewidth=0)
    ax.plot(g, mean, color="#3182bd", label="mean")
    ax.plot(g, best, color="#e6550d", label="best")
    if any("best_so_far" in r for r in rows):
        ax.plot(g, column(rows, "best_so_far"), color="#636363", linestyle="--", linewidth=1, label="best so far")
    generation_axis(ax)
    ax.set_ylabel("fitness")
    ax.set_title("Fitness per generation")
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def species_sizes(rows: list[dict]) -> tuple[list[str], np.ndarray] | None:
    """Species ids and a (generations, species) array of their sizes, when the log has ``species_sizes``."""
    if not rows or not all(isinstance(r.get("species_sizes"), dict) for r in rows):
        return None
    ids = sorted({k for r in rows for k in r["species_sizes"]}, key=lambda k: (int(k) if str(k).lstrip("-").isdigit() else math.inf, str(k)))
    sizes = np.array([[float(r["species_sizes"].get(k, 0)) for k in ids] for r in rows])
    return [str(k) for k in ids], sizes


def plot_species(rows: list[dict], path: Path) -> Path:
    g = column(rows, "generation")
    fig = figure()
    ax = fig.add_subplot()
    stacked = species_sizes(rows)
    if stacked is not None:
        ids, sizes = stacked
        ax.stackplot(g, sizes.T, labels=[f"species {k}" for k in ids], linewidth=0.3, edgecolor="white")
        ax.set_ylabel("genomes")
        ax.set_title("Species sizes per generation")
        if len(ids) <= 12:
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    else:
        ax.step(g, column(rows, "species"), where="mid", color="#756bb1")
        ax.set_ylabel("species")
        ax.set_title("Number of species per generation")
    integer_axis(ax.yaxis)
    thresholds = [r.get("compatibility_threshold") for r in rows]
    if thresholds and all(isinstance(t, (int, float)) for t in thresholds):
        twin = ax.twinx()
        twin.plot(g, thresholds, color="black", linewidth=1.2, linestyle="--", label="compatibility threshold")
        twin.set_ylabel("compatibility threshold")
        twin.set_ylim(bottom=0)
        twin.legend(fontsize=7, loc="lower right")
    generation_axis(ax)
    return save_figure(fig, path)


def plot_network_size(rows: list[dict], path: Path) -> Path:
    g = column(rows, "generation")
    fig = figure(7.0, 4.2)
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(g, column(rows, "hidden_nodes_mean"), color="#31a354")
    top.set_ylabel("hidden nodes")
    top.set_title("Network size per generation (population mean)")
    bottom.plot(g, column(rows, "connections_mean"), color="#8c6d31")
    bottom.set_ylabel("connections")
    generation_axis(top)
    generation_axis(bottom)
    top.set_xlabel("")
    return save_figure(fig, path)


def plot_win_rates(rows: list[dict], path: Path) -> Path:
    """Self-play: the generation's best against the computer paddle and the hall of fame."""
    g = column(rows, "generation")
    fig = figure(7.0, 3.4)
    ax = fig.subplots()
    for key, label, color in (("win_rate_computer", "vs computer paddle", "#e6550d"),
                              ("win_rate_hall_of_fame", "vs hall of fame", "#3182bd")):
        ys = [np.nan if r.get(key) is None else float(r[key]) for r in rows]
        ax.plot(g, ys, label=label, color=color, marker=".")
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel("win rate")
    ax.set_title("Win rate of each generation's best")
    ax.legend(loc="lower right", fontsize=8)
    generation_axis(ax)
    return save_figure(fig, path)


# ------------------------------------------------------------------------------ documents
@dataclass
class _Section:
    title: str
    image: Path | None = None
    text: str = ""




def _markdown(title: str, rows, sections: list[_Section], base: Path) -> str:
    out = [f"# {title}", "", "| | |", "|---|---|"]
    out += [f"| {label} | {md_cell(value)} |" for label, value in rows]
    for s in sections:
        out += ["", f"## {s.title}", ""]
        if s.text:
            out += [s.text]
        if s.image is not None and s.text:
            out += [""]
        if s.image is not None:
            out += [f"![{s.title}]({s.image.relative_to(base).as_posix()})"]
    return "\n".join(out).rstrip() + "\n"


_MIME = {".png": "image/png", ".gif": "image/gif", ".svg": "image/svg+xml"}


def _data_uri(path: Path) -> str:
    return f"data:{_MIME[path.suffix.lower()]};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _html(title: str, rows, sections: list[_Section], version: str) -> str:
    e = html.escape
    out = [
        "<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{e(title)}</title>", f"<style>{CSS}</style>", "</head>", "<body>", f"<h1>{e(title)}</h1>", "<table>",
    ]
    out += [f"<tr><td>{e(label)}</td><td>{e(str(value))}</td></tr>" for label, value in rows]
    out.append("</table>")
    for s in sections:
        out.append(f"<h2>{e(s.title)}</h2>")
        if s.text:
            out.append(f"<p>{e(s.text)}</p>")
        if s.image is not None:
            out.append(f'<img src="{_data_uri(s.image)}" alt="{e(s.title)}">')
    out += [f"<footer>Written by ggp {e(version)} (ggp report).</footer>", "</body>", "</html>"]
    return "\n".join(out) + "\n"


def write_report(
    run_dir: str | os.PathLike,
    heldout_episodes: int | None = None,
    video: bool = True,
    *,
    video_max_steps: int = VIDEO_MAX_STEPS,
    engine: str = "auto",
) -> tuple[Path, Path]:
    """Write ``report.html`` and ``report.md`` (and ``report_files/``) inside ``run_dir``.

    ``heldout_episodes``: measure the champion again on that many held-out seeds (default: use
    champion.json's numbers); ``video``: record a GIF of the champion; ``engine``: how to draw
    the network (see :func:`~ggp_agents.reports.drawing.draw_network`). Returns the two paths.
    """
    from ggp_agents import __version__

    run = load_run(run_dir)
    held = heldout(run, heldout_episodes)
    files = run.path / FILES
    files.mkdir(exist_ok=True)
    rows = summary_rows(run, held)
    sections = [_Section("Fitness", plot_fitness(run.log, files / "fitness.png"),
                         "Best and mean fitness of each generation; the band is the mean ± one standard deviation.")]
    if any(r.get("species") is not None for r in run.log):
        stacked = species_sizes(run.log) is not None
        sections.append(_Section("Species", plot_species(run.log, files / "species.png"),
                                 ("Genomes per species, stacked." if stacked else "Number of species (the log has no per-species sizes).")
                                 + (" Dashed: the compatibility threshold each generation was speciated with (right axis)."
                                    if all(isinstance(r.get("compatibility_threshold"), (int, float)) for r in run.log) else "")))
    if any(r.get("win_rate_computer") is not None for r in run.log):
        sections.append(_Section("Win rates", plot_win_rates(run.log, files / "win_rates.png"),
                                 "Self-play: the win rate of each generation's best over fixed matches against the "
                                 "built-in computer paddle and against the hall of fame of earlier champions."))
    if run.algorithm == "neat":
        sections.append(_Section("Network size", plot_network_size(run.log, files / "network_size.png"),
                                 "Population mean of hidden nodes and connections of the compiled networks "
                                 "(nodes and genes that cannot reach an output are not counted)."))
    champion = run.champion
    if champion is None:
        why = "The run has not finished: there is no champion.json yet." if run.summary is None else "The run wrote no champion.json."
        sections.append(_Section("Champion", None, why))
    else:
        graph = network_graph(champion)
        neat = champion.data.get("algorithm") == "neat"
        how = "from its genome (disabled genes left out)" if neat else "from its weight matrices (non-zero weights)"
        sections.append(_Section("Champion network", draw_network(graph, files / "network.png", engine=engine),
                                 f"{len(graph.nodes)} nodes and {len(graph.edges)} edges, {how}; blue edges are positive "
                                 "weights, red negative, wider is larger; the bias node's edges are the node biases."))
        if video:
            if "rgb_array" in render_modes(champion):
                gif = record(champion, files / "champion.gif", episodes=1, seed=0, max_steps=video_max_steps)
                sections.append(_Section("Champion playing", gif, f"One episode from reset seed 0 (at most {video_max_steps} steps)."))
            else:
                sections.append(_Section("Champion playing", None, f"No video: {champion.env_id} has no rgb_array render mode."))
    title = f"{run.config['env_id']} · {run.algorithm.upper()} · {run.path.name}"
    md_path, html_path = run.path / "report.md", run.path / "report.html"
    atomic_write_text(md_path, _markdown(title, rows, sections, run.path))
    atomic_write_text(html_path, _html(title, rows, sections, __version__))
    return html_path, md_path


# ------------------------------------------------------------------------------ command line
def add_report_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The arguments of ``ggp report`` (for a subcommand parser)."""
    parser.add_argument("run_dir", metavar="RUN_DIR", help="a run directory written by ggp train")
    parser.add_argument(
        "--heldout-episodes", type=int, default=None, metavar="N",
        help="measure the champion again on N held-out seeds (default: the numbers in champion.json)",
    )
    parser.add_argument("--no-video", dest="video", action="store_false", help="leave out the GIF of the champion playing")
    return parser


def run_report(args: argparse.Namespace) -> tuple[Path, Path]:
    """Do what parsed ``ggp report`` arguments ask; prints and returns the paths written."""
    html_path, md_path = write_report(args.run_dir, heldout_episodes=args.heldout_episodes, video=args.video)
    print(html_path)
    print(md_path)
    return html_path, md_path


def main_report(argv: list[str] | None = None) -> int:
    """``ggp report RUN_DIR [--heldout-episodes N] [--no-video]``."""
    parser = argparse.ArgumentParser(prog="ggp report", description="Write report.html and report.md for a training run.")
    run_report(add_report_arguments(parser).parse_args(argv))
    return 0
