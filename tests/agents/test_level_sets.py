"""Training on level sets: which levels a run trains on and which it holds out, recorded, and exact on every backend and on resume."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ggp_agents import load_champion, resume, train
from ggp_agents.cli import main
from ggp_agents.envs import LevelSet, make_env
from ggp_agents.evaluation import evaluate_candidate
from ggp_agents.reports.report import heldout, load_run, summary_rows
from ggp_agents.training import generation_seeds, heldout_seeds
from ggp_agents.training.seeds import SeedStreams, spread_over_levels

GEN = "ggp/PlatformerGen-v0"
TINY = dict(pop_size=6, generations=3, episodes=2, heldout_episodes=3, validation_episodes=3, validation_top=1, confirmation_episodes=0)


def read_log(run_dir):
    return [json.loads(line) for line in (run_dir / "log.jsonl").read_text().splitlines()]


def untimed(rows):
    timed = {"seconds", "elapsed", "evals_per_s", "steps_per_s"}
    return [{k: v for k, v in r.items() if k not in timed} for r in rows]


def figures(run_dir):
    """What must not depend on the backend or an interruption: the log, the champion and the summary's figures."""
    champion = json.loads((run_dir / "champion.json").read_text())
    summary = {k: v for k, v in json.loads((run_dir / "summary.json").read_text()).items() if k != "elapsed"}
    return untimed(read_log(run_dir)), champion["network"], champion["genome"], champion["levels"], summary


# ------------------------------------------------------------------------ spreading seeds
def modulo_levels(n):
    return LevelSet({"count": n, "summary": f"{n} levels"}, lambda s: s % n)


