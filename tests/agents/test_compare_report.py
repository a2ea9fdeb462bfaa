"""Reports that compare runs (``ggp report A B ...``) and the listing of runs (``ggp runs``), on real tiny runs."""

from __future__ import annotations

import html.parser
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from small_runs import train_small  # tests/agents/small_runs.py (pytest puts this folder on sys.path)

from ggp_agents.cli import main
from ggp_agents.reports import compare
from ggp_agents.reports.compare import Entry, band, group_runs, write_comparison
from ggp_agents.reports.listing import list_runs, run_facts
from ggp_agents.reports.report import load_run

pytest.importorskip("matplotlib")


def number(x, digits: int = 6) -> str:
    """How the reports write a number: integers with thousands separators, floats to ``digits`` significant digits."""
    return f"{x:,}" if isinstance(x, int) else format(float(x), f".{digits}g")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("runs")
    return {
        "neat-0": train_small(base / "cartpole-neat-0", seed=0),
        "neat-1": train_small(base / "cartpole-neat-1", seed=1),
        "cne": train_small(base / "cartpole-cne", algorithm="cne", seed=0),
        "flappy": train_small(base / "flappy", env_id="ggp/FlappyBird-v0", generations=2),
    }


@pytest.fixture
def figures(monkeypatch):
    """Every figure the comparison saves, by file name (the files are still written)."""
    saved = {}
    real = compare.save_figure

    def save(fig, path):
        saved[path.name] = fig
        return real(fig, path)

    monkeypatch.setattr(compare, "save_figure", save)
    return saved


@pytest.fixture(scope="module")
def cartpole_report(runs, tmp_path_factory):
    out = tmp_path_factory.mktemp("compare") / "cartpole"
    html_path, md_path = write_comparison([runs["neat-0"], runs["neat-1"], runs["cne"]], out)
    return out, html_path, md_path


class _Images(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.sources = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.sources.append(dict(attrs)["src"])


def _md_links(text: str) -> list[str]:
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)


def _table(md: str, heading: str) -> list[dict]:
    """The rows of the first markdown table after ``## heading``, as dicts by column name."""
    lines = md.split(f"\n## {heading}\n", 1)[1].splitlines()
    table = [line for line in lines[next(i for i, s in enumerate(lines) if s.startswith("|")):]]
    table = table[: next((i for i, s in enumerate(table) if not s.startswith("|")), len(table))]
    header = [c.strip() for c in table[0].strip("|").split("|")]
    return [dict(zip(header, (c.strip() for c in row.strip("|").split("|")))) for row in table[2:]]


# ------------------------------------------------------------------------------ the report
def test_comparison_writes_html_and_md_whose_relative_image_links_all_resolve(cartpole_report):
    out, html_path, md_path = cartpole_report
    assert html_path == out / "report.html" and md_path == out / "report.md"
    md_links = _md_links(md_path.read_text(encoding="utf-8"))
    parser = _Images()
    parser.feed(html_path.read_text(encoding="utf-8"))
    assert md_links == parser.sources  # the same images, in the same order
    names = {Path(link).name for link in md_links}
    assert {"fitness-generations-CartPole-v1.png", "fitness-evaluations-CartPole-v1.png", "heldout-CartPole-v1.png",
            "network-size-CartPole-v1.png", "species-CartPole-v1.png"} <= names
    for link in md_links:
        assert not link.startswith(("/", "data:")) and not Path(link).is_absolute(), link
        file = out / link
        assert file.is_file() and file.stat().st_size > 1000, link
        assert file.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_summary_table_has_one_row_per_run_with_the_numbers_of_its_files(runs, cartpole_report):
    out, _, md_path = cartpole_report
    rows = {r["run"]: r for r in _table(md_path.read_text(encoding="utf-8"), "Summary")}
    assert set(rows) == {"cartpole-neat-0", "cartpole-neat-1", "cartpole-cne"}
    for key in ("neat-0", "neat-1", "cne"):
        path = runs[key]
        summary = json.loads((path / "summary.json").read_text())
        config = json.loads((path / "config.json").read_text())
        held = json.loads((path / "champion.json").read_text())["heldout"]
        row = rows[path.name]
        assert row["env"] == "CartPole-v1"
        assert row["algorithm"] == config["train"]["algorithm"].upper()
        assert row["seed"] == str(config["train"]["seed"])
        assert row["generations"] == str(summary["generations"]) == "3"
        assert row["best"] == number(summary["fitness"], 4)
        assert row["held-out"] == f"{number(held['mean'], 4)} ± {number(held['std'], 3)} (3 seeds)"
        assert row["threshold"] == number(config["fitness_threshold"]) == "475"
        assert row["solved"] == ("yes" if summary["solved"] else "no")
        assert row["stopped by"] == summary["stopped_by"] == "generations"


