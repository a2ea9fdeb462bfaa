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
from ggp_agents.evaluation.parallel import ProcessBackend, RayBackend  # noqa: E402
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
    train("CartPole-v1", "neat", pop_size=20, generations=3, heldout_episodes=2, backend=name, workers=WORKERS, out=out)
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


@pytest.mark.parametrize("name", ALL)
def test_candidate_that_raises_once_succeeds_on_retry(backend_for, name, tmp_path, no_hang):
    marker = tmp_path / "failed-once"
    backend = backend_for(name, EnvTask(flaky_env.TASK_ID, {"failure": "raise", "once": str(marker)}))
    networks = _flaky_networks()
    result = backend.evaluate(networks, SEEDS)
    assert marker.exists(), "the poisoned candidate should have failed once"
    assert result.fitnesses.tolist() == _flaky_reference(networks)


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


def test_workers_run_their_chunk_batched_where_the_env_has_an_exact_vector_form():
    from ggp_agents.evaluation.parallel import Evaluator

    neat = NEAT(NEATConfig(pop_size=12), 8, 2, seed=1)
    networks = [neat.network(g) for g in neat.ask()]
    flappy, cartpole = Evaluator(EnvTask("ggp/FlappyBird-v0")), Evaluator(EnvTask("CartPole-v1"))
    try:
        assert flappy.batched is not None and cartpole.batched is None
        status, fitnesses, steps = flappy.evaluate(0, networks, [3, 4])
        expected = [evaluate_candidate(flappy.serial.env, flappy.serial.adapter, n, [3, 4]) for n in networks]
        assert status == "ok" and fitnesses == [f for f, _ in expected] and steps == sum(n for _, n in expected)
    finally:
        flappy.close()
        cartpole.close()


def test_workers_get_one_chunk_each_where_they_batch_it_else_four():
    from ggp_agents.evaluation.parallel import chunks, chunks_per_worker

    assert chunks_per_worker(EnvTask("ggp/Snake-v0")) == 1
    assert chunks_per_worker(EnvTask("CartPole-v1")) == 4
    with pytest.raises(ValueError, match="unknown env id 'NoSuchEnv-v0'"):  # resolved once, when the task is made
        EnvTask("NoSuchEnv-v0")
    assert list(chunks(150, 2, 1)) == [(0, 75, False), (75, 150, False)]
    assert len(chunks(150, 2, 4)) == 8 and sum(b - a for a, b, _ in chunks(150, 2, 4)) == 150
