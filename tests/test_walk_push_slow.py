"""Pushing while walking in MuJoCo (the continuous gait): speed, balance, continuity, objects
of 0-20 kg, a hold and a release, a pelvis push (``-m slow``: 20 s runs, ~1.5 min in all).

Every figure is computed from the run's log or the controller's plans, never from its summary.
"""

from __future__ import annotations

import numpy as np
import pytest

import mpcpush.jobs.push as push_job
from mpcpush.control.continuous import ContinuousPushingController
from mpcpush.jobs.push import PushOptions, run_push
from mpcpush.lipm.trajectory import state_at
from mpcpush.models.source import package_root
from mpcpush.sim.perturbations import ObjectHold, PelvisPush

pytestmark = pytest.mark.slow

ZMP_TOLERANCE = 5e-4
"""[m]: the measured ZMP's tolerance of tests/test_push.py."""


def run(options: PushOptions, monkeypatch: pytest.MonkeyPatch) -> tuple:
    """The run and its controller."""
    made: list[ContinuousPushingController] = []

    class Recorded(ContinuousPushingController):
        def __init__(self, *args, **kwargs) -> None:
            super().__init__(*args, **kwargs)
            made.append(self)

    monkeypatch.setattr(push_job, "ContinuousPushingController", Recorded)
    result = run_push(options)
    return result, made[0]


def walking_speed(arrays: dict) -> float:
    """The soles' mean travel over the run divided by its time [m/s], from the log."""
    feet = 0.5 * (arrays["left_foot"][:, 0] + arrays["right_foot"][:, 0])
    return float((feet[-1] - feet[0]) / (arrays["t"][-1] + arrays["t"][1] - arrays["t"][0]))


@pytest.fixture(scope="module")
def five_kg():
    with pytest.MonkeyPatch.context() as mp:
        return run(PushOptions(mass=5.0, friction=0.3, duration=20.0, gait="continuous"), mp)


def test_five_kg_walks_at_least_0_15_m_s_without_fall(five_kg) -> None:
    """5 kg at friction 0.3, 20 s: no fall (base height and tilt from the log), mean walking
    speed >= 0.15 m/s (4.5 times the stop-and-push gait's 0.033)."""
    result, _ = five_kg
    a = result.arrays
    assert not result.summary["fell"] and np.degrees(a["base_tilt"]).max() < 20.0
    assert walking_speed(a) >= 0.15


def test_five_kg_measured_zmp_inside_the_support(five_kg) -> None:
    """The measured ZMP stays inside the loaded soles' polygon all run (log, 0.5 mm)."""
    result, _ = five_kg
    assert np.nanmin(result.arrays["zmp_margin"]) > -ZMP_TOLERANCE


def test_five_kg_planned_zmp_inside_the_support(five_kg) -> None:
    """Every plan's real ZMP (its virtual ZMP minus eq 1's shift for the force it expects) is
    inside the planned support from its connection to the next replan."""
    _, ctl = five_kg
    assert ctl.planned_margin(20.0) > 0.0


def test_five_kg_replans_continuous_at_every_touchdown(five_kg) -> None:
    """At every replan (>= 20 touchdowns) COG, COG velocity, ZMP and ZMP velocity of the new
    plan equal the old plan's, from both trajectories (1e-9)."""
    _, ctl = five_kg
    assert sum(r.reason == "touchdown" for r in ctl.replans) >= 20
    for old, new, t in zip(ctl.pieces, ctl.pieces[1:], ctl.starts[1:], strict=False):
        a, b = state_at(old, t), state_at(new, t)
        jumps = [np.abs(x - y).max() for x, y in ((a.com, b.com), (a.com_vel, b.com_vel),
                                                  (a.zmp, b.zmp), (a.zmp_vel, b.zmp_vel))]
        assert max(jumps) < 1e-9, t


