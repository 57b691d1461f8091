"""Cross-validation of the planner backends (preview, preview-qp, lmpc, nmpc) and the analytic planner.

Every planner is run through ``mpcpush.plan`` on the same scenario; the tolerances are stated
in each test with the value measured when it was written.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

import mpcpush
from mpcpush.errors import PlannerNotFound, ScenarioError, SolverError
from mpcpush.lipm.model import zmp_from_cog
from mpcpush.planning.interface import HandForce
from mpcpush.planning.scenario_plan import initial_state, problem_at
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import load_scenario
from mpcpush.solvers import get_planner
from mpcpush.solvers.qp import available_qp_solvers

RECEDING = ("preview", "preview-qp", "lmpc", "nmpc")

QP_TOLERANCE = {"daqp": 1e-9, "quadprog": 1e-9, "osqp": 1e-6, "proxqp": 1e-6, "clarabel": 1e-7}
"""COG agreement [m] of ``lmpc`` per QP solver with quadprog (active-set, exact) on the same
problem; measured 1.5e-14 (daqp, called directly), 9e-8 (osqp, called directly, warm-started
from the shifted jerks, constraints active), 5e-9 (proxqp), 8e-11 (clarabel)."""


@pytest.fixture
def coarse(three_steps: dict) -> dict:
    """Three 0.17 m steps sampled at 10 ms (the MPC period, 0.1 s, is a multiple of it)."""
    sc = copy.deepcopy(three_steps)
    sc["dt"] = 0.01
    return sc


@pytest.fixture
def kicked(coarse: dict) -> dict:
    """Two steps with two 0.12 m/s COG velocity kicks (per axis): large enough for lmpc's ZMP constraints
    to become active, small enough to be recoverable without changing the footsteps."""
    sc = copy.deepcopy(coarse)
    sc["footsteps"] = [{"side": "right", "x": 0.15, "y": -0.09}, {"side": "left", "x": 0.3, "y": 0.09}]
    sc["timing"]["final_stop"] = 2.0
    sc["disturbances"] = [{"t": 2.2, "com_vel_delta": [0.12, 0.12]},
                          {"t": 4.0, "com_vel_delta": [0.12, -0.12]}]
    return sc


def final_support_centre(sc: dict) -> np.ndarray:
    tl = FootstepTimeline.from_scenario(load_scenario(sc))
    return tl.final_zmp


def test_every_backend_is_registered() -> None:
    """The five planners of the issue are in the registry and available on this machine."""
    assert set(mpcpush.available_planners()) >= {"analytic", *RECEDING}


def test_preview_qp_equals_preview(coarse: dict) -> None:
    """The preview QP (quadprog) reproduces Kajita's preview law: COG equal to 1e-6 m
    (measured 1.4e-11 m), ZMP to 1e-6 m."""
    a = mpcpush.plan(coarse, "preview")
    b = mpcpush.plan(coarse, "preview-qp")
    assert np.abs(a.com - b.com).max() < 1e-6
    assert np.abs(a.zmp - b.zmp).max() < 1e-6


@pytest.mark.parametrize("name", RECEDING)
def test_lipm_identity_holds(coarse: dict, name: str) -> None:
    """Each plan's arrays satisfy ZMP = COG - COG''/omega² (eq 6) to 1e-9 m."""
    p = mpcpush.plan(coarse, name)
    w = load_scenario(coarse).omega
    assert np.abs(zmp_from_cog(p.com, p.com_acc, w) - p.zmp).max() < 1e-9


@pytest.mark.parametrize("name", RECEDING)
def test_cog_comes_to_rest_over_final_support(coarse: dict, name: str) -> None:
    """At the end of the final stop the COG is within 1 cm of the final support centre and
    slower than 2 cm/s (measured: 1.5 mm, 6 mm/s for the MPCs)."""
    p = mpcpush.plan(coarse, name)
    assert np.abs(p.com[-1] - final_support_centre(coarse)).max() < 0.01
    assert np.abs(p.com_vel[-1]).max() < 0.02


@pytest.mark.parametrize("solver", available_qp_solvers())
def test_lmpc_zmp_inside_support_polygon(kicked: dict, solver: str) -> None:
    """After two COG kicks the lmpc ZMP is inside the support polygon at every sample,
    to the solver's tolerance (the constraints are active: measured min margin 0)."""
    p = mpcpush.plan(kicked, "lmpc", solver=solver)
    assert p.zmp_margin.min() > -QP_TOLERANCE[solver]
    assert p.zmp_margin.min() < 1e-3  # the constraints were needed


