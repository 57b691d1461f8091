"""Planner backends, one module each, behind one registry.

Each entry names the module and class of a :class:`~mpcpush.planning.planner.Planner` and the Python
packages it needs; a backend whose package is missing is listed as unavailable with the
install hint instead of breaking the import of mpcpush.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass
from typing import Any

from mpcpush.errors import PlannerNotFound, ScenarioError, show
from mpcpush.scenario.validation import check_option_types


@dataclass(frozen=True)
class PlannerSpec:
    """A registry entry: ``name`` -> ``module:cls``, needing the import names ``requires``;
    ``qp`` when its constructor's ``solver`` is a qpsolvers name (``mpcpush compare --solver``)."""

    name: str
    module: str
    cls: str
    summary: str
    requires: tuple[str, ...] = ()
    qp: bool = False

    def missing(self) -> list[str]:
        """The packages the planner needs that are not installed."""
        return [r for r in self.requires if importlib.util.find_spec(r) is None]


REGISTRY: dict[str, PlannerSpec] = {
    spec.name: spec
    for spec in (
        PlannerSpec("analytic", "mpcpush.solvers.analytic", "AnalyticPlanner",
                    "closed-form COG connection, Harada et al. 2004 eqs 5-17", ("scipy",)),
        PlannerSpec("preview", "mpcpush.solvers.preview", "PreviewPlanner",
                    "ZMP preview control, Kajita et al. 2003 (DARE gains)", ("scipy",)),
        PlannerSpec("preview-qp", "mpcpush.solvers.preview_qp", "PreviewQPPlanner",
                    "preview cost as a receding-horizon QP (qpsolvers)", ("qpsolvers",), qp=True),
        PlannerSpec("lmpc", "mpcpush.solvers.lmpc", "LinearMPCPlanner",
                    "linear MPC with ZMP constraints, Wieber 2006 (qpsolvers/osqp)", ("qpsolvers",),
                    qp=True),
        PlannerSpec("nmpc", "mpcpush.solvers.nmpc", "NonlinearMPCPlanner",
                    "casadi Opti MPC with the hand force of eq (1)", ("casadi",)),
        PlannerSpec("herdt", "mpcpush.solvers.herdt", "FootstepMPCPlanner",
                    "linear MPC placing the next footsteps, Herdt et al. 2010 (daqp)",
                    ("qpsolvers",), qp=True),
    )
}


def planner_names() -> list[str]:
    """Every registered planner name, available or not."""
    return list(REGISTRY)


def available_planners() -> list[str]:
    """The planners whose dependencies are installed on this machine."""
    return [name for name, spec in REGISTRY.items() if not spec.missing()]


def planner_class(name: str) -> type:
    """The Planner class registered as ``name``."""
    if not isinstance(name, str):
        raise PlannerNotFound(show(name), planner_names())
    spec = REGISTRY.get(name)
    if spec is None:
        raise PlannerNotFound(name, planner_names())
    missing = spec.missing()
    if missing:
        raise PlannerNotFound(
            name, planner_names(), f"needs {', '.join(missing)} (pip install {' '.join(missing)})"
        )
    return getattr(importlib.import_module(spec.module), spec.cls)


def get_planner(name: str, **options: Any) -> Any:
    """A new planner instance; ``options`` go to its constructor (see the README table)."""
    cls = planner_class(name)
    check_option_types(name, options)
    try:
        return cls(**options)
    except TypeError as exc:
        raise ScenarioError(f"{name} options", options, str(exc)) from None
