"""Nothing lost, nothing silently wrong (issue 15): each test is a failure it prevents.

One writer per run directory, a run's identity on its files, the log as history, strict and
validated JSON, signals and exit codes, faults at every stage, imports a user agreed to. Runs are
a short CartPole (60 steps), 20 candidates, 2 episodes: milliseconds a generation.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ggp_agents import resume, train
from ggp_agents.reports.listing import run_facts
from ggp_agents.training.files import RunFileWarning

TIMING = ("evals_per_s", "steps_per_s", "seconds", "elapsed")
SHORT_CARTPOLE = {"max_episode_steps": 60}
FAST = dict(env_kwargs=SHORT_CARTPOLE, pop_size=20, episodes=2, heldout_episodes=3)
TIMEOUT = 120
ROOT = Path(__file__).resolve().parents[2]
TINY = ["--pop-size", "20", "--episodes", "2", "--heldout-episodes", "3", "--quiet", "--env-arg", "max_episode_steps=60"]


def read_log(run_dir: Path) -> list[dict]:
    return [json.loads(line) for line in (run_dir / "log.jsonl").read_text(encoding="utf-8").splitlines()]


def untimed(rows) -> str:
    return json.dumps([{k: v for k, v in row.items() if k not in TIMING} for row in rows])


def champion_genome(run_dir: Path):
    return json.loads((run_dir / "champion.json").read_text(encoding="utf-8"))["genome"]


def run(run_dir: Path, generations: int, seed: int = 3, **more):
    return train("CartPole-v1", "neat", seed=seed, generations=generations, checkpoint_every=2, out=run_dir, **{**FAST, **more})


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """An uninterrupted 6-generation run, seed 3."""
    run_dir = tmp_path_factory.mktemp("reference") / "run"
    run(run_dir, 6)
    return run_dir


def _env() -> dict:
    env = dict(os.environ)
    env.update(SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy", PYGAME_HIDE_SUPPORT_PROMPT="1")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])  # this checkout's ggp, not an installed one
    return env


def ggp(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ggp_agents", *args], cwd=cwd, env=_env(), capture_output=True, text=True, timeout=TIMEOUT)


def start(cwd: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "ggp_agents", *args], cwd=cwd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # background shells ignore SIGINT
    )  # fmt: skip


def wait_for_rows(proc: subprocess.Popen, log: Path, n: int) -> None:
    deadline = time.monotonic() + TIMEOUT
    while not (log.exists() and len(log.read_text().splitlines()) >= n):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.02)


# ------------------------------------------------------------ one writer per run directory
def test_a_second_writer_on_a_run_directory_is_refused_naming_the_holders_pid(tmp_path):
    ggp_run = ["train", "CartPole-v1", "--generations", "2", "--seed", "1", "--out", "run", *TINY]
    assert ggp(tmp_path, *ggp_run).returncode == 0
    proc = start(tmp_path, "resume", "run", "--generations", "100000", "--quiet")
    try:
        wait_for_rows(proc, tmp_path / "run/log.jsonl", 4)
        rows_before = len(read_log(tmp_path / "run"))
        assert run_facts(tmp_path / "run").status == "in progress"  # `ggp runs` sees the live writer's lock
        with pytest.raises(OSError, match=rf"in use by another ggp train or resume \(pid {proc.pid} "):
            resume(tmp_path / "run", generations=rows_before + 2)
        assert len(read_log(tmp_path / "run")) >= rows_before  # the refused writer deleted nothing
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 130
    gens = [r["generation"] for r in read_log(tmp_path / "run")]
    assert gens == list(range(1, len(gens) + 1))  # one writer: no generation logged twice


def test_a_lock_left_by_a_killed_writer_is_no_lock(tmp_path):
    proc = start(tmp_path, "train", "CartPole-v1", "--generations", "100000", "--seed", "1", "--out", "run", *TINY)
    wait_for_rows(proc, tmp_path / "run/log.jsonl", 3)
    proc.kill()  # SIGKILL: no handler runs, the lock file stays behind
    proc.communicate(timeout=TIMEOUT)
    assert (tmp_path / "run/run.lock").exists()
    assert run_facts(tmp_path / "run").status == "unfinished"  # for `ggp runs` too, a lock nobody holds is none
    result = resume(tmp_path / "run", generations=4)  # the kernel dropped the flock with the process
    assert result.generations == 4
    assert not (tmp_path / "run/run.lock").exists()


# ------------------------------------------------------------------------- run identity
def test_run_id_and_config_hash_are_in_config_every_checkpoint_and_the_champion(tmp_path):
    run(tmp_path / "run", 2)
    config = json.loads((tmp_path / "run/config.json").read_text())
    assert len(config["run_id"]) == 32 and len(config["config_hash"]) == 64
    for path in (tmp_path / "run/checkpoints").iterdir():
        data = json.loads(path.read_text())
        assert (data["format_version"], data["run_id"], data["config_hash"]) == (2, config["run_id"], config["config_hash"])
    champion = json.loads((tmp_path / "run/champion.json").read_text())
    assert (champion["run_id"], champion["config_hash"]) == (config["run_id"], config["config_hash"])
    run(tmp_path / "again", 2)
    assert json.loads((tmp_path / "again/config.json").read_text())["run_id"] != config["run_id"]  # a new id per run
    assert json.loads((tmp_path / "again/config.json").read_text())["config_hash"] == config["config_hash"]  # same settings


def test_a_foreign_checkpoint_is_not_resumed_and_not_lost(reference, tmp_path):
    run(tmp_path / "other", 8, seed=5)  # another run of the same env, further on
    run(tmp_path / "run", 4)
    foreign = (tmp_path / "other/checkpoints/checkpoint-000008.json").read_text()
    in_the_way = (tmp_path / "other/checkpoints/checkpoint-000006.json").read_text()
    (tmp_path / "run/checkpoints/checkpoint-000006.json").write_text(in_the_way)  # where this run's next checkpoint goes
    (tmp_path / "run/checkpoints/checkpoint-000008.json").write_text(foreign)  # newer than this run's
    with pytest.warns(RunFileWarning, match="checkpoint-000008.json is not this run's checkpoint"):
        result = resume(tmp_path / "run", generations=6)
    assert result.generations == 6 and result.evaluations == 6 * 20
    assert untimed(read_log(tmp_path / "run")) == untimed(read_log(reference))
    assert champion_genome(tmp_path / "run") == champion_genome(reference)
    checkpoints = tmp_path / "run/checkpoints"
    assert (checkpoints / "checkpoint-000008.json").read_text() == foreign  # neither loaded nor rotated away
    [aside] = checkpoints.glob("checkpoint-000006.json.replaced-*")  # kept aside, not overwritten
    assert aside.read_text() == in_the_way


def test_stray_checkpoint_names_are_neither_loaded_nor_deleted(reference, tmp_path):
    run(tmp_path / "run", 4, keep_checkpoints=2)
    checkpoints = tmp_path / "run/checkpoints"
    mine = (checkpoints / "checkpoint-000002.json").read_text()
    for name in ("checkpoint-keep.json", "checkpoint-000010-backup.json", "checkpoint-999999.json.orig"):
        (checkpoints / name).write_text(mine)
    resume(tmp_path / "run", generations=6)
    assert untimed(read_log(tmp_path / "run")) == untimed(read_log(reference))
    names = sorted(p.name for p in checkpoints.iterdir())
    assert names == ["checkpoint-000004.json", "checkpoint-000006.json", "checkpoint-000010-backup.json", "checkpoint-999999.json.orig",
                     "checkpoint-keep.json"]  # fmt: skip


def test_a_checkpoint_whose_content_is_another_generation_is_not_loaded(reference, tmp_path):
    run(tmp_path / "run", 4)
    checkpoints = tmp_path / "run/checkpoints"
    (checkpoints / "checkpoint-000090.json").write_text((checkpoints / "checkpoint-000004.json").read_text())  # renamed by hand
    with pytest.warns(RunFileWarning, match="named for generation 90"):
        resume(tmp_path / "run", generations=6)
    assert untimed(read_log(tmp_path / "run")) == untimed(read_log(reference))


@pytest.mark.parametrize("damage", ["truncated", "empty", "not json", "wrong structure"])
def test_a_corrupt_newest_checkpoint_falls_back_to_the_newest_intact_one(reference, tmp_path, damage):
    run(tmp_path / "run", 4)
    newest = tmp_path / "run/checkpoints/checkpoint-000004.json"
    text = newest.read_text()
    newest.write_text({"truncated": text[: len(text) // 2], "empty": "", "not json": "\x00garbage",
                       "wrong structure": json.dumps({**json.loads(text), "trainer": [1, 2]})}[damage])  # fmt: skip
    with pytest.warns(RunFileWarning) as caught:
        result = resume(tmp_path / "run", generations=6)
    [message] = [str(w.message) for w in caught if "cannot be read" in str(w.message)]
    assert "checkpoint-000004.json" in message and "resuming from" in message and "checkpoint-000002.json" in message
    assert result.generations == 6
    assert untimed(read_log(tmp_path / "run")) == untimed(read_log(reference))
    assert champion_genome(tmp_path / "run") == champion_genome(reference)
    assert list((tmp_path / "run/checkpoints").glob("checkpoint-000004.json.bad-*"))  # kept aside


def test_a_run_from_before_run_ids_still_resumes(reference, tmp_path):
    run(tmp_path / "run", 4)
    config_path = tmp_path / "run/config.json"
    config = json.loads(config_path.read_text())
    del config["run_id"], config["config_hash"]
    config_path.write_text(json.dumps(config))
    for path in (tmp_path / "run/checkpoints").iterdir():  # as version 1 wrote them
        data = json.loads(path.read_text())
        del data["run_id"], data["config_hash"]
        path.write_text(json.dumps({**data, "format_version": 1}))
    resume(tmp_path / "run", generations=6)
    assert untimed(read_log(tmp_path / "run")) == untimed(read_log(reference))
    assert sorted(p.name for p in (tmp_path / "run/checkpoints").iterdir()) == [
        "checkpoint-000002.json", "checkpoint-000004.json", "checkpoint-000006.json"]  # the old ones rotate as the run's own


# ----------------------------------------------------------------------- the log is history
def test_a_bad_line_in_the_middle_of_the_log_is_reported_and_kept_never_a_reason_to_drop_rows(reference, tmp_path):
    run(tmp_path / "run", 4)
    log = tmp_path / "run/log.jsonl"
    lines = log.read_text().splitlines()
    lines[1] = '{"generation": 2, "best": 12'  # line 2 garbled
    log.write_text("\n".join(lines) + "\n")
    original = log.read_text()
    with pytest.warns(RunFileWarning, match=r"log.jsonl: line\(s\) 2 are not log rows"):
        resume(tmp_path / "run", generations=6)
    ref = read_log(reference)
    assert untimed(read_log(tmp_path / "run")) == untimed(ref[:1] + ref[2:])  # every intact row, in place
    [aside] = (tmp_path / "run").glob("log.jsonl.bad-*")
    assert aside.read_text() == original


# ------------------------------------------------------------------- strict, validated JSON
def _strict_loads(text: str):
    def refuse(token):
        raise ValueError(f"not JSON: {token}")

    return json.loads(text, parse_constant=refuse)


def test_every_file_a_run_writes_is_strict_json(tmp_path):
    # no held-out episodes: the held-out mean and std are NaN; the first generation's last_best -inf
    run(tmp_path / "run", 2, heldout_episodes=0)
    files = [tmp_path / "run" / name for name in ("config.json", "champion.json", "summary.json")]
    files += list((tmp_path / "run/checkpoints").iterdir())
    for path in files:
        _strict_loads(path.read_text())
    for line in (tmp_path / "run/log.jsonl").read_text().splitlines():
        _strict_loads(line)
    summary = _strict_loads((tmp_path / "run/summary.json").read_text())
    assert summary["heldout_mean"] == "NaN"  # the documented encoding, read back as a float
    from ggp_agents import load_champion

    champion = load_champion(tmp_path / "run")
    assert champion.data["heldout"]["mean"] != champion.data["heldout"]["mean"]  # NaN again


@pytest.mark.parametrize(
    ("file", "edit", "fragment"),
    [
        ("config.json", lambda d: {**d, "train": [1, 2]}, "config.json: field 'train' must be object, found list"),
        ("config.json", lambda d: {**d, "env_kwargs": "max_episode_steps=60"}, "config.json: field 'env_kwargs' must be object"),
        ("config.json", lambda d: {**d, "train": {**d["train"], "episodes": "two"}}, "config.json: field 'train': invalid TrainConfig.episodes"),
        ("config.json", lambda d: {k: v for k, v in d.items() if k != "env_id"}, "config.json: field 'env_id' is missing"),
        ("checkpoint", lambda d: {**d, "trainer": {**d["trainer"], "evaluations": None}}, "field 'trainer.evaluations' must be integer"),
        ("checkpoint", lambda d: {**d, "strategy": {"population": 7}}, "field 'strategy' is not a neat state"),
        ("checkpoint", lambda d: {**d, "generation": "4"}, "field 'generation' must be integer"),
    ],
)
def test_wrong_structure_json_is_an_error_naming_the_file_and_the_field(tmp_path, file, edit, fragment):
    run(tmp_path / "run", 4, keep_checkpoints=1)
    path = tmp_path / "run" / "config.json" if file == "config.json" else tmp_path / "run/checkpoints/checkpoint-000004.json"
    path.write_text(json.dumps(edit(json.loads(path.read_text()))))
    with warnings_ignored(), pytest.raises((ValueError, FileNotFoundError)) as error:
        resume(tmp_path / "run", generations=6)
    assert fragment in str(error.value)
    assert path.name in str(error.value)


def warnings_ignored():
    import warnings

    context = warnings.catch_warnings()
    context.__enter__()
    warnings.simplefilter("ignore")

    class _Exit:
        def __enter__(self):
            return self

        def __exit__(self, *exc):
            context.__exit__(*exc)

    return _Exit()


@pytest.mark.parametrize("file", ["config.json", "champion.json", "checkpoints/checkpoint-000002.json"])
def test_deeply_nested_json_is_a_clear_error(tmp_path, file):
    run(tmp_path / "run", 2, keep_checkpoints=1)
    (tmp_path / "run" / file).write_text("[" * 100_000 + "]" * 100_000)
    from ggp_agents import load_champion

    with warnings_ignored(), pytest.raises((ValueError, FileNotFoundError), match="nested too deeply"):
        load_champion(tmp_path / "run") if file == "champion.json" else resume(tmp_path / "run", generations=3)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), "NaN", "-Infinity"])
def test_a_champion_with_non_finite_weights_is_refused(tmp_path, value):
    from ggp_agents import load_champion

    run(tmp_path / "run", 1)
    path = tmp_path / "run/champion.json"
    data = json.loads(path.read_text())
    data["network"]["biases"][-1][0] = value
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"champion.json: field 'network.biases\[\d+\]' holds NaN or infinite values"):
        load_champion(path)


def test_a_champion_field_of_the_wrong_type_names_the_field(tmp_path):
    from ggp_agents import load_champion

    run(tmp_path / "run", 1)
    path = tmp_path / "run/champion.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), "env_kwargs": [60]}))
    with pytest.raises(ValueError, match="champion.json: field 'env_kwargs' must be an object, found list"):
        load_champion(path)


# ------------------------------------------------------------------------ faults at every stage
class _Signal(__import__("gymnasium").Env):
    """Five steps of a constant observation; the reward is ``reward`` (NaN for a broken env). Reset
    seeds in ``FAIL`` make the first step raise, once per seed (``ALWAYS``: every time)."""

    FAIL: set = set()
    ALWAYS = False

    def __init__(self, reward: float = 1.0):
        import numpy as np
        from gymnasium import spaces

        self.observation_space = spaces.Box(0.0, 1.0, (1,), dtype=np.float64)
        self.action_space = spaces.Discrete(2)
        self.reward = reward

    def reset(self, *, seed=None, options=None):
        import numpy as np

        super().reset(seed=seed)
        self.t, self.seed_ = 0, seed
        return np.full(1, 0.5), {}

    def step(self, action):
        import numpy as np

        if self.seed_ in self.FAIL:
            if not self.ALWAYS:
                self.FAIL.discard(self.seed_)
            raise RuntimeError(f"flaky env: seed {self.seed_}")
        self.t += 1
        return np.full(1, 0.5), self.reward * (int(action) + 1), False, self.t >= 5, {}


SIGNAL_ID = "ggptest/Signal-v0"
if SIGNAL_ID not in __import__("gymnasium").registry:
    __import__("gymnasium").register(SIGNAL_ID, entry_point=_Signal)


def test_nan_rewards_are_an_error_naming_the_env_not_a_crash(tmp_path):
    from ggp_agents.evaluation import EvaluationError

    with pytest.raises(EvaluationError, match=rf"every candidate's fitness on {SIGNAL_ID} in generation 1 is NaN"):
        train(SIGNAL_ID, "neat", env_kwargs={"reward": float("nan")}, pop_size=10, generations=3, episodes=1, out=tmp_path / "run")


def test_some_nan_fitnesses_count_as_the_worst(tmp_path, monkeypatch):
    from ggp_agents.evaluation import serial

    real = serial.SerialBackend.evaluate

    def evaluate(self, networks, seeds, start=0):
        result = real(self, networks, seeds, start)
        if len(networks) == 10:
            result.fitnesses[::2] = float("nan")  # half of every generation
        return result

    monkeypatch.setattr(serial.SerialBackend, "evaluate", evaluate)
    result = train(SIGNAL_ID, "neat", pop_size=10, generations=3, episodes=1, heldout_episodes=2, out=tmp_path / "run",
                   backend="serial")
    assert result.fitness == result.fitness  # a finite champion


@pytest.fixture
def failing_heldout(monkeypatch):
    """``failing_heldout(always)``: the first held-out seed's first step raises (once, or always)."""
    from ggp_agents.training import heldout_seeds

    def arm(always: bool) -> None:
        monkeypatch.setattr(_Signal, "FAIL", {heldout_seeds(0, 2)[0]})
        monkeypatch.setattr(_Signal, "ALWAYS", always)

    return arm


