"""The XOR benchmark of the NEAT paper (Stanley & Miikkulainen 2002, section 4.1).

Two inputs in {0, 1}, one output that should be their exclusive or. The fitness is the one
neat-python's example uses: 4 minus the sum of squared errors over the four cases, so a perfect
network scores 4. A network *solves* XOR when every output is on the right side of 0.5.

>>> from ggp_agents.problems.xor import solve_xor                      # doctest: +SKIP
>>> solved, generations, evaluations = solve_xor(NEAT(n_inputs=2, n_outputs=1, seed=0), 150)  # doctest: +SKIP
"""

from __future__ import annotations

import numpy as np

from ggp_agents.network import Network, stack

__all__ = ["XOR_INPUTS", "XOR_TARGETS", "evaluate_xor", "xor_fitness", "xor_solved", "solve_xor"]

#: The four cases, one per row.
XOR_INPUTS = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]])
#: The wanted output of each case.
XOR_TARGETS = np.array([0.0, 1.0, 1.0, 0.0])


def _outputs(network: Network) -> np.ndarray:
    if network.n_inputs != 2 or network.n_outputs != 1:
        raise ValueError(
            f"XOR needs a network with 2 inputs and 1 output, got {network.n_inputs} inputs and {network.n_outputs} outputs"
        )
    return network.activate_batch(XOR_INPUTS)[:, 0]


def xor_fitness(network: Network) -> float:
    """4 minus the sum of squared errors over the four cases (4 is perfect)."""
    out = _outputs(network)
    return float(4.0 - np.sum((out - XOR_TARGETS) ** 2))


def xor_solved(network: Network) -> bool:
    """True when all four outputs are on the right side of 0.5."""
    out = _outputs(network)
    return bool(np.all((out > 0.5) == (XOR_TARGETS > 0.5)))


def evaluate_xor(networks: list[Network]) -> tuple[list[float], list[bool]]:
    """:func:`xor_fitness` and :func:`xor_solved` of every network, in one batched forward pass
    (:func:`~ggp_agents.network.stack`, which gives each network's own outputs bit for bit)."""
    _outputs(networks[0])  # checks the network's shape
    batch = stack(networks)  # a recurrent network sees each pattern from its initial state
    out = batch.activate(np.broadcast_to(XOR_INPUTS, (len(networks), 4, 2)), batch.initial_state(len(networks) * 4))[:, :, 0]
    fitnesses = (4.0 - np.sum((out - XOR_TARGETS) ** 2, axis=1)).tolist()
    return fitnesses, np.all((out > 0.5) == (XOR_TARGETS > 0.5), axis=1).tolist()


def solve_xor(strategy, max_generations: int, on_generation=None) -> tuple[bool, int, int]:
    """Run ``strategy`` on XOR until a candidate solves it or ``max_generations`` pass.

    Returns ``(solved, generations, evaluations)``: ``generations`` counts the generations
    evaluated, including the one holding the first solver; ``evaluations`` counts every network
    evaluated, the whole of the solving generation included (the paper's 4,755 evaluations for
    32 generations of 150 count whole generations too). The solving generation is also told
    to the strategy, so ``strategy.best`` is at least as fit as that solver afterwards.

    A generation is evaluated in one batched forward pass (:func:`evaluate_xor`).
    ``on_generation(networks, fitnesses, metrics)``, when given, is called after each ``tell``
    with what ``tell`` returned (``benchmarks/xor.py --out`` logs the run with it).
    """
    if isinstance(max_generations, bool) or not isinstance(max_generations, (int, np.integer)) or max_generations < 1:
        raise ValueError(f"invalid max_generations={max_generations!r}: expected an integer >= 1")
    evaluations = 0
    for generation in range(1, int(max_generations) + 1):
        candidates = strategy.ask()
        networks = [strategy.network(c) for c in candidates]
        fitnesses, solved = evaluate_xor(networks)
        evaluations += len(candidates)
        metrics = strategy.tell(fitnesses)
        if on_generation is not None:
            on_generation(networks, fitnesses, metrics)
        if any(solved):
            return True, generation, evaluations
    return False, int(max_generations), evaluations
