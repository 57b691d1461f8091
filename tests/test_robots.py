"""Each installed robot's MuJoCo model (MjSpec) and placo model describe the same robot.

The built-in robot always runs; G1 and TALOS run when example-robot-data is installed
(``pip install ".[robots]"``) and are skipped otherwise. Tolerance 1e-9 for all three: both
sides read the same URDF numbers (MuJoCo with ``fusestatic`` and ``inertiafromgeom`` off), and
the differences measured are rounding, about 1e-15.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from mpcpush.models.profile import FOOT_FRAMES, FRAMES, HAND_FRAMES
from mpcpush.models.robots import robot_profile
from mpcpush.models.source import package_root, urdf_info, urdf_text
from mpcpush.models.spec import PALM_GEOMS, SOLE_GEOMS, scene_spec
from mpcpush.sim.joint_map import JointMap
from mpcpush.wholebody.robot import load_profile_robot

TOL = 1e-9  # [kg], [m], [-], [J]
N_CONFIGS = 10
ERD = package_root("example-robot-data") is not None
ROBOTS = [pytest.param("builtin"),
          *(pytest.param(name, marks=pytest.mark.skipif(not ERD, reason='needs pip install ".[robots]"'))
            for name in ("g1", "talos"))]


class Robot:
    """A robot's profile, compiled scene, placo model and joint map."""

    def __init__(self, name: str) -> None:
        self.profile = robot_profile(name)
        self.model = scene_spec(self.profile).compile()
        self.data = mujoco.MjData(self.model)
        self.placo = load_profile_robot(self.profile)
        self.jmap = JointMap(self.placo.model, self.model)

    def configurations(self, n: int, seed: int):
        """Random base poses and joint angles within limits (capped at +-3 rad), pinocchio q."""
        rng = np.random.default_rng(seed)
        lower = np.maximum(self.placo.model.lowerPositionLimit[7:], -3.0)
        upper = np.minimum(self.placo.model.upperPositionLimit[7:], 3.0)
        for _ in range(n):
            q = np.zeros(self.placo.model.nq)
            q[0:3] = rng.uniform(-1.0, 1.0, 3)
            quat = rng.normal(size=4)
            q[3:7] = quat / np.linalg.norm(quat)
            q[7:] = rng.uniform(lower, upper)
            yield q

    def at(self, q: np.ndarray) -> None:
        """Both models at configuration ``q`` (kinematics and COM)."""
        self.data.qpos[:] = self.jmap.qpos_from_q(q, self.data.qpos)
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        self.placo.state.q = q
        self.placo.update_kinematics()


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request) -> Robot:
    return Robot(request.param)


def test_total_mass_agrees(robot):
    """The robot's mass is the same in pinocchio and MuJoCo (to TOL)."""
    mj = float(robot.model.body_subtreemass[robot.jmap.root_body])
    assert mj == pytest.approx(robot.placo.total_mass(), abs=TOL)


def test_center_of_mass_agrees(robot):
    """Whole-body COM agrees over random configurations (to TOL)."""
    for q in robot.configurations(N_CONFIGS, seed=1):
        robot.at(q)
        np.testing.assert_allclose(robot.data.subtree_com[robot.jmap.root_body],
                                   robot.placo.com_world(), atol=TOL, rtol=0)


def test_canonical_frames_agree(robot):
    """Trunk, sole and palm frames have the same pose in both over random configurations."""
    for q in robot.configurations(N_CONFIGS, seed=2):
        robot.at(q)
        for name in FRAMES:
            pose = robot.placo.get_T_world_frame(name)
            site = robot.data.site(name)
            np.testing.assert_allclose(site.xpos, pose[:3, 3], atol=TOL, rtol=0, err_msg=name)
            np.testing.assert_allclose(site.xmat.reshape(3, 3), pose[:3, :3], atol=TOL, rtol=0,
                                       err_msg=name)


def test_kinetic_energy_agrees(robot):
    """0.5 v^T M(q) v agrees for random q, v: the same inertias (MuJoCo's armature removed)."""
    rng = np.random.default_rng(3)
    pdata = robot.placo.model.createData()
    for q in robot.configurations(5, seed=3):
        v = rng.normal(size=robot.placo.model.nv)
        qvel = robot.jmap.qvel_from_v(q, v)
        robot.data.qpos[:] = robot.jmap.qpos_from_q(q, robot.data.qpos)
        mujoco.mj_forward(robot.model, robot.data)
        full = np.zeros((robot.model.nv, robot.model.nv))
        mujoco.mj_fullM(robot.model, robot.data, full)
        mj = 0.5 * qvel @ full @ qvel - 0.5 * np.sum(robot.model.dof_armature * qvel**2)
        energy = 0.5 * v @ pin.crba(robot.placo.model, pdata, q) @ v
        assert mj == pytest.approx(energy, abs=TOL, rel=0)


def test_home_keyframe_is_placo_home(robot):
    """MuJoCo's "home" keyframe is placo's home configuration (to TOL)."""
    key = robot.model.key("home")
    np.testing.assert_allclose(robot.jmap.q_from_qpos(key.qpos), load_profile_robot(robot.profile).state.q,
                               atol=TOL, rtol=0)
    np.testing.assert_allclose(key.ctrl, robot.jmap.qpos_from_q(robot.jmap.q_from_qpos(key.qpos))[
        robot.model.jnt_qposadr[robot.model.actuator_trnid[:, 0]]], atol=0, rtol=0)