@pytest.mark.parametrize("k, n", [(5, 10), (10, 10), (7, 3), (3, 500)])
def test_k_spread_episodes_play_min_k_n_distinct_levels_and_each_level_k_over_n_times(k, n):
    levels = modulo_levels(n)
    seeds = spread_over_levels(lambda m: heldout_seeds(0, m), k, levels)
    played = [s % n for s in seeds]
    assert len(seeds) == k and len(set(seeds)) == k
    assert len(set(played)) == min(k, n)
    counts = np.bincount(played, minlength=n)
    assert counts.max() - counts[counts > 0].min() <= 1 and (k < n or counts.min() == k // n)
    assert set(seeds) <= set(heldout_seeds(0, 64 * k * n))  # taken from the stream, in order
    assert sorted(seeds, key=heldout_seeds(0, 64 * k * n).index) == seeds


def test_without_a_level_set_or_with_one_level_or_unlimited_ones_the_streams_are_unchanged():
    for levels in (None, modulo_levels(1), LevelSet({"count": None}, lambda s: s)):
        streams = SeedStreams(3, levels, levels)
        assert streams.generation(2, 5) == generation_seeds(3, 2, 5)
        assert streams.heldout(7) == heldout_seeds(3, 7)


# ------------------------------------------------------------------------ the record
@pytest.fixture(scope="module")
def generated_run(tmp_path_factory):
    """4 generated training levels, held out on the unseen ones (the env's default), seed 1, the batched backend."""
    run_dir = tmp_path_factory.mktemp("levels") / "run"
    train(GEN, "neat", seed=1, env_kwargs={"num_levels": 4}, out=run_dir, backend="batched", **TINY)
    return run_dir


def test_training_on_generated_levels_records_the_training_and_the_unseen_heldout_levels(generated_run):
    config = json.loads((generated_run / "config.json").read_text())
    champion = load_champion(generated_run)
    summary = json.loads((generated_run / "summary.json").read_text())
    record = config["levels"]
    assert record == champion.data["levels"] == summary["levels"]
    assert record["training"]["summary"] == "generated levels 0-3 (easy)" and record["training"]["count"] == 4
    assert record["training"]["difficulty"] == "easy" and record["training"]["difficulty_fields"]["pit_width"] == [1, 2]
    assert config["heldout_env_kwargs"] == {"start_level": 4, "num_levels": 0}
    assert record["heldout"]["summary"] == "generated levels 4 on, unlimited (easy)" and not record["heldout_on_training_levels"]
    assert record["heldout"]["env_kwargs"] == {"num_levels": 0, "start_level": 4}
    # validation covers min(K, N) = 3 distinct training levels; the held-out episodes play none of them
    assert len(set(record["validation"])) == 3 and set(record["validation"]) <= {0, 1, 2, 3}
    assert len(record["heldout_played"]) == 3 and min(record["heldout_played"]) >= 4
    # each generation's two training episodes play two distinct training levels, as the log says
    rows = read_log(generated_run)
    assert all(len(set(r["levels"])) == 2 and set(r["levels"]) <= {0, 1, 2, 3} for r in rows)


def test_the_heldout_figure_is_the_champions_on_the_heldout_levels(generated_run):
    champion = load_champion(generated_run)
    record = champion.data["levels"]
    env, adapter = champion.make_env(env_kwargs=record["heldout"]["env_kwargs"])
    seeds = SeedStreams(1).heldout(3)  # an unlimited set: the plain held-out seeds
    played = [evaluate_candidate(env, adapter, champion.network, [s])[0] for s in seeds]
    assert [env.unwrapped.seed_level(s) for s in seeds] == record["heldout_played"]
    env.close()
    assert float(np.mean(played)) == champion.data["heldout"]["mean"]
    assert heldout(load_run(generated_run), 3)["mean"] == champion.data["heldout"]["mean"]  # the report measures it again there


def test_hand_made_levels_train_on_a_list_and_hold_out_the_levels_the_user_gives(tmp_path):
    run_dir = tmp_path / "run"
    result = train("ggp/Platformer-v0", "neat", seed=0, env_kwargs={"level": [1, 2]}, heldout_env_kwargs={"level": [3]}, out=run_dir,
                   **{**TINY, "generations": 1})
    record = result.levels
    assert [lv["level"] for lv in record["training"]["levels"]] == [1, 2] and record["training"]["summary"] == "levels 1, 2"
    assert record["heldout"]["summary"] == "level 3" and record["heldout_played"] == [3, 3, 3]
    assert sorted(record["validation"]) in ([1, 1, 2], [1, 2, 2])  # 3 episodes over 2 levels: each once, then one again
    assert all(sorted(r["levels"]) == [1, 2] for r in read_log(run_dir))
    assert all(len(lv["sha256"]) == 16 for lv in record["training"]["levels"])
    rows = dict(summary_rows(load_run(run_dir), None))
    assert rows["Training levels"] == "levels 1, 2" and rows["Held-out levels"].startswith("level 3")



@pytest.mark.parametrize("change", ["edited", "removed"])
def test_a_level_file_changed_since_the_run_started_is_refused_on_resume(tmp_path, change):
    from ggp_envs.platformer.level import load_level

    level_file = tmp_path / "mine.txt"
    level_file.write_text(load_level(1).to_text())
    run_dir = tmp_path / "run"
    train("ggp/Platformer-v0", "neat", seed=0, env_kwargs={"level": [str(level_file), 2]}, out=run_dir, **{**TINY, "generations": 1})
    before = sorted(p.name for p in run_dir.rglob("*"))
    if change == "edited":  # the same file name, another level: a coin more on the first map row
        text = load_level(1).to_text().splitlines()
        row = next(i for i, line in enumerate(text) if set(line) <= set(".XBHP?o^eSF") and "." in line)
        text[row] = "o" + text[row][1:]
        level_file.write_text("\n".join(text) + "\n")
        with pytest.raises(ValueError, match=r"config\.json: the training levels are not the ones this run started with: it recorded "
                                             rf"'{level_file}' sha256 [0-9a-f]{{16}}; 2 sha256 [0-9a-f]{{16}}, the env now plays"):
            resume(run_dir, generations=2)
    else:
        level_file.unlink()
        with pytest.raises(ValueError, match=r"there is no file"):
            resume(run_dir, generations=2)
    assert sorted(p.name for p in run_dir.rglob("*") if p.name != "run.lock") == [n for n in before if n != "run.lock"]
    assert len(read_log(run_dir)) == 1  # nothing trained on other levels

def test_a_run_without_heldout_levels_says_it_holds_out_on_its_training_levels(tmp_path):
    result = train("ggp/Platformer-v0", "neat", seed=0, env_kwargs={"level": [1, 2]}, out=tmp_path / "run", **{**TINY, "generations": 1})
    assert result.levels["heldout_on_training_levels"] and result.levels["heldout"]["summary"] == "levels 1, 2"
    rows = dict(summary_rows(load_run(tmp_path / "run"), None))
    assert "no held-out levels given" in rows["Held-out levels"]


def test_an_env_without_a_level_set_records_none_and_trains_as_before(tmp_path):
    result = train("CartPole-v1", "neat", seed=0, out=tmp_path / "run", env_kwargs={"max_episode_steps": 50}, **TINY)
    assert result.levels is None and "levels" not in read_log(tmp_path / "run")[0]
    assert json.loads((tmp_path / "run" / "config.json").read_text())["heldout_env_kwargs"] == {}


def test_any_env_can_hold_out_on_other_arguments(tmp_path):
    """Held-out arguments are not only levels: CartPole trained on 50-step episodes, judged on 20-step ones."""
    result = train("CartPole-v1", "neat", seed=0, out=tmp_path / "run", env_kwargs={"max_episode_steps": 50},
                   heldout_env_kwargs={"max_episode_steps": 20}, **TINY)
    assert result.levels is None and 0 < result.heldout_mean <= 20 < result.fitness
    rows = dict(summary_rows(load_run(tmp_path / "run"), None))
    assert rows["Held-out env arguments"].startswith('{"max_episode_steps": 20}')


# ------------------------------------------------------------------------ exactness
def test_a_level_set_run_is_the_same_on_every_backend(generated_run, tmp_path):
    reference = figures(generated_run)
    for backend in ("serial", "process"):
        run_dir = tmp_path / backend
        train(GEN, "neat", seed=1, env_kwargs={"num_levels": 4}, out=run_dir, backend=backend,
              workers=None if backend == "serial" else 2, **TINY)
        assert figures(run_dir) == reference, backend


def test_an_interrupted_level_set_run_resumes_to_the_uninterrupted_result(generated_run, tmp_path, monkeypatch, interrupt_generation):
    run_dir = tmp_path / "run"
    interrupt_generation(3, TINY["pop_size"])
    with pytest.raises(KeyboardInterrupt):
        train(GEN, "neat", seed=1, env_kwargs={"num_levels": 4}, out=run_dir, checkpoint_every=1, **TINY)
    monkeypatch.undo()
    assert len(read_log(run_dir)) == 2
    resume(run_dir)
    assert figures(run_dir) == figures(generated_run)


def test_a_run_from_before_level_sets_resumes_on_the_plain_seeds_and_its_training_env(tmp_path):
    run_dir = tmp_path / "run"
    train(GEN, "neat", seed=2, env_kwargs={"num_levels": 4}, out=run_dir, **{**TINY, "generations": 1})
    config = json.loads((run_dir / "config.json").read_text())
    for key in ("levels", "heldout_env_kwargs"):
        del config[key]
    del config["train"]["cover_levels"]
    (run_dir / "config.json").write_text(json.dumps(config))
    champion = json.loads((run_dir / "champion.json").read_text())
    del champion["levels"]
    (run_dir / "champion.json").write_text(json.dumps(champion))
    assert load_champion(run_dir).data.get("levels") is None  # old files load, and report without level rows
    assert not [label for label, _ in summary_rows(load_run(run_dir), None) if "levels" in label]
    result = resume(run_dir, generations=2)
    env = make_env(GEN, {"num_levels": 4})
    assert read_log(run_dir)[-1]["levels"] == [env.unwrapped.seed_level(s) for s in generation_seeds(2, 1, 2)]
    assert result.levels["heldout_on_training_levels"] and result.levels["heldout"]["summary"] == "generated levels 0-3 (easy)"
    env.close()


# ------------------------------------------------------------------------ errors
@pytest.mark.parametrize("kwargs, heldout, message", [
    ({"level": []}, None, r"level=\[\]: expected a non-empty list of levels, each one of 1, 2, 3"),
    ({"level": [1, 1]}, None, "level 1 is given twice"),
    ({"level": [1, 9]}, None, "item 1: invalid level=9: expected one of 1, 2, 3"),
    ({"level": [1]}, {"level": [4]}, r"heldout_env_kwargs=\{'level': \[4\]\}: .*invalid level=4: expected one of 1, 2, 3"),
    ({"level": [1]}, {"colour": "red"}, r"heldout_env_kwargs=\{'colour': 'red'\}"),
    ({"level": [1]}, [3], "heldout_env_kwargs must be a dict"),
])
def test_a_bad_level_set_is_refused_before_training_naming_the_problem(tmp_path, kwargs, heldout, message):
    with pytest.raises(ValueError, match=message):
        train("ggp/Platformer-v0", "neat", env_kwargs=kwargs, heldout_env_kwargs=heldout, out=tmp_path / "run", **TINY)
    assert not (tmp_path / "run" / "log.jsonl").exists()


def test_heldout_env_kwargs_are_refused_for_a_two_player_id(tmp_path):
    with pytest.raises(ValueError, match="heldout_env_kwargs are for one-player envs"):
        train("ggp/pong_v0", "neat", heldout_env_kwargs={"target_score": 3}, out=tmp_path / "run", **TINY)


def test_the_cli_trains_on_a_level_set_and_holds_out_the_levels_given(tmp_path, capsys):
    run_dir = tmp_path / "run"
    code = main(["train", GEN, "--env-arg", "num_levels=3", "--heldout-env-arg", "start_level=100", "--heldout-env-arg", "num_levels=5",
                 "--generations", "1", "--pop-size", "5", "--episodes", "2", "--heldout-episodes", "2", "--quiet", "--out", str(run_dir)])
    out = capsys.readouterr().out
    assert code == 0 and "training levels     generated levels 0-2 (easy)" in out and "held-out levels     generated levels 100-104" in out
    assert json.loads((run_dir / "config.json").read_text())["heldout_env_kwargs"] == {"start_level": 100, "num_levels": 5}
    assert main(["train", GEN, "--heldout-env-arg", "start_level", "--out", str(tmp_path / "bad")]) == 2
    assert "--heldout-env-arg 'start_level' is not KEY=VALUE" in capsys.readouterr().err
    assert main(["train", "ggp/Platformer-v0", "--env-arg", "level=[1, 9]", "--generations", "1", "--out", str(tmp_path / "bad")]) == 1
    assert "item 1: invalid level=9: expected one of 1, 2, 3" in capsys.readouterr().err


def test_ggp_eval_plays_a_champion_on_its_heldout_levels_or_on_changed_env_arguments(generated_run, capsys):
    champion = load_champion(generated_run)
    held = champion.data["levels"]["heldout"]["env_kwargs"]
    assert main(["eval", str(generated_run), "--episodes", "2", "--heldout-levels"]) == 0
    out = capsys.readouterr().out
    assert f"playing {GEN} with {held}" in out
    env, adapter = champion.make_env(env_kwargs=held)
    expected = [evaluate_candidate(env, adapter, champion.network, [s])[0] for s in (0, 1)]
    env.close()
    assert f"mean fitness {np.mean(expected):.2f}" in out  # the episodes were the held-out env's
    assert main(["eval", str(generated_run), "--episodes", "1", "--env-arg", "start_level=500"]) == 0
    assert f"playing {GEN} with {{'num_levels': 4, 'start_level': 500}}" in capsys.readouterr().out
    assert main(["eval", str(generated_run), "--env-arg", "num_levels=-1"]) == 2
    assert "argument --env-arg: cannot make" in capsys.readouterr().err
    assert main(["eval", str(generated_run), "--env-arg", "start_level=5", "--heldout-levels"]) == 2
    assert "give one" in capsys.readouterr().err
    assert main(["eval", "snake", "--heldout-levels"]) == 2
    assert "records no held-out levels" in capsys.readouterr().err
