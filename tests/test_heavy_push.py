"""Leaning into heavy objects (``mpcpush.jobs.heavy``): the lean's capacity by eq (1), and
(``-m slow``) issue 24's pushes on the built-in robot at mu 0.3, checked from their logs."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from mpcpush.control.cycle import PushingTiming
from mpcpush.jobs.heavy import FORCE_RAMP, MAX_PUSH, PUSH, RELEASE_SHARE, capacity, lean_into
from mpcpush.jobs.push import PushOptions
from mpcpush.jobs.push_options import MIN_STEP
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


def _figures(mass: float, force: float | None):
    from metrics_recompute import recompute

    from mpcpush.jobs.push import run_push
    from mpcpush.loop.torques import PeakTorque

    torque = PeakTorque(start=0.1)
    r = run_push(lean_into(PushOptions(mass=mass, duration=30.0), force), hooks=(torque,))
    a = r.arrays
    mine = recompute(r.summary, a)  # the tests' own code from the log (row loops, scipy's hull)
    return r.summary, a, mine, torque


@pytest.mark.slow
@pytest.mark.parametrize(("mass", "force"), [(40.0, 140.0), (48.0, 155.0)])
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
        # up to the hold's cut before the cap (--push-end cap): that replan's connection re-solves
        # its first section, and the plan's ZMP leaves the reference by up to 3 mm (measured)
        cut = [r for r in a["replan_t"] if a["t"][b0] < r < a["t"][b1 - 1]]
        c1 = b0 + int(np.searchsorted(a["t"][b0:b1], cut[0])) if cut else b1
        middle = 0.5 * (a["left_target"][b0:c1, 0] + a["right_target"][b0:c1, 0])
        # 0.1 mm (0.06 N): the controller's mean and the log's hold may differ by a boundary row
        np.testing.assert_allclose(a["zmp_plan"][b0:c1, 0] - middle, k * leaned_for, atol=1e-4)
        leaned_for = float(a["hand_force"][b0:b1, 0].mean())
        assert 0.8 * force < leaned_for < 1.1 * force  # the object resists: near f_xd


@pytest.mark.slow
def test_too_heavy_object_takes_no_step_and_the_robot_stands():
    """100 kg (294 N) beyond the lean's 240 N: no step, no fall, the object moves < 2 cm."""
    s, a, mine, _ = _figures(100.0, 188.0)
    assert not mine["fell"]
    assert s["step_lengths_measured_m"] == []
    assert abs(a["object_pos"][-1, 0] - a["object_pos"][0, 0]) < 0.02


@pytest.mark.slow
def test_adaptive_force_reports_100_kg_too_heavy_without_a_fall():
    """``--force adaptive`` on 100 kg (294 N): the desired force in the log ramps and is held
    below the lean's capacity (240 N), the object moves < 2 cm, no step, no fall; the summary
    reports it too heavy, its binding limit the most used one, the ZMP's use from the log."""
    s, a, mine, _ = _figures(100.0, None)
    cap = capacity(lean_into(PushOptions(mass=100.0), None))[0]
    assert not mine["fell"]
    assert a["desired_force"].max() <= cap + 1e-6
    assert s["step_lengths_measured_m"] == []
    assert abs(a["object_pos"][-1, 0] - a["object_pos"][0, 0]) < 0.02
    lean = s["lean"]
    assert lean["too_heavy"] and not lean["moved_at"]
    use = lean["limit_use"]
    assert lean["binding_limit"] == max(use, key=use.get)
    # the ZMP's use from the log: 1 - the smallest measured margin over half the sole
    at = a["desired_force"] >= 0.99 * a["desired_force"].max()
    sole = s["robot"]["sole"][0]
    assert use["zmp"] == pytest.approx(1.0 - np.nanmin(a["zmp_margin"][at]) / (0.5 * sole), abs=1e-9)


