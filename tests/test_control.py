"""Pushing control without the simulator: impedance (eqs 3-4), eq (1) lean, the push/step cycle."""

from __future__ import annotations

import numpy as np
import pytest

from mpcpush.control.cycle import PushingTiming, pushing_cycle
from mpcpush.control.impedance import ArmImpedance, ImpedanceParams
from mpcpush.control.lean import lean_offset
from mpcpush.errors import ScenarioError
from mpcpush.lipm.model import hand_force_zmp_shift as zmp_shift

DT = 0.002


def push_object(mass: float, mu: float, duration: float, params: ImpedanceParams) -> ArmImpedance:
    """Eq (4) against a 1-D object with Coulomb friction, in stiff contact with the hand."""
    arm = ArmImpedance(params, DT)
    g, k, b = 9.81, 2e5, 2e3  # contact stiffness [N/m] and damping [N s/m]
    x_o, v_o = 0.0, 0.0
    for _ in range(int(duration / DT)):
        pen = arm.x - x_o
        f = max(0.0, k * pen + b * (arm.velocity - v_o)) if pen > 0 else 0.0
        arm.step(f)
        friction = mu * mass * g
        net = f - np.sign(v_o) * friction if abs(v_o) > 1e-6 else max(0.0, f - friction)
        v_o = max(0.0, v_o + DT * net / mass)
        x_o += DT * v_o
    return arm


def test_free_space_speed_is_fd_over_c() -> None:
    """Without contact the hand reaches f_xd / c = 0.14 m/s (1e-6)."""
    p = ImpedanceParams(max_push=10.0)
    arm = ArmImpedance(p, DT)
    for _ in range(1000):
        arm.step(0.0)
    assert abs(arm.velocity - p.desired_force / p.damping) < 1e-6


def test_sliding_object_speed() -> None:
    """Pushing a sliding object, the hand's steady speed is (f_xd - mu m g)/c (2 %)."""
    p = ImpedanceParams(max_push=10.0)
    arm = push_object(5.0, 0.3, 2.0, p)
    expected = (p.desired_force - 0.3 * 5.0 * 9.81) / p.damping
    assert abs(arm.velocity - expected) < 0.02 * expected


def test_too_heavy_object_does_not_move() -> None:
    """With mu m g > f_xd the hand stops: travel under 1 mm after 2 s."""
    arm = push_object(30.0, 0.3, 2.0, ImpedanceParams())
    assert arm.travel < 1e-3


def test_push_is_capped() -> None:
    """The hand travel in one pushing phase never exceeds the 0.17 m cap."""
    arm = push_object(1.0, 0.1, 3.0, ImpedanceParams())
    assert arm.travel == pytest.approx(0.17, abs=1e-12)


def test_lighter_object_pushed_farther() -> None:
    """In one 2.7 s pushing phase a 5 kg object moves farther than a 15 kg one (mu = 0.3)."""
    light = push_object(5.0, 0.3, 2.7, ImpedanceParams(max_push=10.0)).travel
    heavy = push_object(15.0, 0.3, 2.7, ImpedanceParams(max_push=10.0)).travel
    assert light > heavy > 0.0


def test_eq1_shift_and_lean() -> None:
    """70 N at 1 m on 58 kg moves the ZMP back by 0.123 m; the lean is the opposite."""
    s = zmp_shift(70.0, 1.0, 58.0)
    assert s == pytest.approx(-70.0 / (58.0 * 9.81), rel=1e-12)
    assert lean_offset(70.0, 1.0, 58.0) == -s


@pytest.mark.parametrize("bad", [{"mass": 0.0}, {"damping": -1.0}, {"desired_force": float("nan")}])
def test_bad_impedance_params(bad: dict) -> None:
    """Non-positive or non-finite impedance parameters are refused, naming the field."""
    with pytest.raises(ScenarioError, match=next(iter(bad))):
        ImpedanceParams(**bad)


def cycle(step: float):
    return pushing_cycle(0.0, (0.0, 0.1), (0.0, -0.1), (0.0, 0.0), step, 0.12, 70.0,
                         PushingTiming(), 0.22, 0.12)


def test_cycle_feet_side_by_side_after_stepping() -> None:
    """After the stepping phase both feet moved by the step length and are side by side."""
    c = cycle(0.13)
    assert c.left == (0.13, 0.1) and c.right == (0.13, -0.1)
    assert c.push_end - c.push_begin == pytest.approx(2.7)
    assert c.push_begin == pytest.approx(PushingTiming().stepping) == pytest.approx(1.8)


def test_cycle_without_step_is_a_push_only() -> None:
    """A push amount under min_step gives no step: the cycle is one pushing phase."""
    c = cycle(0.005)
    assert c.step_length == 0.0 and c.push_begin == 0.0
    assert all(p.kind != "single" for p in c.timeline.phases)


