"""Bounded time, steps and counts, and a full disk (issue 15): each test is a failure it prevents.

- ``time_limit`` is honoured within a generation: a generation still running at the limit is
  cut and discarded, and the run resumes to the uninterrupted result. The slow env
  (``flaky_env.py`` with ``delay`` on chosen seeds) makes one generation take at least a known
  time, so the tests assert what was cut, never how long anything took.
- An env without a step limit (``CliffWalking-v1``) is capped at ``max_episode_steps``, the same
  on every backend, recorded and hashed; older config.json files resume without a cap.
- A huge count is a usage error naming the field, the value and the range, before anything is made.
- A full disk before the first checkpoint says to start again, never to resume (ENOSPC simulated).
"""

from __future__ import annotations

import itertools
import json
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import flaky_env  # noqa: E402

from ggp_agents import resume, train  # noqa: E402
from ggp_agents.cli import main  # noqa: E402
from ggp_agents.evaluation import EnvTask  # noqa: E402
from ggp_agents.evaluation.backends import make_backend  # noqa: E402
from ggp_agents.evaluation.core import OutOfTime, time_budget  # noqa: E402
from ggp_agents.neat import NEAT, NEATConfig  # noqa: E402
from ggp_agents.training.seeds import generation_seeds, heldout_seeds  # noqa: E402

TIMING = ("evals_per_s", "steps_per_s", "seconds", "elapsed")
POP, LENGTH = 8, 10


def read_log(run_dir: Path) -> list[dict]:
    return [json.loads(line) for line in (run_dir / "log.jsonl").read_text(encoding="utf-8").splitlines()]


def untimed(rows) -> str:
    return json.dumps([{k: v for k, v in row.items() if k not in TIMING} for row in rows])


def outcome(run_dir: Path) -> tuple:
    """What must be equal between two runs: the log and the champion, without timings."""
    champion = json.loads((run_dir / "champion.json").read_text(encoding="utf-8"))
    summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    return untimed(read_log(run_dir)), champion["genome"], champion["network"], {k: v for k, v in summary.items() if k != "elapsed"}


def slow_kwargs(generation: int, limit: float, workers: int = 1) -> dict:
    """A slow-env setting whose ``generation`` (0-based) takes at least 1.3 x ``limit`` seconds on
    ``workers`` processes (every step of its episodes sleeps), the others milliseconds."""
    delay = 1.3 * limit * workers / (POP * LENGTH)
    return {"length": LENGTH, "delay": delay, "slow_seeds": generation_seeds(0, generation, 1)}


def slow_run(out: Path, env_kwargs: dict, **settings):
    settings = {"pop_size": POP, "episodes": 1, "seed": 0, "heldout_episodes": 2, "validation_episodes": 2, "confirmation_episodes": 0,
                **settings}
    return train(flaky_env.TASK_ID, "cne", env_kwargs=env_kwargs, out=out, **settings)


# --------------------------------------------------------------------- time limit
BACKEND_LIMITS = {"serial": (2.0, 1), "batched": (2.0, 1), "process": (4.0, 2)}  # limit, workers (process: its start counts)


@pytest.fixture(scope="module")
def slow_reference(tmp_path_factory) -> dict:
    """Per limit: an uninterrupted 3-generation run on the slow env whose third generation is slow."""
    runs = {}
    for limit, workers in set(BACKEND_LIMITS.values()):
        out = tmp_path_factory.mktemp("slow-reference") / f"run-{limit:g}-{workers}"
        parallel = {"backend": "process", "workers": workers} if workers > 1 else {"backend": "batched"}
        slow_run(out, slow_kwargs(2, limit, workers), generations=3, **parallel)
        runs[limit, workers] = out
    return runs


@pytest.mark.parametrize("name", list(BACKEND_LIMITS))
def test_a_generation_past_the_time_limit_is_cut_and_the_run_resumes_to_the_uninterrupted_result(tmp_path, slow_reference, name):
    limit, workers = BACKEND_LIMITS[name]
    out = tmp_path / "run"
    extra = {"workers": workers} if name == "process" else {}
    result = slow_run(out, slow_kwargs(2, limit, workers), generations=3, time_limit=limit, backend=name, **extra)
    # the third generation takes at least 1.3 x the limit: checked only between generations, it
    # would have finished (3 generations); cut, the run keeps the two complete ones
    assert result.stopped_by == "time_limit"
    assert result.generations == 2 == len(read_log(out))
    checkpoint = json.loads((out / "checkpoints" / "checkpoint-000002.json").read_text())
    assert checkpoint["generation"] == 2 and checkpoint["trainer"]["elapsed"] < limit
    assert json.loads((out / "champion.json").read_text())["generation"] == 2
    assert json.loads((out / "summary.json").read_text())["heldout_mean"] is not None  # the held-out run is not cut

    resumed = resume(out, time_limit=None)
    assert resumed.generations == 3 and resumed.stopped_by == "generations"
    assert outcome(out) == outcome(slow_reference[limit, workers])


