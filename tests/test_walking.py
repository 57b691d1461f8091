"""Feet schedule along a gait timeline: swing trajectories and support share."""

from __future__ import annotations

import numpy as np
import pytest

from mpcpush.control.cycle import PushingTiming, pushing_cycle
from mpcpush.control.feet import SwitchedFeet, TimelineFeet
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.types import Footstep, Timing

LEFT, RIGHT = (0.0, 0.09), (0.0, -0.09)  # [m]
TIMING = Timing(single_support=0.7, double_support=0.3, final_stop=0.5, initial_stop=1.0)


def walk() -> TimelineFeet:
    """Three 0.15 m steps from the right foot, 1 s standing first, soles at z = 0.01 m."""
    steps = [Footstep("right", 0.15, -0.09), Footstep("left", 0.3, 0.09),
             Footstep("right", 0.3, -0.09)]
    return TimelineFeet(FootstepTimeline.build(steps, TIMING, LEFT, RIGHT, (0.0, 0.0)),
                        step_height=0.05, z=0.01)


def test_swing_foot_lands_with_zero_velocity() -> None:
    """The swing sole reaches its landing with zero velocity (finite difference, 1e-6 m/s)."""
    feet = walk()
    swing = next(p for p in feet.timeline.phases if p.kind == "single")
    h = 1e-7
    before = feet(swing.t_end - h).right[:3, 3]
    at = feet(swing.t_end).right[:3, 3]
    assert np.allclose((at - before) / h, 0.0, atol=1e-6)
    assert np.allclose(at, [*swing.landing, 0.01], atol=1e-12)


def test_swing_apex_is_the_step_height() -> None:
    """Mid-swing the sole is ``step_height`` above ``z`` (1e-12 m); the stance foot stays put."""
    feet = walk()
    swing = next(p for p in feet.timeline.phases if p.kind == "single")
    target = feet(0.5 * (swing.t_begin + swing.t_end))
    assert target.right[2, 3] == pytest.approx(0.06, abs=1e-12)
    assert np.allclose(target.left[:3, 3], [*LEFT, 0.01], atol=1e-12)


def test_share_is_one_on_the_stance_foot_in_single_support() -> None:
    """In single support the share is 1 on the stance foot and 0 on the swing foot."""
    feet = walk()
    for p in feet.timeline.phases:
        if p.kind == "single":
            share = feet(0.5 * (p.t_begin + p.t_end)).left_share
            assert share == (0.0 if p.swing == "left" else 1.0)


def test_share_follows_the_reference_zmp_between_the_soles() -> None:
    """Standing it is 1/2; a transfer moves it continuously from 1/2 to the stance foot (1e-12)."""
    feet = walk()
    transfer = feet.timeline.phases[1]
    assert feet(0.5).left_share == pytest.approx(0.5, abs=1e-12)
    assert feet(transfer.t_begin).left_share == pytest.approx(0.5, abs=1e-12)
    assert feet(0.5 * (transfer.t_begin + transfer.t_end)).left_share == pytest.approx(0.75)
    assert feet(transfer.t_end - 1e-9).left_share == pytest.approx(1.0, abs=1e-6)
    assert feet(feet.duration + 1.0).left_share == pytest.approx(0.5, abs=1e-12)


def test_pushing_cycle_timeline_steps_then_holds_both_feet() -> None:
    """On a push/step cycle the feet step by the push amount and the push keeps share 1/2."""
    cycle = pushing_cycle(0.0, LEFT, RIGHT, (0.0, 0.0), 0.1, 0.02, 20.0, PushingTiming(),
                          0.22, 0.12)
    feet = TimelineFeet(cycle.timeline)
    hold = next(p for p in cycle.timeline.phases if p.kind == "push")
    target = feet(0.5 * (hold.t_begin + hold.t_end))
    assert target.left_share == pytest.approx(0.5, abs=1e-12)
    assert np.allclose(target.left[:2, 3], [0.1, 0.09], atol=1e-12)
    assert np.allclose(target.right[:2, 3], [0.1, -0.09], atol=1e-12)


def test_rejects_negative_step_height() -> None:
    """A negative swing height raises, naming the value."""
    with pytest.raises(ValueError, match=r"step_height=-0\.1"):
        TimelineFeet(walk().timeline, step_height=-0.1)


def replanned() -> tuple[SwitchedFeet, FootstepTimeline, FootstepTimeline, float]:
    """The walk of :func:`walk`, replanned mid-swing of its first step to shorter steps."""
    before = walk().timeline
    swing = next(p for p in before.phases if p.kind == "single")
    ts = 0.5 * (swing.t_begin + swing.t_end)
    after = before.replan(ts, [Footstep("right", 0.08, -0.09), Footstep("left", 0.08, 0.09)])
    feet = SwitchedFeet([(0.0, TimelineFeet(before, 0.05, 0.01)), (ts, TimelineFeet(after, 0.05, 0.01))])
    return feet, before, after, ts


def test_replanned_swing_is_continuous_at_the_replan() -> None:
    """At a mid-swing replan the swing sole does not jump (1e-6 m); before it, the old feet."""
    feet, before, _, ts = replanned()
    old = TimelineFeet(before, 0.05, 0.01)
    assert np.allclose(feet(ts - 1e-9).right, old(ts - 1e-9).right, atol=1e-12)
    assert np.allclose(feet(ts).right[:3, 3], old(ts).right[:3, 3], atol=1e-6)


def test_replanned_swing_lands_on_the_new_footstep() -> None:
    """The swinging foot lands on the replanned footstep (1e-12 m) with zero velocity (1e-6 m/s)."""
    feet, _, after, ts = replanned()
    swing = after.phase_at(ts)
    h = 1e-7
    at = feet(swing.t_end).right[:3, 3]
    assert np.allclose(at, [0.08, -0.09, 0.01], atol=1e-12)
    assert np.allclose((at - feet(swing.t_end - h).right[:3, 3]) / h, 0.0, atol=1e-6)
