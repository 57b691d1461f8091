"""The pushing phase's end (issue 23, item 2): the paper's fixed Tp, or ``push_end = "cap"``, which
ends it when the hands reach the push cap so that lighter objects cycle faster; and telling an
object pushed at the robot (:mod:`mpcpush.control.pushed_back`)."""

from __future__ import annotations

import numpy as np
import pytest
from metrics_recompute import touchdowns

from mpcpush.control.cycle import PushingTiming, pushing_cycle
from mpcpush.control.impedance import ArmImpedance, ImpedanceParams
from mpcpush.control.push_end import SETTLE, ramp_down, reaches_cap, should_end
from mpcpush.control.pushed_back import pushed_back
from mpcpush.errors import ScenarioError
from mpcpush.jobs.push import PushOptions, run_push

TIMING = PushingTiming(transfer=0.4, min_step=0.02)
DT = 0.002


def _cycle():
    """A push-only cycle from t = 0 (feet at x = 0, y = +-0.09), f_xd = 70 N, lean 0.08 m."""
    return pushing_cycle(0.0, (0.0, 0.09), (0.0, -0.09), (0.0, 0.0), 0.0, 0.08, 70.0, TIMING, 0.22, 0.12)


def _moving(speed: float, travel: float) -> ArmImpedance:
    """An impedance whose hand has travelled ``travel`` [m], moving at ``speed`` [m/s]."""
    imp = ArmImpedance(ImpedanceParams(), DT, 0.0)
    imp.x, imp.x_prev = travel, travel - speed * DT
    return imp


def test_the_cut_ramps_the_force_down_after_the_settle():
    """Cut at 1.5 s (in the hold, 0.7-2.4 s): the force stays 70 N for SETTLE, falls to 0 over
    the 0.3 s ramp, the virtual ZMP from the lean back to the middle; no step; the phase ends
    SETTLE + 0.3 s after the cut, 0.3 s earlier than Tp = 2.7 s."""
    cycle = _cycle()
    cut = ramp_down(cycle, 1.5, TIMING.force_ramp, SETTLE)
    assert cut.push_end == pytest.approx(1.5 + SETTLE + 0.3)
    assert cut.push_end < cycle.push_end
    assert cut.desired_force(1.5) == pytest.approx(70.0)
    assert cut.desired_force(1.5 + SETTLE) == pytest.approx(70.0)
    assert cut.desired_force(cut.push_end) == pytest.approx(0.0, abs=1e-9)
    assert 0.0 < cut.desired_force(1.5 + SETTLE + 0.15) < 70.0
    zmp = cut.timeline.zmp_reference()
    assert zmp.at(1.5)[0] == pytest.approx(0.08) and zmp.at(cut.push_end)[0] == pytest.approx(0.0)
    assert cut.step_length == 0.0 and cut.push_begin == cycle.push_begin


def test_the_cut_comes_when_the_hands_reach_the_cap_within_the_settle():
    """0.11 m/s with 0.06 m left reaches the cap in 0.55 s < SETTLE: cut; 0.05 m/s does not;
    never during the ramp-up nor once cutting would not end the phase before Tp."""
    cycle, cap = _cycle(), ImpedanceParams().max_push
    assert reaches_cap(_moving(0.11, cap - 0.06), SETTLE)
    assert not reaches_cap(_moving(0.05, cap - 0.06), SETTLE)
    assert reaches_cap(_moving(0.0, cap), SETTLE)  # held at the cap
    assert should_end(cycle, TIMING, _moving(0.11, cap - 0.06), 1.0)
    assert not should_end(cycle, TIMING, _moving(0.11, cap - 0.06), 0.5)  # force still rising
    assert not should_end(cycle, TIMING, _moving(0.0, cap), cycle.push_end - 0.3 - SETTLE + 0.01)


def test_an_object_pushing_back_is_told_by_the_yield_or_the_force():
    """The hands yield at 0.03 m/s ((85 - 70) / 500), or the force exceeds 1.15 f_xd."""
    assert pushed_back(_moving(-0.03, 0.0), np.array([75.0, 0, 0]), 70.0)
    assert pushed_back(_moving(0.0, 0.0), np.array([85.0, 0, 0]), 70.0)
    assert not pushed_back(_moving(0.0, 0.0), np.array([70.0, 0, 0]), 70.0)
    assert not pushed_back(_moving(0.1, 0.0), np.array([15.0, 0, 0]), 70.0)
    assert not pushed_back(_moving(-0.03, 0.0), None, 70.0)


def test_a_bad_push_end_is_named():
    with pytest.raises(ScenarioError, match="push_end"):
        PushOptions(push_end="early")
    with pytest.raises(ScenarioError, match="push_end"):
        PushOptions(push_end="cap", mode="position")


def _speeds(a: dict, first_step: float) -> tuple[float, float]:
    """From the log: the walking speed (the feet's mean x travel over the run) and the stepping
    rate (the slope of the feet's mean x against time from the first touchdown, at
    ``first_step`` [s], on: it does not tie between two masses that finish the same number of
    steps) [m/s]."""
    t = a["t"]
    feet = 0.5 * (a["left_foot"][:, 0] + a["right_foot"][:, 0])
    after = t >= first_step
    return float((feet[-1] - feet[0]) / t[-1]), float(np.polyfit(t[after], feet[after], 1)[0])


@pytest.mark.slow
def test_speed_falls_with_the_mass_and_the_cap_ends_cycle_faster():
    """40 s at mu 0.3 on a subset of the sweep ``speed_vs_mass``'s masses: the walking speed
    measured from the logs never rises with the mass from 0 to 22 kg (mu m g = 64.7 N <= 0.95
    f_xd) with either ending; with ``push_end="cap"`` the stepping rate falls strictly (with the
    fixed timing it ties at the cap: 0 and 4 kg); each run steps at least twice (measured
    touchdowns of >= 0.02 m), none falls; the cap ending walks faster than the fixed one at 0 kg
    (measured 42.7 vs 34.2 mm/s)."""
    masses = (0.0, 4.0, 8.0, 14.0, 22.0)
    speeds: dict[str, list[tuple[float, float]]] = {"fixed": [], "cap": []}
    for end in speeds:
        for mass in masses:
            a = run_push(PushOptions(mass=mass, duration=40.0, push_end=end)).arrays
            assert a["t"][-1] == pytest.approx(40.0, abs=0.01)  # no fall (the log ends at one)
            steps = [s for s in touchdowns(a) if s["step_length_m"] >= 0.02]
            assert len(steps) >= 2, (end, mass)
            speeds[end].append(_speeds(a, steps[0]["t"]))
    cap, fixed = np.array(speeds["cap"]), np.array(speeds["fixed"])
    assert (np.diff(cap[:, 0]) <= 1e-6).all() and (np.diff(fixed[:, 0]) <= 1e-6).all(), (cap, fixed)
    assert (np.diff(cap[:, 1]) < 0.0).all(), cap
    assert cap[0, 0] > fixed[0, 0] + 5e-3
