"""A generation evaluated on a Ray cluster: :class:`RayBackend`, one Ray actor per worker.

The same contract, worker side (:class:`~ggp_agents.evaluation.parallel.Evaluator`: envs built
once and kept, every chunk batched), dealt chunks, crash retry, ``timeout`` and time budget as
:class:`~ggp_agents.evaluation.parallel.ProcessBackend` (see :mod:`ggp_agents.evaluation.parallel`);
Ray is imported only when a RayBackend is made.

>>> backend = make_backend("ray", EnvTask("CartPole-v1"), address="auto")   # doctest: +SKIP
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import signal
import threading
import time
import warnings

import numpy as np

from ggp_agents.evaluation.core import EnvTask, EvalResult, EvaluationError, time_left
from ggp_agents.evaluation.parallel import Evaluator, check_timeout, check_workers, chunks, chunks_per_worker, raise_reply
from ggp_agents.network import Network
from ggp_agents.network.wire import pack

__all__ = ["RAY_MISSING", "RayBackend"]

RAY_MISSING = 'the ray backend needs Ray, an optional extra: pip install "ggp[ray]"'


def _import_ray():
    try:
        import ray
        import ray.exceptions
    except ImportError as e:
        raise ImportError(RAY_MISSING) from e
    return ray


@contextlib.contextmanager
def _keep_signal_handlers():
    """Give SIGINT and SIGTERM back the handlers they had before the block (in the main thread).

    ``ray.init`` installs its own: for SIGTERM, a C stack dump ("*** SIGTERM received ...") and
    ``sys.exit(15)``, which would skip the caller's handler (``ggp train``'s: a checkpoint, exit
    code 143, and :meth:`RayBackend.close` shutting Ray down on the way out).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in saved.items():
            if handler is not None:  # None: set outside Python, nothing to give back
                signal.signal(s, handler)


