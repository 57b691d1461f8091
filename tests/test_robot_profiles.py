"""Robot profiles: the built-in one, a TOML profile written here, errors naming the key, and
the known robots' registry."""

from __future__ import annotations

import sys

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from mpcpush.errors import MpcpushError, ScenarioError
from mpcpush.models import humanoid
from mpcpush.models.profile import FRAMES, ProfileError, load_profile_file
from mpcpush.models.robots import known_robots, robot_profile
from mpcpush.models.source import RobotNotFound, placo_urdf
from mpcpush.models.spec import scene_spec
from mpcpush.sim.joint_map import JointMap
from mpcpush.sim.objects import PushedObject
from mpcpush.sim.scene import Scene
from mpcpush.wholebody.robot import load_profile_robot

TOL = 1e-9

# the built-in humanoid's URDF as a user's robot: frames are its links of the canonical names
USER_TOML = """
name = "my_robot"
summary = "the built-in humanoid, loaded from its URDF through a profile"
[model]
urdf = "robot.urdf"
[joints]
left_leg = ["left_hip_yaw", "left_hip_roll", "left_hip_pitch", "left_knee", "left_ankle_pitch",
            "left_ankle_roll"]
right_leg = ["right_hip_yaw", "right_hip_roll", "right_hip_pitch", "right_knee",
             "right_ankle_pitch", "right_ankle_roll"]
left_arm = ["left_shoulder_pitch", "left_shoulder_roll", "left_shoulder_yaw", "left_elbow",
            "left_wrist_yaw"]
right_arm = ["right_shoulder_pitch", "right_shoulder_roll", "right_shoulder_yaw", "right_elbow",
             "right_wrist_yaw"]
chest = ["chest_yaw", "chest_pitch"]
[frames.trunk]
link = "trunk"
[frames.left_foot]
link = "left_foot"
[frames.right_foot]
link = "right_foot"
[frames.left_hand]
link = "left_hand"
[frames.right_hand]
link = "right_hand"
[soles]
length = 0.22
width = 0.12
thickness = 0.025
[palms]
size = [0.09, 0.09, 0.04]
[home]
left_hip_pitch = -0.4
left_knee = 0.8
left_ankle_pitch = -0.4
right_hip_pitch = -0.4
right_knee = 0.8
right_ankle_pitch = -0.4
[gains.legs]
kp = 3000.0
kv = 60.0
armature = 0.1
[gains.arms]
kp = 400.0
kv = 10.0
armature = 0.1
[gains.chest]
kp = 2000.0
kv = 40.0
armature = 0.1
[fall]
min_base_height = 0.45
"""


@pytest.fixture
def user_toml(tmp_path):
    (tmp_path / "robot.urdf").write_text(humanoid.humanoid_urdf())
    path = tmp_path / "my_robot.toml"
    path.write_text(USER_TOML)
    return path


