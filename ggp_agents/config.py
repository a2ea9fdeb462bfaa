"""Validated dataclass configs, saved to and loaded from TOML or JSON.

Declare a config as a frozen dataclass whose fields use :func:`option`::

    @dataclass(frozen=True)
    class MyConfig(Config):
        pop_size: int = option(150, "candidates per generation", low=2)
        rate: float = option(0.5, "probability of a mutation", low=0.0, high=1.0)
        activation: str = option("tanh", "hidden activation", choices=("tanh", "relu"))

Every field has a default and a one-line doc; construction checks types, ranges and choices and
raises ``ValueError`` naming the field, the value and what is valid. No field is mandatory in a
file: missing keys keep their defaults, unknown keys are an error that lists the known ones.
"""

from __future__ import annotations

import dataclasses
import json
import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["Config", "option", "atomic_write_text", "decode_nonfinite", "loads_checked", "read_json_object", "strict_dumps"]

#: How a non-finite float is written in ggp's files (strict JSON has no NaN or Infinity); on reading,
#: these three strings, and the bare tokens older files hold, become floats again (float() reads them too).
NONFINITE = {"NaN": float("nan"), "Infinity": float("inf"), "-Infinity": float("-inf")}
#: The deepest nesting a file ggp reads may have (ggp writes a few levels; deeper is not ggp's file).
MAX_DEPTH = 200


def option(default, doc: str, *, low=None, high=None, choices=None, low_open: bool = False):
    """A config field: default, one-line doc, and optional bounds (inclusive) or choices."""
    meta = {"doc": doc, "low": low, "high": high, "choices": choices, "low_open": low_open}
    if isinstance(default, (list, dict)):
        raise TypeError("use a tuple for sequence defaults (configs are immutable)")
    return dataclasses.field(default=default, metadata=meta)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path`` and rename it over ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        umask = os.umask(0)  # mkstemp makes the file 0600; give it the usual permissions
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _encode_nonfinite(value):
    """``value`` with every non-finite float (numpy's too) as its :data:`NONFINITE` string."""
    if type(value).__module__ == "numpy":  # a numpy scalar or array (env_kwargs from numpy code): its Python value
        value = value.tolist() if hasattr(value, "tolist") else value
    if isinstance(value, float):
        if value != value:
            return "NaN"
        if value in (float("inf"), float("-inf")):
            return "Infinity" if value > 0 else "-Infinity"
        return value
    if isinstance(value, dict):
        return {k: _encode_nonfinite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_encode_nonfinite(v) for v in value]
    return value


def strict_dumps(data, **kwargs) -> str:
    """``json.dumps`` that writes strict JSON: a non-finite float becomes the string ``"NaN"``,
    ``"Infinity"`` or ``"-Infinity"`` (:func:`decode_nonfinite` reads it back), never a bare token.

    Data of plain finite values (a checkpoint, almost always) is dumped as it is: the walk that
    rewrites non-finite floats and numpy values took three quarters of the time of a platformer
    checkpoint (2.8 MB, every generation). Only where ``json`` refuses the data (a non-finite float,
    a numpy integer or bool) is it walked, and then dumped: the same text either way."""
    try:
        return json.dumps(data, allow_nan=False, **kwargs)
    except (ValueError, TypeError):
        return json.dumps(_encode_nonfinite(data), allow_nan=False, **kwargs)