class RayBackend:
    """Evaluate a generation on ``workers`` Ray actors (None: every CPU of the cluster).

    If Ray is already initialized in this process, that instance is used. Otherwise
    ``address=None`` starts a local instance with ``workers`` CPUs, and ``"auto"`` or ``"HOST:PORT"``
    connects to a running cluster (``ray start --head`` on one machine, ``ray start
    --address=HOST:PORT`` on the others). Each actor takes one CPU and holds its env; ggp and the
    env's package must be installed on every node. :meth:`close` kills the actors, and shuts Ray
    down only if this backend started it. The SIGINT and SIGTERM handlers this process had before
    ``ray.init`` are kept (Ray's own would replace them), so a stopped run still checkpoints and
    closes the backend. ``timeout`` as for :class:`ProcessBackend`: a call
    past it (counted from when the actor could start it; actors are up before they are given work) kills and replaces its actor.
    """

    name = "ray"

    #: Chunks queued on an actor at once, so it starts the next as soon as one ends.
    IN_FLIGHT = 2
    #: Seconds an actor may take to start (made, or made again after a failure) before it is an error.
    STARTUP = 120.0

    def __init__(self, task: EnvTask, workers: int | None = None, address: str | None = None, timeout: float | None = None):
        ray = self._ray = _import_ray()
        workers = check_workers(workers)
        self.timeout = check_timeout(timeout)
        self.task = task
        self.started_ray = False
        if not ray.is_initialized():
            quiet = dict(log_to_driver=False, logging_level=logging.WARNING)
            with _keep_signal_handlers():
                if address is None:
                    ray.init(num_cpus=workers or os.cpu_count(), include_dashboard=False, **quiet)
                else:
                    ray.init(address=address, **quiet)
            self.started_ray = True
        cpus = int(ray.cluster_resources().get("CPU", 0))
        if cpus < 1:
            raise RuntimeError("the Ray cluster has no CPU for the ray backend's actors")
        if workers is not None and workers > cpus:  # the extra actors would wait forever for a CPU
            warnings.warn(f"workers={workers} but the Ray cluster has {cpus} CPUs: using {cpus} actors", stacklevel=2)
            workers = cpus
        self.workers = workers or cpus
        self._per_worker = chunks_per_worker(task)
        self._actor_class = ray.remote(num_cpus=1, max_restarts=0)(Evaluator)
        self._actors = [self._actor_class.remote(task) for _ in range(self.workers)]
        self._wait_ready(self._actors)
        self._answered: set[int] = set()  # id() of the actors that have finished a call
        self.retries = 0  # as ProcessBackend's: evaluations an actor retried, and chunks whose actor was lost
        self._closed = False

    def evaluate(self, networks: list[Network], seeds: list[int]) -> EvalResult:
        if self._closed:
            raise RuntimeError("this RayBackend is closed")
        networks, seeds = list(networks), [int(s) for s in seeds]
        fitnesses = np.empty(len(networks))
        pending = chunks(len(networks), self.workers, self._per_worker)
        in_flight: dict = {}  # ObjectRef -> (actor index, actor, job, deadline)
        load = [0] * self.workers  # calls queued on each slot; a retry takes a slot alone
        last = [0.0] * self.workers  # the deadline of the slot's last call: the next starts after it
        try:
            return self._run(networks, seeds, fitnesses, pending, in_flight, load, last)
        finally:
            # after an error, Ctrl-C or the time budget's end, actors still busy are replaced, so no
            # stale answer can reach a later generation and no actor goes on with abandoned work
            for i in sorted({i for i, actor, *_ in in_flight.values() if self._actors[i] is actor}):
                self._replace(i)

    def _run(self, networks, seeds, fitnesses, pending, in_flight: dict, load: list, last: list) -> EvalResult:
        ray, steps = self._ray, 0
        while pending or in_flight:
            for i in range(self.workers):
                while pending and load[i] < self.IN_FLIGHT and not (pending[0][1] and load[i]):
                    indices, retry = job = pending.popleft()
                    actor = self._actors[i]
                    deadline = math.inf if self.timeout is None else max(last[i], time.monotonic()) + self.timeout
                    last[i] = deadline
                    ref = actor.evaluate.remote(indices, pack([networks[c] for c in indices]), seeds)
                    in_flight[ref] = (i, actor, job, deadline)
                    load[i] += self.IN_FLIGHT if retry else 1
            left = None if self.timeout is None else max(0.0, min(d for *_, d in in_flight.values()) - time.monotonic())
            budget = time_left()  # the run's time budget: past it, OutOfTime
            done, _ = ray.wait(list(in_flight), num_returns=1, timeout=budget if left is None else left if budget is None else min(left, budget))
            if not done and (left is None or budget is not None and budget < left):
                continue  # the budget's end, not a call's timeout: time_left raises OutOfTime
            if not done:  # the earliest deadline passed: that call's actor is replaced, its chunk retried
                ref = min(in_flight, key=lambda r: in_flight[r][3])
                i, actor, (indices, retry), _ = in_flight.pop(ref)
                load[i] -= self.IN_FLIGHT if retry else 1
                if retry:
                    raise EvaluationError(
                        f"evaluating candidate {indices[0]} on {self.task.env_id} failed twice: its Ray actor took longer "
                        f"than timeout={self.timeout:g} s and was stopped; a step that never returns (or a far too small "
                        "timeout) does this"
                    )
                if self._actors[i] is actor:  # one retry per actor lost, however many of its calls were queued
                    self._replace(i)
                    last[i] = 0.0
                    self.retries += 1
                pending.extendleft(((c,), True) for c in reversed(indices))
                continue
            for ref in done:
                i, actor, (indices, retry), _ = in_flight.pop(ref)
                load[i] -= self.IN_FLIGHT if retry else 1
                try:
                    reply = ray.get(ref)
                except ray.exceptions.RayError as e:  # the actor died, or the call failed
                    if retry:
                        first_line = str(e).strip().splitlines()[0] if str(e).strip() else ""
                        hint = "" if id(actor) in self._answered else "; it had not finished a call: making the env may be what fails"
                        raise EvaluationError(
                            f"evaluating candidate {indices[0]} on {self.task.env_id} failed twice: its Ray actor failed "
                            f"({type(e).__name__}: {first_line}){hint}"
                        ) from None
                    if self._actors[i] is actor:  # not yet replaced for another of its calls: one retry per actor lost
                        self._replace(i)
                        last[i] = 0.0
                        self.retries += 1
                    pending.extendleft(((c,), True) for c in reversed(indices))
                    continue
                self._answered.add(id(actor))
                if reply[0] != "ok":
                    raise_reply(reply)
                fitnesses[list(indices)] = reply[1]
                steps += reply[2]
                self.retries += reply[3]
        return EvalResult(fitnesses, steps)

    def _wait_ready(self, actors: list) -> None:
        """Wait until ``actors`` are up (a Ray worker process started, ggp imported, the env made), so
        that ``timeout`` counts a call's evaluation, not an actor's start: on a busy machine starting
        one takes seconds. An actor not up within :data:`STARTUP` seconds is an EvaluationError."""
        ray = self._ray
        refs = [actor.__ray_ready__.remote() for actor in actors]
        done, _ = ray.wait(refs, num_returns=len(refs), timeout=self.STARTUP)
        if len(done) < len(refs):
            raise EvaluationError(f"a Ray actor for {self.task.env_id} did not start within {self.STARTUP:g} s (making the env may hang)")
        # (an actor that died as it started is ready too, as a failed ref: its first call reports it)

    def _replace(self, i: int) -> None:
        """A fresh actor in slot ``i``, once it is up; calls still queued on the old one fail and are retried."""
        old, self._actors[i] = self._actors[i], self._actor_class.remote(self.task)
        self._answered.discard(id(old))
        try:
            self._ray.kill(old)
        except Exception:
            pass
        self._wait_ready([self._actors[i]])

    def close(self) -> None:
        """Kill the actors; shut Ray down if this backend started it (idempotent)."""
        if self._closed:
            return
        self._closed = True
        for actor in self._actors:
            try:
                self._ray.kill(actor)
            except Exception:
                pass
        self._actors = []
        if self.started_ray:
            self._ray.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
