"""The ``turn`` camera of the videos (docs/steering.md): beside the push, swinging with it, so
that the robot and the object it pushes stay side by side in the frame through a turn.
Rendered offscreen (the ``gl`` fixture: EGL, else OSMesa; skipped where none renders)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from steer_frames import SIZE, box_visible

from mpcpush.output.video import default_follow
from mpcpush.sim.objects import OBJECT_BODY, PushedObject
from mpcpush.sim.render import VIEWS, FrameRenderer
from mpcpush.sim.scene import Scene


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene.humanoid(extra_bodies=[PushedObject().mjcf()])


def turned(scene: Scene, yaw: float) -> np.ndarray:
    """The scene's qpos with the robot and the box turned by ``yaw`` [rad] about the world
    origin (a push that has turned by ``yaw``)."""
    qpos = scene.data.qpos.copy()
    c, s = math.cos(yaw), math.sin(yaw)
    quat = np.zeros(4)
    for joint in range(scene.model.njnt):
        if scene.model.jnt_type[joint] != mujoco.mjtJoint.mjJNT_FREE:
            continue
        a = scene.model.jnt_qposadr[joint]
        x, y = qpos[a : a + 2]
        qpos[a : a + 2] = (c * x - s * y, s * x + c * y)
        turn = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
        mujoco.mju_mulQuat(quat, turn, qpos[a + 3 : a + 7])
        qpos[a + 3 : a + 7] = quat
    return qpos


def test_turn_camera_keeps_the_box_beside_the_robot(gl, scene):
    """After a 90 deg turn (robot and box turned about the origin), the ``turn`` camera sees the
    whole box beside the robot: the box's centre is >= 60 px right of the robot's in a 320 px
    frame, both inside it, and >= 95 % of the box's unoccluded pixels are drawn (measured: 81 px,
    100 %); the straight ``side`` camera, looking along +y, sees the box behind the robot
    (< 30 px apart; measured 0 px) and less than 60 % of it (measured 48 %)."""
    qpos = turned(scene, math.pi / 2)
    body = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
    follow = default_follow(scene.model)
    columns = {}
    for camera in ("turn", "side"):
        with FrameRenderer(scene.model, SIZE, follow, VIEWS[camera].camera) as r:
            r.render(qpos)
            data = mujoco.MjData(scene.model)
            data.qpos[:] = qpos
            mujoco.mj_forward(scene.model, data)
            pixels = r.project(np.vstack([data.subtree_com[follow[0]], data.xpos[body]]))
        assert np.all((pixels >= 0) & (pixels <= SIZE)), (camera, pixels)
        columns[camera] = pixels[1, 0] - pixels[0, 0]
    assert columns["turn"] >= 60.0, columns
    assert abs(columns["side"]) < 30.0, columns
    assert box_visible(scene.xml, "turn", qpos)[0] >= 0.95
    assert box_visible(scene.xml, "side", qpos)[0] < 0.6


def test_turn_camera_azimuth_follows_the_push():
    """The ``turn`` camera's azimuth is the ``side`` camera's 90 deg plus the heading from the
    robot (first point) to the object (last point): 90 deg straight ahead, 180 deg after a
    left turn of 90 deg, 45 deg after a right turn of 45 deg."""
    for box, azimuth in (((1.0, 0.0), 90.0), ((0.0, 1.0), 180.0), ((0.7, -0.7), 45.0)):
        camera = mujoco.MjvCamera()
        VIEWS["turn"].camera.place(camera, np.array([[0.0, 0.0, 0.7], [*box, 0.4]]), 45.0, 4 / 3)
        assert camera.azimuth == pytest.approx(azimuth, abs=1e-9)
        assert camera.lookat[:2] == pytest.approx(0.5 * np.array(box), abs=1e-9)