def test_analytic_has_no_zmp_constraints(kicked: dict) -> None:
    """The same kicks push the unconstrained analytic connection's ZMP out of the polygon
    (measured -61 mm): the reason the constrained backends exist."""
    assert mpcpush.plan(kicked, "analytic").zmp_margin.min() < -0.01


@pytest.mark.parametrize("solver", available_qp_solvers())
def test_lmpc_agrees_across_qp_solvers(kicked: dict, solver: str) -> None:
    """lmpc with each QP solver matches lmpc with quadprog (per-solver tolerance QP_TOLERANCE)."""
    ref = mpcpush.plan(kicked, "lmpc", solver="quadprog")
    p = mpcpush.plan(kicked, "lmpc", solver=solver)
    assert np.abs(p.com - ref.com).max() < QP_TOLERANCE[solver]


@pytest.mark.parametrize("name", ["analytic", *RECEDING])
def test_every_planner_recovers_from_kicks(kicked: dict, name: str) -> None:
    """Closed loop on the ideal LIPM: after the last kick every planner brings the COG within
    1 cm of the final support centre and below 2 cm/s (measured 1.5 mm, 4 mm/s)."""
    p = mpcpush.plan(kicked, name)
    assert np.all(np.isfinite(p.com))
    assert np.abs(p.com[-1] - final_support_centre(kicked)).max() < 0.01
    assert np.abs(p.com_vel[-1]).max() < 0.02


def test_nmpc_equals_lmpc_without_hand_force(kicked: dict) -> None:
    """With zero hand force the casadi program is lmpc's QP: COG within 1e-4 m (measured 6e-11)."""
    a = mpcpush.plan(kicked, "lmpc", solver="quadprog")
    b = mpcpush.plan(kicked, "nmpc")
    assert np.abs(a.com - b.com).max() < 1e-4


def test_nmpc_hand_force_shifts_cog_by_eq1(coarse: dict) -> None:
    """A constant push f = 70 N at z_H = 0.8 m on a 58 kg robot: eq (1) moves the ZMP by
    -z_H f/(M g), so at rest the COG and its LIPM ZMP settle that far *ahead* of the no-force
    plan: equal to 1 mm after a 3 s final stop (measured 0.1 mm)."""
    coarse["timing"]["final_stop"] = 3.0
    sc = load_scenario(coarse)
    problem = problem_at(sc, FootstepTimeline.from_scenario(sc), initial_state(sc))
    force = HandForce((70.0, 0.0), height=0.8, mass=58.0)
    pushed = dataclasses.replace(problem, hand_force=force)
    planner = get_planner("nmpc")
    free, loaded = planner.plan(problem), planner.plan(pushed)
    shift = force.zmp_shift(sc.gravity)
    assert shift[0] == pytest.approx(-0.8 * 70.0 / (58.0 * 9.81))
    np.testing.assert_allclose(loaded.com[-1] - free.com[-1], -shift, atol=1e-3)
    np.testing.assert_allclose(loaded.zmp[-1] - free.zmp[-1], -shift, atol=1e-3)


def test_nmpc_equals_lmpc_with_hand_force(coarse: dict) -> None:
    """With a known hand force both MPCs solve the same QP: COG within 1e-4 m (measured 1e-10)."""
    sc = load_scenario(coarse)
    problem = problem_at(sc, FootstepTimeline.from_scenario(sc), initial_state(sc))
    pushed = dataclasses.replace(problem, hand_force=HandForce((70.0, -20.0), height=0.8, mass=58.0))
    a = get_planner("lmpc", solver="quadprog").plan(pushed)
    b = get_planner("nmpc").plan(pushed)
    assert np.abs(a.com - b.com).max() < 1e-4


