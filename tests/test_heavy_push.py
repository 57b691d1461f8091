"""Leaning into heavy objects (``mpcpush.jobs.heavy``): the lean's capacity by eq (1), and
(``-m slow``) issue 24's pushes on the built-in robot at mu 0.3, checked from their logs."""

from __future__ import annotations

import numpy as np
import pytest

from mpcpush.jobs.heavy import FORCE_RAMP, MAX_PUSH, PUSH, RELEASE_SHARE, capacity, lean_into
from mpcpush.jobs.push import PushOptions
from mpcpush.lipm.model import GRAVITY


def _room_force(options: PushOptions) -> float:
    """Eq (1) by hand: the force whose ZMP shift is half the sole less the 3 cm margin."""
    setup = options.setup()
    k = setup.hand_height / (setup.robot_mass * GRAVITY)
    return (0.5 * setup.sole[0] - setup.force_plan.margin) / k


def test_capacity_of_the_paper_plan_and_of_the_lean():
    plain = PushOptions()
    room = _room_force(plain)
    assert capacity(plain) == pytest.approx((2 * room, room), rel=1e-9)  # 96 and 48 N
    assert capacity(plain)[0] == pytest.approx(95.8, abs=0.1)
    heavy = lean_into(PushOptions(mass=40.0), 130.0)
    assert capacity(heavy) == pytest.approx((room / RELEASE_SHARE + room, room / RELEASE_SHARE), rel=1e-9)


def test_lean_into_sets_the_heavy_cycle():
    o = lean_into(PushOptions(mass=40.0, distance=0.30), 130.0)
    r = o.resolved()
    assert r.timing.push == PUSH and r.timing.force_ramp == FORCE_RAMP
    assert o.impedance_params.desired_force == 130.0 and o.impedance_params.max_push == MAX_PUSH
    assert o.force_plan.release_share == RELEASE_SHARE and o.force_plan.measured_travel
    assert o.distance == 0.30  # a given distance is kept


def _figures(mass: float, force: float):
    from metrics_recompute import recompute

    from mpcpush.jobs.push import run_push
    from mpcpush.loop.torques import PeakTorque

    torque = PeakTorque(start=0.1)
    r = run_push(lean_into(PushOptions(mass=mass, duration=30.0), force), hooks=(torque,))
    a = r.arrays
    mine = recompute(r.summary, a)  # the tests' own code from the log (row loops, scipy's hull)
    return r.summary, a, mine, torque


@pytest.mark.slow
@pytest.mark.parametrize(("mass", "force"), [(40.0, 130.0), (48.0, 155.0)])
def test_heavy_object_moves_by_leaning(mass, force):
    """40 kg (118 N) and 48 kg (141 N, 0.25 of the robot's weight): >= 0.3 m in 30 s, no fall,
    measured ZMP margin >= 5 mm, no palm force in measured single support, every joint's peak
    torque below its limit, the lean planned for the full force (eq 1 from the log's plan)."""
    s, a, mine, torque = _figures(mass, force)
    assert not mine["fell"]
    assert torque.ratio()[0] < 1.0  # no joint at its torque limit
    assert a["object_pos"][-1, 0] - a["object_pos"][0, 0] >= 0.3
    assert mine["zmp_margin_measured_min_m"] >= 0.005
    assert mine["hand_force_single_support_max_n"] <= 10.0
    # eq (1) from the log's plan: the first push leans for the full force, each later one for
    # the wrist force measured while the last one held it (all within the lean's capacity)
    setup = s["effective_options"]["setup"]
    k = setup["hand_height"] / (setup["robot_mass"] * GRAVITY)
    hold = (a["pushing"] > 0.5) & (a["desired_force"] >= force - 1e-9)
    edges = np.flatnonzero(np.diff(np.r_[0, hold.astype(int), 0]))
    holds = list(zip(edges[::2], edges[1::2], strict=True))
    assert len(holds) >= 4
    leaned_for = force
    for b0, b1 in holds:
        middle = 0.5 * (a["left_target"][b0:b1, 0] + a["right_target"][b0:b1, 0])
        # 0.1 mm (0.06 N): the controller's mean and the log's hold may differ by a boundary row
        np.testing.assert_allclose(a["zmp_plan"][b0:b1, 0] - middle, k * leaned_for, atol=1e-4)
        leaned_for = float(a["hand_force"][b0:b1, 0].mean())
        assert 0.8 * force < leaned_for < 1.1 * force  # the object resists: near f_xd


@pytest.mark.slow
def test_too_heavy_object_takes_no_step_and_the_robot_stands():
    """100 kg (294 N) beyond the lean's 240 N: no step, no fall, the object moves < 2 cm."""
    s, a, mine, _ = _figures(100.0, 188.0)
    assert not mine["fell"]
    assert s["step_lengths_measured_m"] == []
    assert abs(a["object_pos"][-1, 0] - a["object_pos"][0, 0]) < 0.02
