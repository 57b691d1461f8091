"""Planner backends, one module each, behind one registry.

Each entry names the module and class of a :class:`~mpcpush.planning.planner.Planner` and the Python
packages it needs; a backend whose package is missing is listed as unavailable with the
install hint instead of breaking the import of mpcpush. :data:`REGISTRY` holds the built-in
planners; :func:`specs` adds the installed (entry point ``mpcpush.planners``) and the
session-registered ones (:func:`register_planner`, :mod:`mpcpush.solvers.plugins`).
"""

from __future__ import annotations

import importlib
from typing import Any

from mpcpush.errors import PlannerNotFound, ScenarioError, show
from mpcpush.scenario.validation import check_option_types

from .plugins import entry_point_specs, register_planner, session_specs, unregister_planner
from .registry import REGISTRY, PlannerSpec

__all__ = ["REGISTRY", "PlannerSpec", "available_planners", "get_planner", "planner_class",
           "planner_names", "register_planner", "specs", "unregister_planner"]


def specs() -> dict[str, PlannerSpec]:
    """Every registry entry: the built-in planners, then the installed ones (entry points, read
    once per process), then the session's (:func:`register_planner`)."""
    return {**REGISTRY, **entry_point_specs(), **session_specs()}


def planner_names() -> list[str]:
    """Every registered planner name, available or not."""
    return list(specs())


def available_planners() -> list[str]:
    """The planners whose dependencies are installed on this machine (broken plugins out)."""
    return [name for name, spec in specs().items() if not spec.broken and not spec.missing()]


def planner_class(name: str) -> type:
    """The Planner class registered as ``name``."""
    if not isinstance(name, str):
        raise PlannerNotFound(show(name), planner_names())
    spec = specs().get(name)
    if spec is None:
        raise PlannerNotFound(name, planner_names())
    if spec.broken:
        raise PlannerNotFound(name, planner_names(), spec.broken)
    missing = spec.missing()
    if missing:
        raise PlannerNotFound(
            name, planner_names(), f"needs {', '.join(missing)} (pip install {' '.join(missing)})"
        )
    if spec.loaded is not None:
        return spec.loaded
    return getattr(importlib.import_module(spec.module), spec.cls)


def get_planner(name: str, **options: Any) -> Any:
    """A new planner instance; ``options`` go to its constructor (see the README table)."""
    cls = planner_class(name)
    check_option_types(name, options)
    try:
        return cls(**options)
    except TypeError as exc:
        raise ScenarioError(f"{name} options", options, str(exc)) from None
