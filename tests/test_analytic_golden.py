"""The analytic replans equal those of the code before the fast replan (commit 36cd0d9).

``tests/data/analytic_replans.npz`` holds, for the three scenarios of
``tests/data/hrp2_like_scenarios/`` (the bundled examples as they were then: an HRP-2-like
pendulum, 0.8 m high, feet 0.2 m apart; the bundled ones now fit the built-in humanoid), both ZMP-velocity
variants and the three terminal conditions, the plan from the initial state and two replans
from kicked states (54 connections; the states are stored too), as computed by
``AnalyticPlanner.trajectory`` at 36cd0d9: ``P``, ``Q``, the particular and the ZMP
coefficients. The banded path does the same floating-point operations as that code, so it is
compared bitwise (with this machine's numpy and LAPACK); the solution map and the ZMP spline
(now derived by eq 8) to tolerances.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import mpcpush
from mpcpush.lipm.model import LIPMState
from mpcpush.lipm.trajectory import ClosedFormCOG
from mpcpush.planning.interface import PlanningProblem
from mpcpush.planning.scenario_plan import initial_state, problem_at
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.solvers.analytic import AnalyticPlanner, _closed_form

DATA = np.load(Path(__file__).parent / "data" / "analytic_replans.npz")
EXAMPLES = Path(__file__).parent / "data" / "hrp2_like_scenarios"


def cases() -> Iterator[tuple[str, PlanningProblem]]:
    """Every stored connection as ``(key, problem)``."""
    for name in ("three_steps", "replan_shorter", "disturbed"):
        raw = json.loads((EXAMPLES / f"{name}.json").read_text())
        for zvc in (True, False):
            for term in ("position", "dcm", "rest"):
                sc = mpcpush.Scenario.from_dict({**raw, "zmp_velocity_conditions": zvc,
                                                 "terminal": term})
                tl = FootstepTimeline.from_scenario(sc)
                yield f"{name}-{zvc}-{term}-0", problem_at(sc, tl, initial_state(sc))
                for k in (1, 2):
                    v = DATA[f"{name}-{zvc}-{term}-{k}/state"]
                    state = LIPMState(float(v[0]), v[1:3], v[3:5], v[5:7], v[7:9])
                    yield f"{name}-{zvc}-{term}-{k}", problem_at(sc, tl, state)


CASES = list(cases())


def before(key: str, problem: PlanningProblem) -> ClosedFormCOG:
    """The stored trajectory of ``key``."""
    ref = AnalyticPlanner().reference(problem)
    return _closed_form(problem.omega, ref.knots, DATA[f"{key}/P"], DATA[f"{key}/Q"],
                        DATA[f"{key}/particular"])


@pytest.mark.parametrize(("key", "problem"), CASES, ids=[k for k, _ in CASES])
def test_banded_connection_is_bitwise_unchanged(key: str, problem: PlanningProblem) -> None:
    """With the solution map disabled (``map_sections=0``) a replan, also a repeated one, gives
    the stored P, Q and particular coefficients bit for bit."""
    planner = AnalyticPlanner(map_sections=0)
    planner.trajectory(problem)
    traj = planner.trajectory(problem)
    np.testing.assert_array_equal(traj.P, DATA[f"{key}/P"])
    np.testing.assert_array_equal(traj.Q, DATA[f"{key}/Q"])
    np.testing.assert_array_equal(traj.particular.coeffs, DATA[f"{key}/particular"])


@pytest.mark.parametrize(("key", "problem"), CASES, ids=[k for k, _ in CASES])
def test_mapped_replan_equals_the_stored_cog(key: str, problem: PlanningProblem) -> None:
    """A second replan of the same timing (the solution map) gives the stored COG position
    and velocity to 1e-10 m, m/s (measured 2.9e-11 at worst: a 54 ms first section, rcond
    2e-9; 1e-14 typically)."""
    planner = AnalyticPlanner()
    planner.trajectory(problem)
    traj = planner.trajectory(problem)
    assert "map" in planner.built_for(problem).memo
    t = np.linspace(problem.t0, problem.tf, 400)
    new, old = traj.evaluate(t), before(key, problem).evaluate(t)
    assert np.abs(new.com - old.com).max() < 1e-10
    assert np.abs(new.com_vel - old.com_vel).max() < 1e-10


@pytest.mark.parametrize(("key", "problem"), CASES, ids=[k for k, _ in CASES])
def test_zmp_plan_equals_the_stored_spline(key: str, problem: PlanningProblem) -> None:
    """The ZMP spline derived by eq (8) equals the stored one to 1e-12 m (measured 4e-15)."""
    traj = AnalyticPlanner().trajectory(problem)
    ref = AnalyticPlanner().reference(problem)
    old = mpcpush.PiecewisePolynomial(ref.knots, DATA[f"{key}/zmp_plan"])
    t = np.linspace(problem.t0, problem.tf, 400)
    assert np.abs(traj.zmp_plan(t) - old(t)).max() < 1e-12
