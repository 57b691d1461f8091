"""Walking in MuJoCo on a planner's COG plan: standing, six steps, every planner, the CLI.

A fall is what :class:`~mpcpush.sim.fall.FallDetector` reports: the base below 0.45 m or
tilted more than 0.7 rad. ZMP margins are those of the measured ZMP (floor contact forces)
inside the hull of the soles that carry more than 1 N.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from video_checks import logged_state_matches

import mpcpush
from mpcpush.cli import main
from mpcpush.control.feet import TimelineFeet
from mpcpush.control.scripted import ScriptedController
from mpcpush.jobs.metrics import SETTLE, loaded_support_margin
from mpcpush.jobs.render import run_scene
from mpcpush.jobs.walk import WalkOptions, prepare, walk
from mpcpush.lipm.support import double_support_polygon
from mpcpush.loop.closed_loop import ClosedLoop
from mpcpush.models import humanoid
from mpcpush.output.recording import scene_digest
from mpcpush.scenario.gait import Phase, PhaseTimeline

QUIET = {"progress": False, "plots": False}


@pytest.fixture(scope="module")
def standing():
    """5 s standing on a one-phase ``stop`` timeline, COG held above the middle of the soles."""
    sim = ClosedLoop.humanoid()
    left, right = sim.robot.get_T_world_left()[:2, 3], sim.robot.get_T_world_right()[:2, 3]
    mid = 0.5 * (left + right)
    size = (humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH)
    stop = Phase("stop", 0.0, 5.0, tuple(left), tuple(right), tuple(mid), tuple(mid),
                 double_support_polygon(left, right, *size))
    feet = TimelineFeet(PhaseTimeline((stop,), *size))
    log = sim.run(ScriptedController(lambda t: (mid, np.zeros(2)), feet), 5.0)
    return log, loaded_support_margin(log, *size)


@pytest.fixture(scope="module")
def six_steps():
    """Six 0.17 m steps and a closing step (0.3 s double, 0.7 s single support), analytic COG."""
    return walk(None, WalkOptions(planner="analytic", steps=6, step_length=0.17, **QUIET))


def test_standing_does_not_fall(standing) -> None:
    """Standing 5 s on the feet schedule: no fall, the whole 5 s simulated."""
    log, _ = standing
    assert not log.fell, log.fall_reason
    assert log.sim_time == pytest.approx(5.0, abs=1e-6)


def test_standing_zmp_inside_both_soles_by_5cm(standing) -> None:
    """The measured ZMP stays at least 5 cm inside the two loaded soles (measured ~9 cm)."""
    log, margins = standing
    assert not np.isnan(margins[log["t"] >= SETTLE]).any()
    assert margins[log["t"] >= SETTLE].min() > 0.05


def test_standing_com_error_below_2mm(standing) -> None:
    """The measured COG stays within 2 mm of the reference (measured ~0.1 mm)."""
    log, _ = standing
    assert log.com_error().max() < 2e-3


def test_six_steps_do_not_fall(six_steps) -> None:
    """Six 0.17 m steps on the analytic plan: no fall, trunk tilt under 10 deg (measured 3.4)."""
    s = six_steps.summary
    assert not s.fell, s.fall_reason
    assert s.max_tilt_deg < 10.0


def test_six_steps_zmp_inside_loaded_soles(six_steps) -> None:
    """The measured ZMP stays at least 1 cm inside the loaded soles (measured 28 mm)."""
    t = six_steps.log["t"]
    assert not np.isnan(six_steps.zmp_margin[t >= SETTLE]).any()
    assert six_steps.summary.zmp_margin_measured_min_m > 0.01


def test_six_steps_track_the_plan(six_steps) -> None:
    """COG tracking error: max below 2 cm (measured 9.8 mm), RMS below 8 mm (measured 4.4 mm)."""
    s = six_steps.summary
    assert s.com_tracking_error_max < 0.02
    assert s.com_tracking_error_rms < 0.008


def test_six_steps_travel_the_planned_distance(six_steps) -> None:
    """The COG travels 6 x 0.17 = 1.02 m within 3 cm (measured 1.017 m)."""
    assert six_steps.summary.planned_distance == pytest.approx(1.02, abs=1e-6)
    assert six_steps.summary.distance == pytest.approx(1.02, abs=0.03)


def test_six_steps_soles_end_on_the_last_footsteps(six_steps) -> None:
    """Both soles end within 2 cm of their last footsteps."""
    log, steps = six_steps.log, six_steps.scenario.footsteps
    for side in ("left", "right"):
        last = next(f for f in reversed(steps) if f.side == side)
        assert np.linalg.norm(log[f"{side}_foot"][-1, :2] - [last.x, last.y]) < 0.02


def test_six_steps_keep_the_state_at_the_video_rate(six_steps) -> None:
    """The walk keeps 30 qpos per simulated second of the scene rebuilt from its summary, each
    the simulated state: its COG is the logged measured COG of that instant (to 1e-12 m)."""
    log = six_steps.video_log
    assert len(log["t_video"]) == round(six_steps.log.sim_time * 30.0) + 1
    scene = run_scene(six_steps.summary.to_dict())
    assert scene_digest(scene.xml) == str(log["scene_sha256"])
    assert logged_state_matches(scene.xml, log | {"com": six_steps.log["com"]}, 0.002) < 1e-12


@pytest.mark.slow
def test_every_planner_walks_six_steps() -> None:
    """Every registered planner's plan is walked: no fall, COG error below 2 cm, ZMP margin above
    1 cm. Measured (max/RMS COG error, margin): analytic 7.9/3.6/27, preview 8.1/3.6/27,
    preview-qp (dt 0.02 s) 8.0/3.6/27, lmpc 7.7/3.5/26, nmpc 7.7/3.5/26 mm."""
    rows = []
    for name in mpcpush.available_planners():
        dt = 0.02 if name == "preview-qp" else None  # ~12 ms per receding-horizon tick
        s = walk(None, WalkOptions(planner=name, dt=dt, **QUIET)).summary
        rows.append(s)
    print(f"\n{'planner':<11} {'fell':>5} {'COG max':>8} {'rms':>6} {'rel max':>8} {'margin':>7} "
          f"{'tilt':>5} {'dist':>6} {'RTF':>5}")
    for s in rows:
        print(f"{s.planner:<11} {s.fell!s:>5} {1e3 * s.com_tracking_error_max:>8.2f} "
              f"{1e3 * s.com_tracking_error_rms:>6.2f} {1e3 * s.com_tracking_error_relative_max:>8.2f} "
              f"{1e3 * s.zmp_margin_measured_min_m:>7.1f} {s.max_tilt_deg:>5.2f} {s.distance:>6.3f} "
              f"{s.real_time_factor:>5.2f}")
    print("lengths in mm (distance in m), tilt in deg")
    for s in rows:
        assert not s.fell, (s.planner, s.fall_reason)
        assert s.com_tracking_error_max < 0.02, s.planner
        assert s.zmp_margin_measured_min_m > 0.01, s.planner


def generated(steps: int = 6, step_length: float = 0.17) -> dict:
    """The generated walk from the robot's soles, as a scenario dict."""
    sc, _ = prepare(None, WalkOptions(steps=steps, step_length=step_length))
    return sc.to_dict()


