"""Whole-body control in MuJoCo: feed-forward, stabilizer, standing, COM shift, walking."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mpcpush.control.feet import TimelineFeet
from mpcpush.control.interface import FeetTarget
from mpcpush.control.scripted import ScriptedController
from mpcpush.errors import ControlError
from mpcpush.jobs.metrics import loaded_support_margin
from mpcpush.lipm.model import GRAVITY
from mpcpush.lipm.support import SupportPolygon
from mpcpush.loop.closed_loop import ClosedLoop
from mpcpush.loop.log import RunLog
from mpcpush.models import humanoid
from mpcpush.scenario.gait import FootstepTimeline, PhaseTimeline
from mpcpush.scenario.types import Footstep, Timing
from mpcpush.sim.fall import FallDetector
from mpcpush.sim.scene import Scene
from mpcpush.sim.sensors import sole_corners
from mpcpush.wholebody.feedforward import GravityFeedForward
from mpcpush.wholebody.robot import load_robot
from mpcpush.wholebody.stabilizer import DCMGains, DCMStabilizer

WEIGHT = humanoid.humanoid_description().total_mass() * GRAVITY  # [N]


@pytest.fixture(scope="module")
def standing():
    """5 s of standing still on both feet, COM reference above the middle of the soles."""
    sim = ClosedLoop.humanoid()
    left, right = sim.robot.get_T_world_left().copy(), sim.robot.get_T_world_right().copy()
    mid = 0.5 * (left[:2, 3] + right[:2, 3])
    log = sim.run(ScriptedController(lambda t: (mid, np.zeros(2)),
                                     lambda t: FeetTarget(left, right, 0.5)), 5.0)
    return sim, log


def min_jerk(s: float) -> tuple[float, float, float]:
    """Minimum-jerk blend 0 → 1 on s ∈ [0, 1]: value, first and second derivative."""
    s = float(np.clip(s, 0.0, 1.0))
    return (10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 - 60 * s**3 + 30 * s**4,
            60 * s - 180 * s**2 + 120 * s**3)


class LateralShift:
    """COM over the left sole and back (minimum jerk), with its LIPM ZMP p = c - c''/omega²."""

    def __init__(self, y_start: float, y_end: float, duration: float, hold: float,
                 omega: float) -> None:
        self.y0, self.amplitude = y_start, y_end - y_start
        self.duration, self.hold, self.omega = duration, hold, omega

    def __call__(self, t: float) -> tuple[float, float, float]:
        """COM y [m], COM y velocity [m/s] and LIPM ZMP y [m] at time t [s]."""
        back = t > self.duration + self.hold
        s = (t - self.duration - self.hold if back else t) / self.duration
        f, df, ddf = min_jerk(s)
        if back:
            f, df, ddf = 1.0 - f, -df, -ddf
        a = self.amplitude
        y, vy, ay = self.y0 + a * f, a * df / self.duration, a * ddf / self.duration**2
        return y, vy, y - ay / self.omega**2


SETTLE = 0.01  # [s]: the run starts with soles exactly on the floor, contact forces still zero


def zmp_margins(sim: ClosedLoop, log: RunLog) -> np.ndarray:
    """Distance of the measured ZMP to the hull of both soles [m] (> 0 inside), after SETTLE."""
    data = sim.plant.scene.data
    corners = np.vstack([sole_corners(data, s, humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH)
                         for s in sim.plant.sole_sites])
    return SupportPolygon.from_points(corners).margin(log["zmp"][log["t"] >= SETTLE])


def test_feedforward_balances_weight_in_double_support():
    """With a 50/50 share each foot carries half the weight (to 1e-6 N)."""
    ff = GravityFeedForward(load_robot()).solve(0.5)
    assert ff.left[2] + ff.right[2] == pytest.approx(WEIGHT, abs=1e-6)
    assert ff.left[2] == pytest.approx(0.5 * WEIGHT, abs=1e-6)


def test_feedforward_single_support_unloads_the_other_foot():
    """With all the share on the left foot the right wrench is zero (to 1e-9)."""
    ff = GravityFeedForward(load_robot()).solve(1.0)
    assert np.allclose(ff.right, 0.0, atol=1e-9)
    assert ff.left[2] == pytest.approx(WEIGHT, abs=1e-6)


def test_feedforward_satisfies_base_equilibrium():
    """The foot wrenches balance the free-flyer rows of gravity (to 1e-9)."""
    robot = load_robot()
    ff = GravityFeedForward(robot).solve(0.3)
    g = robot.generalized_gravity()
    jl = robot.frame_jacobian("left_foot", "local_world_aligned")
    jr = robot.frame_jacobian("right_foot", "local_world_aligned")
    assert np.allclose(jl[:, :6].T @ ff.left + jr[:, :6].T @ ff.right, g[:6], atol=1e-9)


def test_feedforward_rejects_bad_share():
    """A support share outside [0, 1] raises, naming the value."""
    with pytest.raises(ControlError, match=r"left_share=1\.5"):
        GravityFeedForward(load_robot()).solve(1.5)


def test_stabilizer_pulls_back_against_dcm_error():
    """A DCM ahead of the plan moves the COM command back by k times the error (to 1e-12 m)."""
    stab = DCMStabilizer(0.75, DCMGains(k=0.5, max_offset=1.0))
    zero = np.zeros(2)
    cmd = stab.command(zero, zero, np.array([0.01, 0.0]), zero)
    assert np.allclose(cmd, [-0.005, 0.0], atol=1e-12)
    assert np.allclose(stab.command(zero, zero, zero, zero), zero, atol=1e-12)


def test_fall_detector_flags_a_tilted_base():
    """A base rotated 1 rad about x is reported as fallen; the home pose is not."""
    scene = Scene.humanoid()
    waist = scene.body_id("waist")
    detector = FallDetector(waist)
    height = float(scene.data.xpos[waist, 2])
    assert detector.check(height, detector.tilt(scene.data)) is None
    scene.data.qpos[3:7] = (np.cos(0.5), np.sin(0.5), 0.0, 0.0)
    mujoco.mj_kinematics(scene.model, scene.data)
    assert "tilt" in (detector.check(height, detector.tilt(scene.data)) or "")


def test_standing_does_not_fall(standing):
    """Standing 5 s with IK, feed-forward and stabilizer: no fall."""
    _, log = standing
    assert not log.fell, log.fall_reason
    assert log.sim_time == pytest.approx(5.0, abs=1e-6)


def test_standing_com_error_below_2mm(standing):
    """Measured COM stays within 2 mm of the reference (measured ~0.1 mm)."""
    _, log = standing
    assert log.com_error().max() < 2e-3


def test_standing_zmp_inside_support_by_5cm(standing):
    """Measured ZMP stays at least 5 cm inside the hull of both soles."""
    sim, log = standing
    margins = zmp_margins(sim, log)
    assert not np.isnan(margins).any()
    assert margins.min() > 0.05


def test_standing_feet_carry_the_weight(standing):
    """At the end the floor carries the weight (to 1 %), split evenly (to 5 %)."""
    _, log = standing
    assert log["floor_force"][-1, 2] == pytest.approx(WEIGHT, rel=1e-2)
    assert log["left_force_z"][-1] == pytest.approx(0.5 * WEIGHT, rel=5e-2)


def test_lateral_com_shift_over_one_foot_and_back():
    """COM moved over the left sole and back (LIPM min-jerk, 2 s each way): no fall.

    Bounds: COM error below 5 mm (measured ~1.6 mm), ZMP at least 1 cm inside the support
    hull, and the left foot carries more than 90 % of the weight during the hold.
    """
    sim = ClosedLoop.humanoid()
    left, right = sim.robot.get_T_world_left().copy(), sim.robot.get_T_world_right().copy()
    x_mid = 0.5 * (left[0, 3] + right[0, 3])
    y_l, y_r = left[1, 3], right[1, 3]
    shift = LateralShift(0.5 * (y_l + y_r), y_l, duration=2.0, hold=1.0, omega=sim.body.omega)

    def com_ref(t: float) -> tuple[np.ndarray, np.ndarray]:
        y, vy, _ = shift(t)
        return np.array([x_mid, y]), np.array([0.0, vy])

    def feet(t: float) -> FeetTarget:
        zmp_y = shift(t)[2]
        return FeetTarget(left, right, float(np.clip((zmp_y - y_r) / (y_l - y_r), 0.0, 1.0)))

    log = sim.run(ScriptedController(com_ref, feet), 6.0)
    assert not log.fell, log.fall_reason
    assert log.com_error().max() < 5e-3
    assert zmp_margins(sim, log).min() > 0.01
    hold = (log["t"] > 2.2) & (log["t"] < 2.8)
    assert log["left_force_z"][hold].min() > 0.9 * WEIGHT


class LipmWalk:
    """Closed-form LIPM COM for the piecewise-linear ZMP through a timeline's phase knots.

    On a section of duration T with ZMP ``p = a + b tau``, the DCM ``xi`` solves
    ``xi' = omega (xi - p)`` backwards from ``xi(end) = p(end)`` (bounded) and the COM solves
    ``c' = omega (xi - c)`` forwards from rest at ``p(0)``:
    ``xi = a + b/omega + b tau + g exp(omega tau)``,
    ``c = a + b tau + g/2 exp(omega tau) + d exp(-omega tau)``.
    """

    def __init__(self, timeline: PhaseTimeline, omega: float) -> None:
        w = self.omega = omega
        knots = [(p.t_begin, p.duration, np.array(p.zmp_begin), np.array(p.zmp_end))
                 for p in timeline.phases]
        xi, backward = knots[-1][3], []
        for t0, dur, z0, z1 in reversed(knots):
            b = (z1 - z0) / dur
            g = (xi - z0 - b / w - b * dur) * np.exp(-w * dur)
            backward.append((t0, dur, z0, b, g))
            xi = z0 + b / w + g
        c, self.sections = knots[0][2].copy(), []
        for t0, dur, a, b, g in reversed(backward):
            d = c - a - g / 2
            self.sections.append((t0, a, b, g, d))
            c = a + b * dur + g / 2 * np.exp(w * dur) + d * np.exp(-w * dur)
        self.t_end, self.c_end, self.z_end = knots[-1][0] + knots[-1][1], c, knots[-1][3]

    def zmp(self, t: float) -> np.ndarray:
        """The piecewise-linear ZMP reference [m]."""
        if t >= self.t_end:
            return self.z_end
        t0, a, b, _, _ = next(s for s in reversed(self.sections) if t >= s[0])
        return a + b * (t - t0)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """COM (x, y) [m] and velocity [m/s] at time t [s]."""
        w = self.omega
        if t >= self.t_end:
            e = np.exp(-w * (t - self.t_end))
            return self.z_end + (self.c_end - self.z_end) * e, -w * (self.c_end - self.z_end) * e
        t0, a, b, g, d = next(s for s in reversed(self.sections) if t >= s[0])
        tau = t - t0
        ep, em = np.exp(w * tau), np.exp(-w * tau)
        return a + b * tau + g / 2 * ep + d * em, b + w * g / 2 * ep - w * d * em


def six_steps(left: np.ndarray, right: np.ndarray, stride: float = 0.15) -> FootstepTimeline:
    """Six alternating steps of ``stride`` [m] from the right foot, ending with the feet together.

    1 s standing first, 0.3 s double and 0.7 s single support, 0.5 s final stop.
    """
    x0, y_l, y_r = left[0, 3], left[1, 3], right[1, 3]
    steps = [Footstep("right" if k % 2 else "left", x0 + stride * k, y_r if k % 2 else y_l)
             for k in range(1, 6)]
    steps.append(Footstep("left", x0 + 5 * stride, y_l))
    timing = Timing(single_support=0.7, double_support=0.3, final_stop=0.5, initial_stop=1.0)
    mid = 0.5 * (left[:2, 3] + right[:2, 3])
    return FootstepTimeline.build(steps, timing, left[:2, 3], right[:2, 3], mid,
                                  humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH)


def test_lipm_walk_closed_form_is_consistent():
    """The test's LIPM COM satisfies c'' = omega² (c - p) and c' = dc/dt (to 1e-6)."""
    left, right = np.eye(4), np.eye(4)
    left[1, 3], right[1, 3] = 0.09, -0.09
    timeline = six_steps(left, right)
    lipm, h = LipmWalk(timeline, 3.6), 1e-5
    for t in np.linspace(0.05, timeline.tf + 0.5, 97):
        c, v = lipm(t)
        acc = (lipm(t + h)[1] - lipm(t - h)[1]) / (2 * h)
        assert np.allclose(acc, 3.6**2 * (c - lipm.zmp(t)), atol=1e-6)
        assert np.allclose((lipm(t + h)[0] - lipm(t - h)[0]) / (2 * h), v, atol=1e-6)


def test_walks_six_steps_of_15cm():
    """Six 0.15 m steps (0.3 s double, 0.7 s single support) on a closed-form LIPM: no fall.

    Bounds (measured in brackets): travel within 3 cm of the planned 0.75 m (8 mm), COM error
    below 2.5 cm in the world (11 mm) and 1.5 cm relative to the soles (7 mm), ZMP at least
    1 cm inside the hull of the loaded soles after SETTLE (3.4 cm).
    """
    sim = ClosedLoop.humanoid()
    left, right = sim.robot.get_T_world_left().copy(), sim.robot.get_T_world_right().copy()
    timeline = six_steps(left, right)
    feet = TimelineFeet(timeline, z=float(left[2, 3]))
    log = sim.run(ScriptedController(LipmWalk(timeline, sim.body.omega), feet), feet.duration + 0.5)
    assert not log.fell, log.fall_reason
    assert log["com"][-1, 0] - log["com"][0, 0] == pytest.approx(0.75, abs=0.03)
    assert log.com_error().max() < 2.5e-2
    assert log.com_error(relative=True).max() < 1.5e-2
    margins = loaded_support_margin(log, humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH, settle=SETTLE)
    assert not np.isnan(margins[log["t"] >= SETTLE]).any()
    assert margins[log["t"] >= SETTLE].min() > 0.01
