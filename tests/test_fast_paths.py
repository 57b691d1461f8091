"""The float fast paths of the simulation loop give the bits of the array code they replace.

Each test compares a hot-path method with the plain numpy formula it stands for (the code
before the fast path), on the same inputs, with ``assert_array_equal`` (or 1e-12 for the
contact sums, whose order the fast path keeps but numpy does not promise).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from test_loop_reference import ref_feedforward

import mpcpush
from mpcpush.control.feet import TimelineFeet, cubic_blend, min_jerk, sole_pose
from mpcpush.control.interface import FeetTarget
from mpcpush.control.plan_reference import PlanReference
from mpcpush.control.scripted import ScriptedController
from mpcpush.lipm.model import dcm
from mpcpush.lipm.spline import PiecewisePolynomial
from mpcpush.loop.closed_loop import ClosedLoop
from mpcpush.loop.log import Channels, RunLog
from mpcpush.models.profile import HAND_FRAMES
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import load_scenario
from mpcpush.sim.plant import foot_bodies
from mpcpush.sim.scene import Scene
from mpcpush.sim.sensors import FloorContactSensor, HandForceSensor
from mpcpush.wholebody.feedforward import GravityFeedForward
from mpcpush.wholebody.ik import WholeBodyIK
from mpcpush.wholebody.robot import load_robot
from mpcpush.wholebody.stabilizer import DCMGains, DCMStabilizer

pytestmark = pytest.mark.kernels  # stored data / same-process equality: also run under other kernels

RNG = np.random.default_rng(7)


@pytest.fixture
def plan(three_steps: dict) -> mpcpush.Plan:
    return mpcpush.plan(three_steps, "analytic")


def probe_times(knots: np.ndarray, n: int = 400) -> np.ndarray:
    """Random times around the knots, the knots themselves and their float neighbours [s]."""
    span = knots[-1] - knots[0]
    return np.concatenate([RNG.uniform(knots[0] - 0.1 * span, knots[-1] + 0.1 * span, n), knots,
                           np.nextafter(knots, np.inf), np.nextafter(knots, -np.inf)])


def test_spline_at_is_the_array_evaluation() -> None:
    """``at`` and ``derivatives_at`` equal ``__call__`` bitwise, any derivative and side."""
    knots = np.cumsum(RNG.uniform(0.1, 1.0, 7))
    spline = PiecewisePolynomial(knots, RNG.normal(size=(6, 5, 2)))
    for side in ("right", "left"):
        for t in probe_times(knots):
            rows = spline.derivatives_at(float(t), 4, side)
            for d in range(6):
                np.testing.assert_array_equal(spline.at(float(t), d, side), spline(t, d, side))
                if d <= 4:
                    np.testing.assert_array_equal(rows[d], spline(t, d, side))


def test_closed_form_scalar_evaluation_is_the_array_one(plan: mpcpush.Plan) -> None:
    """``ClosedFormCOG.evaluate`` at a float equals the array path bitwise, shapes included."""
    traj = plan.trajectory
    for side in ("right", "left"):
        for t in probe_times(np.asarray(traj.knots), 200):
            one, arr = traj.evaluate(float(t), side), traj.evaluate(np.array([t]), side)
            for name in ("t", "com", "com_vel", "com_acc", "com_jerk"):
                np.testing.assert_array_equal(getattr(one, name), getattr(arr, name))


def test_plan_reference_interpolates_like_the_arrays(plan: mpcpush.Plan) -> None:
    """PlanReference's float interpolation is ``(1 - a) c_i + a c_(i+1)`` on the sample arrays."""
    ref = PlanReference(plan, 0.002)
    for t in RNG.uniform(ref.t0, ref.tf, 300):
        i, a = ref._index(float(t))
        com, vel = ref(float(t))
        np.testing.assert_array_equal(com, (1.0 - a) * ref.com[i] + a * ref.com[i + 1])
        np.testing.assert_array_equal(vel, (1.0 - a) * ref.com_vel[i] + a * ref.com_vel[i + 1])
        np.testing.assert_array_equal(ref.planned_zmp(float(t)),
                                      (1.0 - a) * ref.zmp[i] + a * ref.zmp[i + 1])
        sampled = ref.sample(float(t))
        for got, want in zip(sampled, (com, vel, ref.planned_zmp(float(t))), strict=True):
            np.testing.assert_array_equal(got, want)


