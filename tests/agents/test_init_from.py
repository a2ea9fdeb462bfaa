"""A run started from another run's population (``train(..., init_from=RUN_DIR)``, ``ggp train --init-from``)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ggp_agents import resume, train
from ggp_agents.cne import CNE, CNEConfig
from ggp_agents.neat import NEAT, NEATConfig
from ggp_agents.reports.report import load_run, summary_rows
from ggp_agents.training.files import RunFileWarning

TIMING = ("evals_per_s", "steps_per_s", "seconds", "elapsed")
#: CartPole cut at 60 steps (the threshold is never reached), 20 candidates, 2 episodes, no validation
FAST = dict(env_kwargs={"max_episode_steps": 60}, pop_size=20, episodes=2, heldout_episodes=3, validation_episodes=0)


def untimed(run_dir: Path) -> str:
    rows = [json.loads(line) for line in (run_dir / "log.jsonl").read_text(encoding="utf-8").splitlines()]
    return json.dumps([{k: v for k, v in row.items() if k not in TIMING} for row in rows])


def checkpoint(run_dir: Path, generation: int | None = None) -> dict:
    paths = sorted((run_dir / "checkpoints").glob("checkpoint-*.json"))
    path = paths[-1] if generation is None else run_dir / "checkpoints" / f"checkpoint-{generation:06d}.json"
    return json.loads(path.read_text(encoding="utf-8"))


def config(run_dir: Path) -> dict:
    return json.loads((run_dir / "config.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def source(tmp_path_factory) -> Path:
    """A NEAT run of 3 generations on short CartPole episodes."""
    run_dir = tmp_path_factory.mktemp("source") / "run"
    train("CartPole-v1", "neat", seed=0, generations=3, out=run_dir, **FAST)
    return run_dir


def test_a_run_from_another_runs_population_starts_with_it_and_forgets_its_fitness(source, tmp_path):
    settings = {k: v for k, v in FAST.items() if k != "pop_size"}  # the source's population size, by default
    run_dir = tmp_path / "next"
    result = train("CartPole-v1", "neat", seed=1, generations=2, out=run_dir, init_from=source,
                   **{**settings, "env_kwargs": {"max_episode_steps": 80}})
    assert result.generations == 2
    src, start = checkpoint(source)["strategy"], checkpoint(run_dir, 0)["strategy"]
    assert start["algorithm_state"]["population"] == src["algorithm_state"]["population"]
    assert start["algorithm_state"]["innovations"] == src["algorithm_state"]["innovations"]
    assert [s["representative"] for s in start["algorithm_state"]["species"]] == [s["representative"] for s in src["algorithm_state"]["species"]]
    assert all(s["best_fitness"] is None and s["last_improved"] == 0 for s in start["algorithm_state"]["species"])
    assert (start["generation"], start["best"], start["seed"]) == (0, None, 1)
    assert start["rng"] != src["rng"]
    record = config(run_dir)["init_from"]
    assert record["run_id"] == config(source)["run_id"] and record["generation"] == 3
    assert (record["env_id"], record["env_kwargs"], Path(record["run_dir"])) == ("CartPole-v1", {"max_episode_steps": 60}, source.resolve())
    assert config(run_dir)["algorithm_config"] == config(source)["algorithm_config"]  # the source's config by default
    assert config(run_dir)["env_kwargs"] == {"max_episode_steps": 80}  # the new run's own env
    assert "init_from" not in config(source)
    rows = dict(summary_rows(load_run(run_dir), None))  # the report says where the run started
    assert rows["Started from"] == f"the population of {source.resolve()} at generation 3 (trained on CartPole-v1 {{\"max_episode_steps\": 60}})"
    assert "Started from" not in dict(summary_rows(load_run(source), None))


def test_the_same_source_and_seed_give_the_same_run_another_seed_another(source, tmp_path):
    runs = {}
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        train("CartPole-v1", "neat", seed=seed, generations=3, out=tmp_path / name, init_from=source, **FAST)
        runs[name] = untimed(tmp_path / name)
    assert runs["a"] == runs["b"]
    assert runs["a"] != runs["c"]
    fresh = tmp_path / "fresh"
    train("CartPole-v1", "neat", seed=1, generations=3, out=fresh, **FAST)
    assert untimed(fresh) != runs["a"]  # the population it started from decides the run, and the hash says so
    assert config(fresh)["config_hash"] != config(tmp_path / "a")["config_hash"]


def test_a_run_from_another_runs_population_resumes_exactly(source, tmp_path):
    straight = tmp_path / "straight"
    train("CartPole-v1", "neat", seed=1, generations=4, out=straight, init_from=source, **FAST)
    split = tmp_path / "split"
    train("CartPole-v1", "neat", seed=1, generations=2, out=split, init_from=source, **FAST)
    resume(split, generations=4)
    assert untimed(split) == untimed(straight)
    assert json.loads((split / "champion.json").read_text())["genome"] == json.loads((straight / "champion.json").read_text())["genome"]
    assert config(split)["init_from"] == config(straight)["init_from"]  # kept when resume rewrites config.json


def test_cne_starts_from_a_cne_population(tmp_path):
    src = tmp_path / "src"
    train("CartPole-v1", "cne", seed=0, generations=2, out=src, **FAST)
    run_dir = tmp_path / "next"
    train("CartPole-v1", "cne", seed=5, generations=1, out=run_dir, init_from=src, **FAST)
    assert checkpoint(run_dir, 0)["strategy"]["algorithm_state"] == checkpoint(src)["strategy"]["algorithm_state"]


@pytest.mark.parametrize("case, error, match", [
    ("missing", FileNotFoundError, "init_from: run directory not found"),
    ("not a run", FileNotFoundError, r"holds no run \(no config.json\)"),
    ("other algorithm", ValueError, r"is a neat run; a cne run cannot start from its population: train with algorithm='neat'"),
    ("other spaces", ValueError, "trained on CartPole-v1, whose spaces .* differ from Acrobot-v1's"),
    ("other pop_size", ValueError, "the state holds 20 genomes, this config has pop_size=30"),
])
def test_a_source_that_cannot_start_the_run_is_refused_before_anything_is_written(source, tmp_path, case, error, match):
    run_dir = tmp_path / "next"
    env_id, algorithm, init_from, settings = "CartPole-v1", "neat", source, dict(FAST)
    if case == "missing":
        init_from = tmp_path / "nowhere"
    elif case == "not a run":
        init_from = tmp_path / "empty"
        init_from.mkdir()
    elif case == "other algorithm":
        algorithm = "cne"
    elif case == "other spaces":
        env_id, settings["env_kwargs"] = "Acrobot-v1", {}
    else:
        settings["pop_size"] = 30
    with pytest.raises(error, match=match):
        train(env_id, algorithm, generations=1, out=run_dir, init_from=init_from, **settings)
    assert not run_dir.exists()


def test_the_source_run_is_read_not_changed(source, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(source, copy)
    bad = copy / "checkpoints" / "checkpoint-000009.json"
    bad.write_text("{ not json", encoding="utf-8")
    before = sorted(p.name for p in (copy / "checkpoints").iterdir())
    with pytest.warns(RunFileWarning, match="checkpoint-000009.json cannot be read"):
        train("CartPole-v1", "neat", seed=1, generations=1, out=tmp_path / "next", init_from=copy, **FAST)
    assert sorted(p.name for p in (copy / "checkpoints").iterdir()) == before  # nothing set aside or renamed there
    assert config(tmp_path / "next")["init_from"]["generation"] == 3


@pytest.mark.parametrize("algorithm", ["neat", "cne"])
def test_start_from_is_for_a_new_strategy(algorithm):
    cls, cfg = (NEAT, NEATConfig(pop_size=10)) if algorithm == "neat" else (CNE, CNEConfig(pop_size=10))
    old = cls(cfg, 3, 2, seed=0)
    old.ask()
    old.tell([float(i) for i in range(10)])
    new = cls(cfg, 3, 2, seed=7)
    new.start_from(old.state_dict())
    assert new.generation == 0 and new.best is None and new.seed == 7
    assert [new.candidate_to_data(c) for c in new.ask()] == [old.candidate_to_data(c) for c in old.ask()]
    with pytest.raises(RuntimeError, match="before the first ask"):
        new.start_from(old.state_dict())
    with pytest.raises(ValueError, match="inputs"):
        cls(cfg, 4, 2, seed=0).start_from(old.state_dict())


def test_the_cli_starts_a_run_from_another(source, tmp_path):
    base = [sys.executable, "-m", "ggp_agents", "train", "CartPole-v1", "--generations", "1", "--episodes", "2", "--heldout-episodes", "2",
            "--quiet", "--env-arg", "max_episode_steps=60"]
    done = subprocess.run(base + ["--init-from", str(source), "--out", str(tmp_path / "next")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert config(tmp_path / "next")["init_from"]["run_id"] == config(source)["run_id"]
    assert config(tmp_path / "next")["algorithm_config"]["pop_size"] == 20  # the source's, not the default 150
    missing = subprocess.run(base + ["--init-from", str(tmp_path / "nowhere"), "--out", str(tmp_path / "other")],
                             capture_output=True, text=True, timeout=120)
    assert missing.returncode == 1 and "init_from: run directory not found" in missing.stderr
