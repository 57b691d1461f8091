"""The floor reaction from MuJoCo's contact sensors is the contact loop's, and the ZMP is the
centre of pressure on the floor plane.

The built-in scenes carry ``<contact>`` sensors of the robot on the floor
(:func:`models.mjcf.floor_sensors`); :class:`~mpcpush.sim.sensors.FloorWrenchSensor` reads them,
:class:`~mpcpush.sim.sensors.FloorContactSensor` loops over the contacts in Python.
"""

from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest

import mpcpush.jobs.walk as walk_job
from mpcpush.loop.closed_loop import ClosedLoop
from mpcpush.sim.joint_map import JointMap
from mpcpush.sim.plant import Plant, foot_bodies
from mpcpush.sim.scene import Scene
from mpcpush.sim.sensors import FloorContactSensor, FloorWrenchSensor, floor_sensor
from mpcpush.wholebody.robot import load_robot

pytestmark = pytest.mark.kernels  # stored data / same-process equality: also run under other kernels

ZMP_AGREEMENT = 1e-12
"""[m] the two sensors' centres of pressure (the same moment, summed in another order)."""


def without_floor_sensors(xml: str) -> str:
    """The MJCF text without its floor contact sensors."""
    return re.sub(r'\s*<contact name="floor_contact[^>]*/>', "", xml)


@pytest.fixture(scope="module")
def walked() -> list[tuple]:
    """Both sensors' readings after every control step of a one-step walk (double and single
    supports, a landing), with the contacts of that step."""
    feet = foot_bodies(Scene.humanoid())
    readings: list[tuple] = []
    sensors: list = []

    def hook(t: float, data: mujoco.MjData) -> None:
        model = data.model
        if not sensors:
            root = JointMap(load_robot().model, model).root_body
            sensors.extend((FloorWrenchSensor(model, root, feet),
                            FloorContactSensor(model, root, feet)))
        wrench, loop = sensors
        readings.append((wrench.measure(data), loop.measure(data), contacts(model, data, loop)))

    walk_job.walk(None, walk_job.WalkOptions(steps=1, settle=0.0, progress=False, plots=False),
                  hooks=(hook,))
    return readings


def contacts(model: mujoco.MjModel, data: mujoco.MjData,
             loop: FloorContactSensor) -> tuple[np.ndarray, np.ndarray]:
    """Position (n, 3) and world force on the robot (n, 3) of every robot-floor contact."""
    pos, force, f6 = [], [], np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        for geom, other, sign in ((c.geom2, c.geom1, 1.0), (c.geom1, c.geom2, -1.0)):
            if other == loop.floor and loop._robot_geom[geom]:
                mujoco.mj_contactForce(model, data, i, f6)
                force.append(sign * c.frame.reshape(3, 3).T @ f6[:3])
                pos.append(c.pos.copy())
    return np.array(pos).reshape(-1, 3), np.array(force).reshape(-1, 3)


def test_wrench_sensor_forces_are_the_contact_loops_bits(walked: list[tuple]) -> None:
    """Total force, each foot's vertical force and the contact count: equal bit for bit."""
    assert len(walked) > 2000
    singles = 0
    for wrench, loop, _ in walked:
        np.testing.assert_array_equal(wrench.force, loop.force)
        assert (wrench.left_force_z, wrench.right_force_z, wrench.n_contacts) == \
            (loop.left_force_z, loop.right_force_z, loop.n_contacts)
        singles += min(wrench.left_force_z, wrench.right_force_z) == 0.0
    assert singles > 300  # the single supports were measured too


def test_wrench_sensor_zmp_is_the_contact_loops(walked: list[tuple]) -> None:
    """Both centres of pressure agree to 1e-12 m at every step (both NaN without contact)."""
    touching = [(w, c) for w, c, _ in walked if w.n_contacts]
    assert len(touching) > len(walked) - 5
    assert max(float(np.abs(w.zmp - c.zmp).max()) for w, c in touching) < ZMP_AGREEMENT
    assert all(np.isnan(w.zmp).all() and np.isnan(c.zmp).all() for w, c, _ in walked
               if not w.n_contacts)


def test_zmp_has_no_horizontal_moment_on_the_floor(walked: list[tuple]) -> None:
    """About the measured ZMP on z = 0 the contact forces have no horizontal moment (1e-9 N m),
    although their points lie below the floor."""
    depth = 0.0
    for wrench, _, (pos, force) in walked:
        if not len(pos):
            continue
        arm = pos - np.array([*wrench.zmp, 0.0])
        moment = np.cross(arm, force).sum(axis=0)
        assert np.abs(moment[:2]).max() < 1e-9
        depth = max(depth, -float(pos[:, 2].min()))
    assert depth > 1e-4  # the horizontal forces do have a moment about a point at z = 0


def test_plant_reads_the_sensors_of_the_built_in_scene() -> None:
    """The humanoid's scene has the floor sensors: the plant reads them."""
    plant = ClosedLoop.humanoid().plant
    assert isinstance(plant.contacts, FloorWrenchSensor)


def test_plant_falls_back_to_the_contact_loop_without_sensors() -> None:
    """A scene without the floor sensors is measured by the Python contact loop."""
    scene = Scene.from_xml(without_floor_sensors(Scene.humanoid().xml))
    jmap = JointMap(load_robot().model, scene.model)
    feet = foot_bodies(scene)
    assert isinstance(floor_sensor(scene.model, jmap.root_body, feet), FloorContactSensor)
    assert isinstance(Plant(scene, jmap).contacts, FloorContactSensor)
    with pytest.raises(Exception, match="floor contact sensors"):
        FloorWrenchSensor(scene.model, jmap.root_body, feet)


def test_floor_sensors_do_not_change_the_physics() -> None:
    """With and without the sensors, 300 steps under the same controls give the same state bits."""
    scenes = [Scene.humanoid(), Scene.from_xml(without_floor_sensors(Scene.humanoid().xml))]
    assert scenes[0].model.nsensor == scenes[1].model.nsensor + 3
    rng = np.random.default_rng(3)
    ctrl = scenes[0].data.ctrl + rng.normal(scale=0.05, size=(300, scenes[0].model.nu))
    for scene in scenes:
        for u in ctrl:
            scene.data.ctrl[:] = u
            mujoco.mj_step(scene.model, scene.data)
    for name in ("qpos", "qvel", "qacc"):
        np.testing.assert_array_equal(getattr(scenes[0].data, name), getattr(scenes[1].data, name))
