"""A generation evaluated in parallel on a pool of processes on this machine (and what Ray actors share with it).

:class:`ProcessBackend` here and :class:`~ggp_agents.evaluation.distributed.RayBackend` (a Ray
cluster) share the worker's side (:class:`Evaluator`), the chunks and the replies. Both keep the
backend contract (:mod:`ggp_agents.evaluation.backends`): a fitness per network,
in the order given, bit-identical to :class:`~ggp_agents.evaluation.serial.SerialBackend`'s
whichever backend and however many workers; a candidate whose evaluation raises is tried once
more on a freshly made env, then reported as
:class:`~ggp_agents.evaluation.core.EvaluationError` naming the env id and the candidate;
``close()`` releases the workers and is idempotent.

A worker (a process or a Ray actor) is started once per backend, builds its envs once and keeps
them between generations (a vector env where the env has an exact vector form, single envs
otherwise), and is sent only compact network arrays (:class:`~ggp_agents.network.Network`
pickles as a few numpy arrays), never genomes or configs. It evaluates its chunk batched
(:class:`~ggp_agents.evaluation.parallel.Evaluator`). A generation is cut in chunks *dealt* over
the population (chunk ``c`` of ``m`` holds candidates ``c, c + m, ...``), so the elites and their
offspring, whose long episodes come first in a generation, spread over the workers; chunks go to
whichever worker is free: four per worker where the worker steps single envs, one per worker
where it runs a vector env (whose cost per step hardly depends on the chunk's size). Measured
where the time goes (benchmarks/RESULTS.md, "Every core"): the main process's CPU time (pickling
the networks, the messages, the results) is 0.1-2 % of the workers' on CartPole-v1 and the
platformer and about 10 % on Flappy Bird's short early generations; what caps the speed-up is
the work itself (a vector env's fixed cost per lockstep step is paid once per chunk).

A worker that dies (a segfault, ``os._exit``) or, with a ``timeout``, takes longer than that on
one chunk (a step that never returns) does not hang or lose the run: it is killed and replaced,
and each candidate of its chunk is retried once, alone, on the new worker; a candidate whose
worker dies or times out again is reported with the env id and the candidate index. Inside a
run's time budget (:func:`~ggp_agents.evaluation.core.time_budget`) the main process waits no
longer than the budget: past it the busy workers are stopped (Ray: replaced) and
:class:`~ggp_agents.evaluation.core.OutOfTime` is raised.

``retries`` counts what was tried again since the backend was made: an evaluation a worker
retried on a fresh env (as the serial and batched backends count theirs) and a chunk whose worker
was lost (one retry, however many candidates it held), so a run that meets one failure counts
one retry on every backend.

>>> from ggp_agents.evaluation.backends import make_backend              # doctest: +SKIP
>>> from ggp_agents.evaluation.core import EnvTask                         # doctest: +SKIP
>>> backend = make_backend("process", EnvTask("CartPole-v1"), workers=2)   # doctest: +SKIP
>>> result = backend.evaluate(networks, seeds=[1, 2, 3])                   # doctest: +SKIP
>>> backend.close()                                                        # doctest: +SKIP

**Process start method.** :class:`ProcessBackend` starts its workers with ``"forkserver"`` by
default: a clean server process, started from a fresh interpreter, imports numpy, Gymnasium and
our games once, and every worker is forked from it. Workers so start in a fraction of a second
(about as fast as ``"fork"``) but inherit none of this process's threads (Ray's, tqdm's monitor,
BLAS pools), locks or pygame display, which ``"fork"`` would copy, and which is why Python 3.12+
warns about forking a threaded process and 3.14 made ``"forkserver"`` the Linux default. As with
``"spawn"``, the env must be known by id in a fresh process: one of ours, a Gymnasium built-in,
a ``"module:Id"`` id, or an id registered when an importable module (such as the user's main
script) is imported. Workers get this process's ``sys.path``. Pass ``start_method="fork"`` or
``"spawn"`` to choose otherwise.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import threading
import time
import weakref
from collections import deque
from multiprocessing.connection import wait

import numpy as np

from ggp_agents.evaluation.batched import BatchedBackend
from ggp_agents.evaluation.core import EnvTask, EvalResult, EvaluationError, FitnessKeyError, time_left
from ggp_agents.evaluation.serial import SerialBackend
from ggp_agents.network import Network
from ggp_agents.network.wire import Packed, pack, unpack

__all__ = ["Evaluator", "ProcessBackend", "check_timeout", "check_workers", "chunks", "chunks_per_worker", "raise_reply"]

#: Chunks per worker a generation is cut into: enough to balance uneven episodes, few enough
#: to keep the messages per generation low.
CHUNKS_PER_WORKER = 4
# Where workers batch their chunk: measured on Flappy Bird (2 workers), one chunk each evaluates
# 2.2x faster than four at the start of training and 1.35x on its long late episodes.
BATCHED_CHUNKS_PER_WORKER = 1

#: Why an env that works here may fail in a worker, and what to do.
_FRESH_PROCESS = (
    "; a worker is a fresh process, so the env id must be known there: one of ggp's or Gymnasium's, "
    "a 'module:Id' id, or an id registered when an importable module is imported"
)


def check_workers(workers) -> int | None:
    """``workers`` as an int >= 1, or None (every CPU); a ValueError otherwise."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"invalid workers={workers!r}: expected an integer >= 1, or None for every CPU")
    return int(workers)


