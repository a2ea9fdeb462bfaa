"""benchmarks/throughput.py: its --env and --peer choices, and the time-to-threshold column at a tiny budget."""

from __future__ import annotations

import pytest
from benchmark_modules import benchmark_module  # tests/benchmark_modules.py (pytest puts tests/ on sys.path)


@pytest.fixture(scope="module")
def bench():
    with benchmark_module("throughput") as module:
        yield module


@pytest.mark.parametrize(("argv", "message"), [
    (["--env", "ggp/Platformer-v0"], "expected one of ggp/FlappyBird-v0, ggp/Pong-v0, ggp/Snake-v0"),
    (["--env", "ggp/Snake-v0", "--peer", "third-party"], "no third-party game for ggp/Snake-v0; use --peer ggp"),
    (["--threshold-seconds", "-1"], "--threshold-seconds must be at least 0"),
])
def test_bad_choices_are_refused_with_the_valid_ones(bench, argv, message, capsys):
    with pytest.raises(SystemExit):
        bench.parse_args(argv)
    assert message in capsys.readouterr().err


def test_each_env_gets_its_own_defaults_and_peer(bench):
    pytest.importorskip("neat")
    snake = bench.parse_args(["--env", "ggp/Snake-v0"])
    assert (snake.peer, snake.generations, snake.repeats) == ("ggp", 8, 3)  # no third-party Snake: neat-python plays ours
    assert bench.parse_args(["--env", "ggp/Snake-v0", "--generations", "2"]).generations == 2


def test_a_missed_threshold_is_reported_as_not_reached(bench):
    missed = bench.Reach(False, 7, 1_050, 23.4, 16.67)
    assert missed.text() == "not reached in 7 gens (23 s, best 16.67)"
    summary = bench.threshold_summary(bench.Reach(True, 9, 1_350, 4.3, 29.0), missed, 19.0)
    assert "neat-python not within 23 s (7 generations, best 16.67): more than 5.4x our wall time" in summary


def test_a_tiny_run_prints_both_sides_and_the_threshold_column(bench, capsys):
    pytest.importorskip("neat")
    argv = ["--env", "ggp/Snake-v0", "--generations", "1", "--repeats", "1", "--skip-serial", "--pop-size", "10",
            "--threshold-generations", "1", "--threshold-seconds", "60"]
    assert bench.main(argv) == 0
    out = capsys.readouterr().out
    header = next(line for line in out.splitlines() if line.startswith("| run |"))
    assert header.endswith("| to threshold 19 (one run, caps 1 gens / 60 s) |")
    rows = {line.split(" | ")[0]: line for line in out.splitlines() if line.startswith("| ggp NEAT") or line.startswith("| neat-python")}
    assert set(rows) == {"| ggp NEAT, batched", "| neat-python 2.0"}
    assert "ggp/Snake-v0 (ours, via Gymnasium)" in rows["| neat-python 2.0"]
    for row in rows.values():  # one generation of each: reached in 1, or honestly not
        cell = row.rstrip(" |").rsplit(" | ", 1)[1]
        assert cell.startswith("1 gens, ") or cell.startswith("not reached in 1 gens")
