"""The public names for using mpcpush your way: your own controller, your own planner.

Everything a controller or a planner of one's own needs, from one module (the names below are
re-exported from where they live; their docstrings are the reference, ``docs/extending.md``
the guide)::

    from mpcpush.api import ClosedLoop, Controller, References, TimelineFeet, ...

**A controller** (:class:`Controller`) maps each :class:`Measurement` (the plant's state at the
start of a control step: time, COM, soles, floor reaction, hand force, object) to the
:class:`References` of that step (COG and its velocity, the plan's ZMP, the sole targets
:class:`FeetTarget` with the left support share, optional hand poses, the phase name); it
implements ``start()`` (the references at t = 0) and ``step(m)``, records replans in
``self.replans`` (:class:`Replan`) and runs in :meth:`ClosedLoop.run`, which returns the
:class:`RunLog` (one row per control step; ``log["com"]``, ``log["zmp"]``, ...). The helpers:
gait phases and timelines (:class:`Phase`, :class:`PhaseTimeline`, :class:`FootstepTimeline`),
the feet schedule along them (:class:`TimelineFeet`, :class:`SwitchedFeet` across replans), a
plan on the control grid (:class:`PlanReference`), support polygons
(:class:`SupportPolygon`, :func:`foot_polygon`, :func:`double_support_polygon`) and the
measured ZMP's margin in a log (:func:`loaded_support_margin`). :class:`ScriptedController`
(references as functions of time) and :class:`WalkingController` (a plan made ahead) are the
simplest controllers to start from; a robot's sole size and COM height are in its profile
(:func:`robot_profile`).

**A planner** (:class:`Planner`) receives a :class:`PlanningProblem` and returns an evaluable
COG :class:`Trajectory` (e.g. a :class:`JerkTrajectory` of the cart-table model,
:func:`cart_table`); :func:`register_planner` makes it usable by name everywhere the built-in
ones are, :func:`compare` and :func:`checks` cross-validate it against the analytic planner.

**The jobs from Python**: :func:`walk` (:class:`WalkOptions`), :func:`run_push`
(:class:`PushOptions`) and :func:`write_outputs`, a sweep with :func:`load_sweep` (a TOML
file, a bundled name or a dict), :func:`make_engine` and :func:`run_sweep`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from mpcpush.control.feet import SwitchedFeet, TimelineFeet
    from mpcpush.control.interface import Controller, FeetTarget, References, Replan
    from mpcpush.control.plan_reference import PlanReference
    from mpcpush.control.scripted import ScriptedController
    from mpcpush.control.steer_path import Steering
    from mpcpush.control.walking import WalkingController
    from mpcpush.jobs.compare import checks, compare, format_checks, format_table
    from mpcpush.jobs.metrics import loaded_support_margin
    from mpcpush.jobs.push import PushOptions, run_push, write_outputs
    from mpcpush.jobs.walk import WalkOptions, walk
    from mpcpush.lipm.model import LIPMState
    from mpcpush.lipm.support import SupportPolygon, double_support_polygon, foot_polygon
    from mpcpush.lipm.trajectory import COGSamples, JerkTrajectory, Trajectory
    from mpcpush.loop.closed_loop import ClosedLoop, LoopOptions
    from mpcpush.loop.log import RunLog
    from mpcpush.models.robots import robot_profile
    from mpcpush.planning.interface import HandForce, Plan, PlanningProblem
    from mpcpush.planning.planner import Planner
    from mpcpush.planning.scenario_plan import plan
    from mpcpush.scenario.gait import FootstepTimeline, Phase, PhaseTimeline
    from mpcpush.sim.measurement import FloorReaction, Measurement
    from mpcpush.solvers import available_planners, register_planner
    from mpcpush.solvers.condensed import cart_table
    from mpcpush.sweeps.engines import make_engine
    from mpcpush.sweeps.run import run_sweep
    from mpcpush.sweeps.spec import load_sweep

_WHERE = {
    "walk": "mpcpush.jobs.walk",
    "WalkOptions": "mpcpush.jobs.walk",
    "write_outputs": "mpcpush.jobs.push",
    "run_push": "mpcpush.jobs.push",
    "PushOptions": "mpcpush.jobs.push",
    "Steering": "mpcpush.control.steer_path",
    "make_engine": "mpcpush.sweeps.engines",
    "run_sweep": "mpcpush.sweeps.run",
    "load_sweep": "mpcpush.sweeps.spec",
    "COGSamples": "mpcpush.lipm.trajectory",
    "ClosedLoop": "mpcpush.loop.closed_loop",
    "Controller": "mpcpush.control.interface",
    "FeetTarget": "mpcpush.control.interface",
    "FloorReaction": "mpcpush.sim.measurement",
    "FootstepTimeline": "mpcpush.scenario.gait",
    "HandForce": "mpcpush.planning.interface",
    "JerkTrajectory": "mpcpush.lipm.trajectory",
    "LIPMState": "mpcpush.lipm.model",
    "LoopOptions": "mpcpush.loop.closed_loop",
    "Measurement": "mpcpush.sim.measurement",
    "Phase": "mpcpush.scenario.gait",
    "PhaseTimeline": "mpcpush.scenario.gait",
    "Plan": "mpcpush.planning.interface",
    "PlanReference": "mpcpush.control.plan_reference",
    "Planner": "mpcpush.planning.planner",
    "PlanningProblem": "mpcpush.planning.interface",
    "References": "mpcpush.control.interface",
    "Replan": "mpcpush.control.interface",
    "RunLog": "mpcpush.loop.log",
    "ScriptedController": "mpcpush.control.scripted",
    "SupportPolygon": "mpcpush.lipm.support",
    "SwitchedFeet": "mpcpush.control.feet",
    "TimelineFeet": "mpcpush.control.feet",
    "Trajectory": "mpcpush.lipm.trajectory",
    "WalkingController": "mpcpush.control.walking",
    "available_planners": "mpcpush.solvers",
    "cart_table": "mpcpush.solvers.condensed",
    "checks": "mpcpush.jobs.compare",
    "compare": "mpcpush.jobs.compare",
    "double_support_polygon": "mpcpush.lipm.support",
    "foot_polygon": "mpcpush.lipm.support",
    "format_checks": "mpcpush.jobs.compare",
    "format_table": "mpcpush.jobs.compare",
    "loaded_support_margin": "mpcpush.jobs.metrics",
    "plan": "mpcpush.planning.scenario_plan",
    "register_planner": "mpcpush.solvers",
    "robot_profile": "mpcpush.models.robots",
}
"""Where each public name lives: imported on first use (a planner of one's own does not load
MuJoCo and placo with the controller's names)."""


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'mpcpush.api' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = [
    "COGSamples",
    "ClosedLoop",
    "Controller",
    "FeetTarget",
    "FloorReaction",
    "FootstepTimeline",
    "HandForce",
    "JerkTrajectory",
    "LIPMState",
    "LoopOptions",
    "Measurement",
    "Phase",
    "PhaseTimeline",
    "Plan",
    "PlanReference",
    "Planner",
    "PlanningProblem",
    "PushOptions",
    "References",
    "Replan",
    "RunLog",
    "ScriptedController",
    "Steering",
    "SupportPolygon",
    "SwitchedFeet",
    "TimelineFeet",
    "Trajectory",
    "WalkOptions",
    "WalkingController",
    "available_planners",
    "cart_table",
    "checks",
    "compare",
    "double_support_polygon",
    "foot_polygon",
    "format_checks",
    "format_table",
    "load_sweep",
    "loaded_support_margin",
    "make_engine",
    "plan",
    "register_planner",
    "robot_profile",
    "run_push",
    "run_sweep",
    "walk",
    "write_outputs",
]