def test_a_flaky_env_at_the_held_out_run_is_retried_and_counted(tmp_path, failing_heldout):
    failing_heldout(always=False)
    result = train(SIGNAL_ID, "neat", pop_size=10, generations=2, episodes=1, heldout_episodes=2, out=tmp_path / "run")
    assert result.heldout_retries == 1 and result.heldout_mean == result.heldout_mean
    champion = json.loads((tmp_path / "run/champion.json").read_text())
    assert champion["heldout"]["retries"] == 1 and champion["heldout"]["mean"] == result.heldout_mean
    assert json.loads((tmp_path / "run/summary.json").read_text())["heldout_retries"] == 1


def test_the_champion_is_saved_before_the_held_out_run(tmp_path, failing_heldout):
    from ggp_agents import load_champion
    from ggp_agents.evaluation import EvaluationError

    failing_heldout(always=True)
    with pytest.raises(EvaluationError, match=r"held-out episode on ggptest/Signal-v0 \(seed \d+\) failed twice"):
        train(SIGNAL_ID, "neat", pop_size=10, generations=2, episodes=1, heldout_episodes=2, out=tmp_path / "run")
    champion = load_champion(tmp_path / "run")
    assert champion.data["generation"] == 2 and champion.data["heldout"]["mean"] is None


