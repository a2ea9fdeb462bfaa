"""The evaluation backends keep one contract: serial, process pool and Ray give the same results.

Ray runs on a local two-CPU instance started once for this module (the tests that need it skip
only if Ray is not importable). The failing env lives in ``flaky_env.py`` beside this file, so
that workers can import it: process workers receive this process's ``sys.path`` (on which
pytest puts this directory), and the Ray instance gets it as ``code_search_path``.
"""

from __future__ import annotations

import faulthandler
import functools
import importlib.util
import json
import logging
import os
import re
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import flaky_env  # noqa: E402

from ggp_agents import train  # noqa: E402
from ggp_agents.cne import CNE, CNEConfig  # noqa: E402
from ggp_agents.evaluation import EnvTask, EvaluationError, SerialBackend, evaluate_candidate  # noqa: E402
from ggp_agents.evaluation.backends import BACKENDS, make_backend  # noqa: E402
from ggp_agents.evaluation.distributed import RayBackend  # noqa: E402
from ggp_agents.evaluation.parallel import ProcessBackend  # noqa: E402
from ggp_agents.neat import NEAT, NEATConfig  # noqa: E402
from ggp_agents.network import Network  # noqa: E402

WORKERS = 2
SEEDS = [11, 12]


needs_ray = pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason='Ray is not installed (pip install "ggp[ray]")')
ALL = ["serial", "process", pytest.param("ray", marks=needs_ray)]
PARALLEL = ["process", pytest.param("ray", marks=needs_ray)]


@pytest.fixture(scope="module")
def ray_session():
    """A local Ray instance with two CPUs, for the whole module; shut down at its end."""
    import ray
    from ray.job_config import JobConfig

    started = not ray.is_initialized()
    if started:
        ray.init(
            num_cpus=WORKERS,
            include_dashboard=False,
            log_to_driver=False,
            logging_level=logging.WARNING,
            job_config=JobConfig(code_search_path=[str(HERE)]),
        )
    yield ray
    if started:
        ray.shutdown()


@pytest.fixture
def backend_for(request):
    """``backend_for(name, task)``: a backend with two workers, closed after the test."""
    made = []

    def make(name: str, task: EnvTask):
        if name == "ray":
            request.getfixturevalue("ray_session")
        backend = make_backend(name, task, workers=None if name == "serial" else WORKERS)
        made.append(backend)
        return backend

    yield make
    for backend in made:
        backend.close()


@pytest.fixture
def no_hang():
    """A run that hangs is killed with a traceback after two minutes instead of waiting forever."""
    faulthandler.dump_traceback_later(120, exit=True)
    yield
    faulthandler.cancel_dump_traceback_later()


# ------------------------------------------------------------------ real populations
ALGORITHMS = {"neat": (NEAT, NEATConfig), "cne": (CNE, CNEConfig)}


@functools.cache
def population(env_id: str, algorithm: str) -> tuple[EnvTask, tuple[Network, ...]]:
    """The task and the networks of a real population's second generation (varied topologies)."""
    strategy_cls, config_cls = ALGORITHMS[algorithm]
    cfg = config_cls(pop_size=16)
    task = EnvTask(env_id, output_activation=cfg.output_activation)
    env, adapter = task.make()
    env.close()
    strategy = strategy_cls(cfg, adapter.n_inputs, adapter.n_outputs, seed=3)
    strategy.tell([float(i % 5) for i in range(len(strategy.ask()))])
    return task, tuple(strategy.network(c) for c in strategy.ask())


@functools.cache
def reference(env_id: str, algorithm: str) -> tuple[tuple[float, ...], int]:
    """evaluate_candidate of every network on one fresh env: what every backend must return."""
    task, networks = population(env_id, algorithm)
    env, adapter = task.make()
    out = [evaluate_candidate(env, adapter, net, SEEDS, task.fitness_key) for net in networks]
    env.close()
    return tuple(f for f, _ in out), sum(n for _, n in out)


