"""mpcpush: humanoid pushing with real-time gait re-planning (Harada et al. 2004).

Public API::

    import mpcpush
    mpcpush.available_planners()              # ['analytic', ...]
    plan = mpcpush.plan("scenario.json", planner="analytic")
    plan.com, plan.zmp, plan.at(1.2)
    mpcpush.register_planner("mine", MyPlanner)  # your own Planner subclass, everywhere

Your own controller in the closed loop, and the helpers it needs: :mod:`mpcpush.api`.
"""

from .errors import MpcpushError, PlannerNotFound, ScenarioError, SolverError
from .gait import FootstepTimeline, Phase
from .lipm import LIPMState, omega
from .planner import HandForce, Plan, Planner, PlanningProblem
from .planning import plan, problem_at
from .scenario import Footstep, Scenario, Timing, load_scenario
from .solvers import available_planners, get_planner, planner_names, register_planner
from .spline import PiecewisePolynomial
from .support import SupportPolygon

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
    "register_planner",
]
