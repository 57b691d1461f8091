"""Every figure of ``summary.json`` agrees with its recomputation from ``log.npz`` by the test's
own code (``tests/metrics_recompute.py``, from ``docs/metrics.md``'s definitions) within 1 mm,
1 N, 1 ms, 1 mrad or 1e-3 of its value: a 10 s push and a 2-step walk in the default suite; a
disturbed push, a side push, a continuous-gait push and a fall with ``-m slow``. Also: the figures are
what their names say (measured contact states, not the schedule)."""

from __future__ import annotations

import numpy as np
import pytest
from metrics_recompute import DAMPING_KEY, UNITS, damping_run, disagreement, load, recompute, reported

from mpcpush.jobs.push import PushOptions, parse_disturbance, parse_pelvis_push, run_push, write_outputs
from mpcpush.jobs.walk import WalkOptions, walk

FIGURES = (*UNITS, "footsteps", "step_lengths_measured_m")
WALK_ONLY = ("distance", "com_tracking_error_rms", "com_tracking_error_relative_max")
WALK_FIGURES = (*WALK_ONLY, "com_tracking_error_max", "final_com_error", "max_tilt_deg",
                "zmp_margin_measured_min_m", "zmp_margin_planned_min_m", "sole_slip_max_m",
                "landing_error_max_m", "footsteps", "step_lengths_measured_m", "tracking_ok",
                "sim_time")
PUSH_FIGURES = tuple(f for f in FIGURES if f not in WALK_ONLY)
SLOW_PUSHES = {
    "disturbed": PushOptions(mass=10.0, duration=14.0, disturbance=parse_disturbance("8:12:40")),
    "side": PushOptions(mass=5.0, duration=8.0, push_robot=parse_pelvis_push("2.5:0.1:0,300")),
    "continuous": PushOptions(mass=16.0, duration=10.0, gait="continuous"),
    "fall": PushOptions(mass=40.0, friction=0.5, mode="position", duration=8.0),
}
"""The slow cases: 40 N on the object toward the robot from 8 to 12 s; a 30 N s push on the
pelvis toward the left while pushing (the robot steps aside, unscheduled); the continuous gait
on 16 kg; position mode against a 40 kg box at mu 0.5, which falls (at 7.09 s)."""


def _written(result, tmp_path_factory, name):
    """The run's ``summary.json`` and ``log.npz`` read back, and the figures recomputed."""
    folder = tmp_path_factory.mktemp(name)
    write_outputs(result, folder, figures=False)
    summary, arrays = load(folder)
    return summary, arrays, recompute(summary, arrays)


@pytest.fixture(scope="session")
def light_files(light, tmp_path_factory):
    """The session's 10.1 s push of 5 kg (conftest ``light``) written and read back."""
    return _written(light, tmp_path_factory, "light")


@pytest.fixture(scope="session")
def walk_files(tmp_path_factory):
    """A generated 2-step walk written and read back."""
    folder = tmp_path_factory.mktemp("walk")
    walk(None, WalkOptions(steps=2, progress=False, plots=False), out=folder)
    summary, arrays = load(folder)
    return summary, arrays, recompute(summary, arrays)


@pytest.fixture(scope="session")
def slow_files(tmp_path_factory):
    """The :data:`SLOW_PUSHES`, each written and read back (run on first use)."""
    cache: dict[str, tuple] = {}

    def get(name: str):
        if name not in cache:
            cache[name] = _written(run_push(SLOW_PUSHES[name]), tmp_path_factory, name)
        return cache[name]
    return get


def _agrees(files, figure):
    summary, _, mine_all = files
    mine = mine_all[figure]
    assert disagreement(figure, mine, summary[figure]) <= 1.0, (figure, mine, summary[figure])


@pytest.mark.parametrize("figure", PUSH_FIGURES)
def test_push_figure_recomputed(light_files, figure):
    """The 10 s push's figure agrees with its recomputation from log.npz."""
    _agrees(light_files, figure)


@pytest.mark.parametrize("figure", WALK_FIGURES)
def test_walk_figure_recomputed(walk_files, figure):
    """The 2-step walk's figure agrees with its recomputation from log.npz."""
    _agrees(walk_files, figure)


@pytest.mark.slow
@pytest.mark.parametrize("figure", PUSH_FIGURES)
@pytest.mark.parametrize("case", SLOW_PUSHES)
def test_slow_push_figure_recomputed(slow_files, case, figure):
    """The disturbed, side, continuous and falling pushes' figure agrees with its recomputation."""
    _agrees(slow_files(case), figure)


def test_push_steps_are_measured_touchdowns(light_files):
    """Four measured touchdowns (two cycles of two steps), each within 0.15 s and 15 mm of its
    planned footstep, the first of each cycle 0.15-0.19 m ahead of the other sole."""
    summary, _, _ = light_files
    steps = summary["footsteps"]
    assert [s["foot"] for s in steps] == ["right", "left", "right", "left"]
    for s in steps:
        assert abs(s["t"] - s["planned"]["t"]) < 0.15 and s["landing_error_m"] < 0.015, s
    assert all(0.15 < s["step_length_m"] < 0.19 for s in steps[::2])


