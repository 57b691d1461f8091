"""Scenario-level planning: footsteps -> ZMP reference -> planner, with replans and pushes.

A scenario's ``replans`` and ``disturbances`` are events. At each event the planner plans
again from the state of the trajectory being executed at that time (for a disturbance, that
state with its COG velocity changed), toward the reference from that time on. The result is
the connected trajectory (Section V). On the ideal LIPM executing a plan exactly, this is the
closed loop of the disturbance case: the analytic planner connects from the measured state,
a receding-horizon planner simply solves its next problem from it.

Before the first solve every input is validated (the scenario, the planner and its options,
the sizes of the plan: :mod:`mpcpush.scenario.limits`); after the last one the plan is checked
(:mod:`mpcpush.planning.checks`). Floating-point overflow, invalid operations and numpy/scipy
RuntimeWarnings while planning are errors (:class:`~mpcpush.errors.SolverError`), not output.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from mpcpush.errors import ScenarioError, SolverError
from mpcpush.lipm.model import LIPMState
from mpcpush.lipm.spline import PiecewisePolynomial
from mpcpush.lipm.trajectory import ConnectedTrajectory, Trajectory, state_at
from mpcpush.planning.checks import check_plan
from mpcpush.planning.interface import Plan, PlanningProblem
from mpcpush.planning.options import check_planner
from mpcpush.planning.planner import Planner
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import Scenario, load_scenario
from mpcpush.solvers import get_planner


def problem_at(sc: Scenario, timeline: FootstepTimeline, state: LIPMState) -> PlanningProblem:
    """The planning problem from ``state`` (at ``state.t``) to the end of ``timeline``."""
    ref, supports = timeline.from_time(state.t)
    return PlanningProblem(
        initial=state,
        zmp_reference=ref,
        omega=sc.omega,
        dt=sc.dt,
        supports=supports,
        terminal=sc.terminal,
        zmp_velocity_conditions=sc.zmp_velocity_conditions,
        gravity=sc.gravity,
    )


def initial_state(sc: Scenario) -> LIPMState:
    """The scenario's LIPM state at t = 0."""
    return LIPMState.make(0.0, sc.initial_com, sc.initial_com_vel, sc.initial_zmp,
                          sc.initial_zmp_vel)


def event_timelines(sc: Scenario) -> list[tuple[float, str, Any, FootstepTimeline]]:
    """Every event in time order with the footstep timeline in force after it (validated)."""
    timeline = FootstepTimeline.from_scenario(sc)
    events: list[tuple[float, int, str, Any]] = [(r.t, 0, "replan", r) for r in sc.replans]
    events += [(d.t, 1, "disturbance", d) for d in sc.disturbances]
    out = []
    for k, (t, _, kind, ev) in enumerate(sorted(events, key=lambda e: (e[0], e[1]))):
        if kind == "replan":
            timeline = timeline.replan(t, ev.footsteps)
        elif not (0.0 <= t < timeline.tf):
            raise ScenarioError(f"disturbances[{k}].t", t, f"outside the plan [0, {timeline.tf})")
        out.append((t, kind, ev, timeline))
    return out


def planner_for(planner: Any, options: Mapping[str, Any]) -> Planner:
    """A planner from a registry name and its constructor ``options`` (types checked first),
    or a :class:`Planner` instance as is (then ``options`` must be empty)."""
    if isinstance(planner, Planner):
        if options:
            raise ScenarioError("options", dict(options), "options go with a planner name; a "
                                "Planner instance is already configured")
        return planner
    if not isinstance(planner, str):
        raise ScenarioError("planner", planner, "expected a registry name (mpcpush planners) "
                            "or a Planner instance")
    try:  # get_planner checks the options' types (check_option_types)
        return get_planner(planner, **options)
    except ScenarioError as exc:  # the options' own checks: name them `planner.option`
        raise ScenarioError.of([e if e.field.startswith(planner) else
                                e._replace(field=f"{planner}.{e.field}") for e in exc.errors]) from None


@contextmanager
def numerics(solver: str) -> Iterator[None]:
    """Floating-point overflow, division by zero, invalid operations and RuntimeWarnings
    (numpy, scipy) raised while planning become a SolverError naming ``solver``; underflow to
    zero is ordinary. Local to the planning call (not a process-wide setting)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with np.errstate(over="raise", divide="raise", invalid="raise", under="ignore"):
            try:
                yield
            except (FloatingPointError, RuntimeWarning, np.linalg.LinAlgError) as exc:
                raise SolverError(solver, f"numerical failure while planning "
                                  f"({type(exc).__name__}: {exc})") from None


def plan(scenario: str | Path | Mapping[str, Any] | Scenario, planner: str | Planner = "analytic",
         **options: Any) -> Plan:
    """Plan a scenario (a file, a bundled example name, a dict or a Scenario) with a registered
    planner (by name, ``options`` to its constructor) or a Planner instance.

    Every input is validated before the first solve, and the plan is checked
    (:func:`~mpcpush.planning.checks.check_plan`) before it is returned: a ScenarioError for bad input,
    a SolverError for a failed solve or check. Returns the sampled, connected plan.
    """
    sc = load_scenario(scenario)
    pl = planner_for(planner, options)
    size = sc.size()
    check_planner(pl, sc.dt, size.samples, size.planned)
    with numerics(pl.name):
        result, problems = _solve(sc, pl)
        check_plan(result, problems, [(d.t, d.com_vel_delta) for d in sc.disturbances])
    return result


def _solve(sc: Scenario, pl: Planner) -> tuple[Plan, list[PlanningProblem]]:
    timeline = FootstepTimeline.from_scenario(sc)
    events = event_timelines(sc)
    problem = problem_at(sc, timeline, initial_state(sc))
    problems = [problem]
    pieces: list[Trajectory] = [pl.trajectory(problem)]
    refs: list[PiecewisePolynomial] = [problem.zmp_reference]
    spans = [(problem.t0, timeline)]
    for t, kind, ev, tl in events:
        state = state_at(pieces[-1], t)
        if kind == "disturbance":
            state = state.kicked(ev.com_vel_delta)
        problem = problem_at(sc, tl, state)
        problems.append(problem)
        pieces.append(pl.trajectory(problem))
        refs.append(problem.zmp_reference)
        spans.append((t, tl))
    traj = pieces[0] if len(pieces) == 1 else ConnectedTrajectory(tuple(pieces))
    ref = refs[0]
    for r in refs[1:]:
        ref = ref.concatenate(r)
    result = Plan.from_trajectory(pl.name, traj, ref, sc.dt, pl.timings(),
                                  tuple(e[0] for e in events))
    margin = np.empty(len(result.t))
    starts = np.array([s for s, _ in spans])
    which = np.clip(np.searchsorted(starts, result.t, side="right") - 1, 0, len(spans) - 1)
    for k, (_, tl) in enumerate(spans):
        sel = which == k
        margin[sel] = tl.zmp_margin(result.t[sel], result.zmp[sel])
    return replace(result, zmp_margin=margin), problems
