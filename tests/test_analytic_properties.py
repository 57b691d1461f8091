"""Property tests of the analytic planner over random footstep plans, timings and states."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import mpcpush
from mpcpush.lipm.trajectory import state_at
from mpcpush.planning.scenario_plan import problem_at
from mpcpush.solvers.analytic import AnalyticPlanner

TOL = 1e-9  # [m], [m/s] for exact identities; 1e-8 where long plans accumulate rounding

num = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False)  # noqa: E731


@st.composite
def scenarios(draw: st.DrawFn, replan: bool = False) -> dict:
    k = draw(st.integers(1, 6))
    first = draw(st.sampled_from(["left", "right"]))
    feet = {"left": [0.0, 0.1], "right": [0.0, -0.1]}
    steps, side, x = [], first, 0.0
    for _ in range(k):
        x += draw(num(-0.1, 0.3))
        y = draw(num(0.08, 0.14)) * (1 if side == "left" else -1)
        steps.append({"side": side, "x": x, "y": y})
        side = "right" if side == "left" else "left"
    raw = {
        "com_height": draw(num(0.5, 1.1)),
        "dt": 0.01,
        "initial": {
            "com": [draw(num(-0.03, 0.03)), draw(num(-0.03, 0.03))],
            "com_vel": [draw(num(-0.1, 0.1)), draw(num(-0.1, 0.1))],
            "zmp": [draw(num(-0.03, 0.03)), draw(num(-0.03, 0.03))],
        },
        "feet": feet,
        "footsteps": steps,
        "timing": {
            "single_support": draw(num(0.4, 1.0)),
            "double_support": draw(num(0.1, 0.4)),
            "final_stop": draw(num(0.5, 2.0)),
            "start": draw(num(0.3, 1.0)),
        },
        "zmp_velocity_conditions": draw(st.booleans()),
        "terminal": draw(st.sampled_from(["position", "dcm", "rest"])),
    }
    if replan:
        sc = mpcpush.Scenario.from_dict(raw)
        tf = mpcpush.FootstepTimeline.from_scenario(sc).tf
        t = draw(num(0.1, tf - 0.6))
        new = [{**s, "x": s["x"] + draw(num(-0.05, 0.05))} for s in steps]
        raw["replans"] = [{"t": t, "footsteps": new}]
    return raw


SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(scenarios())
def test_random_plans_satisfy_lipm_and_continuity(raw: dict) -> None:
    """LIPM identity, knot continuity, initial state and terminal condition on random plans."""
    plan = mpcpush.plan(raw)
    traj, w = plan.trajectory, plan.omega
    t = np.linspace(traj.t0, traj.tf, 800)
    assert np.max(np.abs(traj.evaluate(t).zmp(w) - traj.zmp_plan(t))) <= TOL
    kn = traj.knots[1:-1]
    left, right = traj.evaluate(kn, side="left"), traj.evaluate(kn)
    assert np.max(np.abs(left.com - right.com)) <= TOL
    assert np.max(np.abs(left.com_vel - right.com_vel)) <= TOL
    np.testing.assert_allclose(plan.com[0], raw["initial"]["com"], atol=TOL)
    np.testing.assert_allclose(plan.com_vel[0], raw["initial"]["com_vel"], atol=TOL)
    np.testing.assert_allclose(plan.zmp[0], raw["initial"]["zmp"], atol=TOL)
    end = traj.evaluate([traj.tf])
    zf = plan.zmp_ref[-1]
    if raw["terminal"] == "position":
        np.testing.assert_allclose(end.com[0], zf, atol=TOL)
    elif raw["terminal"] == "dcm":
        np.testing.assert_allclose(end.com[0] + end.com_vel[0] / w, zf, atol=TOL)
    else:
        np.testing.assert_allclose(end.com[0], zf, atol=TOL)
        np.testing.assert_allclose(end.com_vel[0], 0.0, atol=TOL)


@SETTINGS
@given(scenarios(replan=True))
def test_random_replans_connect_continuously(raw: dict) -> None:
    """At a random replan time COG position/velocity and ZMP position/velocity are continuous."""
    plan = mpcpush.plan(raw)
    old, new = plan.trajectory.pieces
    t = plan.events[0]
    a, b = state_at(old, t), state_at(new, t)
    assert np.max(np.abs(a.com - b.com)) <= TOL
    assert np.max(np.abs(a.com_vel - b.com_vel)) <= TOL
    assert np.max(np.abs(a.zmp - b.zmp)) <= TOL
    if raw["zmp_velocity_conditions"]:
        assert np.max(np.abs(a.zmp_vel - b.zmp_vel)) <= 1e-8


@SETTINGS
@given(scenarios(replan=True))
def test_second_connection_of_a_timing_equals_the_first(raw: dict) -> None:
    """Replanning the same problem again (the timing's solution map instead of the banded
    solve) gives the same COG and ZMP to 1e-9 m (rounding only: the sums run in another
    order; measured 3e-11 on short first sections, 1.2e-10 on a 6-step replan with a
    0.8 s single support, where Z's condition number is larger)."""
    sc = mpcpush.Scenario.from_dict(raw)
    tl = mpcpush.FootstepTimeline.from_scenario(sc)
    base = mpcpush.plan(raw).trajectory.pieces[0]
    problem = problem_at(sc, tl, state_at(base, raw["replans"][0]["t"]).kicked((0.05, -0.03)))
    planner = AnalyticPlanner()
    first, second = planner.trajectory(problem), planner.trajectory(problem)
    t = np.linspace(problem.t0, problem.tf, 400)
    a, b = first.evaluate(t), second.evaluate(t)
    assert np.max(np.abs(a.com - b.com)) <= 1e-9
    assert np.max(np.abs(a.zmp(problem.omega) - b.zmp(problem.omega))) <= 1e-9
