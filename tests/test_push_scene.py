"""The pushed object in MuJoCo and the hand force measurement, without the controller."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mpcpush.errors import ScenarioError
from mpcpush.sim.objects import OBJECT_BODY, OBJECT_GEOM, PushedObject
from mpcpush.sim.scene import Scene
from mpcpush.sim.sensors import HandForceSensor, palm_contact_force


def test_object_friction_has_priority_over_the_floor():
    """The object-floor contact uses the object's mu (0.3), not the floor's larger 1.0."""
    scene = Scene.humanoid(extra_bodies=[PushedObject(friction=0.3).mjcf()])
    for _ in range(20):
        mujoco.mj_step(scene.model, scene.data)
    geom = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_GEOM, OBJECT_GEOM)
    frictions = [c.friction[0] for c in scene.data.contact if geom in (c.geom1, c.geom2)]
    assert frictions and np.allclose(frictions, 0.3, atol=1e-12)


def test_object_rests_with_explicit_inertia():
    """Mass and inertial position are as given; the box rests still for 1 s (below 0.1 mm)."""
    obj = PushedObject(mass=15.0)
    scene = Scene.humanoid(extra_bodies=[obj.mjcf()])
    body = scene.body_id(OBJECT_BODY)
    assert scene.model.body_mass[body] == pytest.approx(15.0)
    assert np.allclose(scene.model.body_ipos[body], 0.0)
    start = scene.data.xpos[body].copy()
    for _ in range(500):
        mujoco.mj_step(scene.model, scene.data)
    assert np.abs(scene.data.xpos[body][:2] - start[:2]).max() < 1e-4


def test_friction_force_is_mu_m_g():
    """The force a push must exceed is mu m g: 14.7 N for 5 kg, 44.1 N for 15 kg at mu = 0.3."""
    assert PushedObject(mass=5.0, friction=0.3).friction_force == pytest.approx(14.715)
    assert PushedObject(mass=15.0, friction=0.3).friction_force == pytest.approx(44.145)


def test_box_that_would_tip_is_refused():
    """A push above d / (2 mu) would tip the box before sliding it: refused, naming the depth."""
    with pytest.raises(ScenarioError, match=r"object\.depth"):
        PushedObject(depth=0.4, friction=0.3).check(0.95)
    PushedObject(depth=0.8, friction=0.3).check(0.95)


@pytest.mark.parametrize("field", ["mass", "friction", "depth"])
def test_non_positive_object_parameters_are_refused(field):
    """Zero mass, friction or size raises a ScenarioError naming the field."""
    with pytest.raises(ScenarioError, match=rf"object\.{field}"):
        PushedObject(**{field: 0.0})


def hold(scene: Scene, steps: int) -> None:
    """Step with the servos holding the home pose (the robot stands for a fraction of a second)."""
    for _ in range(steps):
        mujoco.mj_step(scene.model, scene.data)


def test_wrist_sensor_matches_palm_contact():
    """A palm resting on a fixed block: the weight-compensated wrist sensor equals the palm
    contact force on the block (to 1 N) once the robot has settled on it (1 s: while it
    sways onto the block the hand's own inertia differs by up to 10 N), and reads ~0 (0.5 N)
    on free hands."""
    probe = Scene.humanoid()
    hold(probe, 150)
    assert np.abs(HandForceSensor(probe.model).measure(probe.data)).max() < 0.5
    palm = probe.data.site_xpos[probe.site_id("left_hand")]
    block = (f'<body name="block" pos="{palm[0]:.4f} {palm[1]:.4f} {palm[2] - 0.115:.4f}">'
             f'<geom name="{OBJECT_GEOM}" type="box" size="0.08 0.08 0.1" contype="1" '
             'conaffinity="1"/></body>')
    scene = Scene.humanoid(extra_bodies=[block])
    model, data = scene.model, scene.data
    sensor = HandForceSensor(model)
    hold(scene, 499)
    mujoco.mj_step1(model, data)
    measured = sensor.measure(data)  # the sensor of the last step, as the controller reads it
    mujoco.mj_step2(model, data)
    truth = palm_contact_force(model, data, OBJECT_GEOM)
    assert np.abs(truth).max() > 5.0
    assert np.allclose(sensor.measure(data), truth, atol=1.0)
    assert np.allclose(measured, truth, atol=1.0)