@pytest.mark.parametrize("always", [False, True])
def test_ggp_eval_retries_a_failing_episode_as_training_does(tmp_path, monkeypatch, capsys, always):
    from ggp_agents.cli import main

    train(SIGNAL_ID, "neat", pop_size=10, generations=1, episodes=1, heldout_episodes=1, out=tmp_path / "run")
    monkeypatch.setattr(_Signal, "FAIL", {6})
    monkeypatch.setattr(_Signal, "ALWAYS", always)
    capsys.readouterr()
    code = main(["eval", str(tmp_path / "run"), "--episodes", "3", "--seed", "5"])
    err = capsys.readouterr().err
    if always:  # the shared retry rule's error, one line, exit 1
        assert code == 1 and f"ggp: error: episode 2 (seed 6) on {SIGNAL_ID} failed twice" in err and "Traceback" not in err
    else:
        assert code == 0
        assert "ggp: warning: episode 2 (seed 6) raised RuntimeError('flaky env: seed 6'); played again on a fresh env (1 retry)" in err


# -------------------------------------------------------------------- signals and exit codes
def test_sigterm_writes_a_checkpoint_and_exits_143_and_the_run_resumes(tmp_path):
    proc = start(tmp_path, "train", "CartPole-v1", "--generations", "100000", "--seed", "1", "--out", "run", *TINY)
    wait_for_rows(proc, tmp_path / "run/log.jsonl", 3)
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 143, stderr
    assert "Traceback" not in stderr and "ggp resume run" in stdout and "terminated" in stderr
    checkpoints = sorted((tmp_path / "run/checkpoints").glob("checkpoint-*.json"))
    done = int(checkpoints[-1].stem.split("-")[1])
    assert done >= 2  # the last complete generation, not only the checkpoint_every ones
    assert len(read_log(tmp_path / "run")) >= done
    result = ggp(tmp_path, "resume", "run", "--generations", str(done + 1), "--quiet")
    assert result.returncode == 0, result.stderr


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """A finished 1-generation run (copy it before changing it)."""
    cwd = tmp_path_factory.mktemp("tiny")
    run(cwd / "run", 1, heldout_episodes=1)
    return cwd


