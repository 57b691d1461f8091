"""The registry's entry type and the built-in planners (:data:`REGISTRY`).

Kept apart from :mod:`mpcpush.solvers` so that :mod:`mpcpush.solvers.plugins`, which the
package imports, reads them without importing the package back.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass, field

__all__ = ["REGISTRY", "PlannerSpec"]


@dataclass(frozen=True)
class PlannerSpec:
    """A registry entry: ``name`` -> ``module:cls``, needing the import names ``requires``;
    ``qp`` when its constructor's ``solver`` is a qpsolvers name (``mpcpush compare --solver``);
    ``source``: ``built-in``, ``session`` or the entry point (``module:Class from DIST VERSION``);
    ``loaded``: the class of a plugin, already imported; ``broken``: why a plugin cannot be used
    (one line), empty otherwise."""

    name: str
    module: str
    cls: str
    summary: str
    requires: tuple[str, ...] = ()
    qp: bool = False
    source: str = "built-in"
    loaded: type | None = field(default=None, repr=False, compare=False)
    broken: str = ""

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
