"""Planners from outside the package: registered in a session, or installed with an entry point.

Two ways to add a planner next to the built-in ones (:data:`mpcpush.solvers.registry.REGISTRY`):

- for a session, ``mpcpush.register_planner(name, cls, summary=..., requires=...)``;
- for every session, an installed package declaring the entry point group ``mpcpush.planners``
  (``pyproject.toml``: ``[project.entry-points."mpcpush.planners"]`` then
  ``name = "package.module:Class"``), read with
  ``importlib.metadata.entry_points(group="mpcpush.planners")`` on the first look at the
  registry.

Either way the planner is listed by ``mpcpush planners`` and usable wherever a planner name is
(``plan``, ``compare``, ``walk``, ``push``, sweeps, the benches). ``cls`` must be a concrete
:class:`~mpcpush.planning.planner.Planner` subclass whose ``name`` is the registered name (it labels its
plans); the summary defaults to its ``description`` (or its docstring's first line), the import
names it needs to ``cls.requires``. An entry point that cannot be loaded (import error, not a
Planner, a built-in's name) is kept as a *broken* entry: one line in ``mpcpush planners`` and in
the error of a command that names it, never a traceback, and the other planners are unaffected.

A sweep's worker processes (local or Ray) find the entry points again themselves; the session
registrations travel with each task as :class:`Registration` (``module:Class``) and are
registered again in the worker before its run (:func:`apply`), so a session planner must live in
a module the workers can import (a ``__main__`` script's class works for local workers only).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import importlib.metadata
import inspect
import os
import re
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from mpcpush.errors import ScenarioError
from mpcpush.planning.planner import Planner

from .registry import REGISTRY, PlannerSpec

GROUP = "mpcpush.planners"
"""The entry point group of installed planners."""
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,39}")
"""A planner name: it appears in comma lists (``--planners``), run ids and file names."""


@dataclass(frozen=True)
class Registration:
    """A session registration as it travels to a sweep's worker: ``target`` is
    ``"module:QualifiedClass"``, ``path`` the directory its top-level module was imported from
    (added to the worker's ``sys.path`` if missing: a Ray worker does not inherit the driver's)."""

    name: str
    target: str
    summary: str
    requires: tuple[str, ...]
    path: str | None = None


_SESSION: dict[str, tuple[type, Registration]] = {}
_ENTRY: dict[str, PlannerSpec] | None = None  # filled on first use
_LOADING = False


def default_summary(cls: type) -> str:
    """``cls.description``, else its docstring's first line, else its qualified name."""
    text = getattr(cls, "description", "") or (inspect.getdoc(cls) or "").split("\n")[0]
    return " ".join(str(text).split()) or f"{cls.__module__}.{cls.__qualname__}"


def planner_problem(name: str, cls: Any) -> str | None:
    """Why ``cls`` cannot be the planner ``name`` (``None`` if it can)."""
    if not isinstance(cls, type):
        return f"{cls!r} is not a class (expected a subclass of mpcpush.Planner)"
    if not issubclass(cls, Planner):
        return f"{cls.__qualname__} is not a subclass of mpcpush.Planner"
    if inspect.isabstract(cls):
        missing = ", ".join(sorted(getattr(cls, "__abstractmethods__", ())))
        return f"{cls.__qualname__} does not implement {missing}"
    own = getattr(cls, "name", None)
    if own != name:
        return (f"{cls.__qualname__}.name is {own!r}; it must be the registered name {name!r} "
                "(it labels the plans)")
    return None


def check_name(name: Any) -> str:
    if not isinstance(name, str) or NAME.fullmatch(name) is None:
        raise ScenarioError("planner", name, "a planner name is 1 to 40 letters, digits, '_', '.' "
                            "or '-', starting with a letter or digit")
    return name


def takes_solver(cls: type) -> bool:
    """Whether the constructor of ``cls`` takes ``solver`` (a qpsolvers name: ``--solver``)."""
    try:
        return "solver" in inspect.signature(cls).parameters
    except (TypeError, ValueError):
        return False


def register_planner(name: str, cls: type, summary: str | None = None,
                     requires: Sequence[str] | None = None) -> None:
    """Register the Planner subclass ``cls`` as ``name`` for this session (and the sweeps it
    starts): listed by ``available_planners()`` and usable by ``plan``, ``compare``, the jobs and
    the sweeps. ``summary``: one line for ``mpcpush planners`` (default: ``cls.description``);
    ``requires``: import names it needs (default ``cls.requires`` or none; a missing one makes it
    unavailable with an install hint). Registering a session name again replaces it; a built-in
    or installed planner's name is refused (a ScenarioError naming it)."""
    check_name(name)
    if name in REGISTRY:
        raise ScenarioError("planner", name, "is a built-in planner; register yours under another name")
    if name in entry_point_specs():
        raise ScenarioError("planner", name, "is an installed planner (entry point "
                            f"{entry_point_specs()[name].source}); register yours under another name")
    problem = planner_problem(name, cls)
    if problem is not None:
        raise ScenarioError("planner", name, problem)
    req = tuple(getattr(cls, "requires", ()) if requires is None else requires)
    if not all(isinstance(r, str) and r for r in req):
        raise ScenarioError(f"{name}.requires", list(req), "expected import names (strings)")
    text = default_summary(cls) if summary is None else " ".join(str(summary).split())
    _SESSION[name] = (cls, Registration(name, f"{cls.__module__}:{cls.__qualname__}", text, req,
                                        import_root(cls.__module__)))


