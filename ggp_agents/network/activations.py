"""Activation functions by name, on numpy arrays, each taking ``out=`` to work in place."""

from __future__ import annotations

import numpy as np

__all__ = ["ACTIVATIONS", "TANH_SIGMOIDS", "check_activation"]


# Sigmoids are written through tanh, 1 / (1 + exp(-z)) = (1 + tanh(z / 2)) / 2: the same function,
# with no overflow for large |z| and no clipping (np.clip costs more than the rest on small arrays).
# Every activation takes ``out=`` (which may be ``x`` itself) to work in place.
def _neat_sigmoid(x, out=None):
    # The NEAT paper's steepened sigmoid 1 / (1 + exp(-4.9 x)), as 0.5 + 0.5 * tanh(2.45 x) in
    # place on one array (the same roundings, fewer allocations).
    y = np.asarray(np.multiply(x, 2.45, out=out))  # (a 0-d array for a number)
    np.tanh(y, out=y)
    y *= 0.5
    y += 0.5
    return y


def _sigmoid(x, out=None):
    y = np.asarray(np.multiply(x, 0.5, out=out))
    np.tanh(y, out=y)
    y *= 0.5
    y += 0.5
    return y


def _identity(x, out=None):
    if out is None or out is x:
        return x
    np.copyto(out, x)
    return out


#: Activation functions by name. ``neat_sigmoid`` is the NEAT paper's slope-4.9 sigmoid.
ACTIVATIONS = {
    "neat_sigmoid": _neat_sigmoid,
    "sigmoid": _sigmoid,
    "tanh": lambda x, out=None: np.tanh(x, out=out),
    "relu": lambda x, out=None: np.maximum(x, 0.0, out=out),
    "identity": _identity,
    "clamped": lambda x, out=None: np.clip(x, -1.0, 1.0, out=out),
}


#: The sigmoids written through tanh, by name: the slope ``a`` of ``0.5 + 0.5 * tanh(a * x)``, computed as
#: above (``x * a``, numpy's ``np.tanh`` in place, ``* 0.5``, ``+ 0.5``). A compiled forward pass does the
#: multiplications and the addition in its kernels, the same roundings, and leaves only ``np.tanh`` to numpy.
TANH_SIGMOIDS = {"neat_sigmoid": 2.45, "sigmoid": 0.5}


def check_activation(name: str, field_name: str = "activation") -> str:
    if name not in ACTIVATIONS:
        raise ValueError(f"invalid {field_name}={name!r}: expected one of {', '.join(sorted(ACTIVATIONS))}")
    return name
