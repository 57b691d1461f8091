"""Force-controlled pushing in MuJoCo: push/step cycles, replanning, balance (short runs).

The default set runs two short simulations (a 5 kg object over two push/step cycles and a
too-heavy one over one cycle); the 20 s runs, the disturbance, the position baseline and the
other planners are in ``test_push_slow.py`` (``-m slow``).
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from video_checks import logged_state_matches

from mpcpush.cli import main
from mpcpush.errors import PlannerNotFound, ScenarioError
from mpcpush.jobs.push import PushOptions, parse_disturbance, push_scene, write_outputs

ZMP_TOLERANCE = 5e-4
"""[m]: the support polygon holds the soles carrying more than ``mpcpush.sim.measurement.LOADED``
(1 N); a lifting sole just under it is left out while its force still enters the measured ZMP,
which moves that ZMP by at most 1 N / 570 N x 0.2 m = 0.35 mm (measured: -0.1 mm once, at a
lift-off with 0.998 N left on the sole)."""


def test_light_object_pushed_without_fall(light):
    """No fall; the 5 kg object moves at least 0.3 m (measured 0.37 m); tilt below 10 deg (4.9)."""
    s = light.summary
    assert not s["fell"], s["fall_reason"]
    assert s["object_displacement"] > 0.3
    assert s["max_tilt_deg"] < 10.0


def test_steps_equal_the_preceding_push(light):
    """Each step is the push amount of the pushing phase before it, and at most 0.17 m."""
    s = light.summary
    assert len(s["step_lengths"]) == 2
    assert s["step_lengths"] == s["push_amounts"][: len(s["step_lengths"])]
    assert max(s["step_lengths"]) <= 0.17 + 1e-12
    assert min(s["step_lengths"]) > 0.1  # the light object slides: nearly the cap (0.170)


def test_feet_moved_by_the_steps(light):
    """Both measured soles end ahead of their start by the sum of the steps (to 3 cm: the soles
    land up to ~1 cm off their targets, measured 1.5 cm over two steps)."""
    a, steps = light.arrays, sum(light.summary["step_lengths"])
    for side in ("left", "right"):
        assert a[f"{side}_foot"][-1, 0] - a[f"{side}_foot"][0, 0] == pytest.approx(steps, abs=0.03)


def test_measured_zmp_inside_support(light):
    """The measured ZMP stays inside the loaded soles (to ZMP_TOLERANCE) the whole run."""
    assert light.summary["min_zmp_margin"] > -ZMP_TOLERANCE


def test_commands_continuous_across_replans(light):
    """At every connection the COG, its velocity and the ZMP of the new plan equal the old
    plan's (to 1e-9), and the logged COM command has no jump larger than one step's motion."""
    s = light.summary
    assert len(s["replan_times"]) == 2
    assert all(v < 1e-9 for v in s["max_replan_jump"].values())
    com = light.arrays["com_ref"]
    assert np.abs(np.diff(com, axis=0)).max() < 1e-3  # 2 ms at < 0.5 m/s


def test_too_heavy_object_takes_no_step(heavy):
    """The 30 kg object stays (below 1 cm), the robot takes no step and does not fall."""
    s = heavy.summary
    assert not s["fell"], s["fall_reason"]
    assert s["object_displacement"] < 0.01
    assert s["step_lengths"] == []
    assert len(s["push_amounts"]) == 1 and s["push_amounts"][0] < 0.02


def test_heavy_push_holds_the_desired_force(heavy):
    """While holding, the measured hand force averages f_xd = 70 N (to 10 %): it balances
    the impedance (eq 3) against an object that does not move (measured 67 N)."""
    a = heavy.arrays
    hold = (a["t"] > 2.0) & (a["t"] < 3.3)
    assert np.mean(a["hand_force"][hold, 0]) == pytest.approx(70.0, rel=0.1)


def test_log_keeps_the_state_at_the_video_rate(light):
    """Without a video the run keeps 30 qpos per simulated second, frame k at the first state at
    or after k / 30 s (within one 2 ms step), each the simulated state: its COG is the logged
    measured COG of that instant (to 1e-12 m)."""
    t = light.video_log["t_video"]
    duration = light.summary["options"]["duration"]
    lag = t - np.arange(len(t)) / 30.0
    assert len(t) == round(duration * 30.0) + 1
    assert lag.min() >= -1e-9 and lag.max() <= 0.002 + 1e-9
    xml = push_scene(PushOptions.from_dict(light.summary["options"])).xml
    assert logged_state_matches(xml, light.video_log | {"com": light.arrays["com"]}, 0.002) < 1e-12


def test_outputs_written(light, tmp_path):
    """summary.json holds the named fields, log.npz the channels, and the four figures exist."""
    paths = write_outputs(light, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("fell", "object_displacement", "step_lengths", "mean_walking_speed", "max_tilt_deg",
                "min_zmp_margin", "planner", "mode", "replan_times_us"):
        assert key in summary
    log = np.load(tmp_path / "log.npz")
    for key in ("com_ref", "com", "zmp_plan", "zmp", "hand_force", "left_hand", "object_pos",
                "left_foot", "right_foot", "phase"):
        assert len(log[key]) == len(log["t"])
    nq = push_scene(PushOptions.from_dict(light.summary["options"])).model.nq
    assert log["qpos_video"].shape == (len(log["t_video"]), nq) and log["t_video"].size > 0
    assert {p.name for p in paths} >= {"positions.png", "force.png", "zmp.png", "cog.png"}


@pytest.mark.parametrize("field, value", [("mass", -5.0), ("mass", float("nan")), ("friction", 0.0),
                                          ("duration", -1.0), ("mode", "hybrid")])
def test_bad_options_are_refused(field, value):
    """Non-positive mass, friction or duration and an unknown mode raise, naming the field."""
    with pytest.raises(ScenarioError, match=field):
        PushOptions(**{field: value})


def test_box_deepens_with_friction():
    """By default the box is deep enough to slide at the palm height whatever mu (0.5: 1.19 m);
    an explicit box that would tip is refused."""
    assert PushOptions(friction=0.5).object.depth == pytest.approx(1.25 * 2 * 0.5 * 0.95)
    assert PushOptions().object.depth == pytest.approx(0.8)
    with pytest.raises(ScenarioError, match="tips"):
        PushOptions(friction=0.5, depth=0.8)


def test_unknown_planner_is_refused():
    """An unknown planner raises PlannerNotFound listing the known ones."""
    with pytest.raises(PlannerNotFound, match="analytic"):
        PushOptions(planner="nope")


@pytest.mark.parametrize("distance", [0.9, 0.1])
def test_object_out_of_reach_is_refused(distance):
    """An object beyond the arms' reach, or so close that the leaning chest would hit it."""
    with pytest.raises(ScenarioError, match="distance"):
        PushOptions(distance=distance)


