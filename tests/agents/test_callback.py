"""``train(..., callback=)``: a function after every generation that sees the run and may stop it."""

import json

import pytest
from small_runs import read_log, untimed  # tests/agents/small_runs.py (pytest puts this folder on sys.path)

from ggp_agents import load_champion
from ggp_agents.training import resume, train
from ggp_agents.training.callback import Progress

FAST = dict(env_kwargs={"max_episode_steps": 60}, pop_size=20, episodes=2, heldout_episodes=3, seed=3, backend="serial")


def test_a_true_return_stops_the_run_after_that_generation(tmp_path):
    seen = []

    def stop_at_3(progress):
        seen.append(progress)
        return progress.generation == 3

    result = train("CartPole-v1", "neat", generations=10, out=tmp_path / "run", callback=stop_at_3, **FAST)
    assert result.stopped_by == "callback" and result.generations == 3
    assert [p.generation for p in seen] == [1, 2, 3]
    log = read_log(tmp_path / "run")
    assert [p.row for p in seen] == log  # each call sees its generation's log row
    assert all(isinstance(p, Progress) and p.run_dir == tmp_path / "run" for p in seen)
    assert [p.elapsed for p in seen] == [row["elapsed"] for row in log]
    # stopped as any stop: the champion written and played on its held-out seeds, the checkpoint of generation 3 on disk
    assert load_champion(tmp_path / "run").data["heldout"]["episodes"] == 3
    assert (tmp_path / "run" / "checkpoints" / "checkpoint-000003.json").exists()
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["stopped_by"] == "callback"


def test_progress_champion_is_the_file_the_run_then_writes(tmp_path):
    champions = []

    def keep(progress):
        champions.append(progress.champion())
        return progress.generation == 2

    train("CartPole-v1", "neat", generations=10, out=tmp_path / "run", callback=keep, **FAST)
    written = load_champion(tmp_path / "run")
    last = champions[-1]
    assert last.data["network"] == written.data["network"] and last.network.to_dict() == written.network.to_dict()
    assert {k: v for k, v in last.data.items() if k != "heldout"} == {k: v for k, v in written.data.items() if k != "heldout"}
    assert last.data["heldout"] is None and last.data["generation"] == 2
    assert not [p for p in (tmp_path / "run").iterdir() if p.name.startswith("champion") and p.name != "champion.json"]
    assert champions[0].evaluate(episodes=2, seed=0) == champions[0].evaluate(episodes=2, seed=0)  # a champion that plays


def test_a_callback_that_never_stops_leaves_the_run_unchanged(tmp_path):
    plain = train("CartPole-v1", "neat", generations=4, out=tmp_path / "plain", **FAST)
    watched = train("CartPole-v1", "neat", generations=4, out=tmp_path / "watched", callback=lambda p: p.champion() and None, **FAST)
    assert watched.stopped_by == plain.stopped_by == "generations"
    assert untimed(read_log(tmp_path / "watched")) == untimed(read_log(tmp_path / "plain"))
    assert load_champion(tmp_path / "watched").data["network"] == load_champion(tmp_path / "plain").data["network"]


def test_a_run_stopped_by_its_callback_resumes_to_the_uninterrupted_result(tmp_path):
    ref = tmp_path / "ref"
    train("CartPole-v1", "neat", generations=5, checkpoint_every=2, out=ref, **FAST)
    run_dir = tmp_path / "run"
    train("CartPole-v1", "neat", generations=5, checkpoint_every=2, out=run_dir, callback=lambda p: p.generation == 3, **FAST)
    later = []
    result = resume(run_dir, callback=lambda p: later.append(p.generation))
    assert result.generations == 5 and result.stopped_by == "generations" and later == [4, 5]
    assert untimed(read_log(run_dir)) == untimed(read_log(ref))
    assert load_champion(run_dir).data["network"] == load_champion(ref).data["network"]


def test_a_callback_that_raises_loses_nothing_saved(tmp_path):
    def fail_at_2(progress):
        if progress.generation == 2:
            raise RuntimeError("the user's check failed")

    run_dir = tmp_path / "run"
    with pytest.raises(RuntimeError, match="the user's check failed"):
        train("CartPole-v1", "neat", generations=4, checkpoint_every=1, out=run_dir, callback=fail_at_2, **FAST)
    assert len(read_log(run_dir)) == 2 and (run_dir / "checkpoints" / "checkpoint-000002.json").exists()
    assert resume(run_dir).generations == 4


@pytest.mark.parametrize("bad", [3, "stop", [print]])
def test_a_callback_that_is_not_a_function_is_a_clear_error(tmp_path, bad):
    with pytest.raises(TypeError, match="callback must be a function taking a Progress"):
        train("CartPole-v1", "neat", generations=2, out=tmp_path / "run", callback=bad, **FAST)
    assert not (tmp_path / "run").exists()
    train("CartPole-v1", "neat", generations=1, out=tmp_path / "ok", **FAST)
    with pytest.raises(TypeError, match="callback must be a function"):
        resume(tmp_path / "ok", generations=2, callback=bad)