@pytest.mark.parametrize(
    "args",
    [["eval", "run", "--episodes", "0"], ["record", "run", "--episodes", "0"], ["eval", "run", "--seed", "-1"],
     ["record", "run", "--seed", "-1"], ["record", "run", "--out", "x.avi"], ["play", "run", "--episodes", "0"]],
)
def test_the_same_mistake_is_the_same_exit_code_in_every_subcommand(tiny_run, args):
    proc = ggp(tiny_run, *args)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and proc.stderr.strip().splitlines()[-1].startswith("ggp: error: argument --")


def test_a_run_file_warning_is_one_line_on_the_command_line(tmp_path):
    run(tmp_path / "run", 4)
    (tmp_path / "run/checkpoints/checkpoint-000004.json").write_text("")
    proc = ggp(tmp_path, "resume", "run", "--generations", "5", "--quiet")
    assert proc.returncode == 0, proc.stderr
    [line] = [x for x in proc.stderr.splitlines() if "cannot be read" in x]
    assert line.startswith("ggp: warning: the newest checkpoint") and "resuming from" in line
    assert "RunFileWarning" not in proc.stderr


def test_a_busy_run_directory_is_exit_code_1_on_the_command_line(tmp_path):
    from ggp_agents.training.lock import RunLock

    run(tmp_path / "run", 2)
    with RunLock(tmp_path / "run"):
        proc = ggp(tmp_path, "resume", "run", "--generations", "3", "--quiet")
    assert proc.returncode == 1 and f"(pid {os.getpid()} " in proc.stderr and "Traceback" not in proc.stderr