def test_runs_that_differ_only_in_the_seed_form_one_group(runs, cartpole_report):
    entries = [Entry(load_run(runs[k]), run_facts(runs[k]), k) for k in ("neat-0", "cne", "neat-1")]
    groups = group_runs(entries)
    assert [(g.label, [e.label for e in g.entries]) for g in groups] == [("NEAT", ["neat-0", "neat-1"]), ("CNE", ["cne"])]
    rows = {r["group"]: r for r in _table(cartpole_report[2].read_text(encoding="utf-8"), "Groups")}
    assert rows["NEAT"]["runs"] == "2" and rows["NEAT"]["seeds"] == "0, 1"
    assert rows["CNE"]["runs"] == "1"


def test_fitness_plot_draws_the_seed_mean_with_a_band_and_the_single_run_as_its_own_curve(runs, figures, tmp_path):
    write_comparison([runs["neat-0"], runs["neat-1"], runs["cne"]], tmp_path / "out")
    fig = figures["fitness-generations-CartPole-v1.png"]
    best_axes = fig.axes[0]
    lines = {line.get_label(): line for line in best_axes.get_lines()}
    assert set(lines) == {"NEAT: mean of 2 runs (band: min-max)", "CNE: cartpole-cne"}
    logs = [load_run(runs[k]).log for k in ("neat-0", "neat-1")]
    np.testing.assert_allclose(lines["NEAT: mean of 2 runs (band: min-max)"].get_ydata(),
                               [np.mean([log[g]["best"] for log in logs]) for g in range(3)])
    np.testing.assert_allclose(lines["CNE: cartpole-cne"].get_ydata(), [r["best"] for r in load_run(runs["cne"]).log])
    assert len(best_axes.collections) == 1  # one band: the NEAT group's
    evaluations = figures["fitness-evaluations-CartPole-v1.png"].axes[0]
    np.testing.assert_allclose(evaluations.get_lines()[0].get_xdata(), [r["evaluations"] for r in logs[0]])


def test_band_spans_the_curves_that_reach_each_point():
    grid, mean, low, high, count = band([([1, 2, 3], [1.0, 4.0, 2.0]), ([1, 2], [3.0, 0.0])])
    np.testing.assert_array_equal(grid, [1, 2, 3])
    np.testing.assert_allclose(mean, [2.0, 2.0, 2.0])
    np.testing.assert_allclose(low, [1.0, 0.0, 2.0])
    np.testing.assert_allclose(high, [3.0, 4.0, 2.0])
    np.testing.assert_array_equal(count, [2, 2, 1])
    grid, mean, *_ = band([([0, 10], [0.0, 10.0]), ([5], [1.0])])  # interpolated between a curve's points
    np.testing.assert_allclose(mean, [0.0, 3.0, 10.0])


