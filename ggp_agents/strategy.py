"""The ask/tell contract every algorithm keeps, and the bookkeeping they share.

>>> strategy = SomeStrategy(config, n_inputs=2, n_outputs=1, seed=0)   # doctest: +SKIP
>>> while strategy.best_fitness < 3.9:                                    # doctest: +SKIP
...     candidates = strategy.ask()
...     fitnesses = [evaluate(strategy.network(c)) for c in candidates]
...     metrics = strategy.tell(fitnesses)

A strategy never sees an environment: it proposes candidates, turns each into a
:class:`~ggp_agents.network.Network` and learns from the fitnesses it is told (higher is better).
It owns one ``numpy.random.Generator`` seeded from ``seed``; every random draw comes from it.
Its whole state is plain data (:meth:`Strategy.state_dict`), so a run can be saved and resumed
exactly. ``tests/agents/test_strategy_contract.py`` checks every algorithm against this contract.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from numbers import Real
from typing import Any, Sequence

import numpy as np

from ggp_agents.config import Config
from ggp_agents.network import Network

__all__ = ["Strategy", "check_fitnesses"]


def check_fitnesses(fitnesses: Sequence[Any], expected: int) -> np.ndarray:
    """``fitnesses`` as a float array of length ``expected``; TypeError or ValueError otherwise.

    NaN is allowed (a failed evaluation) and ranks below every number; infinities are allowed.
    """
    if isinstance(fitnesses, (str, bytes)) or not hasattr(fitnesses, "__len__"):
        raise TypeError(f"tell() takes a sequence of {expected} numbers, got {type(fitnesses).__name__}")
    if len(fitnesses) != expected:
        raise ValueError(f"tell() got {len(fitnesses)} fitnesses for {expected} candidates from ask()")
    for i, f in enumerate(fitnesses):
        if isinstance(f, bool) or not isinstance(f, (Real, np.integer, np.floating)):
            raise TypeError(f"fitness {i} is {f!r} ({type(f).__name__}); fitnesses must be real numbers")
    return np.asarray(fitnesses, dtype=np.float64)


class Strategy(ABC):
    """Base of every algorithm: the checks, the generation counter, best-so-far and the run's generator.

    **Constructing.** Every algorithm takes ``(config=None, n_inputs, n_outputs, seed=0)``:
    ``config`` is an instance of the algorithm's :attr:`config_class`, or None for its defaults
    (anything else is a ``TypeError`` naming that class); ``n_inputs`` and ``n_outputs``, the
    network's width, are required (a missing one is a ``TypeError``, as Python's own; their
    default None only marks "missing", since a required parameter cannot follow ``config=None``);
    a bad ``n_inputs``, ``n_outputs`` or ``seed`` is a ``ValueError`` giving the valid range.

    **Telling.** :meth:`tell` takes one real number per candidate of the last :meth:`ask` (a
    ``RuntimeError`` before any ask, a ``ValueError`` for the wrong count, a ``TypeError`` for a
    non-number; NaN marks a failed evaluation and never becomes :attr:`best`) and returns the
    generation's *metrics*: a JSON-ready dict about the generation just told. Every algorithm's
    dict has these keys (an algorithm may add its own, documented in its class):

    * ``"species"``: how many species the told candidates were in, or None for an algorithm
      without species;
    * ``"species_sizes"``: ``{str(species key): members}`` over those species, or None.

    A metric an algorithm lacks is None, never absent, so a log row can take the dict as it is.

    **Subclassing.** Set :attr:`name` and :attr:`config_class`, and implement :meth:`_ask`,
    :meth:`_tell` (returning the algorithm's metrics), :meth:`network` and the plain-data
    ``_state``/``_load_state`` and ``candidate_to_data``/``candidate_from_data`` pairs; the
    base class does the checks and the bookkeeping once.
    """

    #: Name used in files and on the command line ("neat", "cne").
    name: str = ""
    #: The algorithm's config dataclass; ``config=None`` means ``config_class()``.
    config_class: type[Config]

    def __init__(self, config=None, n_inputs: int | None = None, n_outputs: int | None = None, seed: int = 0):
        cls = type(self).__name__
        expected = self.config_class.__name__
        if config is None:
            config = self.config_class()
        elif not isinstance(config, self.config_class):
            raise TypeError(
                f"{cls} takes a {expected} or None (its defaults), got {type(config).__name__}: "
                f"build one with {expected}(...), {expected}.from_dict(fields) or {expected}.load(path)"
            )
        for field_name, value in (("n_inputs", n_inputs), ("n_outputs", n_outputs)):
            if value is None:
                raise TypeError(f"{cls}() missing required argument {field_name!r}: an integer >= 1, the network's width")
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"invalid {field_name}={value!r}: expected an integer >= 1")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"invalid seed={seed!r}: expected an integer >= 0")
        self.config = config
        self.n_inputs = int(n_inputs)
        self.n_outputs = int(n_outputs)
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.generation = 0
        self.best = None
        self.best_fitness = -math.inf
        self._pending: list | None = None

    # ------------------------------------------------------------- the contract
    def ask(self) -> list:
        """The candidates of the current generation (the same list until :meth:`tell`)."""
        if self._pending is None:
            self._pending = list(self._ask())
        return self._pending

    def tell(self, fitnesses: Sequence[float]) -> dict[str, Any]:
        """Learn from one fitness per candidate of the last :meth:`ask`; starts the next generation.

        Returns the metrics of the generation just told (see the class docstring for the keys).
        """
        if self._pending is None:
            raise RuntimeError("tell() was called before ask(): ask for the generation's candidates first")
        f = check_fitnesses(fitnesses, len(self._pending))
        finite = np.where(np.isnan(f), -np.inf, f)
        i = int(np.argmax(finite))
        if not np.isnan(f[i]) and finite[i] > self.best_fitness:
            self.best_fitness = float(f[i])
            self.best = self._copy_candidate(self._pending[i])
        candidates, self._pending = self._pending, None
        metrics = {"species": None, "species_sizes": None, **self._tell(candidates, finite)}
        self.generation += 1
        return metrics

    @abstractmethod
    def network(self, candidate) -> Network:
        """Compile ``candidate`` (pure: the candidate is not changed)."""

    # --------------------------------------------------------------- subclass API
    @abstractmethod
    def _ask(self) -> list:
        ...

    @abstractmethod
    def _tell(self, candidates: list, fitnesses: np.ndarray) -> dict[str, Any]:
        """Breed the next generation; return the algorithm's metrics of this one (may be empty).

        ``fitnesses`` are floats with NaN already replaced by ``-inf``.
        """

    def _copy_candidate(self, candidate):
        return candidate.copy()

    @abstractmethod
    def _state(self) -> dict:
        """Algorithm state as plain data (lists, dicts, numbers, strings)."""

    @abstractmethod
    def _load_state(self, state: dict) -> None:
        ...

    @abstractmethod
    def candidate_to_data(self, candidate) -> Any:
        """A candidate as plain data."""

    @abstractmethod
    def candidate_from_data(self, data) -> Any:
        ...

    def start_from(self, state: dict) -> None:
        """Start this new strategy from the candidates of another run's ``state`` (a :meth:`state_dict`
        of the same algorithm, network sizes and population size): a staged curriculum, or a
        population carried over to a related env.

        What the candidates are carries over (for NEAT also its species, their representatives, the
        compatibility threshold and the innovation numbers); what was measured does not, since a
        fitness on another env is another measure: generation 0, no best, and the algorithm's
        fitness history (NEAT's species' best fitness and stagnation clock) starts afresh. The
        strategy keeps its own seed and generator, so two runs from one population with other
        seeds differ. A ``RuntimeError`` once the strategy has asked for its first generation.
        """
        if self.generation or self._pending is not None:
            raise RuntimeError("start_from() starts a new strategy: call it before the first ask()")
        seed, rng_state = self.seed, self.rng.bit_generator.state
        self.load_state_dict(state)
        self.seed, self.generation, self.best, self.best_fitness, self._pending = seed, 0, None, -math.inf, None
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = rng_state
        self._start_afresh()

    def _start_afresh(self) -> None:
        """After :meth:`start_from` loaded another run's state: forget what it measured (the base
        class has reset the generation and the best; an algorithm resets its own history here)."""
        return None  # an algorithm without a fitness history of its own (CNE) has nothing to reset

    # --------------------------------------------------------------- plain data
    def state_dict(self) -> dict:
        """Everything needed to continue exactly: JSON-ready plain data."""
        return {
            "algorithm": self.name,
            "n_inputs": self.n_inputs,
            "n_outputs": self.n_outputs,
            "seed": self.seed,
            "generation": self.generation,
            "rng": self.rng.bit_generator.state,
            "best": None if self.best is None else self.candidate_to_data(self.best),
            "best_fitness": None if self.best is None else self.best_fitness,
            "pending": None if self._pending is None else [self.candidate_to_data(c) for c in self._pending],
            "algorithm_state": self._state(),
        }

    def load_state_dict(self, state: dict) -> None:
        """Restore a :meth:`state_dict` taken from a strategy of the same class and config."""
        if state.get("algorithm") != self.name:
            raise ValueError(f"state is for algorithm {state.get('algorithm')!r}, not {self.name!r}")
        if (state["n_inputs"], state["n_outputs"]) != (self.n_inputs, self.n_outputs):
            raise ValueError(
                f"state is for {state['n_inputs']} inputs and {state['n_outputs']} outputs, "
                f"this strategy has {self.n_inputs} and {self.n_outputs}"
            )
        self.seed = int(state["seed"])
        self.generation = int(state["generation"])
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = state["rng"]
        self.best = None if state["best"] is None else self.candidate_from_data(state["best"])
        self.best_fitness = -math.inf if state["best_fitness"] is None else float(state["best_fitness"])
        self._load_state(state["algorithm_state"])
        pending = state.get("pending")
        self._pending = None if pending is None else [self.candidate_from_data(c) for c in pending]
