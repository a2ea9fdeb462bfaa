"""benchmarks/solve.py: --neat and --train change the configuration its runs train with, and bad fields are refused."""

from __future__ import annotations

import json

import pytest
from benchmark_modules import benchmark_module  # tests/benchmark_modules.py (pytest puts tests/ on sys.path)


@pytest.fixture(scope="module")
def bench():
    with benchmark_module("solve") as module:
        yield module


@pytest.mark.parametrize(("argv", "message"), [
    (["--neat", "bogus=1"], "unknown NEATConfig field(s) bogus; known fields: add_connection_rate"),
    (["--neat", "weights_per_mutation=0"], "invalid NEATConfig.weights_per_mutation=0"),
    (["--neat", "pop_size"], "--neat 'pop_size' is not KEY=VALUE"),
    (["--train", "episodes=0"], "invalid TrainConfig.episodes=0"),
    (["--train", "seed=3"], "--train cannot set seed: this script sets algorithm, seed,"),
    (["--train", "time_limit=5"], "--train cannot set time_limit"),
])
def test_bad_settings_are_refused_naming_the_field(bench, argv, message, capsys):
    with pytest.raises(SystemExit):
        bench.main(["--envs", "CartPole-v1", *argv])
    assert message in capsys.readouterr().err


def test_the_runs_train_with_the_settings_changed(bench, tmp_path, capsys):
    bench.main(["--envs", "CartPole-v1", "--seeds", "1", "--budget-scale", "0.4", "--out", str(tmp_path),
                "--neat", "pop_size=20", "--neat", "weights_per_mutation=null", "--train", "episodes=2"])
    printed = capsys.readouterr().out
    assert "Changed: NEATConfig.pop_size=20, NEATConfig.weights_per_mutation=None, TrainConfig.episodes=2" in printed
    [run] = tmp_path.iterdir()
    config = json.loads((run / "config.json").read_text())
    assert config["algorithm_config"]["pop_size"] == 20
    assert config["algorithm_config"]["weights_per_mutation"] is None
    assert config["train"]["episodes"] == 2
    assert config["train"]["seed"] == 0  # the script's own setting stays
