"""mpcpush: humanoid pushing with real-time gait re-planning (Harada et al. 2004).

Public API::

    import mpcpush
    mpcpush.available_planners()              # ['analytic', ...]
    plan = mpcpush.plan("scenario.json", planner="analytic")
    plan.com, plan.zmp, plan.at(1.2)
"""

from pathlib import Path

# mpcpush.solvers and mpcpush.models are the checkout's top-level folders solvers/ and models/
# (pyproject.toml: package-dir), which an installed package holds. Imported from a checkout's
# root (``python -m mpcpush`` there finds this folder before the installed package), they are
# found beside this folder.
_CHECKOUT = Path(__file__).resolve().parent.parent
if not (Path(__file__).parent / "solvers").is_dir() and (_CHECKOUT / "solvers" / "__init__.py").is_file():
    __path__.append(str(_CHECKOUT))

from mpcpush.errors import MpcpushError, PlannerNotFound, ScenarioError, SolverError
from mpcpush.lipm.model import LIPMState, omega
from mpcpush.lipm.spline import PiecewisePolynomial
from mpcpush.lipm.support import SupportPolygon
from mpcpush.planning.interface import HandForce, Plan, PlanningProblem
from mpcpush.planning.planner import Planner
from mpcpush.planning.scenario_plan import plan, problem_at
from mpcpush.scenario.gait import FootstepTimeline, Phase
from mpcpush.scenario.model import Scenario, load_scenario
from mpcpush.scenario.types import Footstep, Timing
from mpcpush.solvers import available_planners, get_planner, planner_names

__version__ = "0.1.0"

__all__ = [
    "Footstep",
    "FootstepTimeline",
    "HandForce",
    "LIPMState",
    "MpcpushError",
    "Phase",
    "PiecewisePolynomial",
    "Plan",
    "Planner",
    "PlannerNotFound",
    "PlanningProblem",
    "Scenario",
    "ScenarioError",
    "SolverError",
    "SupportPolygon",
    "Timing",
    "available_planners",
    "get_planner",
    "load_scenario",
    "omega",
    "plan",
    "planner_names",
    "problem_at",
]