def import_root(module: str) -> str | None:
    """The ``sys.path`` directory the top-level package of ``module`` was imported from
    (``None`` for ``__main__`` or a module without a file)."""
    top = sys.modules.get(module.partition(".")[0])
    file = getattr(top, "__file__", None)
    if module == "__main__" or file is None:
        return None
    where = os.path.dirname(os.path.abspath(file))
    return os.path.dirname(where) if os.path.basename(file) == "__init__.py" else where


def unregister_planner(name: str) -> None:
    """Remove the session registration ``name`` (a KeyError-free no-op if there is none)."""
    _SESSION.pop(name, None)


def registrations() -> tuple[Registration, ...]:
    """The session registrations, in registration order (what a sweep's tasks carry)."""
    return tuple(reg for _, reg in _SESSION.values())


def load_target(target: str) -> Any:
    """The object ``"module:Qualified.name"`` names (an ImportError or AttributeError if not)."""
    module, _, qualname = target.partition(":")
    obj: Any = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def portable(regs: Iterable[Registration], engine: str) -> None:
    """Refuse, before any run, session planners that ``engine``'s workers cannot import: a class
    of ``__main__`` is re-imported by local (spawned) workers only from a script file."""
    for reg in regs:
        if not reg.target.startswith("__main__:"):
            continue
        script = getattr(sys.modules.get("__main__"), "__file__", None)
        if engine != "local" or script is None:
            where = "Ray workers" if engine != "local" else "worker processes (no script file)"
            raise ScenarioError("planner", reg.name, f"registered from {reg.target}, which {where} "
                                "cannot import: define the class in an importable module")


def apply(regs: Iterable[Registration]) -> None:
    """Register ``regs`` again in this process (a sweep's worker) unless already known."""
    for reg in regs:
        if reg.name in _SESSION:
            continue
        if reg.path is not None and reg.path not in sys.path:
            sys.path.append(reg.path)
        try:
            cls = load_target(reg.target)
        except Exception as exc:
            raise ScenarioError("planner", reg.name, f"cannot import {reg.target} in this worker "
                                f"process: {type(exc).__name__}: {exc}") from None
        register_planner(reg.name, cls, reg.summary, reg.requires)


def session_specs() -> dict[str, PlannerSpec]:
    """The session planners as registry entries (name -> PlannerSpec)."""
    return {name: PlannerSpec(name, reg.target.partition(":")[0], reg.target.partition(":")[2],
                              reg.summary, reg.requires, takes_solver(cls), source="session",
                              loaded=cls)
            for name, (cls, reg) in _SESSION.items()}


def entry_point_specs() -> dict[str, PlannerSpec]:
    """The installed planners (name -> PlannerSpec), loaded once per process; a broken entry
    has ``broken`` set to its one-line reason."""
    global _ENTRY, _LOADING
    if _ENTRY is None:
        if _LOADING:  # a plugin module looking at the registry while it is imported
            return {}
        _LOADING = True
        try:
            _ENTRY = _load_entry_points()
        finally:
            _LOADING = False
    return _ENTRY


def rescan() -> None:
    """Forget the entry points read so far (the next look at the registry reads them again)."""
    global _ENTRY
    _ENTRY = None


def _broken(spec: PlannerSpec, reason: str) -> PlannerSpec:
    """``spec`` marked broken for ``reason`` (one line)."""
    return dataclasses.replace(spec, broken=f"entry point {spec.source}: {' '.join(reason.split())}")


def _load_entry_points() -> dict[str, PlannerSpec]:
    out: dict[str, PlannerSpec] = {}
    for ep in importlib.metadata.entry_points(group=GROUP):
        dist = getattr(ep, "dist", None)
        origin = f"{ep.value} from {dist.name} {dist.version}" if dist is not None else ep.value
        module, _, attr = ep.value.partition(":")
        spec = PlannerSpec(ep.name, module.strip(), attr.strip(), "", source=origin)
        broken = functools.partial(_broken, spec)
        if NAME.fullmatch(ep.name) is None:
            out[ep.name] = broken("not a valid planner name")
            continue
        if ep.name in REGISTRY:
            out[ep.name] = broken(f"{ep.name!r} is a built-in planner's name; ignored")
            continue
        if ep.name in out and not out[ep.name].broken:
            out[ep.name] = broken(f"{ep.name!r} is also the entry point {out[ep.name].source}")
            continue
        try:
            cls = ep.load()
        except (Exception, SystemExit) as exc:
            out[ep.name] = broken(f"cannot load: {type(exc).__name__}: {exc}")
            continue
        problem = planner_problem(ep.name, cls)
        if problem is not None:
            out[ep.name] = broken(problem)
            continue
        out[ep.name] = PlannerSpec(ep.name, cls.__module__, cls.__qualname__, default_summary(cls),
                                   tuple(getattr(cls, "requires", ())), takes_solver(cls),
                                   source=origin, loaded=cls)
    return out
