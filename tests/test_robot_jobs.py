"""The jobs on each robot: the built-in robot exactly as before robot profiles, a user's robot
from a TOML file written here walking, G1 and TALOS options from their profiles, and (``-m
slow``) G1 and TALOS walking six steps and pushing objects scaled to them.

G1 and TALOS need example-robot-data (``pip install ".[robots]"``) and are skipped without it.
"""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mpcpush.jobs.metrics import loaded_support_margin
from mpcpush.jobs.outcome import TRACKING_BOUND
from mpcpush.jobs.provenance import options_from_dict
from mpcpush.jobs.push import PushOptions, run_push
from mpcpush.jobs.walk import WalkOptions, walk
from mpcpush.loop.log import CHANNELS
from mpcpush.models import humanoid
from mpcpush.models.robots import robot_profile
from mpcpush.models.source import package_root

pytestmark = pytest.mark.kernels  # stored data / same-process equality: also run under other kernels

DATA = Path(__file__).parent / "data"
_spec = importlib.util.spec_from_file_location("builtin_reference", DATA / "builtin_reference.py")
assert _spec is not None and _spec.loader is not None
reference = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(reference)
REF = json.loads(reference.PATH.read_text())
STORED = np.load(reference.ARRAYS)
ZMP_TOLERANCE = 5e-4  # [m]: contact-force noise of the measured ZMP (see test_push.py)
ERD = package_root("example-robot-data") is not None
needs_erd = pytest.mark.skipif(not ERD, reason='needs pip install ".[robots]"')
DESCRIBED = {**CHANNELS, "plan_t": "[s]", "plan_com": "[m]", "plan_zmp": "[m]"}
"""The walk's plan arrays are stored beside its log channels."""


def stored(job: str) -> dict[str, np.ndarray]:
    """The reference arrays of ``job`` ("push" or "walk")."""
    return {k.split("/", 1)[1]: STORED[k] for k in STORED.files if k.startswith(f"{job}/")}


def far_channels(arrays: dict[str, np.ndarray], expected: dict[str, np.ndarray]) -> list[str]:
    """Channels missing on one side, of another shape or kind, or farther from the reference
    than the tolerance of their unit (:data:`builtin_reference.TOLERANCE`), with the worst
    difference."""
    out = sorted(f"{k}: missing" for k in set(arrays) ^ set(expected))
    for name in sorted(set(arrays) & set(expected)):
        a, b = np.asarray(arrays[name]), np.asarray(expected[name])
        if a.shape != b.shape or a.dtype.kind != b.dtype.kind:
            out.append(f"{name}: {a.dtype}{a.shape} against {b.dtype}{b.shape}")
        elif a.dtype.kind != "f":
            if not np.array_equal(a, b):
                out.append(f"{name}: {a!r} against {b!r}")
        else:
            tol = reference.tolerance(DESCRIBED[name])
            if not np.array_equal(np.isnan(a), np.isnan(b)):
                out.append(f"{name}: NaN in other rows")
            elif a.size and np.nanmax(np.abs(a - b), initial=0.0) > tol:
                out.append(f"{name}: {np.nanmax(np.abs(a - b)):.3g} > {tol:g}")
    return out


def far_numbers(summary: Any, expected: Any, path: str = "") -> list[str]:
    """The leaves of two summaries that differ: numbers beyond SUMMARY_RTOL and SUMMARY_ATOL,
    anything else at all."""
    if isinstance(expected, dict) and isinstance(summary, dict):
        keys = sorted(set(summary) | set(expected))
        return [d for k in keys for d in far_numbers(summary.get(k), expected.get(k), f"{path}.{k}")]
    if isinstance(expected, list) and isinstance(summary, list) and len(summary) == len(expected):
        return [d for i, (a, b) in enumerate(zip(summary, expected, strict=True))
                for d in far_numbers(a, b, f"{path}[{i}]")]
    numbers = (int, float)
    key = path.rsplit(".", 1)[-1]
    if key in reference.UNCOMPARED:  # a number in the run (or null) in both
        if (summary is None) == (expected is None) and (
                summary is None or 0.0 <= summary <= reference.PUSH_DURATION):
            return []
    elif isinstance(expected, numbers) and isinstance(summary, numbers) \
            and not isinstance(expected, bool) and not isinstance(summary, bool):
        rtol, atol = ((0.0, reference.TOLERANCE["N"]) if key in reference.PEAKS
                      else (reference.SUMMARY_RTOL, reference.SUMMARY_ATOL))
        if math.isclose(summary, expected, rel_tol=rtol, abs_tol=atol) \
                or (math.isnan(summary) and math.isnan(expected)):
            return []
    elif summary == expected:
        return []
    return [f"{path}: {summary!r} against {expected!r}"]


