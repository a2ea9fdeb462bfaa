"""The backend contract, and the one place a backend is chosen: :func:`make_backend`.

A backend evaluates a generation (:class:`Backend`):

- ``name``: one of :data:`BACKENDS`, or ``"selfplay"`` for a two-player id;
- ``evaluate(networks, seeds) -> EvalResult``: a fitness per network, in the order given, each
  the serial backend's :func:`~ggp_agents.evaluation.serial.evaluate_candidate` of that
  network on the ``seeds``, bit for bit, whichever backend and however many workers;
- a candidate whose evaluation raises is tried once more on a freshly made env, then reported
  as :class:`~ggp_agents.evaluation.core.EvaluationError` naming the env id and the candidate;
- inside a :func:`~ggp_agents.evaluation.core.time_budget` whose deadline passes, ``evaluate``
  stops between two env steps (or stops its busy workers) and raises
  :class:`~ggp_agents.evaluation.core.OutOfTime`; the backend stays usable and exact;
- ``retries``: how many evaluations it tried again since it was made (a failure met and
  retried counts one, on every backend: the trainer logs each generation's count);
- ``close()``: release envs and workers; calling it again does nothing.

A backend may keep state of its own (self-play's hall of fame): then it also has
``after_generation(strategy, result) -> dict`` (joins the log row), ``state_dict()`` and
``load_state_dict(state)`` (saved in checkpoints).

>>> backend = make_backend("process", EnvTask("CartPole-v1"), workers=2)   # doctest: +SKIP
>>> result = backend.evaluate(networks, seeds=[1, 2, 3])                   # doctest: +SKIP
>>> backend.close()                                                        # doctest: +SKIP

**What ``auto`` picks** (:func:`resolve_backend_name`; measured in benchmarks/RESULTS.md,
"Every core"): self-play for a two-player id; ``batched`` where the env has an exact vector form
(a generation's lockstep costs about the same per step on any share of it, so splitting it over
workers gained at most 1.2x of CPU time at two workers); for an env without one, ``process``
with one worker per spare CPU when there are at least two (:func:`spare_cpus`: the CPUs this
process may use, less the load of other processes, now or over the last minute, whichever is lower) and a fresh worker process knows the env id
(one of ggp's, a Gymnasium built-in, a ``"module:Id"`` id), else ``batched`` (its single envs in
lockstep with one network pass per step: 1.4-1.8x the serial loop on CartPole-v1, as fast on
the platformer). Every backend gives the same results, so the choice changes only the speed.
"""

from __future__ import annotations

import os
import time
from typing import Protocol

import gymnasium as gym

from ggp_agents.evaluation.batched import BatchedBackend
from ggp_agents.evaluation.core import EnvTask, EvalResult
from ggp_agents.evaluation.distributed import RayBackend
from ggp_agents.evaluation.parallel import ProcessBackend, check_timeout, check_workers
from ggp_agents.evaluation.serial import SerialBackend
from ggp_agents.network import Network
from ggp_agents.selfplay.backend import SelfPlayBackend

__all__ = ["BACKENDS", "CHOICES", "Backend", "auto_workers", "cpus_busy_now", "make_backend", "resolve_backend_name", "spare_cpus"]

#: Backend names :func:`make_backend` builds.
BACKENDS = ("serial", "process", "ray", "batched")
#: What ``ggp train --backend`` and ``TrainConfig.backend`` accept: the backends and ``"auto"``.
CHOICES = ("auto", *BACKENDS)


class Backend(Protocol):
    """What every backend offers (see the module docstring)."""

    name: str
    retries: int

    def evaluate(self, networks: list[Network], seeds: list[int]) -> EvalResult: ...

    def close(self) -> None: ...


def spare_cpus() -> int:
    """The CPUs this process may run on (its affinity) less the other processes' load, at least 1.

    The load is the 1-minute load average (this process counted out) or, where Linux tells it
    (:func:`cpus_busy_now`), the CPUs busy over the last fifth of a second, whichever leaves more
    spare: the load average trails by minutes, so a run started right after another (its workers
    just gone) would see the other's load and take one CPU. (A job started in the last seconds is
    not in either figure, as before.)"""
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    try:
        others = max(0.0, os.getloadavg()[0] - 1.0)
    except (AttributeError, OSError):  # no load average (Windows)
        others = 0.0
    busy = cpus_busy_now()
    if busy is not None:
        others = min(others, busy)
    return max(1, int(usable - others + 0.5))


