"""Imports a user agreed to: a ``"module:Id"`` env id read from a file imports nothing unasked.

An env id ``"module:Id"`` makes ggp import ``module`` before it looks ``Id`` up, which runs that
module's code. Typed on the command line (``ggp train mypkg:MyEnv-v0``) that is the user's choice;
read from a file (champion.json, config.json), it would run whatever module the file names, such
as one shipped beside a downloaded champion. So an env id from a file is refused
(:class:`ImportRefused`) unless its module is

- ggp's own (``ggp_envs``, ``ggp_agents``),
- already imported in this process (importing it again runs nothing),
- named with ``--allow-import MODULE`` on the command line (:func:`allow_imports`), or
- listed in the environment variable ``GGP_ALLOW_IMPORT`` (comma-separated).

Naming a package allows its submodules (``--allow-import mypkg`` allows ``mypkg.envs:Id``).
"""

from __future__ import annotations

import os
import sys

__all__ = ["ENV_VAR", "ImportRefused", "allow_imports", "check_env_id", "is_allowed"]

ENV_VAR = "GGP_ALLOW_IMPORT"
#: ggp's own packages: always allowed.
OWN = ("ggp_envs", "ggp_agents")

_allowed: set[str] = set()  # named on the command line (allow_imports)


class ImportRefused(ValueError):
    """A file names an env id whose module the user has not allowed."""


def allow_imports(modules) -> None:
    """Allow ``modules`` (names, as ``--allow-import`` gives them) for the rest of this process."""
    _allowed.update(m.strip() for m in modules or () if m and m.strip())


def _named() -> set[str]:
    return _allowed | {m.strip() for m in os.environ.get(ENV_VAR, "").split(",") if m.strip()}


def is_allowed(module: str) -> bool:
    """Whether importing ``module`` for an env id read from a file is allowed (module docstring)."""
    parts = module.split(".")
    prefixes = {".".join(parts[: i + 1]) for i in range(len(parts))}
    return parts[0] in OWN or module in sys.modules or bool(prefixes & _named())


def check_env_id(env_id, source) -> None:
    """Refuse ``env_id``, read from the file ``source``, if it imports a module not allowed."""
    if not isinstance(env_id, str) or ":" not in env_id:
        return
    module = env_id.split(":", 1)[0]
    if not is_allowed(module):
        raise ImportRefused(
            f"{source} names the env id {env_id!r}, which would import and run the module {module!r}; ggp imports "
            f"only modules you allow. If you trust it, pass --allow-import {module} (or set {ENV_VAR}={module})"
        )
