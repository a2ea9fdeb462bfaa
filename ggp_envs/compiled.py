"""Optional compiled kernels (numba), and the switch that turns them off.

Some hot loops (a batched game's step, a batched network's weighted sums) cost far more in numpy's
per-call overhead than in arithmetic when the arrays are small. Where numba is installed (the
``ggp`` package depends on it on the platforms it has wheels for), those loops run as numba
kernels; without it, the same numpy code as before runs. Both give the same floats, bit for bit:
a kernel does only ``+ - * /``, comparisons and float64 -> float32 casts, each rounded once
and in the numpy code's order (no ``fastmath``, so no fused multiply-adds and no reordering),
and never computes a transcendental function (numpy's ``tanh`` and ``exp`` on arrays are SIMD
code that differs from libm's, which numba would call). The tests run every such path with the
kernels on and off.

:func:`kernel` compiles a function the first time it is asked for (numba is imported only then),
caching the machine code on disk (``cache=True``: a later process loads it in milliseconds).
:func:`helper` marks a function that kernels call (it stays a plain Python function until a kernel
that calls it is compiled, when the caller's module name for it is bound to its compiled form).
:data:`ENABLED` says whether kernels are used: False without numba or with the environment
variable ``GGP_NUMBA=0``; tests and benchmarks may set it (objects read it when they are made).
"""

from __future__ import annotations

import importlib.util
import os

__all__ = ["ENABLED", "helper", "kernel"]

#: Whether objects made from now on use compiled kernels (see the module docstring).
ENABLED = importlib.util.find_spec("numba") is not None and os.environ.get("GGP_NUMBA", "1") != "0"

_compiled: dict = {}  # function -> its numba dispatcher


def helper(fn):
    """Mark ``fn`` as a function that kernels call (see the module docstring); returns ``fn``."""
    fn.compiled_helper = True
    return fn


def kernel(fn):
    """``fn`` compiled by ``numba.njit(cache=True)`` (made once per process; numba needed), with the
    :func:`helper` functions it calls bound to their compiled forms in its module."""
    dispatcher = _compiled.get(fn)
    if dispatcher is None:
        try:
            import numba
        except ImportError as e:  # installed but not importable (e.g. a NumPy it does not support)
            raise ImportError(f"numba is installed but does not import ({e}); reinstall it, or set GGP_NUMBA=0 to run "
                              "the numpy code instead") from e

        names = fn.__globals__
        for name in fn.__code__.co_names:
            helper_fn = names.get(name)
            if getattr(helper_fn, "compiled_helper", False) and not hasattr(helper_fn, "py_func"):  # not compiled yet
                names[name] = kernel(names[name])
        dispatcher = _compiled[fn] = numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
    return dispatcher
