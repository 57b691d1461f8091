"""The continuous pushing gait's controller on the ideal plant (tests/ideal_push.py): the robot
follows its COG plan exactly, the hands push a 1-D box with Coulomb friction."""

from __future__ import annotations

import itertools

import ideal_push as ip
import numpy as np
import pytest

from mpcpush.control.balance import ForceBalance, ray_distance
from mpcpush.control.continuous import ContinuousGait, ContinuousPushingController
from mpcpush.errors import ScenarioError
from mpcpush.lipm.model import omega
from mpcpush.lipm.support import foot_polygon
from mpcpush.lipm.trajectory import state_at
from mpcpush.solvers import get_planner

W = omega(ip.COM_HEIGHT)
DURATION = 14.0


def controller(planner: str = "analytic", **gait: float) -> ContinuousPushingController:
    return ContinuousPushingController(get_planner(planner), ip.setup(), ContinuousGait(**gait),
                                       ip.start_pose(), ip.DT, W)


@pytest.fixture(scope="module")
def five_kg() -> tuple[ContinuousPushingController, ip.IdealRun]:
    ctl = controller()
    return ctl, ip.run(ctl, DURATION, 5.0)


def test_replans_are_continuous_at_every_touchdown(five_kg) -> None:
    """At every replan (at least 10 touchdowns) the new plan's COG, COG velocity, ZMP and ZMP
    velocity equal the old plan's, computed from both trajectories (1e-9)."""
    ctl, _ = five_kg
    touchdowns = [r for r in ctl.replans if r.reason == "touchdown"]
    assert len(touchdowns) >= 10
    for old, new, t in zip(ctl.pieces, ctl.pieces[1:], ctl.starts[1:], strict=False):
        a, b = state_at(old, t), state_at(new, t)
        for x, y in ((a.com, b.com), (a.com_vel, b.com_vel), (a.zmp, b.zmp), (a.zmp_vel, b.zmp_vel)):
            assert np.abs(x - y).max() < 1e-9, t


def test_steps_keep_pace_with_the_hands(five_kg) -> None:
    """Once the gait has caught up with the hands (after 11 s), each step equals the hands'
    travel over the step before it (5 mm) and the hands stay within 2 cm of their distance
    ahead of the COG at the start: the body walks at the object's speed."""
    ctl, run = five_kg
    names = tuple(ctl.channels)
    hand = run.channel(names, "hand_target_x")
    t = np.asarray(run.t)
    com = np.array([r.com[0] for r in run.refs])
    late = t >= 11.0
    assert np.abs(hand[late] - com[late] - ctl.offset0).max() < 0.02
    steps = [(tl, length) for tl, _, _, length in ctl.landed if tl >= 11.0]
    assert len(steps) >= 3
    step = ctl.timing.step
    for (t0, _), (t1, length) in itertools.pairwise(steps):
        travel = np.interp(t0, t, hand) - np.interp(t0 - step, t, hand)
        assert abs(length - travel) < 5e-3, (t1, length, travel)


def test_steps_within_the_cap(five_kg) -> None:
    """Every step is at most the 0.17 m push cap; the 5 kg box is pushed at >= 0.15 m/s."""
    ctl, run = five_kg
    steps = ctl.steps_taken(DURATION)
    assert max(steps) <= 0.17 + 1e-12
    speed = (run.box[-1] - run.box[round(6.0 / ip.DT)]) / (DURATION - 6.0)
    assert speed >= 0.15


def test_desired_force_is_what_the_support_holds(five_kg) -> None:
    """At every control step the desired force is at most the expected force plus the one
    whose eq (1) shift takes the planned ZMP to 3 cm from the support's rear edge, that support
    recomputed from the feet schedule (stance sole on one foot), and the lean at most the
    release-safe 48 N (1e-9 N)."""
    ctl, run = five_kg
    names = tuple(ctl.channels)
    desired, expected = run.channel(names, "desired_force"), run.channel(names, "force_expected")
    real = run.channel(names, "zmp_expected")
    balance = ForceBalance(ip.setup().hand_height, 58.0, ContinuousGait().force_margin)
    k = balance.shift_per_newton
    assert expected.max() <= (0.5 * 0.22 - balance.margin) / k + 1e-9
    single = 0
    for i in range(0, len(run.t), 25):
        refs = run.refs[i]
        feet = refs.feet
        if refs.phase == "single":
            stance = feet.left if feet.left_share > 0.5 else feet.right
            support = foot_polygon(stance[:2, 3], 0.22, 0.12)
            room = ray_distance(support, real[i], np.array([-1.0, 0.0])) - balance.margin
            assert desired[i] <= expected[i] + max(room, 0.0) / k + 1e-9
            single += 1
    assert single > 100


def test_a_box_too_heavy_takes_no_step() -> None:
    """A 30 kg box (mu m g = 88 N > f_xd) is pressed but never stepped after: no landing, the
    planned ZMP in the support."""
    ctl = controller()
    ip.run(ctl, 6.0, 30.0)
    assert ctl.landed == []
    assert ctl.planned_margin(6.0) > 0.0