def test_home_soles_flat_on_floor(robot):
    """At home both soles lie on z = 0 with their z axis vertical, knees bent (> 0.3 rad)."""
    home = load_profile_robot(robot.profile)
    for name in FOOT_FRAMES:
        pose = home.get_T_world_frame(name)
        assert abs(pose[2, 3]) < TOL
        np.testing.assert_allclose(pose[:3, 2], (0.0, 0.0, 1.0), atol=1e-6)
    knees = [max(abs(robot.profile.home.get(j, 0.0)) for j in robot.profile.limbs[leg])
             for leg in ("left_leg", "right_leg")]
    assert min(knees) > 0.3


def test_actuators_follow_profile(robot):
    """One position servo per revolute joint with the profile's kp, kv, armature, force limit."""
    model, profile = robot.model, robot.profile
    if profile.model.kind == "builtin":
        from mpcpush.models.humanoid import humanoid_urdf

        efforts = {n: j.effort for n, j in urdf_info(humanoid_urdf()).joints.items()}
    else:
        efforts = {n: j.effort for n, j in urdf_info(urdf_text(profile)).joints.items()}
    assert model.nu == len(robot.jmap.names)
    for a in range(model.nu):
        name = model.actuator(a).name
        servo = profile.servo(name)
        effort = servo.effort if servo.effort is not None else efforts[name]
        joint = model.actuator_trnid[a, 0]
        assert model.joint(joint).name == name
        assert model.actuator_gainprm[a, 0] == servo.kp
        assert model.actuator_biasprm[a, 1:3].tolist() == [-servo.kp, -servo.kv]
        assert model.actuator_forcerange[a].tolist() == [-effort, effort]
        assert model.dof_armature[model.jnt_dofadr[joint]] == servo.armature


def test_only_soles_and_palms_touch(robot):
    """The robot's colliding geoms are the sole boxes and palm pads of the profile's sizes,
    none colliding with another robot geom (conaffinity 0)."""
    model = robot.model
    robot_bodies = {b for b in range(model.nbody) if model.body_rootid[b] == robot.jmap.root_body}
    colliding = {model.geom(g).name for g in range(model.ngeom)
                 if model.geom_bodyid[g] in robot_bodies and model.geom_contype[g]}
    assert all(model.geom_conaffinity[g] == 0 for g in range(model.ngeom)
               if model.geom_bodyid[g] in robot_bodies)
    if robot.profile.model.kind != "builtin":  # the built-in robot's legs and torso touch too
        assert colliding == set(SOLE_GEOMS) | set(PALM_GEOMS)
    for geom in SOLE_GEOMS:
        np.testing.assert_allclose(2 * model.geom(geom).size, robot.profile.sole, atol=1e-15)
    for geom in PALM_GEOMS:
        np.testing.assert_allclose(2 * model.geom(geom).size, robot.profile.palm, atol=1e-15)


def test_hand_force_sensors(robot):
    """Each hand site has a force and a torque sensor named after it."""
    for site in HAND_FRAMES:
        for kind in ("force", "torque"):
            sensor = robot.model.sensor(f"{site}_{kind}")
            assert robot.model.site(int(sensor.objid[0])).name == site


def test_limb_lengths_of_the_builtin_robot():
    """The built-in robot's leg length, hip width and arm reach are its 0.6, 0.18 and 0.51 m,
    the numbers the walking and pushing reach checks use today."""
    from mpcpush.jobs.reach import LegReach
    from mpcpush.models import humanoid
    from mpcpush.models.description import forward_kinematics
    from mpcpush.wholebody.limbs import limb_lengths

    robot = load_profile_robot("builtin")
    limbs = limb_lengths(robot, robot_profile("builtin"))
    reach = LegReach.of(robot)
    assert limbs.leg_length == pytest.approx(humanoid.THIGH_LENGTH + humanoid.SHANK_LENGTH, abs=1e-12)
    assert limbs.leg_length == pytest.approx(reach.leg_length, abs=1e-12)
    assert limbs.hip_width == pytest.approx(reach.hip_width, abs=1e-12)
    zero = forward_kinematics(humanoid.humanoid_description(), {})
    arm = np.linalg.norm(zero["left_hand"][:3, 3] - zero["left_shoulder_pitch_link"][:3, 3])
    assert limbs.arm_reach == pytest.approx(arm, abs=1e-12)


def test_arm_reach_bounds_the_palm(robot):
    """No arm configuration puts the palm farther from the shoulder than the arm reach."""
    from mpcpush.wholebody.limbs import limb_lengths

    limbs = limb_lengths(robot.placo, robot.profile)
    arm = robot.profile.limbs["left_arm"]
    for q in robot.configurations(200, seed=5):
        robot.at(q)
        shoulder = robot.placo.get_T_world_frame(arm[0])[:3, 3]
        palm = robot.placo.get_T_world_frame("left_hand")[:3, 3]
        assert np.linalg.norm(palm - shoulder) <= limbs.arm_reach + 1e-12


def test_scene_is_the_builtin_scene(robot):
    """Every robot stands in the built-in robot's scene: physics options, floor, lights, camera."""
    from mpcpush.sim.scene import Scene

    old, new = Scene.humanoid().model, robot.model
    assert (new.opt.timestep, new.opt.integrator) == (old.opt.timestep, old.opt.integrator)
    np.testing.assert_array_equal(new.opt.gravity, old.opt.gravity)
    for field in ("size", "friction", "contype", "conaffinity"):
        np.testing.assert_array_equal(getattr(new.geom("floor"), field), getattr(old.geom("floor"), field))
    for light in ("sun", "spot"):
        np.testing.assert_array_equal(new.light(light).pos, old.light(light).pos)
    assert new.camera("track").bodyid[0] == robot.jmap.root_body
    np.testing.assert_allclose(new.camera("track").pos, old.camera("track").pos, atol=1e-15)
