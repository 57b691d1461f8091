"""Steering runs in closed loop (``-m slow``, docs/steering.md): the 5 kg box to (2.0 m, 1.0 m,
90 deg) with the analytic and the lmpc planner (and its video from the ``turn`` camera), TALOS
and G1 to the same goal, and the bundled S-shaped path. Every figure is
recomputed here from the log (object pose, sole poses and forces, palm contact forces)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull
from steer_frames import box_visible

from mpcpush.control.steer_path import Steering, read_path_file
from mpcpush.jobs.push import PushOptions, run_push
from mpcpush.jobs.render import run_scene
from mpcpush.output.recording import scene_digest

pytestmark = pytest.mark.slow

LOADED_N = 20.0  # a sole carrying less is not loaded (docs/metrics.md)
CONTACT_N = 1.0  # a sole carrying more belongs to the measured ZMP's support
SOLE = (0.22, 0.12)


def heading(quat: np.ndarray) -> np.ndarray:
    """Yaw of (w, x, y, z) quaternions (N, 4) [rad]."""
    w, x, y, z = quat.T
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def zmp_margin(a: dict, sole: tuple[float, float] = SOLE) -> float:
    """The smallest distance of the measured ZMP inside the hull of the rotated soles carrying
    more than 1 N (after the first 10 ms), recomputed with scipy's hull."""
    worst = math.inf
    half = 0.5 * np.array(sole)
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * half
    for k in range(5, len(a["t"]), 5):
        pts = []
        for side in ("left", "right"):
            if a[f"{side}_force_z"][k] > CONTACT_N:
                p = a[f"{side}_sole_pose"][k]
                c, s = math.cos(heading(p[None, 3:])[0]), math.sin(heading(p[None, 3:])[0])
                pts.append(local @ np.array([[c, s], [-s, c]]) + p[:2])
        if not pts:
            continue
        hull = ConvexHull(np.vstack(pts))
        worst = min(worst, float(-(hull.equations[:, :2] @ a["zmp"][k] + hull.equations[:, 2]).max()))
    return worst


def palms_in_single_support(a: dict) -> float:
    """The largest palm contact force on the object while a sole carries < 20 N [N]."""
    sole = [a[f"{side}_sole_force"][:, 2] for side in ("left", "right")]
    single = (a["t"] > 0.01) & ((sole[0] < LOADED_N) | (sole[1] < LOADED_N))
    palms = np.linalg.norm(a["left_palm_force"] + a["right_palm_force"], axis=1)
    return float(palms[single].max()) if single.any() else 0.0


def shown(name: str, a: dict, goal: tuple[float, float, float], margin: float, palms: float) -> None:
    """Print the run's end error, ZMP margin and palm force (``pytest -s``: the figures of
    docs/steering.md's table)."""
    pose = a["object_pose"][-1]
    moved = np.nonzero(np.hypot(*np.diff(a["object_pose"][:, :2], axis=0).T) > 1e-5)[0]
    print(f"{name}: {100 * math.hypot(pose[0] - goal[0], pose[1] - goal[1]):.1f} cm, "
          f"{abs(math.degrees(heading(pose[None, 3:])[0]) - goal[2]):.1f} deg, ZMP margin "
          f"{1000 * margin:.1f} mm, palms {palms:.1f} N, still from {a['t'][moved[-1]]:.1f} s")


@pytest.fixture(scope="module", params=["analytic", "lmpc"])
def goal_run(request):
    return run_push(PushOptions(mass=5.0, duration=100.0, planner=request.param,
                                steer=Steering(goal=(2.0, 1.0, 90.0))))


def test_goal_reached_within_5cm_and_5deg(goal_run):
    """The box ends within 5 cm and 5 deg of (2.0, 1.0, 90 deg) (measured: analytic 4.0 cm,
    3.1 deg; lmpc 4.5 cm, 2.6 deg), no fall, the run to its end (100 s <= 120 s)."""
    a, s = goal_run.arrays, goal_run.summary
    assert not s["fell"] and len(a["t"]) == round(100.0 / s["control_period"])
    pose = a["object_pose"][-1]
    assert math.hypot(pose[0] - 2.0, pose[1] - 1.0) <= 0.05
    assert abs(math.degrees(heading(pose[None, 3:])[0]) - 90.0) <= 5.0