@pytest.mark.parametrize("algorithm", ["neat", "cne"])
@pytest.mark.parametrize("env_id", ["CartPole-v1", "ggp/FlappyBird-v0"])
@pytest.mark.parametrize("name", ALL)
def test_backend_fitnesses_equal_evaluate_candidate_in_order(backend_for, name, env_id, algorithm):
    task, networks = population(env_id, algorithm)
    fitnesses, steps = reference(env_id, algorithm)
    assert len(set(fitnesses)) > 1, "the population should not all score alike, or order is untested"
    backend = backend_for(name, task)
    assert backend.name == name
    result = backend.evaluate(list(networks), SEEDS)
    assert result.fitnesses.dtype == np.float64
    assert result.fitnesses.tolist() == list(fitnesses)  # bit-identical, in the order given
    assert result.steps == steps
    again = backend.evaluate(list(networks[::-1]), SEEDS)  # the same workers, another order
    assert again.fitnesses.tolist() == list(fitnesses[::-1])


@pytest.mark.parametrize("name", ALL)
def test_backend_evaluates_an_empty_generation(backend_for, name):
    result = backend_for(name, EnvTask("CartPole-v1")).evaluate([], SEEDS)
    assert result.fitnesses.shape == (0,) and result.steps == 0


# ------------------------------------------------------------------ whole runs
TIMING = {"seconds", "elapsed", "evals_per_s", "steps_per_s"}


def _run(tmp_path: Path, name: str) -> tuple[list[dict], dict]:
    out = tmp_path / name
    train("CartPole-v1", "neat", pop_size=20, generations=3, heldout_episodes=2, backend=name,
          workers=None if name in ("serial", "batched") else WORKERS, out=out)
    rows = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    champion = json.loads((out / "champion.json").read_text())
    return [{k: v for k, v in row.items() if k not in TIMING} for row in rows], champion


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("serial"), "serial")


@pytest.mark.parametrize("name", PARALLEL)
def test_train_on_backend_writes_the_serial_log_and_champion(request, tmp_path, serial_run, name):
    if name == "ray":
        request.getfixturevalue("ray_session")
    rows, champion = _run(tmp_path, name)
    serial_rows, serial_champion = serial_run
    assert len(rows) == 3
    assert rows == serial_rows
    assert champion["network"] == serial_champion["network"]
    assert champion.pop("run_id") != serial_champion["run_id"]  # two runs, two ids; the rest is the same
    assert champion == {k: v for k, v in serial_champion.items() if k != "run_id"}


def _flaky_run(out: Path, name: str, generations: int, resume_to: int | None = None) -> tuple[list[dict], dict]:
    """A run on the flaky env whose one poisoned step fails once (the marker beside ``out``): its log rows
    (timing left out) and summary; resumed to ``resume_to`` generations if given."""
    from ggp_agents import resume

    marker = out.parent / f"{out.name}-failed-once"
    train(flaky_env.TASK_ID, "neat", pop_size=12, generations=generations, episodes=2, heldout_episodes=2, backend=name,
          workers=None if name in ("serial", "batched") else WORKERS, env_kwargs={"failure": "raise", "once": str(marker)}, out=out)
    assert marker.exists(), "a candidate of the first generation should have taken the poisoned action"
    if resume_to is not None:
        resume(out, generations=resume_to)
    rows = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    return [{k: v for k, v in row.items() if k not in TIMING} for row in rows], json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def flaky_serial_run(tmp_path_factory):
    return _flaky_run(tmp_path_factory.mktemp("flaky") / "serial", "serial", 4)


@pytest.mark.parametrize("name", ["batched", *PARALLEL])
def test_a_retried_failure_is_counted_in_the_log_and_summary_alike_on_every_backend(request, tmp_path, flaky_serial_run, name, no_hang):
    if name == "ray":
        request.getfixturevalue("ray_session")
    rows, summary = _flaky_run(tmp_path / name, name, 4)
    serial_rows, serial_summary = flaky_serial_run
    assert [r["retries"] for r in serial_rows] == [1, 0, 0, 0]  # the one failure, in the generation it happened
    assert serial_summary["retries"] == 1 and serial_summary["heldout_retries"] == 0
    assert rows == serial_rows
    assert (summary["retries"], summary["heldout_retries"]) == (1, 0)