def decode_nonfinite(value):
    """``value`` with the :data:`NONFINITE` strings turned back into floats (the inverse of :func:`strict_dumps`).

    The rule is positional-free: any string exactly ``"NaN"``, ``"Infinity"`` or ``"-Infinity"`` in a
    file ggp wrote is a float, so those three strings are reserved in ggp's files.
    """
    if isinstance(value, str):
        return NONFINITE.get(value, value)
    if isinstance(value, dict):
        return {k: decode_nonfinite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [decode_nonfinite(v) for v in value]
    return value


def _depth(value, limit: int) -> int:
    """How deeply ``value`` nests (lists and objects), counted up to ``limit + 1`` (without recursion)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, (dict, list)):
            deepest = max(deepest, d)
            if deepest > limit:
                return deepest
            stack.extend((c, d + 1) for c in (v.values() if isinstance(v, dict) else v))
    return deepest


def loads_checked(text: str, path, what: str):
    """``json.loads`` of a file's ``text``, its non-finite strings decoded; corrupt, truncated or too
    deeply nested JSON is a ValueError naming ``path``."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"{path} is not a valid {what} (corrupt or truncated JSON: {e})") from None
    except RecursionError:
        raise ValueError(f"{path} is not a valid {what}: its JSON is nested too deeply to read") from None
    if _depth(data, MAX_DEPTH) > MAX_DEPTH:
        raise ValueError(f"{path} is not a valid {what}: its JSON nests more than {MAX_DEPTH} levels deep")
    return decode_nonfinite(data)


def read_json_object(path: str | os.PathLike, what: str, fmt: str | None = None, version: int | tuple[int, ...] | None = None) -> dict:
    """A JSON object read from ``path``; every way it can be wrong is an error that names the file.

    Missing (FileNotFoundError), not UTF-8, corrupt or truncated JSON, not an object, or, when
    ``fmt``/``version`` are given, another ``"format"`` or ``"format_version"`` (ValueError;
    ``version`` may be a tuple of the versions this ggp reads).
    ``what`` names the file in messages (``"champion file"``, ``"run config"``).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"{what} not found: {path}") from None
    except UnicodeDecodeError as e:
        raise ValueError(f"{path} is not a valid {what} (not UTF-8 text: {e})") from None
    except IsADirectoryError:
        raise ValueError(f"{path} is a directory, not a {what}") from None
    data = loads_checked(text, path, what)
    if fmt is not None and (not isinstance(data, dict) or data.get("format") != fmt):
        found = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise ValueError(f"{path} is not a ggp {what}: expected format {fmt!r}, found {found!r}")
    if not isinstance(data, dict):
        raise ValueError(f"{path} is not a valid {what}: expected a JSON object, found {type(data).__name__}")
    versions = (version,) if isinstance(version, int) else version
    if versions is not None and data.get("format_version") not in versions:
        readable = " or ".join(map(str, versions))
        raise ValueError(f"{path} has format_version {data.get('format_version')!r}; this ggp reads version {readable}")
    return data


def _bound(b) -> str:
    """A range's end as a message shows it (large integers with thousands separators)."""
    return f"{b:,}" if isinstance(b, int) and not isinstance(b, bool) else str(b)


def _type_name(annotation) -> str:
    """'int', 'float', 'tuple[int, ...]'... whether or not annotations are postponed."""
    if isinstance(annotation, type):
        return annotation.__name__
    return str(annotation).replace("typing.", "").split("|")[0].strip()


def _type_ok(value, typ: str) -> bool:
    if typ == "int":
        return isinstance(value, int) and not isinstance(value, bool)
    if typ == "float":
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if typ == "bool":
        return isinstance(value, bool)
    if typ == "str":
        return isinstance(value, str)
    if typ.startswith("tuple"):
        return isinstance(value, tuple)
    return True


class Config:
    """Mixin for frozen dataclass configs (see the module docstring)."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            meta = f.metadata
            typ = _type_name(f.type)
            name = f"{type(self).__name__}.{f.name}"
            if value is None and "None" in str(f.type):
                continue  # an optional field left unset
            if typ == "float" and isinstance(value, int) and not isinstance(value, bool):
                object.__setattr__(self, f.name, float(value))
                value = float(value)
            if typ.startswith("tuple") and isinstance(value, list):
                object.__setattr__(self, f.name, tuple(value))
                value = tuple(value)
            if not _type_ok(value, typ):
                raise ValueError(f"invalid {name}={value!r}: expected {typ} ({meta.get('doc', '')})")
            if typ == "tuple[int, ...]":
                high = meta.get("high")
                if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 and (high is None or v <= high) for v in value):
                    what = "integers >= 1" if high is None else f"integers in [1, {_bound(high)}]"
                    raise ValueError(f"invalid {name}={value!r:.200}: expected a tuple of {what} ({meta['doc']})")
                continue
            if meta.get("choices") is not None and value not in meta["choices"]:
                raise ValueError(
                    f"invalid {name}={value!r}: expected one of {', '.join(map(repr, meta['choices']))} ({meta['doc']})"
                )
            low, high = meta.get("low"), meta.get("high")
            if low is not None or high is not None:
                if value != value:  # NaN
                    raise ValueError(f"invalid {name}={value!r}: expected a number ({meta['doc']})")
                too_low = low is not None and (value <= low if meta.get("low_open") else value < low)
                too_high = high is not None and value > high
                if too_low or too_high:
                    lo = "-inf" if low is None else low
                    hi = "inf" if high is None else high
                    bracket = "(" if meta.get("low_open") else "["
                    raise ValueError(f"invalid {name}={value!r}: expected a value in {bracket}{_bound(lo)}, {_bound(hi)}] ({meta['doc']})")

    # --------------------------------------------------------------- plain data
    def to_dict(self) -> dict[str, Any]:
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]):
        if not isinstance(data, dict):
            raise ValueError(f"{cls.__name__} takes a table of fields, got {type(data).__name__}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown {cls.__name__} field(s) {', '.join(unknown)}; known fields: {', '.join(sorted(known))}")
        return cls(**data)

    @classmethod
    def coerce(cls, value, what: str):
        """``value`` as this config: an instance, a dict of fields or a .toml/.json path; ``what``
        names the argument in the error for anything else."""
        if isinstance(value, cls):
            return value
        if isinstance(value, dict):
            return cls.from_dict(value)
        if isinstance(value, (str, os.PathLike)):
            return cls.load(value)
        raise ValueError(f"{what} must be a {cls.__name__}, a dict or a .toml/.json path, got {type(value).__name__}")

    def replace(self, **changes):
        """A copy with ``changes`` applied (validated; unknown names are an error)."""
        return type(self).from_dict({**self.to_dict(), **changes})

    def save(self, path: str | os.PathLike) -> None:
        """Write as JSON (``.json``) or TOML (``.toml``), atomically."""
        path = Path(path)
        if path.suffix == ".json":
            atomic_write_text(path, json.dumps(self.to_dict(), indent=2) + "\n")
        elif path.suffix == ".toml":
            atomic_write_text(path, _to_toml(self.to_dict()))
        else:
            raise ValueError(f"unknown config file type {path.suffix!r}: expected .toml or .json")

    @classmethod
    def load(cls, path: str | os.PathLike):
        """Read a ``.toml`` or ``.json`` file; missing fields keep their defaults."""
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise FileNotFoundError(f"config file not found: {path}") from None
        try:
            if path.suffix == ".json":
                data = json.loads(text)
            elif path.suffix == ".toml":
                import tomllib

                data = tomllib.loads(text)
            else:
                raise ValueError(f"unknown config file type {path.suffix!r}: expected .toml or .json")
        except (json.JSONDecodeError, ValueError) as e:
            if isinstance(e, ValueError) and "config file type" in str(e):
                raise
            raise ValueError(f"{path} is not a valid {path.suffix[1:].upper()} file: {e}") from None
        return cls.from_dict(data)


def _to_toml(d: dict) -> str:
    lines = []
    for key, value in d.items():
        if value is None:
            continue  # TOML has no null: a missing key means the default, so only None defaults round-trip
        lines.append(f"{key} = {json.dumps(value)}")
    return "\n".join(lines) + "\n"
