"""A person who pushes back (issue 23, item 6): the stop-and-push gait braces against an object
driven at it (``mpcpush/control/brace.py``): holds in double support, leans for the force,
gives way slowly, resumes when the person lets go."""

from __future__ import annotations

import re

import numpy as np
import pytest
from metrics_recompute import touchdowns

from mpcpush.control.balance import ForceBalance
from mpcpush.control.brace import Brace, BraceParams
from mpcpush.control.force_plan import ForcePlan, planned_force
from mpcpush.errors import ScenarioError
from mpcpush.jobs.push import PushOptions, run_push
from mpcpush.jobs.push_options import parse_hold
from mpcpush.lipm.support import double_support_polygon

MASS, HEIGHT, G = 58.0, 0.95, 9.80665
K = HEIGHT / (MASS * G)  # eq (1): backward ZMP shift per newton [m/N]
DT = 0.002


def _brace(**params: float) -> Brace:
    return Brace(BraceParams(**params), ForceBalance(HEIGHT, MASS, 0.03), DT, 70.0, 0.11)


def _settle(b: Brace, force: float, yielding: bool, seconds: float = 1.0) -> bool:
    for k in range(round(seconds / DT)):
        b.update(k * DT, force, yielding)
    return b.active


def test_the_brace_needs_a_push_harder_than_f_xd_that_drives_the_hands_back():
    """85 N with the hands yielding braces (above 1.15 x 70 = 80.5 N); 85 N on hands that do not
    yield (an object that only resists, or the palm chatter) does not; 75 N does not either."""
    assert _settle(_brace(), 85.0, True)
    assert not _settle(_brace(), 85.0, False)
    assert not _settle(_brace(), 75.0, True)


def test_the_brace_holds_until_the_force_falls_under_leave():
    """Once braced, 75 N (above 1.05 x 70 = 73.5 N) keeps it even without yielding; 15 N (the
    person let go, the box slides at mu m g) ends it within 0.3 s, logged once each way."""
    b = _brace()
    _settle(b, 85.0, True)
    assert _settle(b, 75.0, False)
    for k in range(150):
        b.update(1.0 + k * DT, 15.0, False)
    assert not b.active
    assert [braced for _, braced in b.events] == [True, False]


def test_eq4_force_is_raised_by_gain_times_the_excess_within_what_the_support_carries():
    """Braced at 85 N low-passed: f_xd' = 70 + 0.9 (85 - 70) = 83.5 N with the COG 0.06 m ahead
    (the support carries (0.06 + 0.11 - 0.01) / k = 93.6 N); with it 0.02 m ahead it carries
    (0.02 + 0.10) / k = 71.9 N; never below f_xd."""
    b = _brace()
    _settle(b, 85.0, True, 2.0)
    assert b.force(70.0, 0.06) == pytest.approx(83.5, abs=0.05)
    assert b.force(70.0, 0.02) == pytest.approx(0.12 / K, abs=0.2)
    assert b.force(70.0, -0.1) == 70.0


def test_the_cog_offset_is_the_least_lean_for_the_force_within_the_toes_and_rate():
    """Braced at 85 N with the plan leaning 0.02 m: the real ZMP c - k f 0.03 m in front of the
    heels needs c = 85 k - 0.08 = 0.062 m, an offset of 0.042 m, reached at 0.1 m/s (0.2 mm per
    2 ms step); at 110 N it is bounded by the toes: 0.11 - 0.02 - 0.02 = 0.07 m; unbraced it
    returns to 0 at the same rate."""
    b = _brace()
    _settle(b, 85.0, True, 2.0)
    assert b.com_offset(0.02) == pytest.approx(0.0002, abs=1e-9)
    for _ in range(1000):
        offset = b.com_offset(0.02)
    assert offset == pytest.approx(85.0 * K - 0.08 - 0.02, abs=2e-4)
    _settle(b, 110.0, True, 2.0)
    for _ in range(1000):
        offset = b.com_offset(0.02)
    assert offset == pytest.approx(0.07, abs=1e-9)
    _settle(b, 0.0, False, 0.5)
    before = b.offset
    assert before - b.com_offset(0.02) == pytest.approx(0.0002, abs=1e-9)