@pytest.mark.parametrize("name", ["preview", "lmpc", "nmpc"])
def test_hand_force_shift_is_the_same_in_every_backend(coarse: dict, name: str) -> None:
    """preview and lmpc carry the eq (1) shift like nmpc: final COG offset equal to 1 mm."""
    sc = load_scenario(coarse)
    problem = problem_at(sc, FootstepTimeline.from_scenario(sc), initial_state(sc))
    force = HandForce((40.0, 10.0), height=0.8, mass=58.0)
    planner = get_planner(name)
    free = planner.plan(problem)
    loaded = planner.plan(dataclasses.replace(problem, hand_force=force))
    np.testing.assert_allclose(loaded.com[-1] - free.com[-1], -force.zmp_shift(sc.gravity), atol=1e-3)


@pytest.mark.parametrize("name", ["analytic", *RECEDING])
@pytest.mark.parametrize(("path", "value", "field"), [
    (("com_height",), -0.8, "com_height"),
    (("timing", "single_support"), 0.0, "timing.single_support"),
    (("footsteps",), [], "footsteps"),
    (("initial", "com"), [float("nan"), 0.0], "initial.com"),
])
def test_bad_input_is_rejected_by_every_planner(coarse: dict, name: str, path: tuple, value,
                                                field: str) -> None:
    """Every backend rejects the same bad scenarios with a ScenarioError naming the field."""
    sc = copy.deepcopy(coarse)
    node = sc
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
        mpcpush.plan(sc, name)


@pytest.mark.parametrize(("name", "options", "field"), [
    ("preview", {"horizon": -1.0}, "horizon"),
    ("lmpc", {"period": 0.015}, "period"),
    ("lmpc", {"solver": "cplex"}, "solver"),
    ("nmpc", {"solver": "snopt"}, "solver"),
    ("preview-qp", {"solver": "nope"}, "solver"),
])
def test_bad_planner_options_are_named(coarse: dict, name: str, options: dict, field: str) -> None:
    """A bad planner option raises a ScenarioError naming it, before any solve."""
    with pytest.raises(ScenarioError, match=field):
        mpcpush.plan(coarse, name, **options)


def test_unknown_planner_lists_known_names(coarse: dict) -> None:
    with pytest.raises(PlannerNotFound, match="lmpc"):
        mpcpush.plan(coarse, "mpc-of-the-future")


@pytest.mark.parametrize("solver", available_qp_solvers())
def test_infeasible_mpc_raises_with_the_qp(kicked: dict, solver: str) -> None:
    """A 0.3 m/s kick lets no jerk keep the ZMP in the polygon during the next period: lmpc
    raises a SolverError naming the solver and carrying the QP, never returns NaN."""
    sc = copy.deepcopy(kicked)
    sc["disturbances"] = [{"t": 2.2, "com_vel_delta": [0.3, 0.3]}]
    with pytest.raises(SolverError, match=solver) as info:
        mpcpush.plan(sc, "lmpc", solver=solver)
    assert info.value.problem is not None
    assert info.value.problem.P.shape[0] > 0


def test_infeasible_nmpc_raises(kicked: dict) -> None:
    """The casadi formulation reports ipopt's infeasibility as a SolverError."""
    sc = copy.deepcopy(kicked)
    sc["initial"]["zmp"] = sc["initial"]["com"] = [0.3, 0.0]  # ZMP 18 cm ahead of the soles
    with pytest.raises(SolverError, match="ipopt"):
        mpcpush.plan(sc, "nmpc")


def test_missing_qp_solver_names_the_install(coarse: dict, monkeypatch: pytest.MonkeyPatch) -> None:
    """A QP solver that is not installed is named with its pip install hint."""
    import qpsolvers

    monkeypatch.setattr(qpsolvers, "available_solvers", [s for s in qpsolvers.available_solvers
                                                         if s != "daqp"])
    with pytest.raises(ScenarioError, match="pip install daqp"):
        mpcpush.plan(coarse, "lmpc", solver="daqp")


def test_missing_backend_package_names_the_install(coarse: dict, monkeypatch: pytest.MonkeyPatch) -> None:
    """A backend whose package is missing is reported with the install hint, not an ImportError."""
    from mpcpush import solvers

    spec = solvers.REGISTRY["nmpc"]
    monkeypatch.setitem(solvers.REGISTRY, "nmpc", dataclasses.replace(spec, requires=("casadi_nope",)))
    assert "nmpc" not in mpcpush.available_planners()
    with pytest.raises(PlannerNotFound, match="pip install casadi_nope"):
        mpcpush.plan(coarse, "nmpc")
