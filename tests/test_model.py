"""The generated URDF (pinocchio via placo) and MJCF (MuJoCo) describe the same robot."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from mpcpush.models import humanoid
from mpcpush.models.description import ModelError, forward_kinematics
from mpcpush.sim.joint_map import JointMap
from mpcpush.sim.scene import Scene
from mpcpush.wholebody.robot import load_robot

TOL = 1e-9  # [m], [kg], [-]: agreement between the two exports
N_CONFIGS = 20
LINKS = [link.name for _, link in humanoid.humanoid_description().links()]
FRAMES = humanoid.humanoid_description().frame_names()


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def scene():
    return Scene.humanoid()


@pytest.fixture(scope="module")
def jmap(robot, scene):
    return JointMap(robot.model, scene.model)


def random_configurations(robot, n: int, seed: int = 0):
    """Random base poses and joint angles within limits, as pinocchio ``q`` vectors."""
    rng = np.random.default_rng(seed)
    lower = robot.model.lowerPositionLimit[7:]
    upper = robot.model.upperPositionLimit[7:]
    for _ in range(n):
        q = np.zeros(robot.model.nq)
        q[0:3] = rng.uniform(-1.0, 1.0, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = rng.uniform(lower, upper)
        yield q


def mujoco_at(scene, jmap, q):
    scene.data.qpos[:] = jmap.qpos_from_q(q, scene.data.qpos)
    mujoco.mj_kinematics(scene.model, scene.data)
    mujoco.mj_comPos(scene.model, scene.data)
    return scene.data


def placo_at(robot, q):
    robot.state.q = q
    robot.update_kinematics()
    return robot


def test_total_mass_is_hrp2_scale_and_equal(robot, scene):
    """Total mass is 58 kg in the description, pinocchio and MuJoCo (to TOL)."""
    assert humanoid.humanoid_description().total_mass() == pytest.approx(58.0, abs=TOL)
    assert robot.total_mass() == pytest.approx(58.0, abs=TOL)
    assert float(np.sum(scene.model.body_mass)) == pytest.approx(58.0, abs=TOL)


def test_joint_names_map_one_to_one(robot, scene, jmap):
    """Every revolute joint has one MuJoCo joint and one actuator of the same name."""
    assert len(jmap.names) == 24
    assert set(jmap.names) == set(humanoid.humanoid_description().joint_names())
    for name, act in zip(jmap.names, jmap.mj_actuator, strict=True):
        assert scene.model.actuator(int(act)).name == name


def test_configuration_round_trip(robot, jmap):
    """q → qpos → q is the identity, quaternion order included (to TOL)."""
    for q in random_configurations(robot, N_CONFIGS):
        assert np.allclose(jmap.q_from_qpos(jmap.qpos_from_q(q)), q, atol=TOL, rtol=0)


def test_quaternion_convention(robot, scene, jmap):
    """A base rotation about z gives the same base orientation in both (to TOL)."""
    q = robot.state.q.copy()
    q[3:7] = (0.0, 0.0, np.sin(0.3), np.cos(0.3))  # x, y, z, w: 0.6 rad about z
    data = mujoco_at(scene, jmap, q)
    assert np.allclose(data.qpos[3:7], (np.cos(0.3), 0.0, 0.0, np.sin(0.3)), atol=TOL)
    base = data.xmat[jmap.root_body].reshape(3, 3)
    assert np.allclose(base, pin.utils.rotate("z", 0.6), atol=TOL, rtol=0)


def test_center_of_mass_agrees(robot, scene, jmap):
    """Whole-body COM of pinocchio and MuJoCo agree over random configurations (to TOL)."""
    for q in random_configurations(robot, N_CONFIGS, seed=1):
        data = mujoco_at(scene, jmap, q)
        com = placo_at(robot, q).com_world()
        assert np.allclose(data.subtree_com[jmap.root_body], com, atol=TOL, rtol=0)


def test_frames_agree(robot, scene, jmap):
    """Feet, trunk, chest and hand frames have the same pose in both (to TOL)."""
    for q in random_configurations(robot, N_CONFIGS, seed=2):
        data = mujoco_at(scene, jmap, q)
        placo_at(robot, q)
        for name in FRAMES:
            t = robot.get_T_world_frame(name)
            site = scene.site_id(name)
            assert np.allclose(data.site_xpos[site], t[:3, 3], atol=TOL, rtol=0), name
            assert np.allclose(data.site_xmat[site].reshape(3, 3), t[:3, :3], atol=TOL,
                               rtol=0), name


def test_link_poses_agree(robot, scene, jmap):
    """Every link has the same pose in pinocchio and MuJoCo (to TOL)."""
    for q in random_configurations(robot, N_CONFIGS, seed=3):
        data = mujoco_at(scene, jmap, q)
        placo_at(robot, q)
        for name in LINKS:
            t = robot.get_T_world_frame(name)
            body = scene.body_id(name)
            assert np.allclose(data.xpos[body], t[:3, 3], atol=TOL, rtol=0), name
            assert np.allclose(data.xmat[body].reshape(3, 3), t[:3, :3], atol=TOL,
                               rtol=0), name


def test_com_velocity_agrees(robot, scene, jmap):
    """COM velocity from a random qvel agrees (free-flyer velocity frames mapped, to TOL)."""
    rng = np.random.default_rng(4)
    for q in random_configurations(robot, 5, seed=4):
        v = rng.normal(size=robot.model.nv)
        scene.data.qpos[:] = jmap.qpos_from_q(q, scene.data.qpos)
        scene.data.qvel[:] = jmap.qvel_from_v(q, v, scene.data.qvel)
        mujoco.mj_forward(scene.model, scene.data)
        mujoco.mj_subtreeVel(scene.model, scene.data)
        pdata = robot.model.createData()
        pin.centerOfMass(robot.model, pdata, q, v)
        assert np.allclose(scene.data.subtree_linvel[jmap.root_body], pdata.vcom[0], atol=TOL,
                           rtol=0)
        assert np.allclose(jmap.v_from_qvel(scene.data.qpos, scene.data.qvel), v, atol=TOL,
                           rtol=0)


def test_home_pose_soles_on_floor(scene):
    """At the home keyframe both sole frames lie on the floor plane z = 0 (to TOL)."""
    mujoco.mj_resetDataKeyframe(scene.model, scene.data, 0)
    mujoco.mj_forward(scene.model, scene.data)
    for name in humanoid.FOOT_FRAMES:
        assert abs(scene.data.site_xpos[scene.site_id(name)][2]) < TOL


def test_home_pose_bent_knees_and_height():
    """The home pose bends the knees and the robot is about 1.5 m tall (head top, ±0.05 m)."""
    desc = humanoid.humanoid_description()
    assert desc.home["left_knee"] > 0.3 and desc.home["right_knee"] > 0.3
    base = np.eye(4)
    base[:3, 3] = humanoid.home_base_position()
    chest = forward_kinematics(desc, desc.home, base)["chest"]
    assert chest[2, 3] + 0.53 + 0.11 == pytest.approx(1.5, abs=0.05)


def test_sole_box_matches_constants(scene):
    """The sole geoms have the SOLE_LENGTH x SOLE_WIDTH footprint used by the planners."""
    for side in ("left", "right"):
        size = scene.model.geom(f"{side}_sole").size
        assert 2 * size[0] == pytest.approx(humanoid.SOLE_LENGTH)
        assert 2 * size[1] == pytest.approx(humanoid.SOLE_WIDTH)


def test_mjcf_choices(scene):
    """Explicit inertials, implicitfast, 2 ms step, hand force sensors, no self-collision."""
    model = scene.model
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.timestep == pytest.approx(0.002)
    for site in humanoid.HAND_FRAMES:
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, site + "_force") >= 0
    robot_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] > 0]
    assert all(model.geom_conaffinity[g] == 0 for g in robot_geoms)
    assert all(not np.isnan(model.body_ipos[b]).any() for b in range(model.nbody))


def test_bad_inputs_raise_naming_the_value():
    """Invalid descriptions and sensor sites raise ModelError naming the value."""
    from mpcpush.models.description import Inertial
    from mpcpush.models.mjcf import to_mjcf

    with pytest.raises(ModelError, match="mass=-1"):
        Inertial(-1.0, (0, 0, 0), (1, 1, 1))
    with pytest.raises(ModelError, match="nose"):
        to_mjcf(humanoid.humanoid_description(), (0, 0, 1), force_sensor_sites=("nose",))
