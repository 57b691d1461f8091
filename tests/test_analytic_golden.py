"""The analytic replans equal those of the code before the fast replan (commit 36cd0d9).

``tests/data/analytic_replans.npz`` holds, for the three scenarios of
``tests/data/hrp2_like_scenarios/`` (the bundled examples as they were then: an HRP-2-like
pendulum, 0.8 m high, feet 0.2 m apart; the bundled ones now fit the built-in humanoid), both ZMP-velocity
variants and the three terminal conditions, the plan from the initial state and two replans
from kicked states (54 connections; the states are stored too), as computed by
``AnalyticPlanner.trajectory`` at 36cd0d9: ``P``, ``Q``, the particular and the ZMP
coefficients. Stored data is compared within tolerances written in each test, never bit for
bit: another CPU, numpy build or LAPACK kernel gives other last bits (the coefficients of the
hyperbolic terms reach 2.6e5, so an ulp of them is ~5e-11). That a replan repeats its own bits
in one process is tested without stored data: tests/test_analytic_repeat.py.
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

pytestmark = pytest.mark.kernels  # stored data / same-process equality: also run under other kernels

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


COEFF_RTOL = 1e-9
"""Coefficients against the stored ones, relative to the largest stored coefficient of the same
array (measured 1.6e-11 at worst on an AMD EPYC, also with numpy's AVX2/FMA3 and OpenBLAS's
Haswell kernels disabled; 1e-15 on the machine that wrote them)."""
COG_TOLERANCE = 1e-9
"""[m, m/s]: the COG position and velocity of a connection against the stored one (measured
6.2e-11 at worst: a 54 ms first section, rcond 2e-9)."""


def assert_close_to_stored(key: str, name: str, value: np.ndarray) -> None:
    """``value`` equals the stored ``key/name`` within :data:`COEFF_RTOL` of its scale."""
    stored = DATA[f"{key}/{name}"]
    scale = float(np.abs(stored).max())
    np.testing.assert_allclose(value, stored, rtol=0, atol=COEFF_RTOL * scale, err_msg=name)


@pytest.mark.parametrize(("key", "problem"), CASES, ids=[k for k, _ in CASES])
def test_banded_connection_equals_the_stored_one(key: str, problem: PlanningProblem) -> None:
    """With the solution map disabled (``map_sections=0``) a replan gives the stored P, Q and
    particular coefficients within COEFF_RTOL (its repetition's bits:
    tests/test_analytic_repeat.py)."""
    traj = AnalyticPlanner(map_sections=0).trajectory(problem)
    for name in ("P", "Q"):
        assert_close_to_stored(key, name, getattr(traj, name))
    assert_close_to_stored(key, "particular", traj.particular.coeffs)


@pytest.mark.parametrize(("key", "problem"), CASES, ids=[k for k, _ in CASES])
def test_banded_connection_gives_the_stored_cog(key: str, problem: PlanningProblem) -> None:
    """The banded connection's COG position and velocity equal the stored trajectory's within
    COG_TOLERANCE (measured 2.4e-11)."""
    planner = AnalyticPlanner(map_sections=0)
    traj = planner.trajectory(problem)
    t = np.linspace(problem.t0, problem.tf, 400)
    new, old = traj.evaluate(t), before(key, problem).evaluate(t)
    assert np.abs(new.com - old.com).max() < COG_TOLERANCE
    assert np.abs(new.com_vel - old.com_vel).max() < COG_TOLERANCE


@pytest.mark.parametrize(("key", "problem"), CASES, ids=[k for k, _ in CASES])
def test_mapped_replan_equals_the_stored_cog(key: str, problem: PlanningProblem) -> None:
    """A second replan of the same timing (the solution map) gives the stored COG position
    and velocity within COG_TOLERANCE (measured 6.2e-11 at worst: a 54 ms first section, rcond
    2e-9; 1e-14 typically)."""
    planner = AnalyticPlanner()
    planner.trajectory(problem)
    traj = planner.trajectory(problem)
    assert "map" in planner.built_for(problem).memo
    t = np.linspace(problem.t0, problem.tf, 400)
    new, old = traj.evaluate(t), before(key, problem).evaluate(t)
    assert np.abs(new.com - old.com).max() < COG_TOLERANCE
    assert np.abs(new.com_vel - old.com_vel).max() < COG_TOLERANCE


@pytest.mark.parametrize(("key", "problem"), CASES, ids=[k for k, _ in CASES])
def test_zmp_plan_equals_the_stored_spline(key: str, problem: PlanningProblem) -> None:
    """The ZMP spline derived by eq (8) equals the stored one within COG_TOLERANCE [m]
    (measured 1.2e-11 on an AMD EPYC, 4e-15 on the machine that wrote it: eq (8) differences
    the large hyperbolic coefficients)."""
    traj = AnalyticPlanner().trajectory(problem)
    ref = AnalyticPlanner().reference(problem)
    old = mpcpush.PiecewisePolynomial(ref.knots, DATA[f"{key}/zmp_plan"])
    t = np.linspace(problem.t0, problem.tf, 400)
    assert np.abs(traj.zmp_plan(t) - old(t)).max() < COG_TOLERANCE
