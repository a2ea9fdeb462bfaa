"""The champions ggp ships load, fit their envs, are package data, and reach their documented scores.

``ggp_agents/champions/index.json`` documents each one's held-out figures (made by
``benchmarks/ship_champions.py``); evaluation is deterministic, so the replay must give exactly
the same numbers, and the documented mean must reach the env's ``reward_threshold``.
"""

from __future__ import annotations

import fnmatch
import tomllib
from pathlib import Path

import gymnasium as gym
import pytest

from ggp_agents import cli, load_champion
from ggp_agents.champions import CHAMPIONS_DIR, UnknownChampion, find_champion, heldout_figures, shipped
from ggp_agents.training import heldout_seeds

ROOT = Path(__file__).resolve().parents[2]
NAMES = {"flappy_bird": "ggp/FlappyBird-v0", "pong": "ggp/Pong-v0", "snake": "ggp/Snake-v0", "platformer": "ggp/Platformer-v0"}


def test_one_champion_per_game_is_shipped():
    assert {name: entry["env_id"] for name, entry in shipped().items()} == NAMES


@pytest.mark.parametrize("name", sorted(NAMES))
def test_shipped_champion_loads_by_name_and_fits_its_env(name):
    entry = shipped()[name]
    path = CHAMPIONS_DIR / entry["file"]
    assert path.stat().st_size < 32_000  # small data, not a model dump
    champion = find_champion(name)
    assert champion.path == path and champion.env_id == entry["env_id"] == NAMES[name]
    env, adapter = champion.make_env()  # refuses a champion whose spaces differ from its env's
    env.close()
    assert entry["command"].startswith(f"ggp train {entry['env_id']} --seed {entry['seed']}")


@pytest.mark.parametrize("name", sorted(NAMES))
def test_shipped_champion_reaches_its_documented_heldout_score_exactly(name):
    entry = shipped()[name]
    documented = entry["heldout"]
    assert documented["seeds"] == heldout_seeds(entry["seed"], len(documented["seeds"]))  # the run's held-out seeds
    assert heldout_figures(load_champion(CHAMPIONS_DIR / entry["file"]), entry["seed"], len(documented["seeds"])) == documented
    threshold = gym.spec(entry["env_id"]).reward_threshold
    assert entry["solved"] and documented["mean"] >= threshold == entry["reward_threshold"]


def test_champion_files_are_package_data():
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["ggp_agents"]
    files = [p.relative_to(CHAMPIONS_DIR.parent).as_posix() for p in CHAMPIONS_DIR.glob("*.json")]
    assert {"champions/index.json", *(f"champions/{e['file']}" for e in shipped().values())} <= set(files)
    assert all(any(fnmatch.fnmatch(f, p) for p in patterns) for f in files), (files, patterns)


def test_a_name_that_is_neither_path_nor_shipped_lists_the_shipped_names(tmp_path):
    with pytest.raises(UnknownChampion, match=r"no champion 'nope'.*shipped champions: flappy_bird \(ggp/FlappyBird-v0\)"):
        find_champion("nope")
    with pytest.raises(FileNotFoundError, match="champion file not found"):
        find_champion(tmp_path / "missing.json")


def test_ggp_eval_finds_a_shipped_champion_by_name(capsys):
    assert cli.main(["eval", "snake", "--episodes", "2", "--seed", "5"]) == 0
    out = capsys.readouterr().out
    mean = sum(load_champion(CHAMPIONS_DIR / "snake.json").evaluate(episodes=2, seed=5)) / 2
    assert "champions/snake.json: neat champion for ggp/Snake-v0" in out
    assert f"mean fitness {int(mean) if mean.is_integer() else f'{mean:.2f}'} ± " in out


def test_ggp_record_by_name_writes_name_dot_gif_where_asked(tmp_path, capsys):
    assert cli.main(["record", "snake", "--out", str(tmp_path / "snake.gif"), "--max-steps", "5"]) == 0
    assert (tmp_path / "snake.gif").stat().st_size > 0
    assert not list(CHAMPIONS_DIR.glob("*.mp4")) and not list(CHAMPIONS_DIR.glob("*.gif"))
