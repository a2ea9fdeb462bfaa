"""Neuroevolution for any Gymnasium environment: NEAT and conventional neuroevolution (CNE)."""

__version__ = "0.1.0"