def test_the_retry_count_survives_a_resume(tmp_path, flaky_serial_run, no_hang):
    from ggp_agents.reports.report import load_run, summary_rows

    rows, summary = _flaky_run(tmp_path / "resumed", "serial", 2, resume_to=4)  # the failure before the stop, none after
    serial_rows, serial_summary = flaky_serial_run
    assert rows == serial_rows
    assert summary["retries"] == serial_summary["retries"] == 1
    assert dict(summary_rows(load_run(tmp_path / "resumed"), None))["Retries"].startswith("1 (1 in training: ")  # the report says so


# ------------------------------------------------------------------ failures
POISONED = 7


def _flaky_networks(n: int = 12, poisoned: int | None = POISONED) -> list[Network]:
    """Networks of 1 input and 3 outputs: action 0 or 1 by the sign of ``a``; ``poisoned`` takes action 2."""
    nets = []
    for i in range(n):
        a = 1.0 if i % 3 else -1.0
        poison = 100.0 if i == poisoned else -100.0
        nets.append(Network(1, 3, (np.array([[a, -a, 0.0]]),), (np.array([0.0, 0.0, poison]),)))
    return nets


def _flaky_reference(networks) -> list[float]:
    env, adapter = EnvTask(flaky_env.TASK_ID).make()
    return [evaluate_candidate(env, adapter, net, SEEDS)[0] for net in networks]


def _names_candidate(error: Exception, index: int) -> bool:
    text = str(error)
    return flaky_env.ENV_ID in text and re.search(rf"candidate {index}\b", text) is not None


@pytest.mark.parametrize("name", ALL)
def test_candidate_that_always_raises_is_reported_with_env_and_index(backend_for, name, no_hang):
    backend = backend_for(name, EnvTask(flaky_env.TASK_ID, {"failure": "raise"}))
    with pytest.raises(EvaluationError, match="failed twice") as info:
        backend.evaluate(_flaky_networks(), SEEDS)
    assert _names_candidate(info.value, POISONED), str(info.value)
    healthy = _flaky_networks(poisoned=None)  # the backend is still usable: the run is not lost
    assert backend.evaluate(healthy, SEEDS).fitnesses.tolist() == _flaky_reference(healthy)


@pytest.mark.parametrize("name", [*ALL, "batched"])
def test_candidate_that_raises_once_succeeds_on_retry_counted_once(backend_for, name, tmp_path, no_hang):
    marker = tmp_path / "failed-once"
    backend = backend_for(name, EnvTask(flaky_env.TASK_ID, {"failure": "raise", "once": str(marker)}))
    networks = _flaky_networks()
    assert backend.retries == 0
    result = backend.evaluate(networks, SEEDS)
    assert marker.exists(), "the poisoned candidate should have failed once"
    assert result.fitnesses.tolist() == _flaky_reference(networks)
    assert backend.retries == 1  # one failure, one retry, whichever backend
    backend.evaluate(networks, SEEDS)
    assert backend.retries == 1  # a generation without failure adds none


@pytest.mark.parametrize("name", PARALLEL)
def test_worker_that_dies_every_time_is_reported_not_hung(backend_for, name, no_hang):
    backend = backend_for(name, EnvTask(flaky_env.TASK_ID, {"failure": "exit"}))
    with pytest.raises(EvaluationError, match="failed twice") as info:
        backend.evaluate(_flaky_networks(), SEEDS)
    assert _names_candidate(info.value, POISONED), str(info.value)
    healthy = _flaky_networks(poisoned=None)  # dead workers were replaced
    assert backend.evaluate(healthy, SEEDS).fitnesses.tolist() == _flaky_reference(healthy)


