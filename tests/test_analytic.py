"""The analytic planner (eqs 5-17): LIPM identity, connection, continuity, terminal conditions."""

from __future__ import annotations

import numpy as np
import pytest

import mpcpush
from mpcpush.errors import ScenarioError, SolverError
from mpcpush.lipm.trajectory import ClosedFormCOG
from mpcpush.planning.scenario_plan import initial_state, problem_at
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.solvers.analytic import AnalyticPlanner, connect_banded, prepare_reference
from mpcpush.solvers.connection import build_connection, right_hand_side

TOL = 1e-9  # [m], [m/s]: identities and continuity of the closed form
VARIANTS = [(zvc, term) for zvc in (True, False) for term in ("position", "dcm", "rest")]


def solve(raw: dict, **changes) -> tuple[ClosedFormCOG, mpcpush.PlanningProblem]:
    sc = mpcpush.Scenario.from_dict({**raw, **changes})
    problem = problem_at(sc, FootstepTimeline.from_scenario(sc), initial_state(sc))
    return AnalyticPlanner().trajectory(problem), problem


@pytest.mark.parametrize(("zvc", "terminal"), VARIANTS)
def test_lipm_identity_on_samples(three_steps: dict, zvc: bool, terminal: str) -> None:
    """Eq (6) holds on the sampled plan: zmp = com - com_acc / omega^2 equals the ZMP spline."""
    traj, _ = solve(three_steps, zmp_velocity_conditions=zvc, terminal=terminal)
    t = np.linspace(traj.t0, traj.tf, 3001)
    s = traj.evaluate(t)
    assert np.max(np.abs(s.zmp(traj.omega) - traj.zmp_plan(t))) <= TOL


def test_derivatives_match_finite_differences(three_steps: dict) -> None:
    """`com_vel`, `com_acc` agree with central differences of `com` (h = 1e-5 s: 1e-7, 1e-4)."""
    plan = mpcpush.plan(three_steps)
    traj, h = plan.trajectory, 1e-5
    t = plan.t[1:-1]
    t = t[np.min(np.abs(t[:, None] - plan.knots[None]), axis=1) > 2 * h]
    lo, mid, hi = traj.evaluate(t - h), traj.evaluate(t), traj.evaluate(t + h)
    assert np.max(np.abs((hi.com - lo.com) / (2 * h) - mid.com_vel)) < 1e-7
    assert np.max(np.abs((hi.com - 2 * mid.com + lo.com) / h**2 - mid.com_acc)) < 1e-4
    np.testing.assert_array_equal(plan.com_vel[1:-1], traj.evaluate(plan.t[1:-1]).com_vel)


@pytest.mark.parametrize(("zvc", "terminal"), VARIANTS)
def test_cog_continuous_at_every_knot(three_steps: dict, zvc: bool, terminal: str) -> None:
    """COG position and velocity (and the ZMP) are continuous at every knot (1e-9)."""
    traj, _ = solve(three_steps, zmp_velocity_conditions=zvc, terminal=terminal)
    kn = traj.knots[1:-1]
    left, right = traj.evaluate(kn, side="left"), traj.evaluate(kn)
    assert np.max(np.abs(left.com - right.com)) <= TOL
    assert np.max(np.abs(left.com_vel - right.com_vel)) <= TOL
    assert np.max(np.abs(traj.zmp_plan(kn, side="left") - traj.zmp_plan(kn))) <= TOL


@pytest.mark.parametrize(("zvc", "terminal"), VARIANTS)
def test_initial_state_matched(three_steps: dict, zvc: bool, terminal: str) -> None:
    """COG position/velocity and ZMP position (and velocity) match the initial state."""
    raw = {**three_steps, "initial": {"com": [0.01, -0.02], "com_vel": [0.05, 0.03],
                                      "zmp": [0.02, 0.01], "zmp_vel": [0.1, -0.05]}}
    traj, pr = solve(raw, zmp_velocity_conditions=zvc, terminal=terminal)
    s = traj.evaluate([traj.t0])
    assert np.max(np.abs(s.com[0] - pr.initial.com)) <= TOL
    assert np.max(np.abs(s.com_vel[0] - pr.initial.com_vel)) <= TOL
    assert np.max(np.abs(traj.zmp_plan(traj.t0) - pr.initial.zmp)) <= TOL
    if zvc:
        assert np.max(np.abs(traj.zmp_plan(traj.t0, 1) - pr.initial.zmp_vel)) <= TOL