# ----------------------------------------------------------------- imports a user agreed to
PLUGIN = '''
import os, gymnasium as gym
open(os.path.join(os.path.dirname(__file__), f"imported-by-{os.getpid()}"), "w").close()
if "ggptest/Plugin-v0" not in gym.registry:
    gym.register("ggptest/Plugin-v0", entry_point="gymnasium.envs.classic_control.cartpole:CartPoleEnv", max_episode_steps=60)
'''


def test_an_env_id_from_a_file_imports_only_a_module_the_user_allowed(tmp_path, monkeypatch):
    (tmp_path / "ggptest_plugin_mod.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "ggptest_plugin_mod", raising=False)
    train("ggptest_plugin_mod:ggptest/Plugin-v0", "neat", pop_size=10, generations=2, episodes=1, heldout_episodes=1,
          checkpoint_every=1, out=tmp_path / "run")  # typed by the user: imported  # fmt: skip
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))  # the module sits beside the run, importable
    for args in (["eval", "run", "--episodes", "1"], ["resume", "run", "--generations", "3", "--quiet"], ["record", "run", "--out", "x.gif"]):
        proc = ggp(tmp_path, *args)
        assert proc.returncode == 1, proc.stderr
        assert "--allow-import ggptest_plugin_mod" in proc.stderr and "Traceback" not in proc.stderr
    imported = [p.name for p in tmp_path.glob("imported-by-*")]
    assert imported == [f"imported-by-{os.getpid()}"]  # only by the training above, never by a refused command
    assert ggp(tmp_path, "eval", "run", "--episodes", "1", "--allow-import", "ggptest_plugin_mod").returncode == 0
    monkeypatch.setenv("GGP_ALLOW_IMPORT", "other,ggptest_plugin_mod")
    proc = ggp(tmp_path, "resume", "run", "--generations", "3", "--quiet")
    assert proc.returncode == 0, proc.stderr