def test_plan_reference_blocks_are_the_whole_grid(plan: mpcpush.Plan, three_steps: dict) -> None:
    """Sampled a block at a time, as the steps reach them (in order, then jumps), every grid point of
    a plan and of a replanned piece starting at 1.23 s holds the bits of the whole grid's
    evaluation (what PlanReference computed at once before), the block edges included."""
    from mpcpush.control.plan_reference import BLOCK
    from mpcpush.lipm.trajectory import state_at

    sc = mpcpush.load_scenario(three_steps)
    timeline = FootstepTimeline.from_scenario(sc)
    kicked = state_at(plan.trajectory, 1.23).kicked((0.05, 0.0))
    piece = mpcpush.get_planner("analytic").trajectory(mpcpush.problem_at(sc, timeline, kicked))
    for traj in (plan.trajectory, piece):
        ref = PlanReference(traj, 0.002)
        assert ref._last > 2 * BLOCK
        order = [*range(ref._last + 1), *RNG.integers(0, ref._last + 1, 40).tolist()]  # then jumps
        for k in order:
            j, *rows = ref._rows(k)
            for got, whole in zip(rows, (ref.com, ref.com_vel, ref.zmp), strict=True):
                assert got[j] == whole[k].tolist()
        for k in (BLOCK - 1, 2 * BLOCK - 1):  # interpolation across a block edge
            t = ref.t0 + (k + 0.5) * ref.dt
            i, a = ref._index(t)
            assert i == k and 0.0 < a < 1.0
            np.testing.assert_array_equal(ref.sample(t)[0], (1.0 - a) * ref.com[k] + a * ref.com[k + 1])


def test_stabilizer_command_is_the_clipped_dcm_formula() -> None:
    """The per-axis command equals ``c_ref + clip(-k (xi - xi_ref))`` on arrays, bitwise."""
    stab = DCMStabilizer(0.55, DCMGains(k=1.5, max_offset=0.05))
    for _ in range(500):
        c, v, cm, vm = RNG.normal(scale=[0.1, 0.3, 0.1, 0.3], size=(2, 4)).T
        error = dcm(cm, vm, stab.omega) - dcm(c, v, stab.omega)
        expected = c + np.clip(-1.5 * error, -0.05, 0.05)
        np.testing.assert_array_equal(stab.command(c, v, cm, vm), expected)


def test_feedforward_is_the_weighted_minimum_norm_solve() -> None:
    """The preallocated feed-forward equals the np.hstack / np.linalg.solve formula bitwise."""
    robot = load_robot()
    ff = GravityFeedForward(robot)
    q0 = robot.state.q.copy()
    for _ in range(40):
        q = q0.copy()
        q[7:] += RNG.normal(scale=0.05, size=q.size - 7)
        robot.state.q = q
        robot.update_kinematics()
        share = float(RNG.uniform())
        np.testing.assert_array_equal(ff.solve(share).tau, ref_feedforward(ff, robot, share))


def test_floor_contact_sensor_matches_the_numpy_sums() -> None:
    """The one-pass contact sums equal numpy's per-contact rotation and sums (1e-12)."""
    sim = ClosedLoop.humanoid()
    left, right = sim.robot.get_T_world_left().copy(), sim.robot.get_T_world_right().copy()
    mid = 0.5 * (left[:2, 3] + right[:2, 3])
    sim.run(ScriptedController(lambda t: (mid, np.zeros(2)), lambda t: FeetTarget(left, right, 0.5)),
            0.3)
    model, data = sim.plant.scene.model, sim.plant.scene.data
    sensor = FloorContactSensor(model, sim.plant.jmap.root_body, foot_bodies(sim.plant.scene))
    got = sensor.measure(data)
    rows, f6 = [], np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        for robot_geom, sign in ((c.geom2, 1.0), (c.geom1, -1.0)):
            other = c.geom1 if sign > 0 else c.geom2
            if other == sensor.floor and sensor._robot_geom[robot_geom]:
                mujoco.mj_contactForce(model, data, i, f6)
                world = sign * c.frame.reshape(3, 3).T @ f6[:3]
                rows.append((world, c.pos.copy(), model.geom_bodyid[robot_geom]))
    assert got.n_contacts == len(rows) > 0
    world = np.array([r[0] for r in rows])
    pos = np.array([r[1] for r in rows])
    np.testing.assert_allclose(got.force, world.sum(axis=0), rtol=0, atol=1e-12)
    moment = pos[:, :2] * world[:, 2:] - pos[:, 2:] * world[:, :2]  # sum(x w_z - z w_x), y likewise
    np.testing.assert_allclose(got.zmp, moment.sum(axis=0) / world[:, 2].sum(), rtol=0, atol=1e-12)
    for body, name in sensor._foot_of_body.items():
        on = np.array([r[2] == body for r in rows])
        assert getattr(got, f"{name}_force_z") == pytest.approx(world[on, 2].sum(), abs=1e-12)