def test_time_to_threshold_is_the_first_generation_whose_best_reaches_it(runs, tmp_path):
    run = load_run(runs["neat-0"])
    threshold = float(np.median([r["best"] for r in run.log]))
    first = next(r for r in run.log if r["best"] >= threshold)
    assert compare.reached(run, threshold, "best") is first
    assert compare.reached(run, float("inf"), "best") is None
    _, md = write_comparison([runs["neat-0"], runs["neat-1"]], tmp_path / "out")
    rows = {r["run"]: r for r in _table(md.read_text(encoding="utf-8"), "CartPole-v1")}
    for key in ("neat-0", "neat-1"):
        log = load_run(runs[key]).log
        row = next((r for r in log if r["best"] >= 475), None)
        expected = "not reached in 3 generations" if row is None else f"generation {row['generation']}, {number(row['evaluations'])} evaluations"
        assert rows[runs[key].name]["a generation's best reached it"].startswith(expected)


def test_runs_of_different_envs_get_a_section_each_and_a_note(runs, tmp_path):
    _, md_path = write_comparison([runs["neat-0"], runs["flappy"]], tmp_path / "mixed")
    md = md_path.read_text(encoding="utf-8")
    assert "2 different envs (CartPole-v1, ggp/FlappyBird-v0)" in md
    assert "\n## CartPole-v1\n" in md and "\n## ggp/FlappyBird-v0\n" in md
    assert (tmp_path / "mixed" / "report_files" / "fitness-generations-ggp-FlappyBird-v0.png").is_file()
    assert {r["env"] for r in _table(md, "Summary")} == {"CartPole-v1", "ggp/FlappyBird-v0"}


