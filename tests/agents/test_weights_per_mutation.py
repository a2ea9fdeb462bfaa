"""NEAT's weights_per_mutation in runs: a run from before it existed resumes by the rule it started with."""

from __future__ import annotations

import json

from small_runs import read_log, untimed  # tests/agents/small_runs.py (pytest puts this folder on sys.path)

from ggp_agents import resume, train
from ggp_agents.neat import NEATConfig
from ggp_agents.training.config import saved_algorithm_config

# Snake's first genomes hold 19 x 3 = 57 connections, more than the default 50: the rules differ there
ENV_ID = "ggp/Snake-v0"
SETTINGS = dict(episodes=1, seed=0, heldout_episodes=1, backend="serial", checkpoint_every=2)


def test_a_saved_config_without_the_field_means_every_weight():
    assert saved_algorithm_config("neat", {"pop_size": 20})["weights_per_mutation"] is None
    assert saved_algorithm_config("neat", {"weights_per_mutation": 7})["weights_per_mutation"] == 7
    assert "weights_per_mutation" not in saved_algorithm_config("cne", {"pop_size": 20})
    assert NEATConfig().weights_per_mutation == 50


def test_a_run_from_before_weights_per_mutation_resumes_mutating_every_weight(tmp_path):
    run_dir = tmp_path / "old"
    paper = NEATConfig(pop_size=20, weights_per_mutation=None)
    train(ENV_ID, config=paper, out=run_dir, generations=3, **SETTINGS)
    config = json.loads((run_dir / "config.json").read_text())
    del config["algorithm_config"]["weights_per_mutation"]  # as the version before wrote it
    (run_dir / "config.json").write_text(json.dumps(config))
    resume(run_dir, generations=6)

    straight = train(ENV_ID, config=paper, out=tmp_path / "paper", generations=6, **SETTINGS)
    default = train(ENV_ID, config=NEATConfig(pop_size=20), out=tmp_path / "default", generations=6, **SETTINGS)
    assert untimed(read_log(run_dir)) == untimed(read_log(straight.run_dir))
    assert untimed(read_log(default.run_dir)) != untimed(read_log(straight.run_dir))  # the rule matters on these genomes