@pytest.fixture(scope="module")
def builtin_push():
    return reference.push_run(robot="builtin")


@pytest.fixture(scope="module")
def builtin_walk():
    return reference.walk_run(robot="builtin")


def test_builtin_push_log_is_the_reference_log(builtin_push):
    """robot="builtin": every array of the 6 s push's log and video log equals the reference's
    within the tolerance of its unit (builtin_reference.TOLERANCE), on any build."""
    arrays, _ = builtin_push
    assert far_channels(arrays, stored("push")) == []


def test_builtin_push_summary_is_the_reference_summary(builtin_push):
    """robot="builtin": the push's summary (but wall-clock numbers, options, versions and the
    robot record) equals the reference's, numbers within SUMMARY_RTOL/SUMMARY_ATOL."""
    _, summary = builtin_push
    assert far_numbers(summary, REF["push"]) == []


def test_builtin_walk_is_the_reference_walk(builtin_walk):
    """robot="builtin": the 2-step walk's log, plan and summary equal the reference's within
    the tolerances of builtin_reference."""
    arrays, summary = builtin_walk
    assert far_channels(arrays, stored("walk")) == []
    assert far_numbers(summary, REF["walk"]) == []


# --- a user's robot: one TOML file ----------------------------------------------------------

@pytest.fixture(scope="module")
def toml_walk(tmp_path_factory):
    """The built-in humanoid's URDF as a user's robot (test_robot_profiles.USER_TOML), one step
    of 0.12 m."""
    from test_robot_profiles import USER_TOML

    folder = tmp_path_factory.mktemp("my_robot")
    (folder / "robot.urdf").write_text(humanoid.humanoid_urdf())
    path = folder / "my_robot.toml"
    path.write_text(USER_TOML + "[walk]\nstep_length = 0.12\n")
    return walk(None, WalkOptions(steps=1, robot=str(path), progress=False, plots=False))


def test_toml_robot_walks_its_step(toml_walk):
    """The TOML robot stands on its soles at the end, both 0.12 m (its profile's step length)
    ahead of where they started (5 mm), without falling."""
    log = toml_walk.log
    assert log.fell_at is None and log.diverged_at is None
    for side in ("left", "right"):
        moved = log[f"{side}_foot"][-1, :2] - log[f"{side}_foot"][0, :2]
        np.testing.assert_allclose(moved, [0.12, 0.0], atol=5e-3, err_msg=side)
    assert min(log["left_force_z"][-1], log["right_force_z"][-1]) > 50.0  # [N], on both feet


def test_toml_robot_tracks_its_plan(toml_walk):
    """The TOML robot's measured COG stays within TRACKING_BOUND of the plan, its ZMP in its
    loaded soles (0.5 mm)."""
    log = toml_walk.log
    error = np.linalg.norm(log["com"][:, :2] - log["com_ref"], axis=1)
    assert error.max() < TRACKING_BOUND
    profile = robot_profile(toml_walk.summary.options["robot"])
    margin = loaded_support_margin(log, profile.sole_length, profile.sole_width)
    assert np.nanmin(margin) > -ZMP_TOLERANCE


# --- options from the profile -----------------------------------------------------------------

@needs_erd
def test_g1_push_options_come_from_its_profile():
    """PushOptions(robot="g1") resolves to G1's [push] and [fall] numbers and half its sole."""
    p = robot_profile("g1")
    r = PushOptions(robot="g1").resolved()
    assert (r.mass, r.distance, r.hand_height) == (p.push.object_mass, p.push.distance, p.push.hand_height)
    assert (r.impedance.desired_force, r.impedance.max_push) == (p.push.desired_force, p.push.max_push)
    assert (r.timing.step, r.timing.step_double_support) == (p.push.step_time, p.push.step_double_support)
    assert (r.loop.fall.min_base_height, r.loop.moment_scale) == (p.fall.min_base_height, 0.5 * p.sole_length)
    setup = r.setup()
    assert (setup.hand_y, setup.sole, setup.palm_reach) == (p.push.hand_y, p.sole[:2], p.palm_reach)
    assert (r.object.width, r.object.height) == (p.push.object_width, p.push.object_height)


@needs_erd
def test_robot_is_a_sweep_axis():
    """Setting "robot" in the default options' dict (as a sweep does) gives that robot's
    numbers, and to_dict/from_dict gives the same options back."""
    raw = {**PushOptions().to_dict(), "robot": "g1"}
    options = options_from_dict(PushOptions, raw)
    assert options.resolved().hand_height == robot_profile("g1").push.hand_height
    assert PushOptions.from_dict(options.to_dict()) == options
    walk_options = options_from_dict(WalkOptions, {**WalkOptions().to_dict(), "robot": "talos"})
    assert walk_options.resolved().step_length == robot_profile("talos").walk.step_length


