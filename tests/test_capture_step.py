"""A capture step in the stop-and-push gait (issue 23, item 5): when the measured DCM leaves the
feet or a sole unloads while pushing, the hands let go along a ramp of the impedance's force
target, the robot steps toward the capture point, re-contacts and resumes."""

from __future__ import annotations

import numpy as np
import pytest
from metrics_recompute import touchdowns

from mpcpush.control.capture_step import (
    CaptureParams,
    capture_cycle,
    capture_landing,
    capture_support,
    needs_capture,
    stance_zmp,
    swing_side,
)
from mpcpush.control.cycle import PushingTiming, pushing_cycle
from mpcpush.errors import ScenarioError
from mpcpush.jobs.push import PushOptions, parse_pelvis_push, run_push
from mpcpush.lipm.model import omega

SOLE = (0.22, 0.12)
TIMING = PushingTiming(transfer=0.4, min_step=0.02)
W = omega(0.744)
P = CaptureParams()


def _cycle():
    return pushing_cycle(0.0, (0.0, 0.09), (0.0, -0.09), (0.0, 0.0), 0.0, 0.08, 70.0, TIMING, *SOLE)


def test_a_dcm_outside_the_feet_or_an_unloaded_sole_needs_a_step():
    """The feet span y in [-0.15, 0.15], x in [-0.11, 0.11]: a DCM at y = 0.16 or x = 0.115
    needs a step, one at (0.09, 0.1) does not unless a sole carries < 20 N."""
    feet = capture_support(_cycle(), *SOLE)
    assert needs_capture(feet, (0.0, 0.16), (300.0, 300.0), P)
    assert needs_capture(feet, (0.115, 0.0), (300.0, 300.0), P)
    assert not needs_capture(feet, (0.09, 0.1), (300.0, 300.0), P)
    assert needs_capture(feet, (0.09, 0.1), (560.0, 5.0), P)
    assert needs_capture(feet, (0.0, 0.149), (300.0, 300.0), CaptureParams(margin=0.002))


def test_the_unloaded_foot_steps_else_the_foot_on_the_dcm_side():
    c = _cycle()
    assert swing_side(c, np.array([0.0, 0.08]), (560.0, 0.0)) == "right"
    assert swing_side(c, np.array([0.0, 0.08]), (300.0, 290.0)) == "left"
    assert swing_side(c, np.array([0.0, -0.2]), (300.0, 290.0)) == "right"


def test_the_landing_is_the_predicted_capture_point_within_reach():
    """The stance ZMP is the sole's point nearest the DCM 2 cm inside its edges; the DCM there
    does not move (the landing is the DCM, at least 0.16 m beside the stance foot); a DCM 2 cm
    beyond the held ZMP grows by e^{omega 0.8} = 18 (3.6 1/s), clipped to the 0.3 m reach."""
    c = _cycle()
    xi = np.array([0.05, 0.08])
    hold = stance_zmp(c.left, xi, *SOLE, P.inset)
    assert hold == pytest.approx((0.05, 0.08))
    landing = capture_landing(c, xi, "right", hold, W, P.shift + P.swing, P)
    assert landing[0] == pytest.approx(0.05, abs=1e-9) and landing[1] == pytest.approx(0.09 - 0.16)
    far = np.array([0.11, 0.0])
    hold = stance_zmp(c.right, far, *SOLE, P.inset)
    assert hold == pytest.approx((0.09, -0.05))
    landing = capture_landing(c, far, "left", hold, W, P.shift + P.swing, P)
    assert landing[0] == pytest.approx(0.3)


def test_the_capture_cycle_steps_then_pushes_again():
    """From t = 2: 0.3 s double support (ZMP to the stance sole), 0.5 s single support of the
    swing foot landing at the capture point, 0.4 s settle, then a pushing phase on the new feet
    whose force rises to 70 N again; no force while a foot is lifted."""
    c = _cycle()
    xi = np.array([0.05, 0.08])
    cap = capture_cycle(2.0, c, (0.0, 0.0), xi, "right", W, 0.08, 70.0, TIMING, *SOLE, P)
    kinds = [p.kind for p in cap.timeline.phases]
    assert kinds[:3] == ["double", "single", "double"] and kinds[3:] == ["double", "push", "push", "push"]
    step = cap.timeline.phases[1]
    assert step.swing == "right" and step.t_begin == pytest.approx(2.3) and step.t_end == pytest.approx(2.8)
    assert cap.right == pytest.approx(step.landing) and cap.left == c.left
    assert cap.push_begin == pytest.approx(3.2)
    assert max(abs(cap.desired_force(t)) for t in np.linspace(2.0, 3.2, 50)) < 1e-9
    assert cap.desired_force(cap.push_begin + 0.4 + 0.3 + 0.1) == pytest.approx(70.0)
    assert cap.step_length == pytest.approx(0.05)


def test_bad_capture_parameters_are_named():
    with pytest.raises(ScenarioError, match=r"capture\.release"):
        CaptureParams(release=0.0)
    with pytest.raises(ScenarioError, match=r"capture\.margin"):
        CaptureParams(margin=float("nan"))


@pytest.mark.slow
def test_a_side_push_while_pushing_is_answered_by_a_step():
    """30 N s on the pelvis toward the left (300 N for 0.1 s at 2.5 s) during the first pushing
    phase: the right foot unloads, the hands let go, the right foot steps (a planned touchdown
    0.05-0.3 m ahead, after the push, before 4 s), the robot does not fall and pushes again
    (the palms back on the sliding box with more than 0.8 mu m g = 11.8 N after the step;
    19.9 N measured); from the log."""
    a = run_push(PushOptions(mass=5.0, duration=9.0, push_robot=parse_pelvis_push("2.5:0.1:0,300"))).arrays
    t = a["t"]
    assert t[-1] == pytest.approx(9.0, abs=0.01)  # the log ends at a fall
    assert a["base_tilt"].max() < 0.7
    steps = [s for s in touchdowns(a) if s["planned"] is not None and 2.6 < s["t"] < 4.0]
    assert steps and steps[0]["foot"] == "right"
    assert 0.05 <= steps[0]["x"] - a["right_foot"][0, 0] <= 0.3
    palm = np.linalg.norm(a["left_palm_force"] + a["right_palm_force"], axis=1)
    assert palm[t > steps[0]["t"] + 0.5].max() > 0.8 * 0.3 * 5.0 * 9.81
