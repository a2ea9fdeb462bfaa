"""NEAT (Stanley & Miikkulainen 2002): where each part of the algorithm lives.

* :mod:`~ggp_agents.neat.config` - :class:`NEATConfig`, every setting with the paper's defaults;
* :mod:`~ggp_agents.neat.genome` - node and connection genes, mutation, crossover (gene
  alignment), compatibility distance, compiling a genome to a :class:`~ggp_agents.network.Network`;
* :mod:`~ggp_agents.neat.innovation` - historical markings;
* :mod:`~ggp_agents.neat.species` - speciation, explicit fitness sharing, stagnation;
* :mod:`~ggp_agents.neat.strategy` - :class:`NEAT`, the ask/tell strategy tying them together.
"""

from ggp_agents.neat.config import NEATConfig
from ggp_agents.neat.genome import Genome
from ggp_agents.neat.strategy import NEAT

__all__ = ["NEAT", "NEATConfig", "Genome"]