@pytest.mark.parametrize("field, value", [("enter", 0.0), ("gain", 1.0), ("leave", 1.2),
                                          ("lean_rate", -1.0), ("extend", float("nan"))])
def test_bad_brace_parameters_are_named(field: str, value: float):
    with pytest.raises(ScenarioError, match=re.escape(f"brace.{field}")):
        BraceParams(**{field: value})


def test_the_reserve_raises_the_lean_s_lower_bound():
    """The pushing phase's feet side by side at y = +-0.09, the ZMP at their middle: the rear
    room is (0.11 - 0.03) / k = 47.9 N, so a push measured at 15 N leans for 70 - 47.9 = 22.1 N
    with reserve 1 and for 1.2 x 70 - 47.9 = 36.1 N with reserve 1.2; a bad reserve is named."""
    balance = ForceBalance(HEIGHT, MASS, 0.03)
    support = double_support_polygon((0.0, 0.09), (0.0, -0.09), 0.22, 0.12)
    rear = 0.08 / K
    assert planned_force(15.0, 70.0, balance, support, np.zeros(2))[0] == pytest.approx(70.0 - rear, abs=0.05)
    assert planned_force(15.0, 70.0, balance, support, np.zeros(2), reserve=1.2)[0] \
        == pytest.approx(84.0 - rear, abs=0.05)
    with pytest.raises(ScenarioError, match=re.escape("force_plan.reserve")):
        ForcePlan(reserve=0.9)


@pytest.mark.slow
def test_an_active_hold_is_held_in_double_support_and_the_push_resumes():
    """100 N toward the robot from 6.3 to 10.3 s on the 5 kg box (from the second push's hold),
    with the lean's reserve for 1.2 f_xd: no fall; both soles loaded (>= 20 N) from 6.3 to 10.3 s
    (the robot holds in double support, never steps while the box is driven at it); no palm
    force in single support above 10 N in the whole run; the box's near face never more than
    6 cm closer to the pelvis than at the hold's start (5.0 cm measured: the arms' compliance
    under 85 N and the slow give-way); after the hold a forward step (>= 0.1 m; 0.172 m) and the
    box pushed >= 0.1 m further by 14 s; from the log."""
    options = PushOptions(mass=5.0, duration=14.0, hold=parse_hold("6.3:10.3:100:active", 70.0),
                          force_plan=ForcePlan(reserve=1.2))
    result = run_push(options)
    a, v = result.arrays, result.video_log
    t = a["t"]
    assert t[-1] == pytest.approx(14.0, abs=0.01)  # the log ends at a fall
    assert a["base_tilt"].max() < 0.7
    hold = (t >= 6.3) & (t <= 10.3)
    assert min(a["left_sole_force"][hold, 2].min(), a["right_sole_force"][hold, 2].min()) >= 20.0
    one = (a["left_sole_force"][:, 2] < 20.0) | (a["right_sole_force"][:, 2] < 20.0)
    palm = np.linalg.norm(a["left_palm_force"] + a["right_palm_force"], axis=1)
    assert palm[one].max() <= 10.0
    assert palm[hold].max() > 70.0  # the box really was driven at the hands
    pelvis = np.interp(t, v["t_video"], v["qpos_video"][:, 0])
    gap = a["object_pose"][:, 0] - pelvis  # the rigid box: its near face moves with its centre
    start = gap[np.searchsorted(t, 6.3)]
    assert gap[t >= 6.3].min() >= start - 0.06
    after = [s for s in touchdowns(a) if s["t"] > 10.3 and s["step_length_m"] >= 0.1]
    assert after
    i = np.searchsorted(t, 10.3)
    assert a["object_pose"][-1, 0] - a["object_pose"][i, 0] >= 0.1
