"""Documentation stays true: the README's env table is generated, docstring examples run."""

import doctest
import importlib
from pathlib import Path

import gymnasium as gym
import pytest

import ggp_envs
from ggp_envs import catalog

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_env_table_matches_the_code():
    text = README.read_text(encoding="utf-8")
    assert catalog.readme_block() in text, "README's env table is stale: run python -m ggp_envs.catalog --write"


def test_table_has_a_row_per_env_with_its_spec_sheet_facts():
    rows = catalog.rows()
    assert [r["id"] for r in rows] == list(ggp_envs.ENVS)
    for r in rows:
        assert r["rewards"] and r["end"], r["id"]


@pytest.mark.parametrize("env_id", list(ggp_envs.ENVS))
def test_docstring_examples_run(env_id):
    module = importlib.import_module(gym.spec(env_id).entry_point.split(":")[0])
    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = [t for t in finder.find(module) if t.examples]
    assert tests, f"{module.__name__} has no docstring example"
    for t in tests:
        runner.run(t)
    result = runner.summarize(verbose=False)
    assert result.failed == 0
