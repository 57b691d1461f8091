"""Steering the object (docs/steering.md): turning footholds, the object's path and follower,
the refusals. No simulation here (the closed-loop runs are in test_steering_slow.py)."""

from __future__ import annotations

import io
import math
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest

from mpcpush.cli import main
from mpcpush.control.cycle import PushingTiming, cycle_problem, plan_timeline
from mpcpush.control.steer_path import PathFollower, Steering, parse_goal, read_path_file
from mpcpush.control.steering import StepLimits
from mpcpush.control.turning import (
    Foothold,
    YawedFeet,
    sole_corners,
    sole_polygon,
    stance_footholds,
    turning_cycle,
    turning_margins,
    yaw,
)
from mpcpush.errors import ScenarioError
from mpcpush.lipm.model import LIPMState
from mpcpush.solvers import get_planner

SOLE = (0.22, 0.12)


def test_rotated_sole_swaps_its_extents_at_90_degrees() -> None:
    """A sole turned by 90 deg spans its width along x and its length along y; its polygon's
    margin at the centre is half the width whatever the yaw."""
    corners = sole_corners(Foothold(1.0, 2.0, math.pi / 2), *SOLE)
    np.testing.assert_allclose(np.ptp(corners, axis=0), [SOLE[1], SOLE[0]], atol=1e-12)
    for heading in (0.0, 0.3, 1.2, -2.0):
        assert sole_polygon(Foothold(1.0, 2.0, heading), *SOLE).margin([1.0, 2.0]) == pytest.approx(0.06)


def test_stance_footholds_straddle_the_heading() -> None:
    """Feet side by side facing 90 deg: the left one at -x, the right one at +x."""
    left, right = stance_footholds((1.0, 1.0), math.pi / 2, 0.09)
    assert (left.x, left.y) == pytest.approx((0.91, 1.0))
    assert (right.x, right.y) == pytest.approx((1.09, 1.0))


def test_step_limits_clip_in_the_foot_frame() -> None:
    """A foot facing +y may step 0.22 m along y and 0.1 m across; the yaw change is capped."""
    start = Foothold(0.0, 0.0, math.pi / 2)
    goal = StepLimits().clip(start, Foothold(0.5, 1.0, math.pi))
    assert (goal.x, goal.y) == pytest.approx((0.1, 0.22))
    assert goal.yaw == pytest.approx(math.pi / 2 + math.radians(25.0))


def _turn(yaw: float = math.radians(20.0), lean: float = 0.08):
    half = 0.09
    start = stance_footholds((0.0, 0.0), 0.0, half)
    goal = stance_footholds((0.15, 0.02), yaw, half)
    state = LIPMState.make(0.0, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    cycle = turning_cycle(0.0, start, goal, "left", (0.0, 0.0), lean, yaw, 70.0,
                          PushingTiming(transfer=0.4, min_step=0.02), *SOLE)
    return cycle, state, goal


def test_turning_cycle_leans_along_the_push_and_supports_on_rotated_soles() -> None:
    """The hold phase's virtual ZMP is the feet's middle plus lean u (eq 1 rotated into x, y);
    the single supports are the rotated stance soles; the left foot swings first."""
    cycle, _, goal = _turn()
    phases = cycle.timeline.phases
    kinds = ["double", "single", "double", "single", "double", "push", "push", "push"]
    assert [p.kind for p in phases] == kinds
    assert phases[1].swing == "left" and phases[3].swing == "right"
    middle = 0.5 * (np.array(goal[0].xy) + np.array(goal[1].xy))
    u = np.array([math.cos(math.radians(20.0)), math.sin(math.radians(20.0))])
    np.testing.assert_allclose(phases[6].zmp_begin, middle + 0.08 * u, atol=1e-12)
    # single support of the right foot (the left swings): the right sole at its start yaw 0
    np.testing.assert_allclose(phases[1].support.vertices.min(axis=0), [-0.11, -0.15], atol=1e-12)
    assert phases[3].support.margin(goal[0].xy) == pytest.approx(0.06)  # left, rotated, 6 cm


@pytest.mark.parametrize("planner", ["analytic", "lmpc"])
def test_planned_turn_keeps_the_zmp_on_the_rotated_soles(planner: str) -> None:
    """The plan of a 20-degree turning cycle (the planners' constraints are the rotated soles)
    keeps its ZMP, the lean taken off, inside the feet that carry the robot: margin > 5 mm."""
    cycle, state, _ = _turn()
    timeline = plan_timeline(cycle, state)
    plan = get_planner(planner).trajectory(cycle_problem(cycle, state, 3.2, 0.01, "dcm", timeline))
    t = np.arange(0.0, cycle.push_end, 0.01)
    margins = turning_margins(cycle, plan.evaluate(t).zmp(plan.omega), t)
    assert margins.min() > 0.005


def test_yawed_feet_turn_the_swing_foot_along_its_blend() -> None:
    """Half way through the left swing the left sole has turned half of the 20 deg (the minimum
    jerk blend is 1/2 at s = 1/2), the right one not at all; at the push both face 20 deg."""
    cycle, state, _ = _turn()
    feet = YawedFeet(plan_timeline(cycle, state), cycle.yaws)
    swing = cycle.timeline.phases[1]
    left, right = feet.yaw_at(0.5 * (swing.t_begin + swing.t_end))
    assert (left, right) == pytest.approx((math.radians(10.0), 0.0))
    pose = feet(cycle.push_begin + 0.1).left
    assert math.atan2(pose[1, 0], pose[0, 0]) == pytest.approx(math.radians(20.0))


def test_yaw_of_quaternions() -> None:
    """The heading of rotations by 1 rad and -2.5 rad about z, one of them tilted 0.3 rad about
    its own x (the heading is the rotation's yaw either way)."""
    tilt = np.array([math.cos(0.15), math.sin(0.15), 0.0, 0.0])
    turn = np.array([math.cos(0.5), 0.0, 0.0, math.sin(0.5)])
    w1, x1, y1, z1 = turn
    w2, x2, y2, z2 = tilt
    tilted = np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                       w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])
    back = np.array([math.cos(-1.25), 0.0, 0.0, math.sin(-1.25)])
    np.testing.assert_allclose(yaw(np.stack([turn, tilted, back])), [1.0, 1.0, -2.5], atol=1e-12)