@pytest.mark.parametrize("text", ["12:20", "a:b:c", "20:12:30", "12:20:-5", "-1:2:3", "1:inf:3"])
def test_malformed_disturbance_is_refused(text):
    """--disturb needs T0:T1:FORCE with 0 <= T0 < T1 and FORCE >= 0."""
    with pytest.raises(ScenarioError, match="disturb"):
        parse_disturbance(text)


def test_disturbance_holds_the_object_back_only_in_its_window():
    """The parsed disturbance is -FORCE along x inside [T0, T1) and zero outside."""
    d = parse_disturbance("12:20:30")
    assert (d.at(11.9), d.at(12.0), d.at(19.9), d.at(20.0)) == (0.0, -30.0, -30.0, 0.0)


NO_DISPLAY = [["--viewer"]] if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) else []


@pytest.mark.parametrize("args", [*NO_DISPLAY, ["--mass", "-1"], ["--friction", "-0.1"], ["--duration", "0"],
                                  ["--planner", "nope"], ["--mode", "x"], ["--disturb", "1:2"],
                                  ["--mass", "5", "--disturb", "3:2:1"], ["--distance", "0.9"]])
def test_cli_bad_input_exits_2(args, tmp_path, capsys):
    """Bad push input: one ``mpcpush: error`` line and exit status 2, nothing written."""
    assert main(["push", *args, "--out", str(tmp_path / "out")]) == 2
    assert "mpcpush: error:" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_cli_push_writes_outputs(tmp_path, capsys):
    """``mpcpush push`` (0.5 s, palms still reaching the box) exits 0 and writes every output."""
    assert main(["push", "--duration", "0.5", "--quiet", "--out", str(tmp_path)]) == 0
    assert "no fall" in capsys.readouterr().out
    names = {p.name for p in tmp_path.iterdir()}
    assert names >= {"summary.json", "log.npz", "positions.png", "force.png", "zmp.png", "cog.png"}
