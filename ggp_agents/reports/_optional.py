"""Imports of the optional ``report`` extra, failing with an error that names the extra."""

from __future__ import annotations

import importlib

EXTRA = "pip install 'ggp[report]'"


def require(module: str, what: str):
    """``importlib.import_module(module)``, or an ImportError saying how to install it."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(f"{what} needs the package {module.split('.')[0]!r}: {EXTRA} (missing: {e.name or module})") from e
