"""The ``ggp`` command line, end to end in a subprocess (``python -m ggp_agents ...``).

Budgets are tiny: CartPole-v1, 20 candidates, a few generations, 2 episodes each.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ggp_agents import load_champion
from ggp_agents.cli import parse_env_args
from ggp_agents.training import TrainConfig

TIMEOUT = 120
TINY = ["--pop-size", "20", "--episodes", "2", "--heldout-episodes", "3", "--quiet"]


def _env() -> dict:
    env = dict(os.environ)
    env.update(SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy", PYGAME_HIDE_SUPPORT_PROMPT="1")
    return env


def ggp(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ggp_agents", *args], cwd=cwd, env=_env(), capture_output=True, text=True, timeout=TIMEOUT
    )


def ok(proc: subprocess.CompletedProcess) -> subprocess.CompletedProcess:
    assert proc.returncode == 0, f"exit {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"
    return proc


def network(run_dir: Path) -> dict:
    return json.loads((run_dir / "champion.json").read_text())["network"]


@pytest.fixture(scope="module")
def run3(tmp_path_factory) -> Path:
    """A finished 3-generation CartPole run (do not change it: copy it first)."""
    cwd = tmp_path_factory.mktemp("run3")
    ok(ggp(cwd, "train", "CartPole-v1", "--generations", "3", "--threshold", "1e9", "--out", "run", *TINY))
    return cwd / "run"


# ------------------------------------------------------------------- --env-arg parser


def test_parse_env_args_reads_json_values_and_keeps_other_text_as_strings():
    got = parse_env_args(["gap_size=120", "level=2", "speed=1.5", "name=foo", "on=true", "off=null", "sizes=[1, 2]",
                          'quoted="7"', "expr=a=b", "empty="])  # fmt: skip
    assert got == {"gap_size": 120, "level": 2, "speed": 1.5, "name": "foo", "on": True, "off": None, "sizes": [1, 2],
                   "quoted": "7", "expr": "a=b", "empty": ""}  # fmt: skip
    assert type(got["gap_size"]) is int and type(got["speed"]) is float
    assert parse_env_args(None) == {} == parse_env_args([])


@pytest.mark.parametrize(("items", "fragment"), [(["gap"], "'gap' is not KEY=VALUE"), (["=5"], "'=5' is not KEY=VALUE"),
                                                 (["a=1", "a=2"], "a is given twice")])  # fmt: skip
def test_parse_env_args_rejects_malformed_items_by_name(items, fragment):
    with pytest.raises(ValueError, match=re.escape(fragment)):
        parse_env_args(items)


# -------------------------------------------------------------------- commands


def test_help_lists_the_subcommands(tmp_path):
    out = ok(ggp(tmp_path, "--help")).stdout
    for command in ("envs", "train", "resume", "eval", "play"):
        assert re.search(rf"^\s+{command}\s", out, re.M), command
    assert ok(ggp(tmp_path, "--version")).stdout.strip().startswith("ggp ")


def test_envs_lists_our_games_and_classic_control_with_their_spaces(tmp_path):
    out = ok(ggp(tmp_path, "envs")).stdout
    rows = {line.split()[0]: line for line in out.splitlines() if line.strip()}
    assert "Box((8,), float32)" in rows["ggp/FlappyBird-v0"] and "Discrete(2)" in rows["ggp/FlappyBird-v0"]
    assert rows["CartPole-v1"].split()[1:] == ["Box((4,),", "float32)", "Discrete(2)", "4", "2", "475"]
    assert "Box(-2, 2, (1,), float32)" in rows["Pendulum-v1"]
    assert "FrozenLake-v1" not in rows  # not classic control: only with --all
    assert rows["ggp/pong_v0"].split()[1:] == ["(two-player)", "Box(-1,", "1,", "(7,),", "float32)", "Discrete(3)", "7", "3"]

    every = ok(ggp(tmp_path, "envs", "--all")).stdout
    assert re.search(r"^FrozenLake-v1\s+Discrete\(16\)\s+Discrete\(4\)\s+16\s+4\s", every, re.M)
    assert "ggp/FlappyBird-v0" in every and "CartPole-v1" in every


def test_train_eval_resume_end_to_end(run3, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(run3, run)
    for name in ("config.json", "log.jsonl", "champion.json", "summary.json", "checkpoints/checkpoint-000003.json"):
        assert (run / name).is_file(), name
    assert len((run / "log.jsonl").read_text().splitlines()) == 3

    out = ok(ggp(tmp_path, "eval", "run/champion.json", "--episodes", "4", "--seed", "5")).stdout
    expected = load_champion(run).evaluate(episodes=4, seed=5)
    mean = float(re.search(r"mean fitness (\S+) ± (\S+) over 4 episodes \(seeds 5\.\.8\)", out).group(1))
    assert mean == pytest.approx(sum(expected) / 4, abs=0.01)
    table = [line.split() for line in out.splitlines() if re.match(r"\s+\d+\s+\d+\s", line)]
    assert [float(r[2]) for r in table] == pytest.approx(expected, abs=0.01)
    assert [int(r[1]) for r in table] == [5, 6, 7, 8]

    ok(ggp(tmp_path, "eval", "run", "--episodes", "1"))  # a run directory works as well

    out = ok(ggp(tmp_path, "resume", "run", "--generations", "5", "--quiet")).stdout
    assert "stopped by" in out and "ggp eval" in out
    assert json.loads((run / "summary.json").read_text())["generations"] == 5
    assert len((run / "log.jsonl").read_text().splitlines()) == 5


def test_summary_names_the_run_and_the_follow_up_commands(run3, tmp_path):
    shutil.copytree(run3, tmp_path / "again")
    out = ok(ggp(tmp_path, "resume", "again", "--generations", "4", "--quiet")).stdout
    validated = f"on {TrainConfig().validation_episodes} validation seeds"
    for fragment in ("generations", "evaluations", "wall time", "training fitness", "validation fitness", validated,
                     "held-out fitness", "over 3 episodes", "1000000000: not solved (held-out", "stopped by",
                     "run directory", "again/champion.json", "ggp eval again/champion.json",
                     "ggp resume again --generations 8"):  # fmt: skip
        assert fragment in out, fragment
    assert "note:" not in out  # the run did not stop on the threshold, so it claimed nothing


def test_resume_to_more_generations_equals_a_straight_run(run3, tmp_path):
    shutil.copytree(run3, tmp_path / "resumed")
    ok(ggp(tmp_path, "resume", "resumed", "--generations", "5", "--quiet"))
    ok(ggp(tmp_path, "train", "CartPole-v1", "--generations", "5", "--threshold", "1e9", "--out", "straight", *TINY))
    assert network(tmp_path / "resumed") == network(tmp_path / "straight")
    resumed = [json.loads(x) for x in (tmp_path / "resumed/log.jsonl").read_text().splitlines()]
    straight = [json.loads(x) for x in (tmp_path / "straight/log.jsonl").read_text().splitlines()]
    assert [r["best"] for r in resumed] == [r["best"] for r in straight]


def test_env_args_reach_the_env_with_json_types(tmp_path):
    ok(ggp(tmp_path, "train", "ggp/FlappyBird-v0", "--env-arg", "gap_size=150", "--generations", "1", "--pop-size", "4",
           "--episodes", "1", "--heldout-episodes", "0", "--out", "flappy", "--quiet"))  # fmt: skip
    config = json.loads((tmp_path / "flappy/config.json").read_text())
    assert config["env_kwargs"] == {"gap_size": 150} and type(config["env_kwargs"]["gap_size"]) is int
    assert json.loads((tmp_path / "flappy/champion.json").read_text())["env_kwargs"] == {"gap_size": 150}


@pytest.fixture
def bad_files(run3, tmp_path):
    text = (run3 / "champion.json").read_text()
    (tmp_path / "truncated.json").write_text(text[: len(text) // 2])
    (tmp_path / "foreign.json").write_text(json.dumps({"weights": [1, 2, 3]}))
    (tmp_path / "unknown.toml").write_text("pop_size = 10\nno_such_field = 1\n")
    return tmp_path


@pytest.mark.parametrize(
    ("args", "code", "fragment"),
    [
        (["train", "CartPol-v1"], 2, "did you mean 'CartPole-v1'"),
        (["train", "CartPole-v1", "--algo", "foo"], 2, "invalid choice: 'foo'"),
        (["train", "CartPole-v1", "--pop-size", "1"], 2, "--pop-size: invalid NEATConfig.pop_size=1"),
        (["train", "CartPole-v1", "--generations", "0"], 2, "--generations: invalid TrainConfig.generations=0"),
        (["train", "CartPole-v1", "--env-arg", "gap_size"], 2, "--env-arg 'gap_size' is not KEY=VALUE"),
        (["train", "CartPole-v1", "--config", "unknown.toml"], 1, "unknown NEATConfig field(s) no_such_field"),
        (["eval", "truncated.json"], 1, "not a valid champion file (corrupt or truncated JSON"),
        (["eval", "foreign.json"], 1, "is not a ggp champion file"),
        (["eval", "missing.json"], 1, "champion file not found"),
        (["resume", "no_such_run"], 1, "run directory not found: no_such_run"),
    ],
)
def test_bad_input_is_a_one_line_error_without_traceback(bad_files, args, code, fragment):
    proc = ggp(bad_files, *args)
    assert proc.returncode == code, proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    last = proc.stderr.strip().splitlines()[-1]
    assert re.match(r"ggp( train)?: error: ", last) and fragment in last, proc.stderr
    assert not (bad_files / "runs").exists()  # nothing was started


def test_ctrl_c_checkpoints_and_the_run_resumes_to_the_uninterrupted_result(tmp_path):
    args = ["train", "CartPole-v1", "--generations", "1000", "--threshold", "1e9", "--out", "run", *TINY]
    proc = subprocess.Popen(
        [sys.executable, "-m", "ggp_agents", *args], cwd=tmp_path, env=_env(), stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # background shells ignore SIGINT
    )  # fmt: skip
    log = tmp_path / "run/log.jsonl"
    deadline = time.monotonic() + TIMEOUT
    # 3 lines: generation 2's snapshot is taken after its line is logged, before generation 3's
    while not (log.exists() and len(log.read_text().splitlines()) >= 3):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert "ggp resume run" in stdout
    checkpoints = sorted((tmp_path / "run/checkpoints").glob("checkpoint-*.json"))
    assert checkpoints
    done = int(checkpoints[-1].stem.split("-")[1])
    assert done >= 2

    ok(ggp(tmp_path, "resume", "run", "--generations", str(done + 2), "--quiet"))
    assert json.loads((tmp_path / "run/summary.json").read_text())["generations"] == done + 2
    ok(ggp(tmp_path, "train", "CartPole-v1", "--generations", str(done + 2), "--threshold", "1e9", "--out", "straight", *TINY))
    assert network(tmp_path / "run") == network(tmp_path / "straight")


def test_play_runs_an_episode_in_a_headless_window(tmp_path):
    # a 1-generation, 2-candidate champion: it falls within a few steps, so the 50 fps window is short
    ok(ggp(tmp_path, "train", "CartPole-v1", "--generations", "1", "--pop-size", "2", "--episodes", "1",
           "--heldout-episodes", "0", "--out", "tiny", "--quiet"))  # fmt: skip
    out = ok(ggp(tmp_path, "play", "tiny/champion.json", "--episodes", "1")).stdout
    expected = load_champion(tmp_path / "tiny").evaluate(episodes=1, seed=0)[0]
    assert re.search(rf"episode 1 \(seed 0\): fitness {int(expected)} in \d+ steps", out), out


def test_record_and_report_commands_exit_zero_and_write_files(tmp_path):
    run = tmp_path / "r"
    assert ggp(tmp_path, "train", "CartPole-v1", "--generations", "1", "--pop-size", "6", "--episodes", "1",
               "--heldout-episodes", "1", "--out", str(run), "--quiet").returncode == 0
    rep = ggp(tmp_path, "report", str(run), "--no-video")
    assert rep.returncode == 0, rep.stderr
    assert (run / "report.html").exists() and (run / "report.md").exists()
    rec = ggp(tmp_path, "record", str(run), "--out", str(tmp_path / "c.gif"), "--max-steps", "20")
    assert rec.returncode == 0, rec.stderr
    assert (tmp_path / "c.gif").stat().st_size > 0


def test_train_a_two_player_id_with_selfplay_settings_from_a_file(tmp_path):
    (tmp_path / "sp.json").write_text(json.dumps({"hall_of_fame_size": 2, "opponents": 1, "target_score": 2}), encoding="utf-8")
    ok(ggp(tmp_path, "train", "ggp/pong_v0", "--generations", "3", "--selfplay-config", "sp.json", "--out", "pong", *TINY))
    config = json.loads((tmp_path / "pong/config.json").read_text())
    assert config["selfplay_config"]["hall_of_fame_size"] == 2 and config["selfplay_config"]["target_score"] == 2
    proc = ggp(tmp_path, "train", "CartPole-v1", "--generations", "1", "--selfplay-config", "sp.json", "--out", "cp", *TINY)
    assert proc.returncode == 1 and "two-player ids" in proc.stderr.strip().splitlines()[-1] and "Traceback" not in proc.stderr