def cpus_busy_now(interval: float = 0.2) -> float | None:
    """How many CPUs of the machine were busy over the next ``interval`` seconds (this process
    sleeps meanwhile), from Linux's ``/proc/stat``; None where it cannot be read."""

    def busy_and_total():
        with open("/proc/stat", encoding="ascii") as f:
            fields = [int(v) for v in f.readline().split()[1:]]
        idle = fields[3] + (fields[4] if len(fields) > 4 else 0)  # idle + iowait
        total = sum(fields[:8])  # guest time is already in user time
        return total - idle, total

    try:
        busy0, total0 = busy_and_total()
        time.sleep(interval)
        busy1, total1 = busy_and_total()
    except (OSError, ValueError, IndexError):
        return None
    if total1 <= total0:
        return None
    return (busy1 - busy0) / (total1 - total0) * (os.cpu_count() or 1)


def _fresh_process_knows(task: EnvTask) -> bool:
    """Whether a worker started from a fresh interpreter can make the env by its id."""
    if ":" in task.env.make_id:
        return True  # "module:Id": the worker imports the module
    entry = getattr(gym.spec(task.env.make_id), "entry_point", None)
    return isinstance(entry, str) and entry.split(":")[0].startswith(("ggp_envs.", "gymnasium."))


def auto_workers(task: EnvTask) -> int | None:
    """The process pool's size ``auto`` picks for ``task`` (see the module docstring), or None
    where it picks a single-process backend."""
    if task.env.two_player or task.env.vector or not _fresh_process_knows(task):
        return None
    spare = spare_cpus()
    return spare if spare >= 2 else None


def resolve_backend_name(name: str, task: EnvTask) -> str:
    """The backend ``name`` stands for on ``task``: ``"auto"`` is ``"selfplay"`` for a two-player
    id, ``"process"`` where :func:`auto_workers` gives a pool, else ``"batched"`` (see the module
    docstring)."""
    return _resolve(name, task)[0]


def _resolve(name: str, task: EnvTask) -> tuple[str, int | None]:
    """:func:`resolve_backend_name` and, where ``auto`` chose a process pool, its size (the load
    is read once, so the name and the size agree)."""
    if name not in CHOICES:
        raise ValueError(f"unknown backend {name!r}: expected one of {', '.join(CHOICES)}")
    if task.env.two_player:
        if name not in ("auto", "serial"):
            raise ValueError(f"self-play ({task.env_id}) evaluates serially: use backend='serial', not {name!r}")
        return "selfplay", None
    if name == "auto":
        pool = auto_workers(task)
        return ("process", pool) if pool else ("batched", None)
    return name, None


def make_backend(
    name: str, task: EnvTask, workers: int | None = None, address: str | None = None, timeout: float | None = None
) -> Backend:
    """The backend called ``name`` (one of :data:`CHOICES`) for ``task``.

    ``workers`` is the number of worker processes or Ray actors (None: every CPU; for ``auto``,
    every spare one); ``address`` is the Ray cluster to connect to (``"auto"``, ``"HOST:PORT"``;
    None: a local instance); ``timeout`` the seconds a process worker or Ray actor may spend on
    its share of a generation before it is replaced (None: no limit; the other backends run in
    this process and ignore it). A two-player id's task gets the self-play backend.
    """
    resolved, pool = _resolve(name, task)
    workers = check_workers(workers)
    timeout = check_timeout(timeout)
    if workers is None and pool is not None:
        workers = pool
    if address is not None and resolved != "ray":
        raise ValueError(f"address={address!r} is for the ray backend only, not {name!r}")
    if resolved == "selfplay":
        return SelfPlayBackend(task, workers=workers)
    if resolved == "serial":
        return SerialBackend(task)
    if resolved == "process":
        return ProcessBackend(task, workers, timeout=timeout)
    if resolved == "batched":
        return BatchedBackend(task, workers)
    return RayBackend(task, workers, address, timeout=timeout)
