"""Memory a run will need, estimated before anything is allocated, and the refusal past a limit.

An image observation such as Box(0, 255, (210, 160, 3)) has 100,800 inputs: NEAT's minimal start
connects each to each output, so 150 genomes of 6 outputs hold 90 million connection genes, about
38 GB; without a check the kernel kills the run after a minute of swapping. :func:`check_memory`
refuses such a run at once with the estimate, the limit and what to do.

The estimates are peak bytes measured with ``tracemalloc`` over a generation (ask, compile, tell,
ask) on this code: NEAT about 420 bytes per connection gene of the minimal start per genome (the
gene dicts and tuples, the compiled networks, the distance table), CNE about 31 bytes per weight
per individual (parents, offspring and compiled networks). Both are rounded up.
"""

from __future__ import annotations

__all__ = ["NEAT_BYTES_PER_GENE", "CNE_BYTES_PER_WEIGHT", "MemoryLimitError", "estimate_bytes", "check_memory"]

NEAT_BYTES_PER_GENE = 450
CNE_BYTES_PER_WEIGHT = 32


class MemoryLimitError(ValueError):
    """A run whose estimated memory exceeds ``TrainConfig.memory_limit_gb``."""


def _cne_weights(cfg, n_inputs: int, n_outputs: int) -> int:
    sizes = [n_inputs, *cfg.hidden_sizes, n_outputs]
    weights = 0
    for k in range(1, len(sizes)):
        context = sizes[k] if getattr(cfg, "recurrent", False) and k < len(sizes) - 1 else 0
        weights += (sizes[k - 1] + context + 1) * sizes[k]
    return weights


def estimate_bytes(algorithm: str, cfg, n_inputs: int, n_outputs: int) -> int:
    """Peak bytes of a generation of ``algorithm`` with config ``cfg`` at the start of a run."""
    if algorithm == "neat":
        genes = n_inputs * n_outputs + n_outputs  # the minimal start: every input to every output, plus the biases
        return NEAT_BYTES_PER_GENE * cfg.pop_size * genes
    if algorithm == "cne":
        return CNE_BYTES_PER_WEIGHT * cfg.pop_size * _cne_weights(cfg, n_inputs, n_outputs)
    raise ValueError(f"unknown algorithm {algorithm!r}: expected 'neat' or 'cne'")


def _gb(n: float) -> str:
    return f"{n / 1e9:,.1f} GB" if n >= 1e8 else f"{n / 1e6:,.1f} MB"


def check_memory(algorithm: str, cfg, n_inputs: int, n_outputs: int, limit_gb: float, env_id: str) -> int:
    """The estimate of :func:`estimate_bytes`; a :class:`MemoryLimitError` when it exceeds ``limit_gb``."""
    need = estimate_bytes(algorithm, cfg, n_inputs, n_outputs)
    if need > limit_gb * 1e9:
        raise MemoryLimitError(
            f"{algorithm.upper()} on {env_id} would need about {_gb(need)} ({n_inputs:,} inputs, {n_outputs:,} outputs, "
            f"population {cfg.pop_size:,}), above the memory limit of {limit_gb:g} GB: give the env a smaller observation "
            "(a state vector, or a wrapper such as gymnasium.wrappers.ResizeObservation and GrayscaleObservation), a smaller "
            "population, or raise the limit (--memory-limit GB, TrainConfig.memory_limit_gb) if the machine has the memory"
        )
    return need