def test_a_held_box_stops_the_gait() -> None:
    """The box held from 6 s on: the robot closes its feet within two steps and stands."""
    ctl = controller()
    ip.run(ctl, 10.0, 5.0, hold=(6.0, 20.0))
    after = [tl for tl, _, _, _ in ctl.landed if tl > 6.0]
    assert len(after) <= 2
    assert ctl.pending is None


def test_step_adjusts_to_the_measured_dcm() -> None:
    """The robot measured 0.1 m/s faster than planned from 6 s: at the next lift-off the landing
    moves ahead by capture_gain x (DCM error - dead band), at most max_adjust (1e-9 m), once;
    the foot lands where the last adjustment of its swing put it."""
    ctl = controller()
    ip.run(ctl, 9.0, 5.0, dcm_kick=(6.0, 0.1))
    g = ctl.gait
    lifted = [a for a in ctl.adaptations if a.reason == "lift-off"]
    assert lifted
    a = lifted[0]
    want = g.capture_gain * (a.dcm_error[0] - g.capture_deadband)
    assert a.landing[0] - a.nominal[0] == pytest.approx(min(want, g.max_adjust), abs=1e-9)
    assert a.landing[0] > a.nominal[0]
    assert sum(b.touchdown == a.touchdown and b.reason == "lift-off" for b in ctl.adaptations) == 1
    last = [b for b in ctl.adaptations if b.touchdown == a.touchdown][-1]
    landed = [p for t, _, p, _ in ctl.landed if abs(t - a.touchdown) < 1e-9]
    assert landed and np.abs(np.asarray(landed[0]) - last.landing).max() < 1e-12


def test_herdt_lands_where_it_places_the_footholds() -> None:
    """With herdt every landing is the first foothold of the last plan made before it, as the
    MPC placed it (1e-12 m), and every replan starts on the old plan's state (1e-9)."""
    ctl = controller("herdt")
    ip.run(ctl, 6.0, 5.0)
    assert len(ctl.landed) >= 3
    starts = np.asarray(ctl.starts)
    for t, _, landing, _ in ctl.landed:
        k = int(np.searchsorted(starts, t - 1e-9)) - 1
        chosen = ctl.pieces[k].landings  # type: ignore[attr-defined]
        assert np.abs(np.asarray(landing) - chosen[0]).max() < 1e-12
    for old, new, t in zip(ctl.pieces, ctl.pieces[1:], ctl.starts[1:], strict=False):
        a, b = state_at(old, t), state_at(new, t)
        assert np.abs(a.com - b.com).max() < 1e-9 and np.abs(a.com_vel - b.com_vel).max() < 1e-9


def test_bad_gait_parameters_are_refused() -> None:
    """A non-positive damping, a cap beyond the legs' reach or an unknown connection state is
    a ScenarioError naming it."""
    with pytest.raises(ScenarioError) as info:
        ContinuousGait(damping=0.0)
    assert info.value.field == "continuous.damping"
    with pytest.raises(ScenarioError) as info:
        ContinuousGait(max_step=0.3, max_reach=0.28)
    assert info.value.field == "continuous.max_step"
    with pytest.raises(ScenarioError) as info:
        ContinuousGait(connect="wish")
    assert info.value.field == "continuous.connect"


def test_measured_connection_starts_from_the_measured_cog() -> None:
    """connect="measured", the robot measured 0.05 m/s faster than planned from 3 s: every
    touchdown's new plan starts at the measured COG position and velocity and at the old
    plan's ZMP and ZMP velocity (1e-9, from the trajectories); the COG is off the old plan."""
    seen: list[tuple[float, np.ndarray, np.ndarray]] = []

    class Recording(ContinuousPushingController):
        def _connection_state(self, t, m):
            seen.append((t, np.array(m.com[:2]), np.array(m.com_vel[:2])))
            return super()._connection_state(t, m)

    ctl = Recording(get_planner("analytic"), ip.setup(), ContinuousGait(connect="measured"),
                    ip.start_pose(), ip.DT, W)
    ip.run(ctl, 8.0, 5.0, dcm_kick=(3.0, 0.05))
    after = [(t, com, vel) for t, com, vel in seen if t > 3.0]
    assert len(after) >= 3
    for t, com, vel in after:
        k = ctl.starts.index(t)
        old, new = state_at(ctl.pieces[k - 1], t), state_at(ctl.pieces[k], t)
        assert np.abs(new.com - com).max() < 1e-9 and np.abs(new.com_vel - vel).max() < 1e-9
        assert np.abs(new.zmp - old.zmp).max() < 1e-9 and np.abs(new.zmp_vel - old.zmp_vel).max() < 1e-9
        assert np.abs(new.com_vel - old.com_vel).max() > 0.01