def test_goal_path_ends_at_the_goal_heading() -> None:
    """The goal's Bezier path starts at the object, ends at the goal, along the goal heading."""
    path = Steering(goal=(2.0, 1.0, 90.0)).object_path((0.75, 0.0, 0.0))
    np.testing.assert_allclose(path.points[[0, -1]], [[0.75, 0.0], [2.0, 1.0]])
    assert math.degrees(path.end_yaw) == pytest.approx(90.0, abs=1.0)
    assert path.min_radius() > 0.5


def test_follower_turns_left_for_a_path_to_the_left_and_stops_at_the_end() -> None:
    """Right hand harder (difference > 0) and a left turn for a target on the left; the push
    shrinks with the heading error; at the end with the heading right, nothing is asked."""
    st = Steering(path=((1.0, 0.0), (1.5, 0.5)))
    path = st.object_path((0.5, 0.0, 0.0))
    follow = PathFollower(path, st, 70.0, 0.17)
    c = follow((1.0, 0.0, 0.0))
    assert c.difference > 0.0 and c.turn > 0.0 and 0.0 < c.push_scale < 1.0
    assert follow((0.5, -0.05, 0.0)).cross_track == pytest.approx(-0.05)
    end = follow((1.5, 0.5, math.radians(45.0)))
    assert end.push_scale == 0.0 and end.turn == 0.0
    assert c.difference <= 0.9 * 70.0


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"goal": (-1.0, 0.0, 0.0)}, "behind"),
    ({"goal": (0.9, 1.5, 170.0)}, "pulled"),
    ({"path": ((1.0, 0.0), (0.5, 0.1))}, "pull"),
    ({"path": ((1.0, 0.0), (1.0, 0.0))}, "equal"),
])
def test_paths_that_need_a_pull_are_refused(kwargs: dict, words: str) -> None:
    """A goal behind the face, a turn tighter than 0.5 m, a path turning back: refused."""
    with pytest.raises(ScenarioError, match=words):
        Steering(**kwargs).object_path((0.75, 0.0, 0.0))


def test_bad_steering_values_are_refused() -> None:
    """Both a goal and a path, a non-finite goal, a gain <= 0."""
    for kwargs in ({"goal": (1.0, 0.0, 0.0), "path": ((1.0, 0.0),)}, {"goal": (math.nan, 0.0, 0.0)},
                   {"goal": (1.0, 0.0, 0.0), "yaw_gain": 0.0}, {}):
        with pytest.raises(ScenarioError):
            Steering(**kwargs)
    with pytest.raises(ScenarioError, match="three finite"):
        parse_goal("1,2")