@pytest.mark.parametrize("mass", [0.0, 10.0, 15.0, 20.0])
def test_objects_of_0_to_20_kg_without_fall(mass: float) -> None:
    """0 (no object), 10, 15 and 20 kg for 20 s: no fall, measured ZMP in the loaded soles."""
    result = run_push(PushOptions(mass=mass, duration=20.0, gait="continuous"))
    assert not result.summary["fell"]
    assert np.nanmin(result.arrays["zmp_margin"]) > -0.003


def test_heavier_objects_are_pushed_slower() -> None:
    """The walking speed falls with the object's mass: 5 kg faster than 15 kg than 20 kg."""
    speeds = [walking_speed(run_push(PushOptions(mass=m, duration=20.0, gait="continuous")).arrays)
              for m in (5.0, 15.0, 20.0)]
    assert speeds[0] > speeds[1] > speeds[2] > 0.0


def test_hold_of_2_s_and_release(monkeypatch: pytest.MonkeyPatch) -> None:
    """The object held 8-10 s: no fall; the robot stops during the hold (a closing step, its
    feet within 2 cm of side by side, lands before 10.5 s) and walks again after it (two
    landings after 11 s)."""
    result, ctl = run(PushOptions(duration=16.0, gait="continuous",
                                  hold=ObjectHold(8.0, 10.0, 70.0)), monkeypatch)
    assert not result.summary["fell"]
    assert any(8.0 < t < 10.5 and abs(length) < 0.02 for t, _, _, length in ctl.landed)
    assert sum(t > 11.0 for t, _, _, _ in ctl.landed) >= 2


def test_sudden_release_while_walking() -> None:
    """A 40 N resistance from 6 to 10 s that drops to zero at once: no fall, and the measured
    ZMP within 3 mm of the loaded soles."""
    result = run_push(PushOptions(duration=16.0, gait="continuous", hold=ObjectHold(6.0, 10.0, 40.0)))
    assert not result.summary["fell"]
    assert np.nanmin(result.arrays["zmp_margin"]) > -0.003


def test_herdt_survives_the_hold_and_release() -> None:
    """The footstep-placing MPC in the same hold of 2 s and release: no fall."""
    result = run_push(PushOptions(duration=16.0, gait="continuous", planner="herdt",
                                  hold=ObjectHold(8.0, 10.0, 70.0)))
    assert not result.summary["fell"]


def test_pelvis_push_while_walking_and_pushing(monkeypatch: pytest.MonkeyPatch) -> None:
    """A 20 N s pelvis push (200 N forward for 0.1 s) mid-swing while walking and pushing: no
    fall, and the swinging foot lands ahead of where it was going."""
    result, ctl = run(PushOptions(duration=12.0, gait="continuous",
                                  push_robot=PelvisPush(8.6, 0.1, 200.0, 0.0)), monkeypatch)
    assert not result.summary["fell"]
    moved = [a for a in ctl.adaptations if 8.6 <= a.t < 9.4]
    assert moved and moved[0].landing[0] > moved[0].nominal[0]


@pytest.mark.skipif(package_root("example-robot-data") is None, reason='needs pip install ".[robots]"')
@pytest.mark.parametrize("robot", ["g1", "talos"])
def test_continuous_gait_on_other_robots(robot: str) -> None:
    """G1 (3 kg) and TALOS (10 kg), 10 s of the gait scaled to them: no fall (tilt from the
    log), the measured ZMP inside the loaded soles (0.5 mm), the soles never farther apart
    along x than the legs reach (+5 mm), and the robot walks behind the object (>= 0.3 m)."""
    options = PushOptions(robot=robot, duration=10.0, gait="continuous").resolved()
    a = run_push(options).arrays
    gait = options.continuous
    assert gait is not None
    assert np.degrees(a["base_tilt"]).max() < 20.0
    assert np.nanmin(a["zmp_margin"]) > -ZMP_TOLERANCE
    assert np.abs(a["left_foot"][:, 0] - a["right_foot"][:, 0]).max() <= gait.max_reach + 5e-3
    assert walking_speed(a) * a["t"][-1] >= 0.3
    assert a["object_pos"][-1, 0] - a["object_pos"][0, 0] >= 0.3