@pytest.mark.parametrize(("zvc", "terminal"), VARIANTS)
def test_untouched_sections_track_reference(three_steps: dict, zvc: bool, terminal: str) -> None:
    """Sections that are not re-solved realise the reference ZMP exactly (1e-9 m)."""
    traj, pr = solve(three_steps, zmp_velocity_conditions=zvc, terminal=terminal)
    ref = pr.zmp_reference
    t = np.linspace(ref.t0, ref.tf, 4001)
    sec = ref.section_index(t)
    last = ref.sections - 1 if terminal == "rest" else ref.sections
    inner = (sec > 0) & (sec < last)
    zmp = traj.evaluate(t).zmp(traj.omega)
    assert np.max(np.abs(zmp[inner] - ref(t[inner]))) <= TOL


@pytest.mark.parametrize("zvc", [True, False])
def test_terminal_conditions_hold(three_steps: dict, zvc: bool) -> None:
    """position: x(tf) = final ZMP (eq 13); dcm: x + x'/omega = final ZMP; rest: both x, x' = 0."""
    for terminal in ("position", "dcm", "rest"):
        traj, pr = solve(three_steps, zmp_velocity_conditions=zvc, terminal=terminal)
        end = traj.evaluate([traj.tf])
        zf = pr.final_zmp
        if terminal == "position":
            assert np.max(np.abs(end.com[0] - zf)) <= TOL
        elif terminal == "dcm":
            assert np.max(np.abs(end.com[0] + end.com_vel[0] / traj.omega - zf)) <= TOL
        else:
            assert np.max(np.abs(end.com[0] - zf)) <= TOL
            assert np.max(np.abs(end.com_vel[0])) <= TOL


def test_replan_keeps_continuity(replan_shorter: dict) -> None:
    """A replan with shorter steps keeps COG position/velocity and ZMP continuous at t (1e-9)."""
    plan = mpcpush.plan(replan_shorter)
    traj = plan.trajectory
    t = plan.events[0]
    before = traj.pieces[0].evaluate([t])
    after = traj.pieces[1].evaluate([t])
    w = plan.omega
    assert np.max(np.abs(before.com - after.com)) <= TOL
    assert np.max(np.abs(before.com_vel - after.com_vel)) <= TOL
    assert np.max(np.abs(before.zmp(w) - after.zmp(w))) <= TOL
    assert np.max(np.abs(before.zmp_vel(w) - after.zmp_vel(w))) <= TOL
    np.testing.assert_allclose(plan.com[-1], [0.58, 0.0], atol=TOL)


def test_banded_solve_equals_dense_solve(three_steps: dict) -> None:
    """The banded LU solution of eq (17) equals numpy.linalg.solve on the dense Z (1e-10)."""
    _, pr = solve(three_steps)
    ref = prepare_reference(pr.zmp_reference, 0.05)
    Z = build_connection(ref.durations, pr.omega, True, "rest", ref.degree)
    s = pr.initial
    state = np.stack([s.com, s.com_vel, s.zmp, s.zmp_vel])
    b, _ = right_hand_side(Z, ref.coeffs, state)
    banded = connect_banded(Z, ref, state)
    y = np.linalg.solve(Z.dense(), b)
    m = Z.sections
    assert np.max(np.abs(y[5 : 5 + 2 * m : 2] - banded.P)) < 1e-10
    assert np.max(np.abs(y[6 : 6 + 2 * m : 2] - banded.Q)) < 1e-10
    assert np.max(np.abs(y[:5] - banded.particular.coeffs[0, :5])) < 1e-10


def test_system_size_is_2m_plus_3_or_5(three_steps: dict) -> None:
    """Z has 2m + 3 rows for the basic method and 2m + 5 with the ZMP velocity conditions."""
    _, pr = solve(three_steps)
    T = pr.zmp_reference.durations
    m = len(T)
    assert build_connection(T, pr.omega, False, "position").size == 2 * m + 3
    assert build_connection(T, pr.omega, True, "position").size == 2 * m + 5


def test_factorisation_is_reused(three_steps: dict) -> None:
    """Two solves with the same timing build Z once (cached by the section durations)."""
    sc = mpcpush.Scenario.from_dict(three_steps)
    tl = FootstepTimeline.from_scenario(sc)
    planner = AnalyticPlanner()
    problem = problem_at(sc, tl, initial_state(sc))
    planner.trajectory(problem)
    built = planner.built_for(problem)
    planner.trajectory(problem)
    assert len(planner._cache) == 1
    assert planner.built_for(problem) is built