def test_path_files(tmp_path: Path) -> None:
    """TOML and JSON waypoints are read; a file without them is refused naming it."""
    (tmp_path / "s.toml").write_text("waypoints = [[1.0, 0.0], [1.5, 0.5]]\n")
    (tmp_path / "s.json").write_text('{"waypoints": [[1.0, 0.0], [1.5, 0.5]]}')
    (tmp_path / "bad.json").write_text('{"points": []}')
    for name in ("s.toml", "s.json"):
        assert read_path_file(str(tmp_path / name)) == ((1.0, 0.0), (1.5, 0.5))
    with pytest.raises(ScenarioError, match=r"bad\.json"):
        read_path_file(str(tmp_path / "bad.json"))


@pytest.mark.parametrize(("argv", "words"), [
    (["--goal=-1,0,0"], "goal=(-1.0, 0.0, 0.0): is behind"),
    (["--goal", "2,1,90", "--gait", "continuous"], "stop-and-push"),
    (["--goal", "2,1,90", "--mass", "0"], "no object"),
    (["--goal", "2,1", ], "three finite"),
])
def test_cli_refuses_in_one_line_with_exit_2(tmp_path: Path, argv: list[str], words: str) -> None:
    """`mpcpush push --goal ...` that cannot be done: one line naming the value, exit 2, no
    output directory written."""
    err = io.StringIO()
    with redirect_stdout(io.StringIO()), redirect_stderr(err):
        try:
            rc = main(["push", *argv, "--duration", "2", "--out", str(tmp_path / "out")])
        except SystemExit as exc:
            rc = exc.code if isinstance(exc.code, int) else 2
    lines = err.getvalue().strip().splitlines()
    assert rc == 2 and len(lines) == 1 and words in lines[0]
    assert not (tmp_path / "out" / "summary.json").exists()


def _agreement(planner: str, yaw_deg: float) -> float:
    """Largest |COG - analytic COG| [m] of ``planner`` on the cycle turning by ``yaw_deg``,
    outside the first and last 0.5 s (as `mpcpush compare`)."""
    yaw = math.radians(yaw_deg)
    start, goal = stance_footholds((0.0, 0.0), 0.0, 0.09), stance_footholds((0.15, 0.0), yaw, 0.09)
    state = LIPMState.make(0.0, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    cycle = turning_cycle(0.0, start, goal, "left", (0.0, 0.0), 0.08, yaw, 70.0,
                          PushingTiming(transfer=0.4, min_step=0.02), *SOLE)
    problem = cycle_problem(cycle, state, 3.2, 0.01, "dcm", plan_timeline(cycle, state))
    t = np.arange(0.5, cycle.push_end - 0.5, 0.01)
    ref = get_planner("analytic").trajectory(problem).evaluate(t).com
    return float(np.abs(get_planner(planner).trajectory(problem).evaluate(t).com - ref).max())


@pytest.mark.parametrize("planner", ["lmpc", "herdt"])
def test_turning_cycle_cross_validates_like_a_straight_one(planner: str) -> None:
    """On a 20 deg turning cycle lmpc and herdt (lmpc in stop-and-push: no free footholds)
    agree with the analytic COG as on the straight cycle: within 1 mm of the straight cycle's
    agreement (measured 9.2 vs 9.3 mm), and within 1 cm."""
    turning, straight = _agreement(planner, 20.0), _agreement(planner, 0.0)
    assert turning < 0.01 and abs(turning - straight) < 1e-3


def test_sweep_spec_steers_and_refuses_a_pull(tmp_path: Path) -> None:
    """`steer.goal` is an option path of a sweep spec like any other; an axis value that
    needs a pull is refused before any run, naming it."""
    from mpcpush.sweeps.spec import SweepSpecError, load_sweep

    good, bad = tmp_path / "good.toml", tmp_path / "bad.toml"
    good.write_text('job = "push"\n[base]\nsteer.goal = [2.0, 1.0, 90.0]\n'
                    '[axes]\nplanner = ["analytic", "lmpc"]\n')
    bad.write_text('job = "push"\n[axes]\n"steer.goal" = [[2.0, 1.0, 90.0], [-1.0, 0.0, 0.0]]\n')
    runs = load_sweep(str(good)).runs
    assert [(r.options["planner"], r.options["steer"]["goal"]) for r in runs] == [
        ("analytic", [2.0, 1.0, 90.0]), ("lmpc", [2.0, 1.0, 90.0])]
    with pytest.raises(SweepSpecError, match=r"axes\.steer\.goal\[1\].*behind"):
        load_sweep(str(bad))
