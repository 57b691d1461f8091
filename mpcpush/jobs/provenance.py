"""What a run's ``summary.json`` records so that it can be reproduced from it alone.

:func:`options_to_dict` writes a job's options dataclass (nested dataclasses included) as JSON
values; :func:`options_from_dict` rebuilds the same dataclass from them, so
``PushOptions.from_dict(summary["options"])`` runs the same simulation again.
:func:`versions` names the packages the numbers came from.
"""

from __future__ import annotations

import dataclasses
import functools
import platform
import sys
import types
import typing
from collections.abc import Mapping
from importlib import metadata
from typing import Any, TypeVar

from mpcpush.errors import ScenarioError

PACKAGES = ("mpcpush", "numpy", "scipy", "mujoco", "placo", "pin", "qpsolvers", "osqp", "daqp",
            "quadprog", "casadi", "matplotlib")
"""The packages whose versions a summary records."""

T = TypeVar("T")


def versions() -> dict[str, str | None]:
    """Python and the installed version of each of :data:`PACKAGES` (``None`` if absent), a new
    dict each call."""
    return dict(_versions())


@functools.cache
def _versions() -> dict[str, str | None]:
    """:func:`versions`, looked up once per process: reading the 12 packages' metadata costs
    ~30 ms, paid twice by every run of a sweep's worker before (its record and its summary)."""
    out: dict[str, str | None] = {"python": platform.python_version(), "platform": sys.platform}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def options_to_dict(options: Any) -> dict[str, Any]:
    """A dataclass instance as a JSON-ready dict (nested dataclasses as dicts, tuples as lists,
    private fields left out)."""
    def value(v: Any) -> Any:
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            return options_to_dict(v)
        if isinstance(v, (tuple, list)):
            return [value(x) for x in v]
        if isinstance(v, Mapping):
            return {str(k): value(x) for k, x in v.items()}
        return v

    return {f.name: value(getattr(options, f.name)) for f in dataclasses.fields(options)
            if f.init and not f.name.startswith("_")}


def _build(kind: Any, raw: Any, path: str) -> Any:
    origin = typing.get_origin(kind)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(kind) if a is not type(None)]
        if raw is None:
            return None
        return _build(args[0], raw, path) if len(args) == 1 else raw
    if isinstance(kind, type) and dataclasses.is_dataclass(kind):
        return options_from_dict(kind, raw, path)
    if origin is tuple and isinstance(raw, list):
        return tuple(raw)
    return raw


@functools.lru_cache(maxsize=64)
def _type_hints(cls: type) -> dict[str, Any]:
    """``typing.get_type_hints(cls)``, once per class (a sweep builds its options per run)."""
    return typing.get_type_hints(cls)


def options_from_dict(cls: type[T], raw: Any, path: str = "options") -> T:
    """The ``cls`` dataclass of :func:`options_to_dict`'s dict ``raw`` (validated by ``cls``)."""
    if not isinstance(raw, Mapping):
        raise ScenarioError(path, raw, f"expected an object of {cls.__name__} fields")
    assert dataclasses.is_dataclass(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        raise ScenarioError(f"{path}.{unknown[0]}", raw[unknown[0]],
                            f"not an option of {cls.__name__} (known: {', '.join(fields)})")
    hints = _type_hints(cls)
    kwargs = {k: _build(hints[k], v, f"{path}.{k}") for k, v in raw.items()}
    return typing.cast(T, cls(**kwargs))