def test_a_run_cut_before_its_first_generation_ends_says_there_is_no_champion_and_how_to_resume(tmp_path, capsys):
    out = tmp_path / "run"
    kwargs = slow_kwargs(0, 0.5)
    code = main(["train", flaky_env.TASK_ID, "--algo", "cne", "--pop-size", str(POP), "--episodes", "1", "--time-limit", "0.5",
                 "--heldout-episodes", "2", "--validation-episodes", "2", "--quiet", "--out", str(out),
                 *itertools.chain.from_iterable(("--env-arg", f"{k}={json.dumps(v)}") for k, v in kwargs.items())])
    err = capsys.readouterr().err
    assert code == 1
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "before the first generation" in err and "no champion yet" in err and f"ggp resume {out} --time-limit" in err
    assert not (out / "champion.json").exists() and not (out / "log.jsonl").exists()
    result = resume(out, time_limit=None, generations=1)  # what the message says works
    assert result.generations == 1


def test_the_held_out_run_is_not_cut_by_the_time_limit(tmp_path):
    limit = 1.0
    slow = generation_seeds(0, 1, 1) + heldout_seeds(0, 3)  # the second generation and the held-out episodes
    kwargs = {"length": LENGTH, "delay": 2 * limit / (3 * LENGTH), "slow_seeds": slow}  # held-out: at least twice the limit
    result = slow_run(tmp_path / "run", kwargs, generations=None, time_limit=limit, heldout_episodes=3)
    assert result.stopped_by == "time_limit" and result.generations == 1
    assert np.isfinite(result.heldout_mean)
    assert json.loads((tmp_path / "run" / "champion.json").read_text())["heldout"]["mean"] == result.heldout_mean


def _networks(n: int = 20):
    strategy = NEAT(NEATConfig(pop_size=n), 4, 2, seed=0)
    return [strategy.network(c) for c in strategy.ask()]


def _counter(after: int):
    """A clock that reads 0 for ``after`` calls, then 1: a deadline of 1 passes at a chosen check."""
    calls = itertools.count()
    return lambda: 0.0 if next(calls) < after else 1.0


@pytest.mark.parametrize("name", ["serial", "batched"])
def test_an_evaluation_in_this_process_is_cut_between_two_steps_and_the_backend_stays_exact(name):
    task = EnvTask("CartPole-v1")
    backend = make_backend(name, task)
    networks, seeds = _networks(), [1, 2]
    try:
        reference = backend.evaluate(networks, seeds)
        with time_budget(1.0, _counter(50)), pytest.raises(OutOfTime):
            backend.evaluate(networks, seeds)
        again = backend.evaluate(networks, seeds)  # outside the budget: nothing is cut
        assert again.fitnesses.tolist() == reference.fitnesses.tolist() and again.steps == reference.steps
    finally:
        backend.close()


@pytest.mark.parametrize("pop_size, checks", [(100, 3), (20, 0)])  # 200 episodes: the vector phase; 40: guessed rounds with kernels
def test_the_vector_phase_and_the_guessed_rounds_of_the_batched_backend_are_cut_too(kernels, pop_size, checks):
    from ggp_agents.neat import NEATConfig as C

    task = EnvTask("ggp/FlappyBird-v0")
    backend = make_backend("batched", task)
    env, adapter = task.make()
    env.close()
    strategy = NEAT(C(pop_size=pop_size), adapter.n_inputs, adapter.n_outputs, seed=0)
    networks = [strategy.network(c) for c in strategy.ask()]
    try:
        with time_budget(1.0, _counter(checks)), pytest.raises(OutOfTime):
            backend.evaluate(networks, [1, 2])
        serial = make_backend("serial", task)
        reference = serial.evaluate(networks, [1, 2])
        serial.close()
        again = backend.evaluate(networks, [1, 2])  # and the backend stays exact
        assert again.fitnesses.tolist() == reference.fitnesses.tolist() and again.steps == reference.steps
    finally:
        backend.close()


# ---------------------------------------------------------------------- step cap
NO_LIMIT = "CliffWalking-v1"  # no TimeLimit: a greedy player that walks in circles never ends its episode


def test_an_env_without_a_step_limit_is_capped_and_its_episodes_truncated_not_terminated():
    from ggp_agents.envs import make_env, resolve

    assert resolve(NO_LIMIT).step_cap is None  # no cap asked: none
    ref = resolve(NO_LIMIT, {}, max_episode_steps=7)
    assert ref.step_cap == 7 and ref.env_kwargs == {}  # what files record is the user's arguments
    env = make_env(ref)
    env.reset(seed=0)
    ends = [env.step(0)[2:4] for _ in range(7)]  # action 0 (up) from the start: a wall, never the goal
    assert ends[-1] == (False, True) and all(end == (False, False) for end in ends[:-1])
    env.close()
    assert resolve("CartPole-v1", {}, max_episode_steps=7).step_cap is None  # an env with a limit keeps its own
    assert resolve(NO_LIMIT, {"max_episode_steps": 9}, max_episode_steps=7).step_cap is None  # so does one the user set


