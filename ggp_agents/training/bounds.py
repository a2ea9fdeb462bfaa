"""Memory a run will need, estimated before anything is allocated, and the refusal past a limit.

An image observation such as Box(0, 255, (210, 160, 3)) has 100,800 inputs: NEAT's minimal start
connects each to each output, so 150 genomes of 6 outputs hold 90 million connection genes, about
38 GB; without a check the kernel kills the run after a minute of swapping. :func:`check_memory`
refuses such a run at once with the estimate, the limit and what to do.

The estimates are peak bytes measured with ``tracemalloc`` over a generation (ask, compile, tell,
ask) on this code: NEAT about 420 bytes per connection gene of the minimal start per genome (the
gene dicts and tuples, the compiled networks, the distance table), CNE about 31 bytes per weight
per individual (parents, offspring and compiled networks). Both are rounded up. Each of a
generation's episodes (population x ``episodes``) adds :data:`EPISODE_BYTES` of bookkeeping (24
bytes measured for :class:`~ggp_agents.evaluation.rollout.Episodes`, the rest for the batched
backend's per-episode arrays), so a huge population times huge episode counts is refused too.

:func:`check_workers` warns when a process pool has more workers than the machine has CPUs.
"""

from __future__ import annotations

import os
import warnings

__all__ = [
    "CNE_BYTES_PER_WEIGHT", "EPISODE_BYTES", "NEAT_BYTES_PER_GENE", "BoundsWarning", "MemoryLimitError", "check_memory", "check_workers",
    "check_workers_backend",
    "estimate_bytes",
]

NEAT_BYTES_PER_GENE = 450
CNE_BYTES_PER_WEIGHT = 32
EPISODE_BYTES = 64


class BoundsWarning(UserWarning):
    """A setting that works but is unlikely to be what the user wants (more workers than CPUs)."""


class MemoryLimitError(ValueError):
    """A run whose estimated memory exceeds ``TrainConfig.memory_limit_gb``."""


def _cne_weights(cfg, n_inputs: int, n_outputs: int) -> int:
    sizes = [n_inputs, *cfg.hidden_sizes, n_outputs]
    weights = 0
    for k in range(1, len(sizes)):
        context = sizes[k] if getattr(cfg, "recurrent", False) and k < len(sizes) - 1 else 0
        weights += (sizes[k - 1] + context + 1) * sizes[k]
    return weights


def estimate_bytes(algorithm: str, cfg, n_inputs: int, n_outputs: int, episodes: int = 0) -> int:
    """Peak bytes of a generation of ``algorithm`` with config ``cfg`` at the start of a run, each
    candidate playing ``episodes`` episodes."""
    rows = EPISODE_BYTES * cfg.pop_size * episodes
    if algorithm == "neat":
        genes = n_inputs * n_outputs + n_outputs  # the minimal start: every input to every output, plus the biases
        return NEAT_BYTES_PER_GENE * cfg.pop_size * genes + rows
    if algorithm == "cne":
        return CNE_BYTES_PER_WEIGHT * cfg.pop_size * _cne_weights(cfg, n_inputs, n_outputs) + rows
    raise ValueError(f"unknown algorithm {algorithm!r}: expected 'neat' or 'cne'")


def _gb(n: float) -> str:
    return f"{n / 1e9:,.1f} GB" if n >= 1e8 else f"{n / 1e6:,.1f} MB"


def check_memory(algorithm: str, cfg, n_inputs: int, n_outputs: int, limit_gb: float, env_id: str, episodes: int = 0) -> int:
    """The estimate of :func:`estimate_bytes`; a :class:`MemoryLimitError` when it exceeds ``limit_gb``."""
    need = estimate_bytes(algorithm, cfg, n_inputs, n_outputs, episodes)
    if need > limit_gb * 1e9:
        raise MemoryLimitError(
            f"{algorithm.upper()} on {env_id} would need about {_gb(need)} ({n_inputs:,} inputs, {n_outputs:,} outputs, "
            f"population {cfg.pop_size:,}, {episodes:,} episodes each), above the memory limit of {limit_gb:g} GB: give the env a "
            "smaller observation (a state vector, or a wrapper such as gymnasium.wrappers.ResizeObservation and GrayscaleObservation), "
            "a smaller population or fewer episodes, or raise the limit (--memory-limit GB, TrainConfig.memory_limit_gb) if the "
            "machine has the memory"
        )
    return need


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity where the platform has one)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def check_workers(backend: str, workers: int | None) -> None:
    """A :class:`BoundsWarning` when a ``process`` pool of ``workers`` has more workers than this
    machine's CPUs. Not refused: the result is the same on any number of workers (only the
    speed and the memory change), and more workers than CPUs can pay where env steps wait on
    something else; but on a busy machine it mostly costs memory (a process and an env each)."""
    cpus = usable_cpus()
    if backend == "process" and workers is not None and workers > cpus:
        warnings.warn(
            f"workers={workers} but this machine has {cpus} CPU{'s' if cpus > 1 else ''}: more worker processes than CPUs, each "
            f"with its own env, make the run no faster; --workers {cpus} or fewer (or leave it unset) uses every CPU",
            BoundsWarning, stacklevel=3,
        )


def check_workers_backend(backend: str, workers: int | None) -> None:
    """A ValueError when ``workers`` is set for a backend that has none (``serial``, ``batched``: they
    evaluate in this process); ``train`` and ``ggp train`` both ask it (resume takes an old run's setting)."""
    if workers is not None and backend in ("serial", "batched"):
        raise ValueError(f"workers={workers} is for the process and ray backends (and auto, which may choose process); the "
                         f"{backend} backend evaluates in this process: leave workers unset, or choose backend='process'")
