"""Small benchmark problems that map a compiled network to a fitness (no environment needed)."""

from ggp_agents.problems.xor import XOR_INPUTS, XOR_TARGETS, solve_xor, xor_fitness, xor_solved

__all__ = ["XOR_INPUTS", "XOR_TARGETS", "solve_xor", "xor_fitness", "xor_solved"]
