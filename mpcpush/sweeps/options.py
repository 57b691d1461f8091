"""Options by path: read a job's options dataclass as a tree of dotted paths, convert values
written in TOML to each option's type, and build the dataclass from the defaults and such values.

A path is a chain of field names (``impedance.desired_force``, ``loop.fall.max_tilt``), looked up
in the dataclass and its nested dataclasses by their type hints, so any option added to a job is
addressable here with no change. Values are converted by type: numbers to ``float`` for float
options (``5`` and ``5.0`` name the same run), ``"none"`` to ``None`` for optional ones, strings to
a nested dataclass through the job's parsers (``"12:20:30"`` -> ``ObjectForce``).
"""

from __future__ import annotations

import copy
import dataclasses
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cache
from typing import Any

from mpcpush.errors import MpcpushError, PlannerNotFound, ScenarioError
from mpcpush.jobs.provenance import options_from_dict, options_to_dict
from mpcpush.jobs.push import PushOptions, parse_disturbance, parse_hold, parse_pelvis_push
from mpcpush.jobs.walk import WalkOptions
from mpcpush.sim.perturbations import ObjectForce, ObjectHold, PelvisPush


@dataclass(frozen=True)
class JobKind:
    """A job a sweep runs.

    Attributes:
        name: ``"push"`` or ``"walk"``.
        options: the job's options dataclass.
        parsers: the string forms of nested option types (``ObjectForce``: ``"T0:T1:FORCE"``).
        fixed: options every sweep run sets (no progress line, no viewer).
    """

    name: str
    options: type
    parsers: Mapping[type, Callable[[str], Any]] = field(default_factory=dict)
    fixed: Mapping[str, Any] = field(default_factory=dict)


@cache
def job_kinds() -> dict[str, JobKind]:
    """The jobs a sweep can run, by name."""
    def hold(text: str) -> ObjectHold:
        """FMAX defaults to the built-in robot's desired force (give it for another robot)."""
        impedance = PushOptions().resolved().impedance
        assert impedance is not None
        return parse_hold(text, impedance.desired_force)

    perturbations = {ObjectForce: parse_disturbance, ObjectHold: hold, PelvisPush: parse_pelvis_push}
    return {"push": JobKind("push", PushOptions, perturbations),
            "walk": JobKind("walk", WalkOptions, {PelvisPush: parse_pelvis_push},
                            fixed={"progress": False, "viewer": False})}


def unwrap(hint: Any) -> tuple[Any, bool]:
    """``X | None`` -> ``(X, True)``; any other hint -> ``(hint, False)``."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = typing.get_args(hint)
        rest = [a for a in args if a is not type(None)]
        return (rest[0] if len(rest) == 1 else hint), len(rest) < len(args)
    return hint, False


def _is_options(kind: Any) -> bool:
    return isinstance(kind, type) and dataclasses.is_dataclass(kind)


@cache
def hints_of(cls: type) -> dict[str, Any]:
    """The settable fields of dataclass ``cls`` and their type hints."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)
            if f.init and not f.name.startswith("_")}


def option_type(cls: type, path: str) -> Any:
    """The type hint of the option at dotted ``path`` of ``cls``; KeyError(reason) if none."""
    kind: Any = cls
    parts = path.split(".")
    for i, part in enumerate(parts):
        inner = unwrap(kind)[0]
        if not _is_options(inner):
            raise KeyError(f"{'.'.join(parts[:i])} has no sub-options")
        hints = hints_of(inner)
        if part not in hints:
            raise KeyError(f"not an option of {inner.__name__} (known: {', '.join(hints)})")
        kind = hints[part]
    return kind


def convert(hint: Any, value: Any, parsers: Mapping[type, Callable[[str], Any]]) -> Any:
    """``value`` as read from TOML -> the JSON value of an option of type ``hint`` (what
    :func:`~mpcpush.jobs.provenance.options_from_dict` takes); ValueError(reason) if it cannot."""
    inner, optional = unwrap(hint)
    if value is None or (optional and inner is not str and isinstance(value, str)
                         and value.lower() == "none"):
        if optional:
            return None
        raise ValueError("may not be none")
    if inner is bool:
        if not isinstance(value, bool):
            raise ValueError("expected true or false")
        return value
    if inner is int or inner is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (
                inner is int and not isinstance(value, int)):
            raise ValueError("expected an integer" if inner is int else "expected a number")
        return float(value) if inner is float else value
    if inner is str:
        if not isinstance(value, str):
            raise ValueError("expected a string")
        return value
    if _is_options(inner):
        if isinstance(value, str) and inner in parsers:
            try:
                return options_to_dict(parsers[inner](value))
            except ScenarioError as exc:
                raise ValueError(exc.reason) from None
        if not isinstance(value, Mapping):
            raise ValueError(f"expected a table of {inner.__name__} fields"
                             + (" or its string form" if inner in parsers else ""))
        hints = hints_of(inner)
        unknown = sorted(set(value) - set(hints))
        if unknown:
            raise ValueError(f"{unknown[0]!r} is not a field of {inner.__name__} "
                             f"(known: {', '.join(hints)})")
        return {k: convert(hints[k], v, parsers) for k, v in value.items()}
    origin = typing.get_origin(inner)
    if origin in (dict, Mapping, typing.get_origin(Mapping[str, Any])) and not isinstance(value, Mapping):
        raise ValueError("expected a table")
    if origin in (tuple, list) and not isinstance(value, list):
        raise ValueError("expected a list")
    return value


def flatten(cls: type, table: Mapping[str, Any], prefix: str, section: str,
             errors: list[str]) -> dict[str, Any]:
    """Option path -> value of a TOML table: tables (and dotted keys) under a nested options
    dataclass are its fields; anything else is a value."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{prefix}{key}"
        try:
            hint = option_type(cls, path)
        except KeyError as exc:
            errors.append(f"{section}.{path}={value!r}: {exc.args[0]}")
            continue
        if isinstance(value, Mapping) and _is_options(unwrap(hint)[0]):
            out.update(flatten(cls, value, path + ".", section, errors))
        else:
            out[path] = value
    return out


@cache
def _defaults(options: type) -> dict[str, Any]:
    return options_to_dict(options())


def build(kind: JobKind, values: Mapping[str, Any]) -> Any:
    """The options dataclass of the defaults with ``values`` (path -> converted value) set;
    raises the options' own errors (and TypeError for an incomplete nested table)."""
    full = copy.deepcopy(_defaults(kind.options))
    for path, value in {**kind.fixed, **values}.items():
        node = full
        *parents, last = path.split(".")
        for part in parents:
            if node.get(part) is None:  # an optional nested option that is None by default
                node[part] = {}
            node = node[part]
        node[last] = copy.deepcopy(value)
    return options_from_dict(kind.options, full)


def problem(exc: Exception) -> tuple[str | None, str]:
    """(option path or None, reason) of an error raised while building options."""
    if isinstance(exc, ScenarioError):
        return exc.field.removeprefix("options."), exc.reason
    if isinstance(exc, PlannerNotFound):
        return "planner", str(exc)
    return None, str(exc)


def described(exc: Exception) -> str:
    """The one-line message of a run's error: the option's path and the reason."""
    path, reason = problem(exc)
    if isinstance(exc, ScenarioError):
        return f"{path}={exc.value!r}: {reason}"
    return reason if path is None or isinstance(exc, PlannerNotFound) else f"{path}: {reason}"


BUILD_ERRORS = (MpcpushError, TypeError, ValueError)