def test_sole_slip_is_not_the_landing_error(light_files):
    """A loaded sole slides less than 3 mm, while the feet land up to 15 mm off their targets:
    the two figures are apart."""
    summary, _, _ = light_files
    assert summary["sole_slip_max_m"] < 0.003
    assert summary["landing_error_max_m"] > summary["sole_slip_max_m"]


def test_single_support_hand_force_is_the_palm_contact_force(light_files):
    """While a sole is unloaded the palms touch nothing (contact solver: 0 N), while the wrist
    sensors read the hands' own motion (a few N)."""
    summary, _, _ = light_files
    assert summary["hand_force_single_support_max_n"] < 1.0
    assert summary["wrist_force_single_support_max_n"] > 1.0


def test_palm_force_is_the_wrist_force_while_pushing(light_files):
    """In the pushing phases the palm-object contact force and the wrist sensors' force agree
    within 6 N in 99 % of the rows (the hands' inertia and the sensors' one-step delay)."""
    _, a, _ = light_files
    pushing = a["pushing"] > 0.5
    palm = (a["left_palm_force"] + a["right_palm_force"])[pushing, 0]
    assert np.percentile(np.abs(palm[:-1] - a["hand_force"][pushing, 0][1:]), 99) < 6.0


def test_sole_force_is_the_logged_floor_force(light_files):
    """The contact channels' vertical sole force is the floor reaction channel of the next row
    (the same contact solve: to 1e-9 N)."""
    _, a, _ = light_files
    for side in ("left", "right"):
        np.testing.assert_allclose(a[f"{side}_sole_force"][:-1, 2], a[f"{side}_force_z"][1:],
                                   rtol=0, atol=1e-9)


def test_push_effective_damping_is_the_one_run(light_files):
    """The stop-and-push gait's effective options give the damping eq (4) solved on the logged
    rows gives (500 N s/m), to 1e-3 of it."""
    summary, a, _ = light_files
    assert disagreement(DAMPING_KEY, damping_run(summary, a), reported(summary, DAMPING_KEY)) <= 1.0
    assert reported(summary, DAMPING_KEY) == 500.0


@pytest.mark.slow
def test_continuous_effective_damping_is_the_one_run(slow_files):
    """The continuous gait's effective options give its damping, 260 N s/m, and eq (4) with it
    reproduces the logged hand target (median residual < 1e-9 m where the reach does not clip)."""
    summary, a, _ = slow_files("continuous")
    imp = summary["effective_options"]["setup"]["impedance"]
    assert imp["damping"] == 260.0 and summary["effective_options"]["impedance"]["damping"] == 260.0
    dt = summary["control_period"]
    x, f, fd = a["hand_target_x"], a["hand_force"][:, 0], a["desired_force"]
    on = (a["pushing"][2:] > 0.5) & (a["pushing"][1:-1] > 0.5) & (a["pushing"][:-2] > 0.5)
    predicted = (dt**2 / imp["mass"] * (fd[2:] - f[2:] - imp["damping"] * (x[1:-1] - x[:-2]) / dt)
                 + 2 * x[1:-1] - x[:-2])
    assert np.median(np.abs(predicted - x[2:])[on]) < 1e-9
    assert disagreement(DAMPING_KEY, damping_run(summary, a), imp["damping"]) <= 1.0


@pytest.mark.slow
def test_fall_recomputed_from_the_log_end(slow_files):
    """The fall is where the log ends before the duration asked, with the trunk tilt past its
    0.7 rad limit on the last row: the summary's fall, its time and outcome are those."""
    summary, a, mine = slow_files("fall")
    assert mine["fell"] and summary["outcome"] == "fell" and summary["fell_at"] == float(a["t"][-1])
    assert a["base_tilt"][-1] > summary["effective_options"]["loop"]["fall"]["max_tilt"]


@pytest.mark.slow
def test_side_push_single_support_is_measured_not_scheduled(slow_files):
    """The side push lifts a foot outside every scheduled single support (phase 2), and the
    object moves more than 20 mm while it is up (measured: 54 mm): single support is measured."""
    _, a, _ = slow_files("side")
    t, xy = a["t"], a["object_pose"][:, :2]
    unloaded = (a["left_sole_force"][:, 2] < 20.0) | (a["right_sole_force"][:, 2] < 20.0)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], (unloaded & (t > 0.01)).astype(int), [0]])))
    moved = [float(np.hypot(*(xy[b:e] - xy[b]).T).max())
             for b, e in zip(edges[::2], edges[1::2], strict=True) if not (a["phase"][b:e] == 2).any()]
    assert max(moved, default=0.0) > 0.02