@pytest.mark.slow
def test_walks_a_mid_swing_replan_to_shorter_steps() -> None:
    """Six 0.17 m steps replanned at t = 3.6 s (mid-swing of the third step) to 0.08 m steps:
    no fall, ZMP margin above 1 cm (measured 28.6 mm), COG error below 2 cm (measured 7.7 mm),
    the soles end on the replanned footsteps within 2 cm."""
    raw = generated()
    y = {f["side"]: f["y"] for f in raw["footsteps"][:2]}
    lead = raw["footsteps"][1]["x"]  # the left foot, landed at t = 3.0 s
    new = [{"side": side, "x": lead + 0.08 * min(k + 1, 3), "y": y[side]}
           for k, side in enumerate(("right", "left", "right", "left"))]
    result = walk(dict(raw, replans=[{"t": 3.6, "footsteps": new}]), WalkOptions(**QUIET))
    s = result.summary
    assert not s.fell, s.fall_reason
    assert s.zmp_margin_measured_min_m > 0.01 and s.com_tracking_error_max < 0.02
    for f in new[-2:]:
        assert np.linalg.norm(result.log[f"{f['side']}_foot"][-1, :2] - [f["x"], f["y"]]) < 0.02


@pytest.mark.slow
def test_disturbance_kicks_the_robot_and_it_walks_on() -> None:
    """A 0.1 m/s forward, 0.05 m/s sideways kick at 1.5 s (standing): the measured COG velocity
    jumps by it within 5 mm/s, then six steps with no fall and the ZMP inside the loaded soles
    (measured 0.0997, 0.0506 m/s; margin 4.7 mm, COG error max 12.9 mm)."""
    kick = [0.1, 0.05]
    result = walk(dict(generated(), disturbances=[{"t": 1.5, "com_vel_delta": kick}]),
                  WalkOptions(**QUIET))
    t, vel = result.log["t"], result.log["com_vel"][:, :2]
    i = int(np.searchsorted(t, 1.5))
    assert np.allclose(vel[i + 1] - vel[i - 1], kick, atol=5e-3)
    assert not result.summary.fell, result.summary.fall_reason
    assert result.summary.zmp_margin_measured_min_m > 0.0


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """The installed command line, run outside the source tree."""
    return subprocess.run([sys.executable, "-m", "mpcpush", *args], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


BAD_WALKS = [
    (["--planner", "nope"], "nope"),
    (["--steps", "0"], "steps=0"),
    (["--step-length", "0.35"], "longer than the legs reach"),
    (["--step-length", "0"], "step_length=0.0"),
    (["--dt", "-0.01"], "dt=-0.01"),
    (["missing.json"], "missing.json"),
    (["three_steps", "--steps", "2"], "without a SCENARIO"),
]


def test_walk_bad_input_exits_2_through_the_installed_command(tmp_path: Path) -> None:
    """`python -m mpcpush walk` with a bad value, in a fresh interpreter outside the source
    tree: exit 2, one line naming it, no traceback, no progress line, no output written."""
    args, needle = BAD_WALKS[0]
    proc = run("walk", *args, "--out", "out", cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in proc.stderr
    assert "walk [" not in proc.stderr and not (tmp_path / "out").exists()


@pytest.mark.parametrize(("args", "needle"), BAD_WALKS)
def test_walk_bad_input_exits_2_before_simulating(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str],
                                                  args: list[str], needle: str) -> None:
    """Bad input: exit 2, one line naming the problem, no progress line, no output written
    (the CLI's entry point in this process; the installed command is tested above)."""
    monkeypatch.chdir(tmp_path)
    try:
        code = main(["walk", *args, "--out", "out"])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err
    assert "walk [" not in err and not (tmp_path / "out").exists()


def test_walk_cli_writes_summary_log_and_plot(tmp_path: Path) -> None:
    """A one-step walk writes summary.json (contract keys), log.npz (planned and measured COG and
    ZMP, feet, joint targets), walk.png, and shows its progress on stderr."""
    proc = run("walk", "--steps", "1", "--step-length", "0.1", "--out", "out", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "out"
    summary = json.loads((out / "summary.json").read_text())
    for key in ("fell", "max_tilt_deg", "com_tracking_error_max", "com_tracking_error_rms",
                "zmp_margin_measured_min_m", "distance", "planner", "real_time_factor"):
        assert key in summary
    assert summary["planner"] == "analytic" and summary["fell"] is False
    log = np.load(out / "log.npz")
    n = len(log["t"])
    for key in ("com_ref", "zmp_plan", "zmp", "left_foot", "right_foot"):
        assert log[key].shape[0] == n and log[key].shape[1] >= 2
    assert log["com"].shape == (n, 3) and log["q_target"].shape[0] == n
    assert (out / "walk.png").read_bytes()[:4] == b"\x89PNG"
    # stderr is a pipe: plain lines, the last one at the end of the run (no carriage return)
    assert "walk [analytic]: t = 4.80 / 4.80 s, finished in " in proc.stderr and "\r" not in proc.stderr