# ------------------------------------------------------------------------------ ggp report
def test_ggp_report_of_a_glob_compares_the_runs_it_matches_and_says_where(runs, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["report", str(runs["neat-0"].parent / "cartpole-neat-*"), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"compared 2 runs in {out}" in printed and str(out / "report.html") in printed
    rows = _table((out / "report.md").read_text(encoding="utf-8"), "Summary")
    assert [r["run"] for r in rows] == ["cartpole-neat-0", "cartpole-neat-1"]


def test_ggp_report_default_out_is_a_compare_folder_beside_the_runs(runs, tmp_path, capsys):
    base = tmp_path / "runs"
    for key in ("neat-0", "cne"):
        shutil.copytree(runs[key], base / runs[key].name)
    assert main(["report", str(base / "cartpole-neat-0"), str(base / "cartpole-cne")]) == 0
    made = [p for p in base.iterdir() if p.name.startswith("compare-")]
    assert len(made) == 1 and (made[0] / "report.html").is_file()
    assert str(made[0] / "report.md") in capsys.readouterr().out
    # a glob over the folder now also matches the comparison: it is skipped, with a note
    assert main(["report", str(base / "*"), "--out", str(tmp_path / "again")]) == 0
    assert f"note: skipped {made[0]}: not a run directory" in capsys.readouterr().out


def test_ggp_report_of_one_run_is_the_report_of_one_run(runs, tmp_path, capsys):
    run = shutil.copytree(runs["neat-0"], tmp_path / "one")
    assert main(["report", str(run), "--no-video"]) == 0
    assert capsys.readouterr().out.splitlines() == [str(run / "report.html"), str(run / "report.md")]
    assert "Best training fitness" in (run / "report.md").read_text(encoding="utf-8")


@pytest.mark.parametrize("case", ["not_a_run", "empty_glob", "glob_without_runs", "out_with_one_run", "out_is_a_file"])
def test_ggp_report_bad_input_is_one_error_line_naming_the_problem(runs, tmp_path, capsys, case):
    (tmp_path / "plain").mkdir()
    (tmp_path / "afile").write_text("x")
    argv, message = {
        "not_a_run": ([str(runs["neat-0"]), str(tmp_path / "plain")], f"{tmp_path / 'plain'} is not a run directory: it holds no config.json"),
        "empty_glob": ([str(tmp_path / "nothing-*")], f"no file or directory matches '{tmp_path / 'nothing-*'}'"),
        "glob_without_runs": ([str(tmp_path / "pl*")], "matches 1 path(s) but no run directory"),
        "out_with_one_run": ([str(runs["neat-0"]), "--out", str(tmp_path / "o")], "--out is for a comparison of several runs"),
        "out_is_a_file": ([str(runs["neat-0"]), str(runs["cne"]), "--out", str(tmp_path / "afile")], "is a file"),
    }[case]
    assert main(["report", *argv]) == 1
    err = capsys.readouterr().err
    assert err.startswith("ggp: error: ") and message in err and len(err.splitlines()) == 1


# ------------------------------------------------------------------------------ ggp runs
def test_ggp_runs_lists_every_run_with_its_numbers(runs, capsys):
    root = runs["neat-0"].parent
    assert main(["runs", str(root)]) == 0
    lines = capsys.readouterr().out.splitlines()
    header = lines[0].split()
    assert header[:6] == ["run", "env", "algo", "seed", "generations", "best"]
    rows = {line.split()[0]: line.split() for line in lines[2:2 + len(runs)]}
    assert set(rows) == {p.name for p in runs.values()}
    for path in runs.values():
        summary = json.loads((path / "summary.json").read_text())
        row = rows[path.name]
        assert row[1] == json.loads((path / "config.json").read_text())["env_id"]
        assert row[4] == str(summary["generations"]) and row[5] == number(summary["fitness"], 4)
        assert ("yes" if summary["solved"] else "no") in row
    assert f"{len(runs)} run(s) under {root}, oldest first" in "\n".join(lines)


def test_ggp_runs_sorts_by_time_and_shows_runs_in_progress_and_unfinished(runs, tmp_path, capsys):
    from ggp_agents.training.lock import LOCK_NAME, RunLock

    base = tmp_path / "runs"
    old, crashed, busy, done = (shutil.copytree(runs["neat-0"], base / name) for name in ("old", "crashed", "busy", "done"))
    for path in (old, crashed, busy):
        (path / "summary.json").unlink()
        (path / "champion.json").unlink()
    hour_ago = time.time() - 3600
    for path in old.iterdir():
        os.utime(path, (hour_ago, hour_ago))
    # killed a moment ago: its log is fresh and its lock file stayed behind, but nobody holds the lock
    (crashed / LOCK_NAME).write_text(json.dumps({"pid": 999999, "host": "here", "since": time.time()}))
    os.utime(crashed / "log.jsonl", (time.time() + 1, time.time() + 1))
    os.utime(busy / "log.jsonl", (time.time() + 2, time.time() + 2))
    os.utime(done / "summary.json", (time.time() + 5, time.time() + 5))  # the newest
    with RunLock(busy):  # a live writer, as train and resume are
        listed = list_runs(base)
        assert main(["runs", str(base)]) == 0
    assert [f.path.name for f in listed] == ["old", "crashed", "busy", "done"]
    assert [f.verdict for f in listed] == ["unfinished", "unfinished", "in progress", "no" if not listed[3].solved else "yes"]
    assert listed[0].heldout_mean is None and listed[0].generations == 3
    out = capsys.readouterr().out
    assert re.search(r"^old .* unfinished ", out, re.M) and re.search(r"^busy .* in progress ", out, re.M)
    assert re.search(r"^crashed .* unfinished ", out, re.M)
    with RunLock(done):  # a resume extending a finished run is in progress, summary or not
        assert run_facts(done).status == "in progress"
    assert run_facts(done).status == "finished" and run_facts(busy).status == "unfinished"


def test_ggp_runs_shows_a_run_it_cannot_read_and_a_run_without_generations(runs, tmp_path, capsys):
    base = tmp_path / "runs"
    shutil.copytree(runs["cne"], base / "good")
    (base / "broken").mkdir(parents=True)
    (base / "broken" / "config.json").write_text("{not json")
    fresh = shutil.copytree(runs["cne"], base / "fresh")
    (fresh / "log.jsonl").unlink()
    assert main(["runs", str(base)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^broken .*unreadable: .*config.json is not a valid run config", out, re.M)
    assert re.search(r"^fresh +CartPole-v1 +cne +0 +0 ", out, re.M)
    assert re.search(r"^good +CartPole-v1 +cne", out, re.M)


def test_ggp_runs_of_an_empty_or_missing_folder(tmp_path, capsys):
    assert main(["runs", str(tmp_path)]) == 0
    assert "no run directories under" in capsys.readouterr().out
    assert main(["runs", str(tmp_path / "missing")]) == 1
    assert f"no such directory: {tmp_path / 'missing'}" in capsys.readouterr().err


def test_ggp_train_without_out_says_where_the_run_goes(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = ["train", "CartPole-v1", "--generations", "1", "--pop-size", "4", "--episodes", "1", "--heldout-episodes", "0", "--quiet"]
    assert main(argv) == 0
    first = capsys.readouterr().out.splitlines()[0]
    made = list((tmp_path / "runs").iterdir())
    assert len(made) == 1 and (made[0] / "config.json").is_file()
    assert first == f"run directory: {Path('runs') / made[0].name} (--out DIR chooses another)"


# ------------------------------------------------------------------------------ benchmarks
def test_xor_benchmark_out_writes_run_directories_that_ggp_runs_and_ggp_report_read(tmp_path, capsys):
    root = Path(__file__).resolve().parents[2]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, str(root / "benchmarks" / "xor.py"), "--runs", "2", "--algorithms", "neat", "cne", "--criterion", "solved",
           "--max-generations", "40", "--out", str(tmp_path / "xor")]
    subprocess.run(cmd, check=True, env=env, capture_output=True, text=True, timeout=300)
    listed = list_runs(tmp_path / "xor")
    assert sorted(f.path.name for f in listed) == [f"xor-{a}-solved-seed{s}" for a in ("cne", "neat") for s in (0, 1)]
    for f in listed:
        run = load_run(f.path)
        assert f.env_id == "XOR" and f.status == "finished" and f.generations == len(run.log) == run.log[-1]["generation"]
        assert f.evaluations == run.log[-1]["evaluations"] == len(run.log) * run.config["algorithm_config"]["pop_size"]
        assert f.best == max(r["best"] for r in run.log)
    assert main(["report", str(tmp_path / "xor" / "xor-*"), "--out", str(tmp_path / "report")]) == 0
    groups = {r["group"]: r for r in _table((tmp_path / "report" / "report.md").read_text(encoding="utf-8"), "Groups")}
    assert groups["NEAT"]["runs"] == groups["CNE"]["runs"] == "2"


def test_a_groups_mean_is_solid_while_every_run_goes_on_and_dashed_after_one_ended():
    import matplotlib

    matplotlib.use("Agg")
    from types import SimpleNamespace

    import matplotlib.pyplot as plt

    from ggp_agents.reports.compare import Group, overlay

    def entry(n, offset):
        log = [{"generation": g, "best": float(g + offset)} for g in range(1, n + 1)]
        return SimpleNamespace(run=SimpleNamespace(log=log), label=f"run{n}")

    group = Group("k", "NEAT", [entry(5, 0.0), entry(3, 2.0)], {})
    fig, ax = plt.subplots()
    overlay(ax, [group], "generation", "best")
    solid, dashed = ax.lines
    assert solid.get_linestyle() == "-" and dashed.get_linestyle() == "--"
    ys = np.asarray(solid.get_ydata(), dtype=float)
    assert ys[:3].tolist() == [2.0, 3.0, 4.0] and np.isnan(ys[3:]).all()  # the mean of both runs, where both go on
    ys = np.asarray(dashed.get_ydata(), dtype=float)
    assert np.isnan(ys[:2]).all() and ys[2:].tolist() == [4.0, 4.0, 5.0]  # joined at generation 3, then the longer run alone
    plt.close(fig)