@pytest.mark.parametrize("name", ["serial", "batched", "process"])
def test_the_step_cap_is_counted_the_same_on_every_backend(name):
    from ggp_agents.envs import resolve

    task = EnvTask(resolve(NO_LIMIT, {}, max_episode_steps=25))
    env, adapter = task.make()
    env.close()
    strategy = NEAT(NEATConfig(pop_size=20), adapter.n_inputs, adapter.n_outputs, seed=1)
    networks = [strategy.network(c) for c in strategy.ask()]
    reference = make_backend("serial", task)
    backend = make_backend(name, task, workers=2 if name == "process" else None)
    try:
        expected, got = reference.evaluate(networks, [3, 4]), backend.evaluate(networks, [3, 4])
    finally:
        reference.close()
        backend.close()
    assert got.fitnesses.tolist() == expected.fitnesses.tolist() and got.steps == expected.steps
    assert expected.steps <= 20 * 2 * 25 and expected.steps > 0


def test_train_on_an_env_without_a_step_limit_ends_and_records_the_cap(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["train", NO_LIMIT, "--generations", "1", "--pop-size", "10", "--episodes", "1", "--heldout-episodes", "2",
                 "--max-episode-steps", "40", "--quiet", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    config = json.loads((out / "config.json").read_text())
    assert config["train"]["max_episode_steps"] == 40
    assert json.loads((out / "champion.json").read_text())["max_episode_steps"] == 40
    row = read_log(out)[0]
    # candidates, validation (the top 3, 20 episodes each) and confirmation episodes: each at most the cap
    assert 0 < row["env_steps"] <= (10 + 3 * 20 + 20) * 40

    from ggp_agents import load_champion

    champion = load_champion(out)
    env, _ = champion.make_env()  # ggp eval plays with the cap it was trained with
    assert env.spec.max_episode_steps == 40
    env.close()


def test_the_step_cap_is_part_of_the_config_hash():
    from ggp_agents.training.files import config_hash

    base = {"env_id": NO_LIMIT, "env_kwargs": {}, "algorithm_config": {}, "selfplay_config": None, "spaces": {},
            "train": {"seed": 0, "max_episode_steps": 10_000}}
    other = {**base, "train": {"seed": 0, "max_episode_steps": 500}}
    assert config_hash(base) != config_hash(other)


def test_a_run_from_before_the_step_cap_resumes_without_one(tmp_path):
    out = tmp_path / "run"
    train("CartPole-v1", "neat", pop_size=10, generations=2, episodes=1, heldout_episodes=2, env_kwargs={"max_episode_steps": 40},
          out=out)
    config = json.loads((out / "config.json").read_text())
    del config["train"]["max_episode_steps"]  # as a config.json written before the field
    (out / "config.json").write_text(json.dumps(config))
    result = resume(out, generations=3)
    assert result.generations == 3
    assert "max_episode_steps" not in json.loads((out / "config.json").read_text())["train"] or \
        json.loads((out / "config.json").read_text())["train"]["max_episode_steps"] is None


# ------------------------------------------------------------------- upper bounds
HUGE = [
    ("--generations", "10000000", "TrainConfig.generations", "[1, 1,000,000]"),
    ("--episodes", "100000", "TrainConfig.episodes", "[1, 10,000]"),
    ("--heldout-episodes", "1000000000000", "TrainConfig.heldout_episodes", "[0, 100,000]"),
    ("--validation-episodes", "1000000", "TrainConfig.validation_episodes", "[0, 10,000]"),
    ("--validation-top", "1000000", "TrainConfig.validation_top", "[0, 10,000]"),
    ("--confirmation-episodes", "1000000", "TrainConfig.confirmation_episodes", "[0, 10,000]"),
    ("--checkpoint-every", "10000000", "TrainConfig.checkpoint_every", "[1, 1,000,000]"),
    ("--keep-checkpoints", "100000", "TrainConfig.keep_checkpoints", "[1, 1,000]"),
    ("--workers", "5000", "TrainConfig.workers", "[1, 1,024]"),
    ("--max-episode-steps", "10000000000", "TrainConfig.max_episode_steps", "[1, 1,000,000,000]"),
    ("--pop-size", "10000000", "NEATConfig.pop_size", "[2, 100,000]"),
]


@pytest.mark.parametrize("flag, value, field, valid", HUGE, ids=[h[0] for h in HUGE])
def test_a_huge_count_is_a_usage_error_naming_the_field_the_value_and_the_range(tmp_path, capsys, flag, value, field, valid):
    out = tmp_path / "run"
    code = main(["train", "CartPole-v1", flag, value, "--quiet", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"{field}={value}" in err and valid in err and flag in err
    assert not out.exists()  # refused before anything was made


@pytest.mark.parametrize("hidden, fragment", [([1_000_000], "integers in [1, 100,000]"), ([4] * 101, "101 layers; expected at most 100")])
def test_huge_cne_hidden_layers_in_a_config_file_are_refused_naming_the_field(tmp_path, capsys, hidden, fragment):
    config = tmp_path / "cne.json"
    config.write_text(json.dumps({"hidden_sizes": hidden}))
    code = main(["train", "CartPole-v1", "--algo", "cne", "--config", str(config), "--quiet", "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert code == 1  # a bad file is a runtime error (cli.py's exit-code table), as every other --config problem
    assert err.count("\n") == 1 and "CNEConfig.hidden_sizes" in err and fragment in err


def test_a_population_times_episodes_past_the_memory_limit_is_refused_before_anything_is_allocated(tmp_path, capsys):
    code = main(["train", "CartPole-v1", "--pop-size", "100000", "--episodes", "10000", "--quiet", "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1
    assert "population 100,000, 10,000 episodes each" in err and "above the memory limit of 8 GB" in err


def test_more_process_workers_than_cpus_is_a_one_line_warning_naming_the_cpu_count(tmp_path, capsys, monkeypatch):
    from ggp_agents.training import bounds

    monkeypatch.setattr(bounds, "usable_cpus", lambda: 1)
    code = main(["train", "CartPole-v1", "--backend", "process", "--workers", "2", "--generations", "1", "--pop-size", "10",
                 "--episodes", "1", "--heldout-episodes", "1", "--env-arg", "max_episode_steps=20", "--quiet", "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert code == 0
    assert err == ("ggp: warning: workers=2 but this machine has 1 CPU: more worker processes than CPUs, each with its own env, "
                   "make the run no faster; --workers 1 or fewer (or leave it unset) uses every CPU\n")


# ---------------------------------------------------------------------- disk full
TINY = ["CartPole-v1", "--generations", "4", "--checkpoint-every", "2", "--pop-size", "10", "--episodes", "1", "--heldout-episodes", "2",
        "--env-arg", "max_episode_steps=30", "--quiet"]


@pytest.fixture
def disk_full(monkeypatch):
    """``disk_full(fragment)``: every file write whose path contains ``fragment`` fails with ENOSPC,
    as on a full disk; ``monkeypatch.undo()`` frees the space."""
    import errno

    from ggp_agents.training import files

    real = files.atomic_write_text

    def arm(fragment: str) -> None:
        def write(path, text):
            if fragment in str(path):
                raise OSError(errno.ENOSPC, "No space left on device", str(path))
            return real(path, text)

        monkeypatch.setattr(files, "atomic_write_text", write)

    return arm


@pytest.mark.parametrize("fragment", ["checkpoint-000000", "config.json"])
def test_a_full_disk_before_the_first_checkpoint_says_start_again_and_starting_again_works(tmp_path, capsys, monkeypatch, disk_full,
                                                                                           fragment):
    out = tmp_path / "run"
    disk_full(fragment)
    assert main(["train", *TINY, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "No space left on device" in err
    assert "no checkpoint was written, so there is nothing to resume" in err and "start again with the same `ggp train` command" in err
    assert "ggp resume" not in err
    assert not (out / "config.json").exists()
    monkeypatch.undo()
    assert main(["resume", str(out), "--quiet"]) == 1
    assert "holds no run to resume" in capsys.readouterr().err
    assert main(["train", *TINY, "--out", str(out)]) == 0  # what the message says works


def test_a_full_disk_at_a_later_checkpoint_says_which_one_the_run_resumes_from(tmp_path, capsys, monkeypatch, disk_full):
    out = tmp_path / "run"
    disk_full("checkpoint-000002")
    assert main(["train", *TINY, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot write the checkpoint of generation 2" in err
    assert "saved up to its checkpoint of generation 0" in err and f"ggp resume {out}" in err
    monkeypatch.undo()
    assert main(["resume", str(out), "--quiet"]) == 0
    assert len(read_log(out)) == 4


def test_a_run_directory_with_a_config_but_no_checkpoint_is_never_told_to_resume(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", *TINY, "--out", str(out)]) == 0
    for checkpoint in (out / "checkpoints").iterdir():  # as a run left by a full disk before this fix
        checkpoint.unlink()
    capsys.readouterr()
    assert main(["train", *TINY, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "no checkpoint" in err and "nothing to resume" in err and "ggp resume" not in err
    assert main(["resume", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "stopped before it wrote one" in err and "start again with `ggp train`" in err