def check_timeout(timeout) -> float | None:
    """``timeout`` as a float > 0, or None (no limit); a ValueError otherwise."""
    if timeout is None:
        return None
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float, np.integer, np.floating)) or not timeout > 0 \
            or not math.isfinite(timeout):
        raise ValueError(f"invalid timeout={timeout!r}: expected a number of seconds > 0, or None for no limit")
    return float(timeout)


def chunks(n: int, workers: int, per_worker: int = CHUNKS_PER_WORKER) -> deque:
    """``(candidates, retry)`` jobs covering candidates ``0 .. n - 1``: ``per_worker`` chunks per worker,
    dealt like cards (chunk ``c`` holds candidates ``c, c + m, c + 2m, ...`` of ``m`` chunks).

    Dealt rather than cut in contiguous runs, so each chunk gets its share of every part of the
    population: the elites and their offspring, whose long episodes come first in a generation,
    spread over the workers instead of one worker's chunk holding most of them (the critical path).
    """
    m = min(n, per_worker * workers)
    return deque((tuple(range(c, n, m)), False) for c in range(m))


def chunks_per_worker(task: EnvTask) -> int:
    """Chunks per worker for ``task``: one where the worker runs its chunk on a vector env, else four."""
    return BATCHED_CHUNKS_PER_WORKER if task.env.vector else CHUNKS_PER_WORKER


def _candidates(indices) -> str:
    indices = list(indices)
    if len(indices) == 1:
        return f"candidate {indices[0]}"
    step = indices[1] - indices[0]
    return f"candidates {indices[0]}-{indices[-1]}" + (f" (every {step})" if step > 1 else "")


class Evaluator:
    """A worker's side: its envs, built once and kept between generations, and a chunk's evaluation.

    A chunk runs on :class:`~ggp_agents.evaluation.batched.BatchedBackend` (a vector env where the
    env has an exact one; else single envs in lockstep with one batched network pass per step,
    measured 1.4-1.8x the serial loop on CartPole-v1), bit-identical to the serial loop; on any
    failure there, :class:`SerialBackend`'s candidate loop retries the chunk and names the
    candidate that fails (and if that loop succeeds, the worker stops batching: its env is one
    the batched backend cannot run). :meth:`evaluate` returns a tagged reply rather than raising, so a
    failure crosses the process boundary as plain data: ``("ok", fitnesses, steps, retries)``
    (``retries``: the evaluations the path that gave the fitnesses tried again),
    ``("key_error", message)`` (a missing ``fitness_key``: a setting to fix, not retried, as in
    SerialBackend) or ``("failed", message)``.
    """

    def __init__(self, task: EnvTask):
        self.task = task
        self.serial: SerialBackend | None = None  # the candidate loop, with its env
        self.error: str | None = None  # why the env could not be made, if it could not
        self.batched = None  # a chunk runs in lockstep first
        try:
            self.serial = SerialBackend(task)
        except Exception as e:  # reported by the first chunk, which tries again
            self.error = repr(e)
            return
        try:
            if type(task) is EnvTask:
                self.batched = BatchedBackend(task)
        except Exception:  # the per-candidate loop works for every env
            self.batched = None

    def evaluate(self, indices, networks: list[Network] | Packed, seeds: list[int]) -> tuple:
        """Evaluate ``networks`` (a list, or a chunk :func:`~ggp_agents.network.wire.pack` made), candidates
        ``indices`` of the generation (named in errors)."""
        task = self.task
        if self.serial is None:
            try:
                self.serial = SerialBackend(task)
            except Exception as e:
                return "failed", f"cannot make {task.env_id} in a worker for {_candidates(indices)}: {e!r}{_FRESH_PROCESS}"
        batched_failed = False
        if self.batched is not None and networks:
            try:  # bit-identical to the serial loop; on any failure that loop retries and reports
                before = self.batched.retries
                result = self.batched.evaluate(networks, seeds)
                return "ok", result.fitnesses.tolist(), result.steps, self.batched.retries - before
            except FitnessKeyError as e:
                return "key_error", e.args[0] if e.args else repr(e)
            except Exception:
                batched_failed = True
        fitnesses, steps, before = [], 0, self.serial.retries
        try:
            for index, net in zip(indices, unpack(networks)):
                result = self.serial.evaluate([net], seeds, start=index)
                fitnesses += result.fitnesses.tolist()
                steps += result.steps
        except FitnessKeyError as e:
            return "key_error", e.args[0] if e.args else repr(e)
        except EvaluationError as e:  # the env fails, not the batched pass: batching stays
            return "failed", str(e)
        if batched_failed:  # the serial loop did what the batched pass could not: drop the latter
            self.batched.close()
            self.batched = None
        return "ok", fitnesses, steps, self.serial.retries - before

    def close(self) -> None:
        if self.batched is not None:
            self.batched.close()
        if self.serial is not None:
            self.serial.close()