def test_an_env_id_naming_a_module_in_a_champion_is_refused_in_python_too(tmp_path):
    from ggp_agents import load_champion
    from ggp_agents.allowed_imports import ImportRefused

    run(tmp_path / "run", 1, heldout_episodes=0)
    path = tmp_path / "run/champion.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), "env_id": "this:CartPole-v1"}))
    with pytest.raises(ImportRefused, match="--allow-import this"):
        load_champion(path)
    assert "this" not in sys.modules


def test_a_nan_threshold_is_refused(tmp_path):
    with pytest.raises(ValueError, match="fitness_threshold=nan"):
        run(tmp_path / "run", 1, fitness_threshold=float("nan"))
    proc = ggp(tmp_path, "train", "CartPole-v1", "--threshold", "nan", "--out", "run", *TINY)
    assert proc.returncode == 2 and "--threshold: invalid TrainConfig.fitness_threshold=nan" in proc.stderr


def test_numpy_values_in_env_kwargs_are_written_as_json_numbers(tmp_path):
    import numpy as np

    train(SIGNAL_ID, "neat", env_kwargs={"reward": np.float32(0.5)}, pop_size=10, generations=1, episodes=1, heldout_episodes=1,
          out=tmp_path / "run")  # fmt: skip
    assert json.loads((tmp_path / "run/config.json").read_text())["env_kwargs"] == {"reward": 0.5}


