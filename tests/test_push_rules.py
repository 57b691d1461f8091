"""The paper's rules of pushing, checked on the log of runs (never on the summary's figures).

Section III: the robot steps *without pushing*; the planned ZMP is inside the support; the
soles stay where they land; a too-heavy object takes no step and the robot does not creep; a
slowly moving one is followed (push amounts under min_step accumulate into a step).
Contact states are measured as ``docs/metrics.md`` defines them (a sole is loaded from 20 N of
normal force, the hand force is the contact solver's palm-object force). The
default set uses the two short runs of ``conftest.py`` (5 kg over two cycles, 30 kg over one);
the slow set (``-m slow``) covers light to heavy objects and frictions, a person holding the
object, pelvis pushes and the honest outcome of a walk that does not track its plan.
"""

from __future__ import annotations

import numpy as np
import pytest
from metrics_recompute import touchdowns

from mpcpush.jobs.outcome import EXIT_DIVERGED, EXIT_FELL, EXIT_OK, EXIT_TRACKING, exit_code
from mpcpush.jobs.push import PushOptions, parse_hold, run_push
from mpcpush.jobs.walk import WalkOptions, walk
from mpcpush.lipm.support import double_support_margin
from mpcpush.loop.closed_loop import LoopOptions
from mpcpush.models import humanoid
from mpcpush.sim.perturbations import PelvisPush

LOADED = 20.0
"""[N]: a sole carrying less than this normal force is unloaded: the robot is on one foot."""
NO_CONTACT = 1.0
"""[N]: a palm force below this is no push (the contact solver reports 0 without contact)."""


def on_one_foot(a: dict) -> np.ndarray:
    """Rows of measured single support (a sole below LOADED), after the first 10 ms."""
    unloaded = (a["left_sole_force"][:, 2] < LOADED) | (a["right_sole_force"][:, 2] < LOADED)
    return unloaded & (a["t"] > 0.01)


def one_foot_stretches(a: dict) -> list[slice]:
    """Row ranges of measured single support."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on_one_foot(a).astype(int), [0]])))
    return [slice(b, e) for b, e in zip(edges[::2], edges[1::2], strict=True)]


def palm_force(a: dict) -> np.ndarray:
    """Magnitude of both palms' contact force on the object, per row [N]."""
    return np.linalg.norm(a["left_palm_force"] + a["right_palm_force"], axis=1)


def object_motion(a: dict, rows: slice) -> float:
    """Largest horizontal distance of the object from where it was at the first of ``rows``."""
    xy = a["object_pose"][rows, :2]
    return float(np.linalg.norm(xy - xy[0], axis=1).max())


def planned_margin(a: dict, lean: float, desired: float) -> np.ndarray:
    """Signed distance [m] of the planned real ZMP (the virtual ZMP of the plan minus eq (1)'s
    lean for the desired force) to the planned soles on the floor, per row."""
    zmp = a["zmp_plan"].copy()
    zmp[:, 0] -= lean * a["desired_force"] / desired
    length, width = humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH
    left, right = a["left_target"], a["right_target"]
    lf, rf = left[:, 2] < 1e-9, right[:, 2] < 1e-9
    out = np.full(len(zmp), np.nan)
    both = lf & rf
    out[both] = double_support_margin(left[both, :2], right[both, :2], zmp[both], length, width)
    half = np.array([0.5 * length, 0.5 * width])
    for planted, sole in ((lf & ~rf, left), (rf & ~lf, right)):
        out[planted] = np.min(half - np.abs(zmp[planted] - sole[planted, :2]), axis=1)
    return out


def landing_error(a: dict) -> float:
    """Largest distance of a measured touchdown from its planned footstep [m] (0 without)."""
    return max((s["landing_error_m"] for s in touchdowns(a) if s["planned"] is not None),
               default=0.0)


def test_hands_do_not_push_while_on_one_foot(light):
    """On one foot the palms touch nothing: their contact force is below 1 N (the robot steps
    without pushing)."""
    a = light.arrays
    one = on_one_foot(a)
    assert one.sum() > 500  # four single supports of 0.6 s at 500 Hz
    assert palm_force(a)[one].max() < NO_CONTACT


def test_object_does_not_move_while_stepping(light):
    """The object moves at most 5 mm within any stretch of measured single support."""
    a = light.arrays
    stretches = one_foot_stretches(a)
    assert len(stretches) >= 4
    assert max(object_motion(a, s) for s in stretches) <= 5e-3