@pytest.mark.parametrize("name", PARALLEL)
def test_worker_that_dies_once_is_replaced_and_the_chunk_retried(backend_for, name, tmp_path, no_hang):
    marker = tmp_path / "died-once"
    backend = backend_for(name, EnvTask(flaky_env.TASK_ID, {"failure": "exit", "once": str(marker)}))
    networks = _flaky_networks()
    result = backend.evaluate(networks, SEEDS)
    assert marker.exists(), "the poisoned candidate should have killed its worker once"
    assert result.fitnesses.tolist() == _flaky_reference(networks)
    assert backend.retries == 1  # the lost chunk, retried candidate by candidate, is one retry


@pytest.mark.parametrize("name", PARALLEL)
def test_worker_that_dies_while_making_its_env_is_reported_not_hung(backend_for, name, no_hang):
    backend = backend_for(name, EnvTask(flaky_env.TASK_ID, {"failure": "exit_on_make"}))
    with pytest.raises(EvaluationError, match=re.escape(flaky_env.ENV_ID)):
        backend.evaluate(_flaky_networks(poisoned=None), SEEDS)


@pytest.mark.parametrize("name", PARALLEL)
def test_env_registered_only_here_is_reported_with_what_to_do(backend_for, name, no_hang):
    import gymnasium as gym

    env_id = "ggptest/HereOnly-v0"  # registered in this process only, not by an importable module
    if env_id not in gym.registry:
        gym.register(env_id, entry_point=flaky_env.FlakyEnv)
    backend = backend_for(name, EnvTask(env_id))
    with pytest.raises(EvaluationError, match=r"cannot make ggptest/HereOnly-v0.*'module:Id'"):
        backend.evaluate(_flaky_networks(poisoned=None), SEEDS)


def test_process_workers_ignore_ctrl_c_which_is_for_the_main_process(backend_for):
    backend = backend_for("process", EnvTask(flaky_env.TASK_ID))
    networks = _flaky_networks(poisoned=None)
    backend.evaluate(networks, SEEDS)  # the workers are up and past their start
    for p in backend.processes:
        os.kill(p.pid, signal.SIGINT)
    assert backend.evaluate(networks, SEEDS).fitnesses.tolist() == _flaky_reference(networks)
    assert len(backend.processes) == WORKERS and all(p.is_alive() for p in backend.processes)


# ------------------------------------------------------------------ construction
def test_make_backend_rejects_an_unknown_name_listing_the_choices():
    with pytest.raises(ValueError, match="unknown backend 'threads': expected one of auto, serial, process, ray, batched"):
        make_backend("threads", EnvTask("CartPole-v1"))
    assert BACKENDS == ("serial", "process", "ray", "batched")


@pytest.mark.parametrize("workers", [0, -2, 1.5, True, "2"])
def test_make_backend_rejects_workers_below_one_or_not_an_integer(workers):
    with pytest.raises(ValueError, match=r"invalid workers=.*expected an integer >= 1"):
        make_backend("process", EnvTask("CartPole-v1"), workers=workers)


def test_make_backend_rejects_an_address_for_a_local_backend():
    with pytest.raises(ValueError, match="for the ray backend only"):
        make_backend("process", EnvTask("CartPole-v1"), address="auto")


def test_make_backend_serial_is_the_serial_backend():
    backend = make_backend("serial", EnvTask("CartPole-v1"))
    assert isinstance(backend, SerialBackend) and backend.name == "serial"
    backend.close()