def test_hand_forces_stacked_are_each_hands_formula() -> None:
    """The stacked wrist-sensor product equals ``R_k f_k + m_k g`` hand by hand, bitwise."""
    scene = Scene.humanoid()
    model, data = scene.model, scene.data
    sensor = HandForceSensor(model)
    q0 = data.qpos.copy()
    for _ in range(200):
        data.qpos[:] = q0
        data.qpos[7:] += RNG.normal(scale=0.3, size=model.nq - 7)
        mujoco.mj_kinematics(model, data)
        data.sensordata[:] = RNG.normal(scale=40.0, size=model.nsensordata)
        expected = []
        for site in HAND_FRAMES:
            sid = scene.site_id(site)
            adr = model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{site}_force")]
            weight = model.body_subtreemass[model.site_bodyid[sid]] * model.opt.gravity
            expected.append(data.site_xmat[sid].reshape(3, 3) @ data.sensordata[adr:adr + 3] + weight)
        np.testing.assert_array_equal(sensor.per_hand(data), np.array(expected))
        np.testing.assert_array_equal(sensor.measure(data), np.array(expected).sum(axis=0))


def test_timeline_feet_are_the_pose_and_share_formulas(three_steps: dict) -> None:
    """TimelineFeet in floats equals the array formulas: blended feet, ``sole_pose``, share."""
    timeline = FootstepTimeline.from_scenario(load_scenario(three_steps))
    feet = TimelineFeet(timeline, 0.05, z=0.01)
    for t in probe_times(timeline.knots, 300):
        p = timeline.phase_at(float(t))
        s = min(max((t - p.t_begin) / p.duration, 0.0), 1.0)
        pos = {"left": np.asarray(p.left, dtype=float), "right": np.asarray(p.right, dtype=float)}
        lift = {"left": 0.0, "right": 0.0}
        if p.swing is not None and p.landing is not None:
            pos[p.swing] = pos[p.swing] + (np.asarray(p.landing) - pos[p.swing]) * min_jerk(s)
            lift[p.swing] = 0.05 * math.sin(math.pi * s) ** 2
            share = 0.0 if p.swing == "left" else 1.0
        else:
            zb = np.asarray(p.zmp_begin)
            zmp = zb + (np.asarray(p.zmp_end) - zb) * cubic_blend(s)
            axis = pos["left"] - pos["right"]
            share = float(np.clip((zmp - pos["right"]) @ axis / float(axis @ axis), 0.0, 1.0))
        got = feet(float(t))
        for side in ("left", "right"):
            expected = sole_pose(float(pos[side][0]), float(pos[side][1]), 0.01 + lift[side], 0.0)
            np.testing.assert_array_equal(getattr(got, side), expected)
        assert got.left_share == share


def test_planted_sole_poses_are_reused_read_only(three_steps: dict) -> None:
    """While a foot stays planted TimelineFeet returns its previous (read-only) pose array; a
    swinging foot gets a new one at every step."""
    timeline = FootstepTimeline.from_scenario(load_scenario(three_steps))
    feet = TimelineFeet(timeline, 0.05)
    single = next(p for p in timeline.phases if p.swing is not None)
    t = np.linspace(single.t_begin + 0.01, single.t_end - 0.01, 20)
    targets = [feet(float(x)) for x in t]
    stance = "right" if single.swing == "left" else "left"
    assert all(getattr(f, stance) is getattr(targets[0], stance) for f in targets)
    assert len({id(getattr(f, single.swing)) for f in targets}) == len(targets)
    assert not any(f.left.flags.writeable or f.right.flags.writeable for f in targets)


def test_ik_resends_a_writable_foot_target_changed_in_place() -> None:
    """The IK skips only a read-only target it already has: an array edited in place is sent."""
    robot = load_robot()
    ik = WholeBodyIK(robot, 0.002)
    left, right = robot.get_T_world_left().copy(), robot.get_T_world_right().copy()
    ik.set_feet(left, right)
    left[0, 3] += 0.01
    ik.set_feet(left, right)
    np.testing.assert_array_equal(ik.left_foot.T_world_frame, left)


def test_channels_grow_and_keep_every_row() -> None:
    """Rows written past the initial capacity are all kept, in order."""
    rows = Channels({"t": (), "v": (2,)}, capacity=3)
    for k in range(10):
        rows.add(float(k), (k, -k))
    assert len(rows) == 10
    np.testing.assert_array_equal(rows["t"], np.arange(10.0))
    np.testing.assert_array_equal(rows.arrays()["v"][:, 1], -np.arange(10.0))


def test_runlog_refuses_undescribed_channels() -> None:
    """A log channel must be described in CHANNELS (one place for every channel's unit)."""
    with pytest.raises(KeyError, match="nope"):
        RunLog().start({"t": (), "nope": ()})