def raise_reply(reply: tuple) -> None:
    if reply[0] == "key_error":
        raise FitnessKeyError(reply[1])
    raise EvaluationError(reply[1])


# --------------------------------------------------------------------------- process pool
def _watch_main(alive) -> None:
    """End this worker once the main process is gone: a daemon thread waits on ``alive``, a pipe
    the main process never writes to, whose end there closes when it stops, however it stops. A
    worker notices a main process that stopped by reading EOF on its own pipe, but not one killed
    (SIGKILL) while the worker is busy in a long or hung step, and the forkserver outlives its
    workers: without this, both would be left running."""

    def watch():
        try:
            alive.recv_bytes()
        except (EOFError, OSError):
            pass
        os._exit(0)

    threading.Thread(target=watch, name="ggp-watch-main", daemon=True).start()


def _worker_main(conn, task: EnvTask, alive=None) -> None:
    """A pool worker: build the env, say ``("ready", error)``, then evaluate chunks until ``None`` or EOF.

    If the main process is gone (stopped by a signal while this worker started or evaluated), the
    worker ends quietly: there is no one to answer, and a traceback would only clutter the terminal.
    """
    if alive is not None:
        _watch_main(alive)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the main process's: it checkpoints
    evaluator = Evaluator(task)
    try:
        conn.send(("ready", evaluator.error))
        while True:
            job = conn.recv()
            if job is None:
                break
            indices, networks, seeds = job
            conn.send(("done", indices[0], evaluator.evaluate(indices, networks, seeds)))
    except (EOFError, OSError):  # the main process closed the pipe or is gone
        pass
    finally:
        evaluator.close()


class _Worker:
    """One pool process and the pipe to it; ``job`` is the chunk it is evaluating, if any."""

    def __init__(self, ctx, task: EnvTask):
        self.conn, child = ctx.Pipe()
        alive, self._alive = ctx.Pipe(duplex=False)  # never written: the worker's EOF when this process is gone
        self.process = ctx.Process(target=_worker_main, args=(child, task, alive), name="ggp-eval-worker", daemon=True)
        self.process.start()
        child.close()
        alive.close()
        self.job: tuple | None = None
        self.deadline = math.inf  # when the job's time is up (ProcessBackend's timeout)
        self.ready = False  # it has built its env (or failed to) and said so

    def kill(self) -> int | None:
        """Stop the process now; its exit code (negative: the signal that ended it)."""
        if self.process.is_alive():
            self.process.kill()
        self.process.join()
        self.conn.close()
        self._alive.close()
        return self.process.exitcode


def _shutdown_workers(workers: list, grace: float = 2.0) -> None:
    """Ask idle workers to stop (their envs close), kill the others and the slow ones."""
    for w in workers:
        if w is not None and w.job is None:
            try:
                w.conn.send(None)
            except OSError:
                pass
    deadline = time.monotonic() + grace
    for w in workers:
        if w is not None:
            if w.job is None:
                w.process.join(max(0.0, deadline - time.monotonic()))
            w.kill()
    workers[:] = [None] * len(workers)


