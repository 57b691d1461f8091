"""Types at the public API's entry points: a wrong type is a ScenarioError naming the field.

The options dataclasses (:class:`~mpcpush.jobs.push.PushOptions`,
:class:`~mpcpush.jobs.walk.WalkOptions`, :class:`~mpcpush.loop.closed_loop.LoopOptions`) call
:func:`check_field_types` first in ``__post_init__``: every field is checked against its
annotation (``float``: a real number, not a bool, finite unless its default is not, within
double precision; ``int``: an integer, not a bool; ``str``, ``bool``; ``X | None``; a nested
dataclass: an instance of it; a mapping; a tuple), so that a value of the wrong type is one
``FIELD=VALUE: reason`` before any work, never an ``AttributeError`` or a ``TypeError`` from
inside. :func:`real` and :func:`instance` check one argument of a function.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import types
import typing
from collections.abc import Mapping
from typing import Any

from mpcpush.errors import FieldError, ScenarioError

MAX_INT = 2**53
"""Largest integer option: every integer up to it is exact as a float (a count times a period)."""


def _real_problem(value: Any, finite: bool = True) -> str | None:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return "expected a number"
    try:
        x = float(value)
    except (OverflowError, ValueError, TypeError):
        return "beyond double precision"
    if finite and not math.isfinite(x):
        return "must be finite"
    return None


def real(field: str, value: Any, unit: str = "") -> float:
    """``value`` as a float if it is a finite real number (not a bool), else a ScenarioError."""
    problem = _real_problem(value)
    if problem is not None:
        raise ScenarioError(field, value, problem + (f" [{unit}]" if unit else ""))
    return float(value)


def instance(field: str, value: Any, cls: type | tuple[type, ...], what: str) -> None:
    """A ScenarioError ``field=value: expected what`` unless ``value`` is a ``cls``."""
    if not isinstance(value, cls):
        raise ScenarioError(field, value, f"expected {what}")


@functools.lru_cache(maxsize=64)
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _problem(hint: Any, value: Any, default: Any) -> str | None:
    """Why ``value`` does not fit the annotation ``hint`` (None if it does)."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(hint)
        if value is None and type(None) in args:
            return None
        problems = [_problem(a, value, default) for a in args if a is not type(None)]
        return None if None in problems else problems[0]
    if hint is Any:
        return None
    if hint is float:
        finite = not (isinstance(default, float) and not math.isfinite(default))
        return _real_problem(value, finite)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            return "expected an integer"
        return None if abs(int(value)) <= MAX_INT else f"beyond {MAX_INT} (2^53)"
    if hint is bool:
        return None if isinstance(value, bool) else "expected true or false"
    if hint is str:
        return None if isinstance(value, str) else "expected a string"
    if origin is not None and isinstance(origin, type) and issubclass(origin, Mapping):
        return None if isinstance(value, Mapping) else "expected a mapping"
    if origin is tuple:
        return None if isinstance(value, tuple) else "expected a tuple"
    if isinstance(hint, type):
        name = hint.__name__
        return None if isinstance(value, hint) else f"expected a {name}" + \
            (" (or None)" if default is None else "")
    return None


def check_field_types(obj: Any, prefix: str = "") -> None:
    """One ScenarioError naming every field of the dataclass ``obj`` whose value does not fit
    its annotation (see the module docstring)."""
    cls: type = type(obj)
    hints = _hints(cls)
    errors = []
    for f in dataclasses.fields(obj):
        if not f.init or f.name.startswith("_"):
            continue
        default = f.default if f.default is not dataclasses.MISSING else None
        problem = _problem(hints[f.name], getattr(obj, f.name), default)
        if problem is not None:
            errors.append(FieldError(prefix + f.name, getattr(obj, f.name), problem))
    if errors:
        raise ScenarioError.of(errors)
