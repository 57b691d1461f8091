"""Long pushing runs (``-m slow``): 20 s pushes of 5 and 15 kg, the disturbance of the paper's
experiment, the position-control baseline against a heavy object, every registered planner."""

from __future__ import annotations

import numpy as np
import pytest

from mpcpush import solvers
from mpcpush.jobs.push import PushOptions, parse_disturbance, run_push

pytestmark = pytest.mark.slow

ZMP_TOLERANCE = 5e-4  # [m], see test_push.py


@pytest.fixture(scope="module")
def runs():
    """5 kg and 15 kg pushed for 21 s in force mode (analytic planner)."""
    return {m: run_push(PushOptions(mass=m, duration=21.0)) for m in (5.0, 15.0)}


@pytest.mark.parametrize("mass", [5.0, 15.0])
def test_pushed_20s_without_fall(runs, mass):
    """No fall in 21 s; the object moves (> 0.35 m; 15 kg: 0.372 m measured with the box's quiet
    contact, issue 23 (chatter 0.02 % of the steady force); 0.423 m with MuJoCo's default contact,
    whose chatter, 26 % of the steady force, let the rocking box slide more easily); the
    measured ZMP stays in the loaded soles; every replan continuous (1e-9)."""
    s = runs[mass].summary
    assert not s["fell"], s["fall_reason"]
    assert s["sim_time"] == pytest.approx(21.0, abs=1e-6)
    assert s["object_displacement"] > 0.35
    assert s["zmp_margin_measured_min_m"] > -ZMP_TOLERANCE
    assert all(v < 1e-9 for v in s["max_replan_jump"].values())


@pytest.mark.parametrize("mass", [5.0, 15.0])
def test_steps_capped_and_equal_to_push(runs, mass):
    """Every push amount is at most 0.17 m, and the first measured step of each cycle is the
    push amount before it to 15 mm."""
    s = runs[mass].summary
    first = s["step_lengths_measured_m"][::2]
    assert len(first) >= 4
    assert max(s["push_amounts"]) <= 0.17 + 1e-12
    np.testing.assert_allclose(first, s["push_amounts"][: len(first)], rtol=0, atol=0.015)


def test_lighter_object_walks_faster(runs):
    """The robot walks faster behind 5 kg than behind 15 kg (measured 0.033 vs 0.019 m/s),
    with longer steps (0.170 vs ~0.10 m)."""
    light, heavy = runs[5.0].summary, runs[15.0].summary
    assert light["mean_walking_speed"] > 1.2 * heavy["mean_walking_speed"] > 0.0
    assert min(light["push_amounts"]) > max(heavy["push_amounts"])
    assert min(light["step_lengths_measured_m"][::2]) > max(heavy["step_lengths_measured_m"][::2])


def test_disturbance_shortens_steps_and_keeps_balance():
    """A 10 kg table held back by 30 N from 12 s to 20 s (the paper's experiment window): the
    push inside the window, and so the next steps, shrink to under half of the undisturbed
    ones, then grow again; no fall, ZMP in the soles. 27 s: the planned re-contact counts the
    held pushes without the arms' compression (3 and 27 mm, no step after the first), so the
    first push after the window ends at 24.4 s."""
    s = run_push(PushOptions(mass=10.0, duration=27.0, disturbance=parse_disturbance("12:20:30"))).summary
    assert not s["fell"], s["fall_reason"]
    assert s["zmp_margin_measured_min_m"] > -ZMP_TOLERANCE
    pushes, ends = np.array(s["push_amounts"]), np.array(s["replan_times"])
    inside = (ends - 2.7 >= 12.0) & (ends <= 20.0)  # pushing phases entirely in the window
    before = ends <= 12.0
    assert inside.any() and before.any()
    assert pushes[inside].max() < 0.5 * pushes[before].min()
    assert pushes[-1] > pushes[inside].max()


def test_position_baseline_fails_where_force_mode_holds():
    """60 kg (mu m g = 177 N): the position baseline keeps stepping 0.17 m into the object and
    falls; force mode takes no step and stands."""
    position = run_push(PushOptions(mass=60.0, duration=8.0, mode="position")).summary
    force = run_push(PushOptions(mass=60.0, duration=8.0, mode="force")).summary
    assert position["fell"]
    assert not force["fell"], force["fall_reason"]
    assert force["footsteps"] == []
    assert force["zmp_margin_measured_min_m"] > -ZMP_TOLERANCE


@pytest.mark.parametrize("planner", [n for n in solvers.available_planners() if n != "analytic"])
def test_every_planner_pushes(planner):
    """Each registered planner drives two push/step cycles of 5 kg: no fall, steps taken,
    COG and ZMP commands continuous at each replan (1e-6)."""
    s = run_push(PushOptions(mass=5.0, duration=10.1, planner=planner)).summary
    assert not s["fell"], s["fall_reason"]
    assert s["planner"] == planner
    assert len(s["push_amounts"]) == 2 and len(s["footsteps"]) == 4
    assert all(v < 1e-6 for v in s["max_replan_jump"].values())