class ProcessBackend:
    """Evaluate a generation on a pool of ``workers`` processes on this machine (None: every CPU).

    ``timeout``: seconds a worker may spend on one chunk (None: no limit); past it the worker is
    killed and replaced as if it had died, and a candidate that takes longer again, alone, is
    reported naming the env and the candidate. See the module docstring for the contract, the
    chunking, crash handling and the start method.
    """

    name = "process"

    def __init__(self, task: EnvTask, workers: int | None = None, start_method: str = "forkserver", timeout: float | None = None):
        methods = multiprocessing.get_all_start_methods()
        if start_method not in methods:
            raise ValueError(f"invalid start_method={start_method!r}: expected one of {', '.join(methods)} on this platform")
        self.task = task
        self.workers = check_workers(workers) or os.cpu_count() or 1
        self.timeout = check_timeout(timeout)
        self.start_method = start_method
        self._ctx = multiprocessing.get_context(start_method)
        if start_method == "forkserver":  # imported once in the server, not in every worker
            self._ctx.set_forkserver_preload(["ggp_agents.evaluation.parallel", "ggp_envs"])
        self._per_worker = chunks_per_worker(task)
        self._workers: list[_Worker | None] = [None] * self.workers
        self.retries = 0  # evaluations tried again (in a worker, or a chunk whose worker was lost) since the backend was made
        self._finalizer = weakref.finalize(self, _shutdown_workers, self._workers)
        self._start_missing()

    @property
    def processes(self) -> list:
        """The pool's worker processes (``multiprocessing.Process``), for monitoring or signals."""
        return [w.process for w in self._workers if w is not None]

    def _start_missing(self) -> None:
        for i, w in enumerate(self._workers):
            if w is None:
                self._workers[i] = _Worker(self._ctx, self.task)

    def evaluate(self, networks: list[Network], seeds: list[int]) -> EvalResult:
        if not self._finalizer.alive:
            raise RuntimeError("this ProcessBackend is closed")
        networks, seeds = list(networks), [int(s) for s in seeds]
        fitnesses, steps = np.empty(len(networks)), 0
        pending = chunks(len(networks), self.workers, self._per_worker)
        self._start_missing()
        workers = self._workers
        try:
            while pending or any(w.job is not None for w in workers):
                for i, w in enumerate(workers):
                    if w.job is None and pending:
                        workers[i] = w = self._send(i, pending.popleft(), networks, seeds, pending)
                busy = [w for w in workers if w.job is not None]
                if not busy:
                    continue
                left = None if self.timeout is None else max(0.0, min(w.deadline for w in busy) - time.monotonic())
                budget = time_left()  # the run's time budget: past it, OutOfTime (the busy workers are stopped below)
                left = budget if left is None else left if budget is None else min(left, budget)
                ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy], timeout=left))
                for w in busy:
                    if w.conn not in ready and w.process.sentinel not in ready:
                        if self.timeout is not None and time.monotonic() >= w.deadline:
                            self._lost(workers.index(w), pending, timed_out=True)
                        continue
                    try:
                        if not w.conn.poll():
                            raise EOFError
                        message = w.conn.recv()
                    except (EOFError, OSError):
                        self._lost(workers.index(w), pending)
                        continue
                    if message[0] == "ready":
                        w.ready = True
                        if message[1] is not None:
                            raise EvaluationError(f"a worker process cannot make {self.task.env_id}: {message[1]}{_FRESH_PROCESS}")
                        continue
                    _, first, reply = message
                    indices, _ = w.job
                    assert first == indices[0], "a worker answered for another chunk"
                    w.job = None
                    if reply[0] != "ok":
                        raise_reply(reply)
                    fitnesses[list(indices)] = reply[1]
                    steps += reply[2]
                    self.retries += reply[3]
        finally:
            # after an error, Ctrl-C or the time budget's end, the workers still busy are stopped (and restarted by the
            # next evaluate), so no stale answer can reach a later generation
            for i, w in enumerate(workers):
                if w is not None and w.job is not None:
                    w.kill()
                    workers[i] = None
        return EvalResult(fitnesses, steps)

    def _send(self, i: int, job: tuple, networks, seeds, pending: deque) -> _Worker:
        w = self._workers[i]
        indices, _ = job
        w.job = job
        w.deadline = math.inf if self.timeout is None else time.monotonic() + self.timeout
        try:
            w.conn.send((indices, pack([networks[c] for c in indices]), seeds))
        except OSError:  # it died before taking the job
            self._lost(i, pending)
        return self._workers[i]

    def _lost(self, i: int, pending: deque, timed_out: bool = False) -> None:
        """Worker ``i`` died (or passed the timeout) during its job: replace it; retry the job's
        candidates one by one, once."""
        w = self._workers[i]
        indices, retry = w.job
        w.job = None
        code = w.kill()
        what = f"took longer than timeout={self.timeout:g} s and was stopped" if timed_out else f"died (exit code {code})"
        if not w.ready and not timed_out:  # it died before it could evaluate anything: a replacement would too
            self._workers[i] = None  # started again by the next evaluate
            raise EvaluationError(
                f"a worker process for {self.task.env_id} exited while starting (exit code {code}), before evaluating "
                f"anything: making the env crashed it, or (the {self.start_method!r} start method imports the main "
                "module again in each worker) a script lacks an `if __name__ == \"__main__\":` guard. "
                "Its traceback, if any, is printed above."
            )
        self._workers[i] = _Worker(self._ctx, self.task)
        if retry:
            hint = "; a step that never returns (or a far too small timeout) does this" if timed_out else ""
            raise EvaluationError(f"evaluating candidate {indices[0]} on {self.task.env_id} failed twice: its worker process {what}{hint}")
        self.retries += 1
        pending.extendleft(((c,), True) for c in reversed(indices))

    def close(self) -> None:
        """Stop the worker processes (idempotent)."""
        self._finalizer()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