def test_goal_run_keeps_the_paper_rules(goal_run):
    """Measured ZMP inside the loaded rotated soles (margin >= 0; measured 18 and 29 mm),
    palms <= 10 N on the box in single support (measured 0.0 N: no pushing on one foot)."""
    a = goal_run.arrays
    margin, palms = zmp_margin(a), palms_in_single_support(a)
    shown(goal_run.summary["planner"], a, (2.0, 1.0, 90.0), margin, palms)
    assert margin >= 0.0
    assert palms <= 10.0


@pytest.mark.parametrize("robot", ["talos", "g1"])
def test_robot_goal_within_10cm_and_10deg(robot):
    """TALOS (its 5 kg box) and G1 (its 3 kg box, 0.5 m wide, 40 N, the palms 0.22 m off its
    centre line while steering: ``push.steer_hand_y``) push their box to (2.0, 1.0, 90 deg)
    within 10 cm and 10 deg in 120 s (measured: TALOS 2.9 cm, 2.8 deg; G1 9.1 cm, 3.1 deg),
    no fall, ZMP margin >= 0 on the rotated soles, palms <= 10 N in single support."""
    run = run_push(PushOptions(robot=robot, duration=120.0, steer=Steering(goal=(2.0, 1.0, 90.0))))
    a = run.arrays
    assert not run.summary["fell"]
    pose = a["object_pose"][-1]
    assert math.hypot(pose[0] - 2.0, pose[1] - 1.0) <= 0.10
    assert abs(math.degrees(heading(pose[None, 3:])[0]) - 90.0) <= 10.0
    margin, palms = zmp_margin(a, run.summary["robot"]["sole"]), palms_in_single_support(a)
    shown(robot, a, (2.0, 1.0, 90.0), margin, palms)
    assert margin >= 0.0
    assert palms <= 10.0


def test_s_path_tracked_within_10cm():
    """The bundled S (two opposite 45 deg turns on 1.5 m arcs) is tracked with the object's
    centre at most 10 cm from the path, no fall, ZMP margin >= 0, palms <= 10 N in single
    support."""
    points = read_path_file(str(Path(__file__).parents[1] / "examples" / "pushing" / "s_path.toml"))
    run = run_push(PushOptions(mass=5.0, duration=150.0, steer=Steering(path=points)))
    a = run.arrays
    assert not run.summary["fell"]
    path = np.vstack([a["object_pose"][0, :2], points])
    centre = a["object_pose"][::50, :2]
    seg = np.diff(path, axis=0)
    r = centre[:, None, :] - path[None, :-1]
    u = np.clip(np.einsum("nkj,kj->nk", r, seg) / np.einsum("kj,kj->k", seg, seg), 0, 1)
    dist = np.linalg.norm(r - u[..., None] * seg, axis=2).min(axis=1)
    print(f"S path: cross-track max {100 * dist.max():.1f} cm")
    assert dist.max() <= 0.10
    assert np.linalg.norm(a["object_pose"][-1, :2] - path[-1]) <= 0.10
    margin, palms = zmp_margin(a), palms_in_single_support(a)
    shown("S path", a, (*path[-1], math.degrees(math.atan2(*(path[-1] - path[-2])[::-1]))), margin, palms)
    assert margin >= 0.0
    assert palms <= 10.0


def test_turn_camera_keeps_the_box_in_view_through_the_turn(goal_run, gl):
    """The ``turn`` camera (``--camera turn``) over the goal run's logged video rows, every 4 s:
    it draws at least 90 % of the box's unoccluded pixels in every frame (measured with the
    analytic planner: 99.5 % at least); the ``side`` camera, looking along +y while the box
    turns to +y, loses much of it behind the robot (< 70 %; measured: 55 % once turned)."""
    scene = run_scene(goal_run.summary)
    assert scene_digest(scene.xml) == str(goal_run.video_log["scene_sha256"])
    t, qpos = goal_run.video_log["t_video"], goal_run.video_log["qpos_video"]
    pick = np.searchsorted(t, np.arange(0.0, t[-1], 4.0))
    turn, side = (box_visible(scene.xml, camera, qpos[pick]) for camera in ("turn", "side"))
    print(f"box in view: turn camera {turn.min():.3f}, side camera {side.min():.3f} at least")
    assert turn.min() >= 0.9, turn
    assert side.min() < 0.7, side
