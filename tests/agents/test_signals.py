"""A stopped run leaves nothing behind (issue 15): no worker tracebacks, no orphaned processes.

``ggp train`` runs as a subprocess and is stopped by SIGINT or SIGTERM after its first
checkpoint, or killed while a worker hangs; then its exit code, its stderr and the processes it
started are checked. Processes are read from ``/proc`` (Linux), so these tests skip elsewhere.
"""

from __future__ import annotations

import importlib.util
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
TIMEOUT = 120
TINY = ["--pop-size", "20", "--episodes", "2", "--heldout-episodes", "3", "--quiet", "--env-arg", "max_episode_steps=60",
        "--generations", "100000", "--threshold", "1e9"]  # fmt: skip

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads processes from /proc (Linux)")


def _env() -> dict:
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy", PYGAME_HIDE_SUPPORT_PROMPT="1")
    # this checkout's ggp, not an installed one; this folder for flaky_env
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(HERE), *filter(None, [env.get("PYTHONPATH")])])
    return env


def start(cwd: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, *args], cwd=cwd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # background shells ignore SIGINT
    )  # fmt: skip


def wait_until(proc: subprocess.Popen, done) -> None:
    deadline = time.monotonic() + TIMEOUT
    while not done():
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)


def rows(log: Path) -> int:
    return len(log.read_text().splitlines()) if log.exists() else 0


def _state(pid: int) -> str | None:
    """A process's state letter (``Z``: a zombie, ended but not yet reaped), or None if there is none."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return None


def descendants(pid: int) -> list[int]:
    """Every process started by ``pid``, at any depth (workers are the forkserver's children)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                parent = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(parent, []).append(int(entry.name))
    found, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def left_running(pids: list[int], grace: float = 10.0) -> list[str]:
    """The processes of ``pids`` still running (not ended, not a zombie) after up to ``grace`` seconds."""
    deadline = time.monotonic() + grace
    while True:
        alive = [p for p in pids if _state(p) not in (None, "Z")]
        if not alive or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    return [Path(f"/proc/{p}/cmdline").read_text().replace("\0", " ")[:120] for p in alive if _state(p) not in (None, "Z")]


def stop_after_first_checkpoint(tmp_path: Path, backend: str, sig: int) -> tuple[subprocess.CompletedProcess, list[int]]:
    """``ggp train`` on ``backend`` stopped by ``sig`` once generation 2 is checkpointed; its result and the processes it had started."""
    proc = start(tmp_path, "-m", "ggp_agents", "train", "CartPole-v1", "--backend", backend, "--workers", "2", "--out", "run",
                 "--checkpoint-every", "2", *TINY)  # fmt: skip
    checkpoint = tmp_path / "run/checkpoints/checkpoint-000002.json"
    wait_until(proc, lambda: checkpoint.exists() and rows(tmp_path / "run/log.jsonl") >= 3)
    started = descendants(proc.pid)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=TIMEOUT)
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr), started


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_a_process_backend_run_quietly_and_reaps_its_workers(tmp_path, sig, code):
    result, started = stop_after_first_checkpoint(tmp_path, "process", sig)
    assert result.returncode == code, result.stderr
    assert "Traceback" not in result.stderr and "BrokenPipeError" not in result.stderr, result.stderr
    assert "ggp resume run" in result.stdout  # checkpointed on the way out
    assert len(started) >= 3  # the forkserver and two workers (and the resource tracker)
    assert left_running(started) == []


def test_workers_starting_when_the_main_process_goes_end_without_a_traceback(tmp_path):
    # the main process is gone while its workers still make their env (a signal at the start of a run)
    script = (
        "import os, flaky_env\n"
        "from ggp_agents.evaluation import EnvTask\n"
        "from ggp_agents.evaluation.parallel import ProcessBackend\n"
        "backend = ProcessBackend(EnvTask(flaky_env.TASK_ID, {'make_delay': 1.0}), workers=2)\n"
        "print(' '.join(str(p.pid) for p in backend.processes), flush=True)\n"
        "os._exit(0)\n"
    )
    proc = start(tmp_path, "-c", script)
    stdout, stderr = proc.communicate(timeout=TIMEOUT)  # returns once the workers closed stderr: they ended
    workers = [int(p) for p in stdout.split()]
    assert len(workers) == 2 and left_running(workers) == []
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr, stderr


def test_workers_hung_in_a_step_end_when_the_main_process_is_killed(tmp_path):
    marker = tmp_path / "hanging"  # flaky_env creates it just before its step hangs
    proc = start(tmp_path, "-m", "ggp_agents", "train", "flaky_env:ggptest/Flaky-v0", "--env-arg", "failure=hang", "--env-arg",
                 f"once={marker}", "--backend", "process", "--workers", "2", "--generations", "2", "--out", "run", "--quiet")  # fmt: skip
    wait_until(proc, marker.exists)
    started = descendants(proc.pid)
    proc.kill()  # SIGKILL: no handler runs, the pipes close
    proc.communicate(timeout=TIMEOUT)  # returns once every process holding its stdout and stderr ended
    assert len(started) >= 3
    assert left_running(started) == []


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason='Ray is not installed (pip install "ggp[ray]")')
def test_sigterm_stops_a_ray_run_with_a_checkpoint_and_shuts_ray_down(tmp_path):
    result, started = stop_after_first_checkpoint(tmp_path, "ray", signal.SIGTERM)
    assert result.returncode == 143, result.stderr
    assert "SIGTERM received" not in result.stderr and "Traceback" not in result.stderr, result.stderr  # Ray's C stack dump
    assert "ggp resume run" in result.stdout
    assert started and left_running(started) == []  # Ray's processes (raylet, GCS, workers) were shut down
