"""The QP layer of the MPC backends: daqp and osqp called directly equal the qpsolvers path,
and every failure names the solver and the check that failed."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import mpcpush
from mpcpush.errors import SolverError
from mpcpush.planning.scenario_plan import initial_state, problem_at
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import load_scenario
from mpcpush.solvers import get_planner
from mpcpush.solvers.lmpc import shifted
from mpcpush.solvers.qp import FixedQP, available_qp_solvers


@pytest.fixture(scope="module")
def lmpc_qps() -> tuple[FixedQP, list[tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """The lmpc QP of a walk with two COG kicks (constraints active) and the vectors of the
    QPs lmpc[quadprog] solves on it, in order."""
    from conftest import example

    sc = copy.deepcopy(example("three_steps"))
    sc["dt"] = 0.01
    sc["footsteps"] = [{"side": "right", "x": 0.15, "y": -0.1}, {"side": "left", "x": 0.3, "y": 0.1}]
    sc["timing"]["final_stop"] = 2.0
    sc["disturbances"] = [{"t": 2.2, "com_vel_delta": [0.1, 0.1]}, {"t": 4.0, "com_vel_delta": [0.1, -0.1]}]
    scenario = load_scenario(sc)
    planner = get_planner("lmpc", solver="quadprog")
    _, qp = planner.built_for(problem_at(scenario, FootstepTimeline.from_scenario(scenario),
                                         initial_state(scenario)))
    seen = []
    solve = qp.solve

    def record(q, lower=None, upper=None, initial=None):
        seen.append((q.copy(), lower.copy(), upper.copy()))
        return solve(q, lower, upper)

    qp.solve = record
    mpcpush.plan(sc, planner)
    return qp, seen


@pytest.mark.parametrize("solver", sorted({"daqp", "osqp"} & set(available_qp_solvers())))
def test_direct_call_equals_qpsolvers(lmpc_qps, solver: str) -> None:
    """On every recorded lmpc QP the direct call's minimiser equals the qpsolvers path's to
    1e-9 (daqp, measured 6e-11) or 1e-3 (osqp: both stop at eps 1e-8 on the residuals from
    other warm starts; measured 9e-4 on jerks of up to 10 m/s^3)."""
    qp, seen = lmpc_qps
    direct, via = FixedQP(qp.P, qp.G, solver), FixedQP(qp.P, qp.G, solver, direct=False)
    N = len(qp.P) // 2
    x_prev = None
    worst = 0.0
    for q, lo, hi in seen:
        x = direct.solve(q, lo, hi, initial=None if x_prev is None else shifted(x_prev, N))
        worst = max(worst, float(np.abs(x - via.solve(q, lo, hi)).max()))
        x_prev = x
    assert worst < (1e-9 if solver == "daqp" else 1e-3)


@pytest.mark.skipif("osqp" not in available_qp_solvers(), reason="osqp not installed")
def test_osqp_compiled_solver_equals_its_wrapper(lmpc_qps) -> None:
    """osqp's compiled solver, called as FixedQP does, gives the wrapper's minimisers bit for
    bit (the same update, warm start and solve)."""
    qp, seen = lmpc_qps
    fast, wrapped = FixedQP(qp.P, qp.G, "osqp"), FixedQP(qp.P, qp.G, "osqp")
    wrapped._osqp_raw = None
    x_prev = None
    for q, lo, hi in seen:
        guess = None if x_prev is None else shifted(x_prev, len(qp.P) // 2)
        x_prev = fast.solve(q, lo, hi, initial=guess)
        np.testing.assert_array_equal(x_prev, wrapped.solve(q, lo, hi, initial=guess))


def box_qp(solver: str) -> FixedQP:
    """``min |x|^2`` over two variables with the rows x0, x0 and x1."""
    return FixedQP(np.eye(2), np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), solver)


@pytest.mark.parametrize("solver", available_qp_solvers())
def test_empty_bounds_are_named(solver: str) -> None:
    """A row whose lower bound exceeds its upper one raises a SolverError naming the solver,
    the check and the row."""
    with pytest.raises(SolverError, match=rf"^{solver}: empty bounds at constraint row 1: 2 > 1$"):
        box_qp(solver).solve(np.zeros(2), np.array([-1.0, 2.0, -1.0]), np.array([1.0, 1.0, 1.0]))


@pytest.mark.parametrize(("solver", "check"), [("daqp", r"exitflag -1 \(infeasible\)"),
                                               ("osqp", "status 'primal infeasible'"),
                                               ("quadprog", r"no solution found")])
def test_infeasible_qp_is_named(solver: str, check: str) -> None:
    """x0 <= 0 and x0 >= 1 on two rows (bounds consistent row by row): the SolverError names
    the solver and what it reported."""
    if solver not in available_qp_solvers():
        pytest.skip(f"{solver} not installed")
    with pytest.raises(SolverError, match=rf"^{solver}: {check}") as info:
        box_qp(solver).solve(np.zeros(2), np.array([-5.0, 1.0, -1.0]), np.array([0.0, 5.0, 1.0]))
    assert info.value.problem.P.shape == (2, 2)


@pytest.mark.parametrize("solver", sorted({"daqp", "osqp"} & set(available_qp_solvers())))
def test_non_finite_gradient_is_named(solver: str) -> None:
    """A NaN in the gradient gives no silent NaN minimiser: a SolverError names the solver."""
    with pytest.raises(SolverError, match=rf"^{solver}: "):
        box_qp(solver).solve(np.array([np.nan, 0.0]), -np.ones(3), np.ones(3))