def test_factorisation_is_reused_at_other_absolute_times() -> None:
    """The same push/step cycle started at 3.7 s and at 8.0 s (durations equal up to float
    noise of the knot differences) shares one factorisation; the COG agrees with a fresh build
    to 1e-9 m."""
    from mpcpush.control.cycle import PushingTiming, pushing_cycle
    from mpcpush.lipm.model import LIPMState
    from mpcpush.planning.interface import PlanningProblem

    def problem(t0: float) -> PlanningProblem:
        tl = pushing_cycle(t0, (0.0, 0.09), (0.0, -0.09), (0.02, 0.0), 0.17, 0.08, 70.0,
                           PushingTiming(), 0.22, 0.12).timeline
        state = LIPMState.make(t0, [0.03, 0.0], [0.01, 0.0], [0.02, 0.0], [0.0, 0.0])
        return PlanningProblem(initial=state, zmp_reference=tl.zmp_reference(), omega=3.5,
                               dt=0.002, terminal="dcm")

    planner = AnalyticPlanner()
    first, later = problem(3.7), problem(8.0)
    assert not np.array_equal(np.diff(first.zmp_reference.knots), np.diff(later.zmp_reference.knots))
    planner.trajectory(first)
    shared = planner.trajectory(later)
    assert len(planner._cache) == 1
    fresh = AnalyticPlanner().trajectory(later)
    t = np.linspace(later.t0, later.tf, 50)
    np.testing.assert_allclose(shared.evaluate(t).com, fresh.evaluate(t).com, atol=1e-9)


def test_near_singular_first_section_is_reported(three_steps: dict) -> None:
    """A re-solved first section of 1e-9 s without merging raises SolverError, no trajectory."""
    sc = mpcpush.Scenario.from_dict(three_steps)
    tl = FootstepTimeline.from_scenario(sc)
    t = tl.knots[1] - 1e-9
    base = AnalyticPlanner().trajectory(problem_at(sc, tl, initial_state(sc)))
    from mpcpush.lipm.trajectory import state_at

    problem = problem_at(sc, tl, state_at(base, t))
    with pytest.raises(SolverError, match="analytic"):
        AnalyticPlanner(min_first_section=0.0).trajectory(problem)
    # the default merges that sliver into the next section and connects continuously
    traj = AnalyticPlanner().trajectory(problem)
    assert np.max(np.abs(traj.evaluate([t]).com[0] - problem.initial.com)) <= TOL


def pushed_walk(terminal: str, t_push: float) -> dict:
    """Three steps, COG height 1 m, ds 0.2 s, ss 0.8 s, feet +-0.1 m, a 0.05 m/s push."""
    return {
        "com_height": 1.0, "dt": 0.005, "terminal": terminal,
        "initial": {"com": [0, 0], "com_vel": [0, 0], "zmp": [0, 0]},
        "feet": {"left": [0, 0.1], "right": [0, -0.1]},
        "footsteps": [{"side": "right", "x": 0.1, "y": -0.1}, {"side": "left", "x": 0.2, "y": 0.1},
                      {"side": "right", "x": 0.2, "y": -0.1}],
        "timing": {"single_support": 0.8, "double_support": 0.2, "final_stop": 1.8, "start": 0.8},
        "disturbances": [{"t": t_push, "com_vel_delta": [0.05, 0.05]}],
    }


@pytest.mark.parametrize("t_push", [2.0, 4.1])
def test_rest_terminal_recovers_from_push(t_push: float) -> None:
    """After a 0.05 m/s push (mid-walk or in the final stop) "rest" ends at rest on the final ZMP,
    with the ZMP inside the support polygon (margin > 0)."""
    plan = mpcpush.plan(pushed_walk("rest", t_push))
    np.testing.assert_allclose(plan.com[-1], plan.zmp_ref[-1], atol=TOL)
    np.testing.assert_allclose(plan.com_vel[-1], 0.0, atol=TOL)
    assert np.min(plan.zmp_margin) > 0.0


def test_dcm_terminal_converges_after_push() -> None:
    """After a push in the final stop, "dcm" puts the DCM on the final ZMP at tf (1e-9)."""
    plan = mpcpush.plan(pushed_walk("dcm", 4.1))
    dcm = plan.com[-1] + plan.com_vel[-1] / plan.omega
    np.testing.assert_allclose(dcm, plan.zmp_ref[-1], atol=TOL)


def test_position_terminal_leaves_velocity_after_push() -> None:
    """The paper's eq (13) reaches the final position but not rest after a push (> 1 mm/s left)."""
    plan = mpcpush.plan(pushed_walk("position", 4.1))
    np.testing.assert_allclose(plan.com[-1], plan.zmp_ref[-1], atol=TOL)
    assert np.min(np.abs(plan.com_vel[-1])) > 1e-3


@pytest.mark.parametrize(("option", "value"), [("min_first_section", -0.1), ("map_sections", -1),
                                               ("map_sections", 2.5)])
def test_bad_analytic_options_are_named(option: str, value: float) -> None:
    """A bad analytic planner option raises a ScenarioError naming it."""
    with pytest.raises(ScenarioError, match=option):
        AnalyticPlanner(**{option: value})