def model_arrays(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Every numeric array of a compiled model, by field name."""
    out = {}
    for name in dir(model):
        if not name.startswith("_"):
            value = getattr(model, name)
            if isinstance(value, np.ndarray) and value.dtype != object:
                out[name] = value
    return out


def test_builtin_scene_is_its_mjcf():
    """scene_spec('builtin') with a box compiles to the very MjModel of Scene.humanoid()."""
    box = PushedObject()
    new = model_arrays(scene_spec(robot_profile("builtin"), box).compile())
    old = model_arrays(Scene.humanoid(extra_bodies=[box.mjcf()]).model)
    assert new.keys() == old.keys()
    for name in old:
        np.testing.assert_array_equal(new[name], old[name], err_msg=name)


def test_builtin_profile_reads_the_humanoid():
    """The built-in profile's soles, palms, gains and home are the humanoid's own numbers."""
    profile = robot_profile("builtin")
    assert profile.sole == (humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH, humanoid.SOLE_THICKNESS)
    assert profile.palm_reach == pytest.approx(0.02)  # palm centre to its face
    assert (profile.gains["legs"].kp, profile.gains["legs"].kv) == humanoid.LEG_GAINS
    assert (profile.gains["arms"].kp, profile.gains["arms"].kv) == humanoid.ARM_GAINS
    assert (profile.gains["chest"].kp, profile.gains["chest"].kv) == humanoid.CHEST_GAINS
    assert dict(profile.home) == dict(humanoid.humanoid_description().home)
    joints = set(humanoid.humanoid_description().joint_names())
    assert {j for names in profile.limbs.values() for j in names} == joints


def test_builtin_robot_resolves_to_the_jobs_former_constants():
    """The built-in robot's walk, push and fall options resolve to the constants the jobs had
    before they read a profile (0.17 m steps, palms at 0.95 m, 5 kg, 70 N, ...)."""
    from mpcpush.jobs.push import MIN_STEP, TRANSFER, PushOptions
    from mpcpush.jobs.walk import WalkOptions

    walk = WalkOptions().resolved()
    assert (walk.step_length, walk.step_height) == (0.17, 0.05)
    push = PushOptions().resolved()
    assert (push.mass, push.distance, push.hand_height, push.position_step) == (5.0, 0.28, 0.95, 0.17)
    assert (push.impedance.desired_force, push.impedance.max_push) == (70.0, 0.17)
    assert (push.timing.step, push.timing.step_double_support) == (0.8, 0.2)
    assert (push.timing.transfer, push.timing.min_step) == (TRANSFER, MIN_STEP)
    for loop in (walk.loop, push.loop):
        assert (loop.fall.min_base_height, loop.fall.max_tilt, loop.moment_scale) == (0.45, 0.7, 0.11)
    setup = push.setup()
    assert (setup.hand_y, setup.sole, setup.palm_reach, setup.step_height) == (0.2, (0.22, 0.12), 0.02, 0.05)
    assert (push.object.width, push.object.height) == (0.7, 1.0)
    assert push.near_face == 0.02 + 0.28  # the sole centres 0.02 m ahead of the ankles


def test_toml_profile_loads(user_toml):
    """A profile written to a TOML file loads with its numbers, names and relative URDF path."""
    profile = robot_profile(user_toml)
    assert profile.name == "my_robot"
    assert profile.sole == (0.22, 0.12, 0.025)
    assert profile.gains["legs"].kp == 3000.0
    assert profile.gains["other"] == profile.gains["arms"]  # default for unlisted joints
    assert profile.fall.min_base_height == 0.45
    assert profile.servo("left_knee").kv == 60.0
    assert profile.group_of("chest_pitch") == "chest"
    assert "<robot" in placo_urdf(profile)


def test_toml_robot_has_the_builtin_physics(user_toml):
    """Through the URDF → MjSpec path the built-in robot keeps its MJCF's mass, joint ranges,
    servos and inertia (kinetic energy at random states equal to TOL)."""
    profile = robot_profile(user_toml)
    new = scene_spec(profile).compile()
    old = Scene.humanoid().model
    robot = load_profile_robot(profile)
    assert new.body_subtreemass[1] == pytest.approx(old.body_subtreemass[1], abs=TOL)
    for name in humanoid.humanoid_description().joint_names():
        np.testing.assert_allclose(new.joint(name).range, old.joint(name).range, atol=0)
        np.testing.assert_allclose(new.actuator(name).gainprm, old.actuator(name).gainprm, atol=0)
        np.testing.assert_allclose(new.actuator(name).biasprm, old.actuator(name).biasprm, atol=0)
        np.testing.assert_allclose(new.actuator(name).forcerange, old.actuator(name).forcerange, atol=0)
    jnew, jold = JointMap(robot.model, new), JointMap(robot.model, old)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = robot.state.q.copy()
        q[7:] += rng.normal(scale=0.3, size=q.size - 7)
        v = rng.normal(size=robot.model.nv)
        energies = []
        for model, jmap in ((new, jnew), (old, jold)):
            data = mujoco.MjData(model)
            data.qpos[:] = jmap.qpos_from_q(q, data.qpos)
            data.qvel[:] = jmap.qvel_from_v(q, v, data.qvel)
            mujoco.mj_forward(model, data)
            full = np.zeros((model.nv, model.nv))
            mujoco.mj_fullM(model, data, full)
            energies.append(0.5 * data.qvel @ full @ data.qvel)
        assert energies[0] == pytest.approx(energies[1], abs=TOL, rel=0)


def test_toml_robot_frames_agree(user_toml):
    """The TOML robot's canonical frames agree between pinocchio and MuJoCo (to TOL)."""
    profile = robot_profile(user_toml)
    model = scene_spec(profile).compile()
    data = mujoco.MjData(model)
    robot = load_profile_robot(profile)
    jmap = JointMap(robot.model, model)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = np.zeros(robot.model.nq)
        q[0:3] = rng.uniform(-1.0, 1.0, 3)
        q[3:7] = pin.Quaternion(pin.SE3.Random().rotation).coeffs()
        q[7:] = rng.uniform(robot.model.lowerPositionLimit[7:], robot.model.upperPositionLimit[7:])
        data.qpos[:] = jmap.qpos_from_q(q, data.qpos)
        mujoco.mj_kinematics(model, data)
        robot.state.q = q
        robot.update_kinematics()
        for name in FRAMES:
            np.testing.assert_allclose(data.site(name).xpos, robot.get_T_world_frame(name)[:3, 3],
                                       atol=TOL, rtol=0)


@pytest.mark.parametrize(("edit", "key"), [
    (("[soles]\nlength = 0.22", "[soles]\nlength = -0.22"), "soles.length"),
    (("[palms]\n", "[palms]\ncolour = 1\n"), "palms.colour"),
    (("name = \"my_robot\"", "nmae = \"my_robot\""), "nmae"),
    (("[fall]\nmin_base_height = 0.45", "[fall]\n"), "fall.min_base_height"),
    (("[gains.chest]\nkp = 2000.0", "[gains.chest]\nkp = \"stiff\""), "gains.chest.kp"),
    (("left_knee = 0.8", "left_knee = 3.0"), "home.left_knee"),
    (("chest = [\"chest_yaw\"", "chest = [\"left_knee\""), "joints.chest"),
    (("[frames.left_foot]\nlink = \"left_foot\"", "[frames.left_foot]\nlink = \"left_sock\""),
     "frames.left_foot.link"),
    (("[frames.trunk]\nlink = \"trunk\"", "[frames.trunk]\nlink = \"waist\"\nxyz = [0, 0]"),
     "frames.trunk.xyz"),
    (("[model]\nurdf = \"robot.urdf\"", "[model]\nurdf = \"nowhere.urdf\""), "model.urdf"),
])
def test_bad_profile_names_the_key(user_toml, edit, key):
    """A bad key or value raises a ProfileError (a ScenarioError) naming that TOML key."""
    old, new = edit
    text = user_toml.read_text()
    assert old in text
    user_toml.write_text(text.replace(old, new, 1))
    with pytest.raises(ProfileError) as info:
        scene_spec(load_profile_file(user_toml))
    assert isinstance(info.value, ScenarioError)
    assert info.value.field.split(": ")[-1] == key


def test_bad_toml_syntax_is_one_error(tmp_path):
    """A file that is not TOML raises a ProfileError naming the file."""
    path = tmp_path / "broken.toml"
    path.write_text("name = \n")
    with pytest.raises(ProfileError, match=r"broken\.toml"):
        robot_profile(path)


def test_known_robots_and_missing_package(monkeypatch):
    """builtin, g1 and talos are known; without example-robot-data g1 names the extra to install."""
    assert [r.name for r in known_robots()] == ["builtin", "g1", "talos"]
    assert known_robots()[0].available
    monkeypatch.setattr(sys, "path", [])
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    missing = known_robots()
    assert not missing[1].available and missing[1].hint == 'pip install ".[robots]"'
    with pytest.raises(RobotNotFound, match=r'pip install "\.\[robots\]"') as info:
        robot_profile("g1")
    assert isinstance(info.value, MpcpushError)
    assert "\n" not in str(info.value)


def test_unknown_robot_lists_the_known_ones():
    """An unknown robot name raises RobotNotFound listing builtin, g1 and talos."""
    with pytest.raises(RobotNotFound, match="builtin, g1, talos"):
        robot_profile("asimo")
