"""benchmarks/generalization.py at a tiny budget: its level sets and its table's figures agree."""

from __future__ import annotations

import pytest
from benchmark_modules import benchmark_module  # tests/benchmark_modules.py (pytest puts tests/ on sys.path)


@pytest.fixture(scope="module")
def bench():
    with benchmark_module("generalization") as module:
        yield module


@pytest.fixture(scope="module")
def tiny(bench, tmp_path_factory):
    """N=2, one generation of 10 candidates; 2 episodes per level, 4 unseen levels."""
    out = tmp_path_factory.mktemp("generalization")
    args = bench.parse_args(["--levels", "2", "--generations", "1", "--pop-size", "10", "--episodes", "2", "--unseen", "4", "--out", str(out)])
    return args, bench.run_one(2, args, out)


def test_a_pinned_level_env_plays_exactly_that_level_at_every_reset(bench):
    env = bench.pinned_level_env(7, "easy")
    try:
        assert {env.reset(seed=s)[1]["level"] for s in range(5)} == {7}
    finally:
        env.close()


def test_training_levels_are_all_n_or_an_even_spread_and_unseen_levels_are_in_no_training_set(bench):
    assert bench.training_levels(10) == list(range(10))
    spread = bench.training_levels(500, cap=100)
    assert len(set(spread)) == 100 and spread[0] == 0 and max(spread) < 500
    assert not set(bench.unseen_levels(100)) & set(range(bench.UNSEEN_START))


def test_the_tiny_run_plays_exactly_the_training_levels_and_unseen_ones_apart_from_them(bench, tiny):
    args, row = tiny
    seeds = bench.heldout_seeds(args.seed, 2)
    assert row.training.generations == 1 and row.training.evaluations == 10
    assert sorted((e.level, e.seed) for e in row.train) == sorted((k, s) for k in (0, 1) for s in seeds)
    unseen = {e.level for e in row.unseen}
    assert len(unseen) == 4 and len(row.unseen) == 8 and not unseen & {0, 1}
    assert sorted(row.handmade) == [1, 2, 3] and all(len(eps) == 2 for eps in row.handmade.values())
    assert 1 <= row.played <= 2


def test_the_table_figures_are_rates_and_the_gap_is_training_minus_unseen(bench, tiny):
    _, row = tiny
    episodes = row.train + row.unseen + [e for eps in row.handmade.values() for e in eps]
    assert all(0.0 <= e.completion <= 1.0 and (e.completion == 1.0 or not e.flag) and (e.end == "flag") == e.flag for e in episodes)
    assert set(bench.ENDS) >= {e.end for e in episodes}
    for eps in (row.train, row.unseen):
        assert 0.0 <= bench.flag_rate(eps) <= 1.0 and 0.0 <= bench.mean_completion(eps) <= 1.0
    cells = dict(zip(bench.HEADER, bench.table_row(row)))
    assert cells["N (training levels)"] == "2" and cells["levels played"] == f"{row.played}/2"
    gap = bench.mean_completion(row.train) - bench.mean_completion(row.unseen)
    assert cells["gap: completion (points)"] == f"{100 * gap:+.0f}"
    assert cells["training: flag"] == f"{100 * bench.flag_rate(row.train):.0f} %"
    assert bench.markdown_lines(bench.table_row(row)).count("|") == len(bench.HEADER) + 1


def test_the_champion_plays_a_level_the_same_way_twice(bench, tiny):
    args, row = tiny
    champion = bench.load_champion(row.training.run_dir)
    seeds = bench.heldout_seeds(args.seed, 2)
    assert bench.play_generated(champion, [1], args.difficulty, seeds) == [e for e in row.train if e.level == 1]


def test_reuse_plays_the_finished_run_again_without_training_and_gets_the_same_figures(bench, tiny):
    args, row = tiny
    again = bench.run_one(2, bench.parse_args([*_argv(args), "--reuse"]), args.out)
    assert again.training == bench.Training.of_run(row.training.run_dir) and again.training.wall is None
    assert (again.train, again.unseen, again.handmade, again.played) == (row.train, row.unseen, row.handmade, row.played)
    with pytest.raises(ValueError, match="--reuse"):
        bench.run_one(2, bench.parse_args([*_argv(args), "--reuse", "--difficulty", "medium"]), args.out)


def _argv(args) -> list[str]:
    return ["--levels", "2", "--generations", "1", "--pop-size", "10", "--episodes", "2", "--unseen", "4", "--out", str(args.out)]