@pytest.mark.slow
def test_adaptive_force_moves_48_kg_and_holds_its_force():
    """``--force adaptive`` on 48 kg (141 N): >= 0.3 m in 30 s, no fall, palms off in measured
    single support; each push's desired force (from the log) is held flat once the object
    moves or the hands reach the cap, above mu m g and below the capacity. (Its measured ZMP
    margin is not >= 5 mm: docs/pushing.md.)"""
    s, a, mine, _ = _figures(48.0, None)
    cap = capacity(lean_into(PushOptions(mass=48.0), None))[0]
    assert not mine["fell"]
    assert a["object_pos"][-1, 0] - a["object_pos"][0, 0] >= 0.3
    assert mine["hand_force_single_support_max_n"] <= 10.0
    # after the blend when the hands moved; within SETTLE (0.6 s) when they reached the cap first
    holds = [(m["t"] + 0.35, m["t"] + 0.85) for m in s["lean"]["moved_at"]]
    holds += [(m["t"] + 0.05, m["t"] + 0.55) for m in s["lean"]["capped_at"]]
    assert len(holds) >= 3
    t = a["t"]
    for t0, t1 in holds:
        f = a["desired_force"][(t >= t0) & (t <= t1)]
        assert np.ptp(f) < 1e-6 and 0.3 * 48.0 * GRAVITY < f[0] < cap


def test_adaptive_force_starts_at_the_capacity_ramp():
    """``--force adaptive`` (``lean_into(options, None)``): the desired force's ceiling is the
    lean's capacity (eq 1 by hand), ramped at ADAPTIVE_RATE by the leaning controller."""
    from mpcpush.jobs.heavy import ADAPTIVE_RATE

    o = lean_into(PushOptions(mass=40.0), None)
    room = _room_force(o)
    assert o.impedance_params.desired_force == pytest.approx(room / RELEASE_SHARE + room, rel=1e-9)
    assert o.force_plan.lean and o.force_plan.adaptive_rate == ADAPTIVE_RATE
    assert not lean_into(PushOptions(mass=40.0), 130.0).force_plan.adaptive_rate


def test_hold_at_keeps_eq1_lean_for_the_held_force():
    """The replan when the object moves: the force held, the virtual ZMP's lean in proportion
    (eq 1), back to the middle of the feet with the force's ramp down."""
    from mpcpush.control.cycle import pushing_cycle
    from mpcpush.control.leaning import BLEND, hold_at

    timing = PushingTiming(push=6.0, transfer=0.4, force_ramp=2.4, min_step=MIN_STEP)
    c = pushing_cycle(0.0, (0.0, 0.09), (0.0, -0.09), (0.0, 0.0), 0.0, 0.3, 240.0, timing, 0.22, 0.12)
    t = 0.4 + 1.2  # half-way up the ramp: 120 N, 0.15 m
    rest = hold_at(c, t, 150.0, 2.0, 1.2)
    assert rest.desired_force(t) == pytest.approx(120.0)
    assert rest.desired_force(t + BLEND + 1.0) == pytest.approx(150.0)
    assert rest.lean == pytest.approx(0.15 * 150.0 / 120.0)
    assert rest.lean_at(np.array([t + BLEND + 1.0]))[0] == pytest.approx(rest.lean)
    assert rest.push_end == pytest.approx(t + BLEND + 2.0 + 1.2)
    assert rest.desired_force(rest.push_end - 1e-9) < 1e-6
    assert rest.timeline.phases[-1].zmp_end == (0.0, 0.0)


def test_force_flag_refuses_a_word():
    from mpcpush.cli_flags import force_flag

    assert force_flag("adaptive") == "adaptive" and force_flag("130") == 130.0
    with pytest.raises(argparse.ArgumentTypeError, match="'hard'"):
        force_flag("hard")


def test_force_word_is_named_in_one_line(capsys):
    """``mpcpush push --force hard``: exit 2, one line naming the flag and the bad value."""
    from mpcpush.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["push", "--force", "hard", "--out", "never_written"])
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and len(err.splitlines()) == 1
    assert err.startswith("mpcpush: error: --force='hard': expected a force [N] or 'adaptive'")