def test_planned_zmp_inside_the_support(light):
    """The planned ZMP, minus the lean while pushing, stays inside the planned soles on the
    floor (margin >= 0) in every row, right after each replan included."""
    options = PushOptions.from_dict(light.summary["options"])
    margin = planned_margin(light.arrays, options.lean, options.impedance.desired_force)
    assert np.isfinite(margin).all()
    assert margin.min() >= 0.0


def test_soles_land_on_their_footsteps(light):
    """Every measured touchdown is within 15 mm of its planned footstep."""
    assert 0.0 < landing_error(light.arrays) <= 0.015


def test_no_creep_behind_an_object_that_does_not_move(heavy):
    """Pressing 70 N on a 30 kg box that stays, the soles stay within 2 mm of their start."""
    a = heavy.arrays
    assert touchdowns(a) == []
    for side in ("left", "right"):
        assert np.abs(a[f"{side}_foot"][:, :2] - a[f"{side}_foot"][0, :2]).max() <= 2e-3


def test_hand_yields_to_an_object_that_pushes_back(heavy):
    """Eq (3) is two-sided: against the box that stays, the hand force settles at f_xd
    (within 15 %) and never exceeds it by more than 30 % (no clamped 120 N)."""
    a = heavy.arrays
    hold = (a["t"] > 2.3) & (a["t"] < 3.3)
    assert np.mean(a["hand_force"][hold, 0]) == pytest.approx(70.0, rel=0.15)
    assert a["hand_force"][:, 0].max() <= 1.3 * 70.0


@pytest.fixture(scope="module")
def diverged(tmp_path_factory: pytest.TempPathFactory):
    """10^12 N on the box from 1 s (MuJoCo warns of a huge acceleration), run from an empty
    working directory."""
    from mpcpush.sim.perturbations import ObjectForce

    cwd = tmp_path_factory.mktemp("cwd")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(cwd)
        force = ObjectForce(1.0, 1.5, 100.0)
        # past limits.max_force, which refuses it as an input: set on the frozen instance here
        object.__setattr__(force, "force", 1e12)
        result = run_push(PushOptions(duration=2.0, disturbance=force))
    return result, cwd


def test_a_diverged_simulation_ends_as_diverged_at_its_time(diverged):
    """10^12 N on the box: the run ends 'diverged' at the step it blew up, with its
    own exit code, and the log stops there (no reset inside the log)."""
    result, _ = diverged
    s, t = result.summary, result.arrays["t"]
    assert s["outcome"] == "diverged" and 1.0 <= s["diverged_at"] < 1.1
    assert exit_code(s) == EXIT_DIVERGED
    assert np.all(np.diff(t) > 0) and t[-1] <= s["diverged_at"] + 1e-9


def test_mujoco_warnings_are_the_runs_not_a_file(diverged):
    """MuJoCo's bad-acceleration warning of the diverged run is in its summary, and nothing
    (no MUJOCO_LOG.TXT) is written into the working directory."""
    result, cwd = diverged
    assert any("QACC" in w for w in result.summary["mujoco_warnings"])
    assert list(cwd.iterdir()) == []


def test_a_quiet_run_has_no_mujoco_warnings(light):
    """The 10 s default push issues no MuJoCo warning (and the diverged run's are not carried
    into a later run)."""
    assert light.summary["mujoco_warnings"] == []


@pytest.mark.parametrize(("summary", "code"), [
    ({"outcome": "ok", "fell": False, "tracking_ok": True}, EXIT_OK),
    ({"outcome": "fell", "fell": True, "tracking_ok": False}, EXIT_FELL),
    ({"outcome": "ok", "fell": False, "tracking_ok": False}, EXIT_TRACKING),
    ({"outcome": "diverged", "fell": False, "tracking_ok": False}, EXIT_DIVERGED),
])
def test_exit_codes_tell_the_outcomes_apart(summary, code):
    """0 ok, 1 fell, 3 not tracking, 4 diverged."""
    assert exit_code(summary) == code


# --- slow: objects and frictions, a hold, pelvis pushes, a walk that does not track ---------

CASES = [(0.0, 0.3), (5.0, 0.8), (15.0, 0.2), (15.0, 0.5), (40.0, 0.2), (40.0, 0.8)]