def test_cycle_lean_follows_force() -> None:
    """While pushing, the virtual ZMP lean is proportional to the desired force (1e-12)."""
    c = cycle(0.1)
    t = np.linspace(c.push_begin, c.push_end, 200)
    lean = c.timeline.zmp_reference()(t)[:, 0] - 0.5 * (c.left[0] + c.right[0])
    np.testing.assert_allclose(lean, 0.12 * c.force(t)[:, 0] / 70.0, atol=1e-12)


def test_hand_yields_when_the_object_pushes_back() -> None:
    """A contact pushing with 120 N drives the hand back at (f - f_xd) / c = 0.1 m/s (1e-6)."""
    p = ImpedanceParams()
    arm = ArmImpedance(p, DT)
    for _ in range(1000):
        arm.step(120.0)
    assert arm.velocity == pytest.approx(-(120.0 - p.desired_force) / p.damping, abs=1e-6)
    assert arm.travel < -0.09


def test_reach_is_the_hard_limit_of_yielding() -> None:
    """Yielding stops at the reach's lower end (exactly), at rest."""
    arm = ArmImpedance(ImpedanceParams(), DT, 0.3, reach=(0.25, 0.6))
    for _ in range(2000):
        arm.step(200.0)
    assert arm.x == 0.25 and arm.velocity == 0.0


def test_reach_must_hold_the_start() -> None:
    """A phase that starts outside the reach is refused, naming the reach."""
    with pytest.raises(ScenarioError, match="reach"):
        ArmImpedance(ImpedanceParams(), DT, 0.7, reach=(0.25, 0.6))


def test_hand_backs_off_to_zero_force_when_the_force_ramps_down() -> None:
    """Pressing an immovable object then ramping f_xd to 0 (eq 3 two-sided) leaves below 0.1 N."""
    arm = ArmImpedance(ImpedanceParams(), DT)
    k = 5000.0  # arm and contact compliance [N/m]: 70 N at 14 mm
    f = 0.0
    for i in range(900):  # 1 s at 70 N, 0.3 s ramp to 0, 0.5 s at 0
        fd = 70.0 if i < 500 else max(0.0, 70.0 * (1.0 - (i - 500) / 150.0))
        arm.step(f, fd)
        f = max(0.0, k * arm.x)
    assert f < 0.1 and abs(arm.travel) < 2e-5


def test_short_push_amounts_accumulate_into_a_step() -> None:
    """Issue 23: a push amount under min_step takes no step and is not discarded: the next
    push counts from the same origin (the impedance is not reset to zero travel), so 12 mm then
    10 mm more give a 22 mm step; after the step the count starts again from zero (1e-12).
    The controller is driven without a simulator: the hands' travel is set, then replan."""
    import ideal_push as ip

    from mpcpush.control.pushing import PushingController, PushingSetup
    from mpcpush.lipm.model import omega
    from mpcpush.solvers import get_planner

    setup = PushingSetup(ip.NEAR_FACE, robot_mass=58.0, timing=PushingTiming(min_step=0.02))
    ctl = PushingController(get_planner("analytic"), setup, ip.start_pose(), ip.DT,
                            omega(ip.COM_HEIGHT))
    force = np.array([70.0, 0.0, 0.0])

    def push(travel: float) -> float:
        """Start the current cycle's pushing (after the transfer), put the hands ``travel``
        ahead of where the phase started, end the phase; returns the push amount."""
        c = ctl.cycles[-1]
        start = ctl.contact
        ctl._hand_step(c.push_begin, force)  # the transfer: not pushing yet
        ctl._hand_step(c.push_begin + setup.timing.transfer + 1e-3, force)  # the push begins
        ctl.impedance.x = ctl.hand_x = start + travel
        ctl.replan(c.push_end)
        return ctl.push_amounts[-1]

    origin = ctl.impedance.x_start
    assert push(0.012) == pytest.approx(0.012, abs=1e-12)
    assert ctl.cycles[-1].step_length == 0.0  # under min_step: no step...
    assert ctl.origin == origin  # ...and the amount carries over
    assert push(0.010) == pytest.approx(0.022, abs=1e-12)  # accumulated: the step is taken
    assert ctl.cycles[-1].step_length == pytest.approx(0.022, abs=1e-12)
    assert ctl.origin is None
    assert push(0.005) == pytest.approx(0.005, abs=1e-12)  # counted afresh after the step
    assert ctl.cycles[-1].step_length == 0.0
    # the push cap (0.17 m) counts from the kept origin: the accumulated travel stays within it
    c = ctl.cycles[-1]
    ctl._hand_step(c.push_begin, force)
    ctl._hand_step(c.push_begin + setup.timing.transfer + 1e-3, force)
    assert ctl.impedance.upper == pytest.approx(ctl.impedance.x_start + 0.17, abs=1e-12)
    assert ctl.impedance.travel == pytest.approx(0.005, abs=1e-4)  # one period of eq (4) on
