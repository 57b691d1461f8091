"""The hand force in the stop-and-push plan (``mpcpush.control.force_plan``): planned re-contact
and eq (1) with the measured force, checked on the rules and on the logs of pushes.

The default suite reads the shared 5 kg push (``light``: two pushes, the second leaning for the
force the first measured); ``-m slow`` runs 15 kg, where the paper's re-contact hits the object
at 1.2 f_xd, with and without the force plan.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpcpush.control.balance import ForceBalance
from mpcpush.control.force_plan import ForceError, ForcePlan, planned_force, recontact_x
from mpcpush.errors import ScenarioError
from mpcpush.lipm.model import GRAVITY
from mpcpush.lipm.support import double_support_polygon

SOLE = (0.22, 0.12)  # the built-in robot's [m]
FEET = ((0.0, 0.09), (0.0, -0.09))


def _balance(margin: float = 0.03) -> ForceBalance:
    return ForceBalance(0.95, 58.0, margin)


def _limits(margin: float = 0.03) -> tuple[float, float]:
    """Eq (1) by hand: the force whose ZMP shift is the room to an edge (0.11 m) minus margin."""
    k = 0.95 / (58.0 * GRAVITY)
    room = (0.5 * SOLE[0] - margin) / k
    return room, room


@pytest.mark.parametrize(("measured", "desired"), [(15.0, 70.0), (40.0, 70.0), (60.0, 70.0),
                                                    (0.0, 70.0), (130.0, 120.0), (30.0, 20.0)])
def test_planned_force_keeps_both_edges_margin_away(measured, desired):
    support = double_support_polygon(*FEET, *SOLE)
    expected, force = planned_force(measured, desired, _balance(), support, np.zeros(2))
    front, rear = _limits()
    k = 0.95 / (58.0 * GRAVITY)
    assert force == pytest.approx(min(desired, front + rear), abs=1e-9)
    assert expected == pytest.approx(min(max(measured, force - rear, 0.0), front), abs=1e-9)
    # the force vanishing: the real ZMP moves forward by k f_e, still 3 cm behind the toes
    assert k * expected <= 0.11 - 0.03 + 1e-12
    # the force growing to the desired one: back by k (f_xd - f_e), still 3 cm before the heels
    assert k * (force - expected) <= 0.11 - 0.03 + 1e-12


def test_planned_force_follows_the_measured_force_inside_the_limits():
    support = double_support_polygon(*FEET, *SOLE)
    front, rear = _limits()
    assert planned_force(40.0, 70.0, _balance(), support, np.zeros(2)) == pytest.approx((40.0, 70.0))
    # 120 N cannot be carried both ways: lowered to front + rear (96 N)
    expected, force = planned_force(120.0, 120.0, _balance(), support, np.zeros(2))
    assert (expected, force) == pytest.approx((front, front + rear))
    assert force == pytest.approx(95.9, abs=0.1)


def test_release_share_lets_a_heavy_push_lean_further():
    """Assuming only a quarter of the force can vanish at once, the lean may be for 4 F (192 N on
    the built-in robot): 125 N is leaned for in full, and the desired force is kept."""
    support = double_support_polygon(*FEET, *SOLE)
    front, _ = _limits()
    expected, force = planned_force(125.0, 125.0, _balance(), support, np.zeros(2), 0.25)
    assert (expected, force) == pytest.approx((125.0, 125.0))
    assert planned_force(300.0, 300.0, _balance(), support, np.zeros(2), 0.25)[0] == pytest.approx(4 * front)
    with pytest.raises(ScenarioError, match="release_share"):
        ForcePlan(release_share=0.0)


def test_recontact_point():
    assert recontact_x(0.40, 0.39, 0.005) == pytest.approx(0.385)
    assert recontact_x(0.40, 0.41, 0.005) == pytest.approx(0.395)  # never beyond the target
    assert recontact_x(0.40, None, 0.005) == pytest.approx(0.395)


def test_force_error_filter_mean_and_lean():
    plan = ForcePlan(filter_time=0.1, max_error_lean=0.02)
    err = ForceError(plan, _balance(), 0.002)
    assert err.lean(50.0) == 0.0 and err.mean() is None
    for _ in range(100):  # 0.2 s = 2 time constants of a step from 0 to 60 N
        err.update(0.0, holding=False)
    for k in range(100):
        err.update(60.0, holding=k >= 50)
    assert err.value == pytest.approx(60.0 * (1.0 - (1.0 - 0.002 / 0.102) ** 100), rel=1e-9)
    assert err.mean() == pytest.approx(60.0)
    k = 0.95 / (58.0 * GRAVITY)
    assert err.lean(err.value - 5.0) == pytest.approx(5.0 * k)  # more force felt: lean forward
    assert err.lean(0.0) == pytest.approx(0.02)  # bounded
    err.restart_mean()
    assert err.mean() is None and err.value is not None


@pytest.mark.parametrize("field", ["standoff", "margin", "max_error_lean", "filter_time"])
def test_force_plan_refuses_bad_values(field):
    with pytest.raises(ScenarioError, match=field):
        ForcePlan(**{field: -1.0})
    with pytest.raises(ScenarioError, match=field):
        ForcePlan(**{field: math.nan})


def _palm(a):
    return a["left_palm_force"] + a["right_palm_force"]


def _holds(a):
    """Row ranges of the holds (the impedance pushing at the full desired force)."""
    hold = (a["pushing"] > 0.5) & (a["desired_force"] >= a["desired_force"].max() - 1e-9)
    edges = np.flatnonzero(np.diff(np.r_[0, hold.astype(int), 0]))
    return list(zip(edges[::2], edges[1::2], strict=True))


def _push_margin_x(a, hand_height, mass, length):
    """Along x, the plan's ZMP shifted by eq (1) for the measured palm force, inside the hull of
    the two side-by-side sole targets, on the rows where the impedance pushes [m]."""
    rows = a["pushing"] > 0.5
    shifted = a["zmp_plan"][rows, 0] - hand_height * _palm(a)[rows, 0] / (mass * GRAVITY)
    feet = np.stack([a["left_target"][rows, 0], a["right_target"][rows, 0]])
    return np.minimum(shifted - (feet.min(axis=0) - 0.5 * length),
                      feet.max(axis=0) + 0.5 * length - shifted)


def test_the_second_push_leans_for_the_force_the_first_one_measured(light):
    a, setup = light.arrays, light.summary["effective_options"]["setup"]
    hand_height, mass = setup["hand_height"], setup["robot_mass"]
    k = hand_height / (mass * GRAVITY)
    (a0, b0), (a1, b1) = _holds(a)[:2]
    felt = float(a["hand_force"][a0:b0, 0].mean())  # the wrist force the controller read
    assert 10.0 < felt < 20.0  # the 5 kg box slides: 14.7 N of friction
    room = (0.5 * setup["sole"][0] - setup["force_plan"]["margin"]) / k
    expected = min(max(felt, 70.0 - room), room)
    middle = 0.5 * (a["left_target"][a1:b1, 0] + a["right_target"][a1:b1, 0])
    lean = a["zmp_plan"][a1:b1, 0] - middle
    np.testing.assert_allclose(lean, k * expected, atol=1e-6)
    # the first push leaned for min(f_xd, room): 0.08 m, the paper's plan capped at the toes
    middle0 = 0.5 * (a["left_target"][a0:b0, 0] + a["right_target"][a0:b0, 0])
    np.testing.assert_allclose(a["zmp_plan"][a0:b0, 0] - middle0, k * min(70.0, room), atol=1e-6)
    assert _push_margin_x(a, hand_height, mass, setup["sole"][0]).min() >= 0.02


def _recontact(a):
    """Rows from the first transfer after a step to the end of its force ramp."""
    t, phase = a["t"], a["phase"]
    stepping = np.flatnonzero(phase == 2)  # single support
    begin = int(np.flatnonzero((phase == 3) & (np.arange(len(t)) > stepping[0]))[0])
    end = int(np.flatnonzero((a["desired_force"] >= 70.0 - 1e-9) & (np.arange(len(t)) > begin))[0])
    return begin, end


def test_recontact_follows_the_planned_force_ramp(light):
    a = light.arrays
    begin, end = _recontact(a)
    force = np.linalg.norm(_palm(a), axis=1)
    assert force[begin:end].max() <= 1.15 * 70.0
    # before the impedance starts the hands stop short of the object: no contact at all
    start = int(np.flatnonzero((a["pushing"] > 0.5) & (np.arange(len(force)) >= begin))[0])
    assert force[begin:start].max() == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("enabled", [True, False])
def test_heavy_recontact_without_impact(enabled):
    """15 kg (44 N of friction): the paper's re-contact (``enabled=False``) hits the object in
    the transfer, before the impedance starts and while the plan has no force (measured 67 N
    with the box's quiet contact; 84 N before it); the planned one does not touch it before the
    impedance starts, stays under 1.15 f_xd, and the plan shifted by the measured force stays in
    the feet."""
    from metrics_recompute import recompute

    from mpcpush.jobs.push import PushOptions, run_push

    r = run_push(PushOptions(mass=15.0, duration=16.0, force_plan=ForcePlan(enabled=enabled)))
    a = r.arrays
    force = np.linalg.norm(_palm(a), axis=1)
    begin, _ = _recontact(a)
    start = int(np.flatnonzero((a["pushing"] > 0.5) & (np.arange(len(force)) >= begin))[0])
    one = (a["left_sole_force"][:, 2] < 20.0) | (a["right_sole_force"][:, 2] < 20.0)
    one &= a["t"] >= 0.01
    assert not r.summary["fell"]
    if enabled:
        assert force[begin:start].max() == 0.0
        assert force.max() <= 1.15 * 70.0
        assert force[one].max() <= 10.0
        mine = recompute(r.summary, a)  # the tests' own code (row loops, scipy's hull)
        assert mine["zmp_margin_planned_measured_force_min_m"] >= 0.0
    else:
        assert force[begin:start].max() > 0.5 * 70.0


def test_planners_carry_the_lean_for_the_measured_force():
    """A cycle after a 0.15 m step leaning for 22 N (what the 5 kg push leans for after its first
    push) planned by the analytic connection, ``lmpc`` and ``herdt`` from the same state: in the
    hold their ZMP is at the feet's middle plus eq (1)'s lean within 0.5 mm, their COG within
    0.5 mm of each other, and every plan's ZMP stays 25 mm inside the support moved by the lean."""
    from mpcpush.control.cycle import PushingTiming, cycle_problem, planned_zmp_margin, pushing_cycle
    from mpcpush.lipm.model import LIPMState, omega
    from mpcpush.lipm.trajectory import state_at
    from mpcpush.solvers import get_planner

    rate, timing = omega(0.744), PushingTiming(transfer=0.4, min_step=0.02)
    balance = _balance()
    first = pushing_cycle(1.0, *FEET, (0.0, 0.0), 0.0, balance.shift_per_newton * 48.0, 70.0,
                          timing, *SOLE)
    start = LIPMState.make(0.0, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    state = state_at(get_planner("analytic").trajectory(cycle_problem(first, start, rate, 0.01)),
                     first.push_end)
    lean = balance.shift_per_newton * 22.0
    cycle = pushing_cycle(first.push_end, first.left, first.right,
                          (float(state.zmp[0]), float(state.zmp[1])), 0.15, lean, 70.0, timing, *SOLE)
    problem = cycle_problem(cycle, state, rate, 0.01)
    hold = np.linspace(cycle.push_begin + timing.transfer + timing.force_ramp + 0.5,
                       cycle.push_end - timing.force_ramp - 0.3, 20)
    middle = 0.5 * (cycle.left[0] + cycle.right[0])
    coms = []
    for name in ("analytic", "lmpc", "herdt"):
        plan = get_planner(name).trajectory(problem)
        states = plan.evaluate(hold)
        np.testing.assert_allclose(states.zmp(rate)[:, 0], middle + lean, atol=5e-4)
        assert planned_zmp_margin(cycle, plan, cycle.timeline.t0, cycle.push_end) >= 0.025
        coms.append(states.com)
    assert max(float(np.abs(c - coms[0]).max()) for c in coms) <= 5e-4


def test_feedforward_carries_the_hand_force():
    """J^T f in the static feed-forward (``wholebody/hand_wrench.py``): pushing 70 N forward, the
    floor pushes the feet 70 N forward and still carries the weight (1e-6 N); the free-flyer rows
    balance gravity plus the hands' J^T f / 2 (1e-9); the shoulders' torques change by more than
    5 N m; without a force the torques are the gravity-only ones, bit for bit."""
    from mpcpush.models.profile import HAND_FRAMES
    from mpcpush.wholebody.feedforward import GravityFeedForward
    from mpcpush.wholebody.robot import load_robot

    robot = load_robot()
    ff = GravityFeedForward(robot)
    push = np.array([70.0, 0.0, 0.0])
    pushed, plain = ff.solve(0.5, push), ff.solve(0.5)
    assert pushed.left[0] + pushed.right[0] == pytest.approx(70.0, abs=1e-6)
    assert pushed.left[2] + pushed.right[2] == pytest.approx(plain.left[2] + plain.right[2], abs=1e-6)
    frames = ("left_foot", "right_foot", *HAND_FRAMES)
    jac = {f: robot.frame_jacobian(f, "local_world_aligned") for f in frames}
    rhs = robot.generalized_gravity()[:6] + sum(jac[h][:3, :6].T @ (push / 2) for h in HAND_FRAMES)
    lhs = jac["left_foot"][:, :6].T @ pushed.left + jac["right_foot"][:, :6].T @ pushed.right
    np.testing.assert_allclose(lhs, rhs, atol=1e-9)
    assert np.abs(pushed.tau - plain.tau).max() > 5.0
    assert np.array_equal(ff.torques(0.5), plain.tau)