@pytest.mark.slow
@pytest.mark.parametrize(("mass", "friction"), CASES)
def test_rules_hold_from_no_object_to_40_kg(mass, friction):
    """20 s pushes from no object to 40 kg, friction 0.2 to 0.8: no fall, the palms off on one
    foot (< 1 N), the object still in single support (<= 5 mm), the planned ZMP inside, the
    soles landing within 15 mm of their footsteps; an object heavier than f_xd / (mu g) takes no
    step."""
    result = run_push(PushOptions(mass=mass, friction=friction, duration=20.0))
    a, s = result.arrays, result.summary
    assert s["outcome"] == "ok" and s["tracking_ok"], s
    one = on_one_foot(a)
    if one.any():
        assert palm_force(a)[one].max() < NO_CONTACT
    if "object_pose" in a:
        assert max((object_motion(a, r) for r in one_foot_stretches(a)), default=0.0) <= 5e-3
    options = PushOptions.from_dict(s["options"])
    assert planned_margin(a, options.lean, options.impedance.desired_force).min() >= 0.0
    assert landing_error(a) <= 0.015
    if mass * friction * 9.81 > 70.0:
        assert touchdowns(a) == []


@pytest.mark.slow
def test_a_slowly_moving_heavy_object_is_followed():
    """Issue 23: 22 kg at mu = 0.3 (mu m g = 64.7 N < f_xd = 70 N) creeps a few mm per push;
    the push amounts accumulate until they reach min_step (0.02 m), so in 40 s the robot takes
    at least two measured steps of >= 0.02 m (3 of 24-27 mm measured), does not fall, keeps the
    palms off on one foot, and its steps add up to the object's displacement within 2 cm (76.8
    vs 75.3 mm measured); from the log arrays."""
    result = run_push(PushOptions(mass=22.0, friction=0.3, duration=40.0))
    a = result.arrays
    t = a["t"]
    assert t[-1] == pytest.approx(40.0, abs=0.01)  # the log ends at a fall
    assert a["base_tilt"].max() < 0.7 and a["com"][:, 2].min() > 0.6  # no fall
    steps = [s["step_length_m"] for s in touchdowns(a) if s["step_length_m"] >= 0.02]
    assert len(steps) >= 2
    assert max(steps) <= 0.17 + 1e-3
    one = on_one_foot(a)
    assert one.any() and palm_force(a)[one].max() < NO_CONTACT
    moved = float(a["object_pos"][-1, 0] - a["object_pos"][0, 0])
    assert moved == pytest.approx(sum(steps), abs=0.02)


@pytest.mark.slow
def test_a_person_holding_the_object_stops_the_push_then_lets_go():
    """A 10 kg box held from 12 to 20 s (up to f_xd): the pushes in the window take no step,
    the box never moves toward the robot while held, the steps resume after the release."""
    result = run_push(PushOptions(mass=10.0, duration=26.0, hold=parse_hold("12:20", 70.0)))
    a, s = result.arrays, result.summary
    assert s["outcome"] == "ok", s
    t, x = a["t"], a["object_pos"][:, 0]
    held = (t >= 12.0) & (t < 20.0)
    assert np.maximum.accumulate(x[held]).max() - x[held].min() < 0.01  # no motion back
    assert (np.diff(x[held]) > -1e-4).all()
    ends = np.array(s["replan_times"])
    amounts = np.array(s["push_amounts"])
    inside = (ends - 2.7 >= 12.0) & (ends <= 20.0)
    assert inside.any() and np.abs(amounts[inside]).max() < 0.02
    after = ends > 22.0  # a pushing phase (2.7 s) with at least 2 s of it after the release
    assert after.any() and amounts[after].min() > 0.1


@pytest.mark.slow
@pytest.mark.parametrize(("when", "force"), [(2.5, (150.0, 0.0)), (4.4, (-150.0, 0.0)),
                                             (2.5, (0.0, 250.0))])
def test_pelvis_pushes_are_survived_while_pushing_and_stepping(when, force):
    """A 0.1 s pelvis push of 15-25 N s at full pushing force or mid-step (about two thirds of
    the largest measured survivable impulse, bench/pelvis_push.py): no fall."""
    push = PelvisPush(when, 0.1, *force)
    s = run_push(PushOptions(duration=when + 2.5, push_robot=push)).summary
    assert not s["fell"], s["fall_reason"]


@pytest.mark.slow
def test_a_walk_that_lags_its_plan_is_not_a_success():
    """Ten 0.25 m steps without feet anchoring lag the plan by ~8 cm: no fall, but the COG error
    from the log exceeds the 40 mm bound, and the run's exit code says so (3)."""
    result = walk(None, WalkOptions(steps=10, step_length=0.25, progress=False, plots=False,
                                    loop=LoopOptions(anchor_feet=False)))
    error = result.log.com_error()
    assert not result.log.fell
    assert error.max() > result.summary.tracking_bound_m
    assert exit_code(result.summary.to_dict()) == EXIT_TRACKING