# ------------------------------------------------------------------ where a run may write
def test_a_run_directory_must_be_new_or_empty_so_no_one_elses_files_are_written_over(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "config.json").write_text("{}")  # not a run's: someone else's file of the same name...
    (mine / "checkpoints").mkdir()
    for name in ("notes.txt", "data.csv"):
        (mine / name).write_text("keep me")
    before = {p.name: p.read_bytes() for p in mine.rglob("*") if p.is_file()}
    with pytest.raises(FileExistsError, match="holds a config.json but no checkpoint"):
        train("CartPole-v1", "neat", pop_size=6, generations=1, heldout_episodes=0, out=mine)
    (mine / "config.json").unlink()
    with pytest.raises(FileExistsError, match=r"is not empty \('data.csv', 'notes.txt'\) and holds no ggp run"):
        train("CartPole-v1", "neat", pop_size=6, generations=1, heldout_episodes=0, out=mine)
    assert {p.name: p.read_bytes() for p in mine.rglob("*") if p.is_file()} == {k: v for k, v in before.items() if k != "config.json"}
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    with pytest.raises(FileExistsError, match="is a file, not a directory"):
        train("CartPole-v1", "neat", pop_size=6, generations=1, heldout_episodes=0, out=a_file)
    empty = tmp_path / "empty"
    empty.mkdir()
    assert train("CartPole-v1", "neat", pop_size=6, generations=1, heldout_episodes=0, out=empty).run_dir == empty


@pytest.mark.parametrize("backend", ["serial", "batched"])
def test_workers_with_a_backend_that_has_none_is_refused_naming_the_ones_that_do(tmp_path, backend):
    with pytest.raises(ValueError, match=rf"workers=2 is for the process and ray backends .* the {backend} backend evaluates in this process"):
        train("CartPole-v1", "neat", pop_size=6, generations=1, backend=backend, workers=2, out=tmp_path / "run")
    assert not (tmp_path / "run").exists()
    result = subprocess.run([sys.executable, "-m", "ggp_agents", "train", "CartPole-v1", "--backend", backend, "--workers", "2",
                             "--out", str(tmp_path / "cli")], capture_output=True, text=True)
    assert result.returncode == 2 and "Traceback" not in result.stderr and "workers=2 is for the process and ray" in result.stderr


def test_ctrl_c_while_the_backend_starts_says_the_run_is_saved_and_resume_goes_on(tmp_path, monkeypatch, capsys):
    from ggp_agents.training import trainer

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(trainer, "make_backend", interrupted)
    run_dir = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train("CartPole-v1", "neat", pop_size=6, generations=2, heldout_episodes=1, out=run_dir)
    out = capsys.readouterr().out
    assert "interrupted while the auto backend started: nothing was lost (the checkpoint of generation 0 is on disk)" in out
    assert f"ggp resume {run_dir}" in out
    monkeypatch.undo()
    assert resume(run_dir).generations == 2