@needs_erd
def test_g1_refuses_an_object_beyond_its_arms():
    """An object 0.6 m ahead is beyond G1's arms (0.54 m from the shoulder); the error names the
    distance and the robot."""
    from mpcpush.errors import ScenarioError

    with pytest.raises(ScenarioError, match="g1 robot's arm reaches") as info:
        PushOptions(robot="g1", distance=0.6)
    assert info.value.field == "distance"


# --- the command line -------------------------------------------------------------------------

def mpcpush(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mpcpush", *args], capture_output=True, text=True,
                          check=False)


def test_robots_command_lists_the_known_robots():
    """`mpcpush robots` lists builtin, g1 and talos, each available or with its install hint."""
    run = mpcpush("robots")
    assert run.returncode == 0, run.stderr
    names = [line.split()[0] for line in run.stdout.splitlines()[:3]]
    assert names == ["builtin", "g1", "talos"]
    for line in run.stdout.splitlines()[1:3]:
        assert ("available" in line) == ERD and ('pip install ".[robots]"' in line) != ERD


@pytest.mark.parametrize("job", ["walk", "push"])
def test_unknown_robot_is_one_line_before_any_work(tmp_path, job):
    """--robot asimo: one error line naming it and the known robots, exit 2, no output dir."""
    out = tmp_path / "out"
    run = mpcpush(job, "--robot", "asimo", "--out", str(out), "--quiet")
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and "'asimo'" in run.stderr and "builtin, g1, talos" in run.stderr
    assert not out.exists()


# --- G1 and TALOS walk and push (slow) ----------------------------------------------------------

ROBOTS = [pytest.param(name, marks=[pytest.mark.slow, needs_erd]) for name in ("g1", "talos")]
PUSH_S = 20.0  # [s]: four push/step cycles


@pytest.fixture(scope="module", params=ROBOTS)
def robot_walk(request):
    return request.param, walk(None, WalkOptions(steps=6, robot=request.param, progress=False,
                                                 plots=False))


@pytest.fixture(scope="module", params=ROBOTS)
def robot_push(request):
    return request.param, run_push(PushOptions(duration=PUSH_S, robot=request.param))


def test_robot_walks_six_steps(robot_walk):
    """G1 and TALOS walk six steps of their profile's length: no fall, both soles end 6 step
    lengths ahead (2 cm), COG within TRACKING_BOUND of the plan, ZMP in the loaded soles."""
    name, result = robot_walk
    log, profile = result.log, robot_profile(name)
    assert log.fell_at is None and log.diverged_at is None
    assert float(log["t"][-1]) == pytest.approx(result.timeline.tf + 0.5, abs=0.01)
    for side in ("left", "right"):
        moved = log[f"{side}_foot"][-1, 0] - log[f"{side}_foot"][0, 0]
        assert moved == pytest.approx(6 * profile.walk.step_length, abs=0.02), side
    assert np.linalg.norm(log["com"][:, :2] - log["com_ref"], axis=1).max() < TRACKING_BOUND
    margin = loaded_support_margin(log, profile.sole_length, profile.sole_width)
    assert np.nanmin(margin) > -ZMP_TOLERANCE


def test_robot_pushes_its_object(robot_push):
    """G1 (3 kg) and TALOS (10 kg) push their object for 20 s: no fall, the object slides more
    than 0.3 m, the feet walk more than 60 % of its way, COG within TRACKING_BOUND."""
    name, result = robot_push
    a, profile = result.arrays, robot_profile(name)
    assert result.summary["options"]["mass"] == profile.push.object_mass
    assert a["t"][-1] == pytest.approx(PUSH_S - a["t"][1], abs=1e-9)  # ran to the end
    assert a["base_tilt"].max() < profile.fall.max_tilt
    moved = a["object_pos"][-1, 0] - a["object_pos"][0, 0]
    assert moved > 0.3
    feet = 0.5 * (a["left_foot"][:, 0] + a["right_foot"][:, 0])
    assert feet[-1] - feet[0] > 0.6 * moved
    assert np.linalg.norm(a["com"][:, :2] - a["com_ref"], axis=1).max() < TRACKING_BOUND


def test_robot_push_keeps_the_zmp_in_its_soles(robot_push):
    """While G1 and TALOS push, the measured ZMP stays in their loaded soles (0.5 mm)."""
    name, result = robot_push
    profile = robot_profile(name)
    margin = loaded_support_margin(result.arrays, profile.sole_length, profile.sole_width)
    assert np.nanmin(margin) > -ZMP_TOLERANCE