def test_ray_backend_without_ray_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` now raises ImportError
    with pytest.raises(ImportError, match=re.escape('pip install "ggp[ray]"')):
        make_backend("ray", EnvTask("CartPole-v1"))
    with pytest.raises(ImportError, match=re.escape('pip install "ggp[ray]"')):
        RayBackend(EnvTask("CartPole-v1"))


def test_process_backend_close_is_idempotent_and_final():
    backend = ProcessBackend(EnvTask("CartPole-v1"), workers=1)
    processes = backend.processes
    backend.close()
    backend.close()
    assert not any(p.is_alive() for p in processes)
    with pytest.raises(RuntimeError, match="closed"):
        backend.evaluate(_flaky_networks(1, None), SEEDS)


def test_process_backend_rejects_an_unknown_start_method():
    with pytest.raises(ValueError, match="invalid start_method='threads'"):
        ProcessBackend(EnvTask("CartPole-v1"), workers=1, start_method="threads")


@needs_ray
def test_ray_backend_leaves_a_running_ray_instance_running(ray_session):
    backend = RayBackend(EnvTask("CartPole-v1"), workers=WORKERS)
    assert backend.started_ray is False and backend.workers == WORKERS
    backend.close()
    backend.close()
    assert ray_session.is_initialized()


@pytest.mark.parametrize("name", ["serial", "process"])
def test_missing_fitness_key_is_the_same_setting_error_on_every_backend(name):
    from ggp_agents.evaluation import FitnessKeyError

    cne = CNE(None, 4, 2, seed=0)
    networks = [cne.network(c) for c in cne.ask()[:3]]
    backend = make_backend(name, EnvTask("CartPole-v1", fitness_key="score"), workers=2)
    try:
        with pytest.raises(FitnessKeyError, match="fitness_key='score' is not in the final info"):
            backend.evaluate(networks, [1, 2])
    finally:
        backend.close()


@pytest.mark.parametrize("env_id", ["ggp/FlappyBird-v0", "CartPole-v1"])
def test_workers_run_their_chunk_batched_with_the_serial_fitnesses(env_id):
    from ggp_agents.evaluation.parallel import Evaluator

    task = EnvTask(env_id)
    env, adapter = task.make()
    neat = NEAT(NEATConfig(pop_size=12), adapter.n_inputs, adapter.n_outputs, seed=1)
    networks = [neat.network(g) for g in neat.ask()]
    evaluator = Evaluator(task)
    try:
        assert evaluator.batched is not None  # a vector env, or single envs in lockstep
        status, fitnesses, steps, retries = evaluator.evaluate(tuple(range(0, 24, 2)), networks, [3, 4])
        expected = [evaluate_candidate(env, adapter, n, [3, 4]) for n in networks]
        assert status == "ok" and fitnesses == [f for f, _ in expected] and steps == sum(n for _, n in expected) and retries == 0
    finally:
        evaluator.close()
        env.close()


def test_a_worker_whose_batched_chunk_fails_names_the_candidate_by_its_index_in_the_generation():
    from ggp_agents.evaluation.parallel import Evaluator

    evaluator = Evaluator(EnvTask(flaky_env.TASK_ID, {"failure": "raise"}))
    try:
        status, message = evaluator.evaluate((1, 4, POISONED, 10), _flaky_networks()[1::3], SEEDS)
        assert status == "failed" and _names_candidate(message, POISONED), message
    finally:
        evaluator.close()


def test_chunks_are_dealt_so_each_gets_a_share_of_every_part_of_the_population():
    from ggp_agents.evaluation.parallel import chunks, chunks_per_worker

    assert chunks_per_worker(EnvTask("ggp/Snake-v0")) == 1
    assert chunks_per_worker(EnvTask("CartPole-v1")) == 4
    with pytest.raises(ValueError, match="unknown env id 'NoSuchEnv-v0'"):  # resolved once, when the task is made
        EnvTask("NoSuchEnv-v0")
    assert list(chunks(10, 2, 1)) == [((0, 2, 4, 6, 8), False), ((1, 3, 5, 7, 9), False)]
    for n, workers, per in [(150, 2, 4), (7, 4, 4), (1, 3, 1), (0, 2, 4)]:
        jobs = chunks(n, workers, per)
        assert len(jobs) == min(n, workers * per)
        assert sorted(c for indices, _ in jobs for c in indices) == list(range(n))  # each candidate once
        sizes = [len(indices) for indices, _ in jobs]
        assert not sizes or max(sizes) - min(sizes) <= 1


@pytest.mark.parametrize("workers", [1, 3])
def test_process_backend_gives_the_serial_fitnesses_at_any_worker_count(workers):
    task, networks = population("CartPole-v1", "neat")
    fitnesses, steps = reference("CartPole-v1", "neat")
    with ProcessBackend(task, workers) as backend:
        result = backend.evaluate(list(networks), SEEDS)
        assert result.fitnesses.tolist() == list(fitnesses) and result.steps == steps
        few = backend.evaluate(list(networks[:2]), SEEDS)  # fewer candidates than chunks
        assert few.fitnesses.tolist() == list(fitnesses[:2])


# ------------------------------------------------------------------ timeout
HANG_TIMEOUT = 4.0


@pytest.fixture
def hanging_backend(request):
    """``hanging_backend(name, **env_kwargs)``: a backend with two workers on an env whose poisoned
    step never returns, and a ``HANG_TIMEOUT`` second timeout, warmed up on healthy networks."""
    made = []

    def make(name: str, **kwargs):
        if name == "ray":
            request.getfixturevalue("ray_session")
        backend = make_backend(name, EnvTask(flaky_env.TASK_ID, {"failure": "hang", **kwargs}), workers=WORKERS, timeout=HANG_TIMEOUT)
        made.append(backend)
        backend.evaluate(_flaky_networks(poisoned=None), SEEDS)  # workers up: their start is not in the timeout
        return backend

    yield make
    for backend in made:
        backend.close()


@pytest.mark.parametrize("name", PARALLEL)
def test_a_step_that_never_returns_is_stopped_by_the_timeout_and_named(hanging_backend, name, no_hang):
    backend = hanging_backend(name)
    with pytest.raises(EvaluationError, match="failed twice.*took longer than timeout=4 s") as info:
        backend.evaluate(_flaky_networks(), SEEDS)
    assert _names_candidate(info.value, POISONED), str(info.value)
    healthy = _flaky_networks(poisoned=None)  # the hung worker was replaced
    assert backend.evaluate(healthy, SEEDS).fitnesses.tolist() == _flaky_reference(healthy)


@pytest.mark.parametrize("name", PARALLEL)
def test_a_step_that_hangs_once_is_retried_after_the_timeout(hanging_backend, name, tmp_path, no_hang):
    marker = tmp_path / "hung-once"
    backend = hanging_backend(name, once=str(marker))
    networks = _flaky_networks()
    result = backend.evaluate(networks, SEEDS)
    assert marker.exists(), "the poisoned candidate should have hung once"
    assert result.fitnesses.tolist() == _flaky_reference(networks)
    assert backend.retries == 1


@pytest.mark.parametrize("name", PARALLEL)
def test_a_generation_that_never_ends_is_cut_at_the_time_budget_and_the_workers_recover(backend_for, name, no_hang):
    from ggp_agents.evaluation.core import OutOfTime, time_budget

    backend = backend_for(name, EnvTask(flaky_env.TASK_ID, {"failure": "hang"}))  # no timeout: only the budget stops it
    healthy = _flaky_networks(poisoned=None)
    backend.evaluate(healthy, SEEDS)  # workers up
    with time_budget(time.perf_counter() + 1.0), pytest.raises(OutOfTime):
        backend.evaluate(_flaky_networks(), SEEDS)
    assert backend.evaluate(healthy, SEEDS).fitnesses.tolist() == _flaky_reference(healthy)  # the hung worker was replaced
    with time_budget(0.0, lambda: 1.0), pytest.raises(OutOfTime):  # a budget already spent: nothing is evaluated
        backend.evaluate(healthy, SEEDS)
    assert backend.evaluate(healthy, SEEDS).fitnesses.tolist() == _flaky_reference(healthy)


@pytest.mark.parametrize("timeout", [0, -1.0, float("nan"), float("inf"), "5", True])
def test_make_backend_rejects_a_timeout_that_is_not_a_positive_number(timeout):
    with pytest.raises(ValueError, match=r"invalid timeout=.*expected a number of seconds > 0"):
        make_backend("process", EnvTask("CartPole-v1"), workers=1, timeout=timeout)


def test_train_passes_worker_timeout_to_the_process_backend(tmp_path, no_hang):
    marker = tmp_path / "hung-once"
    out = tmp_path / "run"
    result = train(flaky_env.TASK_ID, "cne", pop_size=8, generations=1, heldout_episodes=0, validation_episodes=0,
                   env_kwargs={"failure": "hang", "once": str(marker)}, backend="process", workers=WORKERS,
                   worker_timeout=HANG_TIMEOUT, out=out)
    assert result is not None
    assert json.loads((out / "config.json").read_text())["train"]["worker_timeout"] == HANG_TIMEOUT


# ------------------------------------------------------------------ auto
def test_auto_is_a_process_pool_on_spare_cpus_where_the_env_has_no_vector_form(monkeypatch):
    from ggp_agents.evaluation import backends
    from ggp_agents.evaluation.batched import BatchedBackend

    monkeypatch.setattr(backends, "spare_cpus", lambda: 2)
    cartpole = make_backend("auto", EnvTask("CartPole-v1"))
    try:
        assert isinstance(cartpole, ProcessBackend) and cartpole.workers == 2
    finally:
        cartpole.close()
    assert backends.resolve_backend_name("auto", EnvTask("ggp/Platformer-v0")) == "process"
    assert backends.resolve_backend_name("auto", EnvTask(flaky_env.TASK_ID)) == "process"  # "module:Id": workers import it
    assert backends.resolve_backend_name("auto", EnvTask("ggp/FlappyBird-v0")) == "batched"  # a vector form
    import gymnasium as gym

    if "ggptest/HereOnly-v0" not in gym.registry:  # registered in this process only: a worker would not know it
        gym.register("ggptest/HereOnly-v0", entry_point=flaky_env.FlakyEnv)
    assert backends.resolve_backend_name("auto", EnvTask("ggptest/HereOnly-v0")) == "batched"
    monkeypatch.setattr(backends, "spare_cpus", lambda: 1)
    single = make_backend("auto", EnvTask("CartPole-v1"))
    assert isinstance(single, BatchedBackend)
    single.close()


def test_spare_cpus_counts_out_the_load_of_other_processes(monkeypatch):
    from ggp_agents.evaluation import backends

    monkeypatch.undo()  # the real function, not the tests' pinned one
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(16)), raising=False)
    monkeypatch.setattr(backends, "cpus_busy_now", lambda: None)  # no /proc/stat: the load average alone
    monkeypatch.setattr(os, "getloadavg", lambda: (1.0, 1.0, 1.0))  # this process alone
    assert backends.spare_cpus() == 16
    monkeypatch.setattr(os, "getloadavg", lambda: (5.2, 5.0, 5.0))
    assert backends.spare_cpus() == 12
    monkeypatch.setattr(os, "getloadavg", lambda: (40.0, 40.0, 40.0))
    assert backends.spare_cpus() == 1
    # the load average trails: the CPUs busy now count where they leave more spare (an earlier run's workers just gone)
    monkeypatch.setattr(backends, "cpus_busy_now", lambda: 0.3)
    assert backends.spare_cpus() == 16
    monkeypatch.setattr(backends, "cpus_busy_now", lambda: 6.0)
    assert backends.spare_cpus() == 10
    monkeypatch.setattr(os, "getloadavg", lambda: (5.2, 5.0, 5.0))
    assert backends.spare_cpus() == 12  # ... and the load average where it leaves more


@pytest.mark.skipif(not os.path.exists("/proc/stat"), reason="Linux's /proc/stat")
def test_cpus_busy_now_sees_a_busy_process():
    import subprocess

    from ggp_agents.evaluation.backends import cpus_busy_now

    idle = cpus_busy_now()
    assert idle is not None and 0.0 <= idle <= os.cpu_count()
    spin = "import time\nend = time.monotonic() + 5\nwhile time.monotonic() < end: pass"
    busy = subprocess.Popen([sys.executable, "-c", spin])
    try:
        time.sleep(0.3)  # past its start-up
        assert cpus_busy_now(0.5) >= 0.7  # one process spinning: about one CPU busy, whatever else runs
    finally:
        busy.kill()
        busy.wait()
