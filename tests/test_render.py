"""Offscreen frames of the scene: the rendering check, the side camera, frames from qpos alone."""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from mpcpush.errors import ScenarioError
from mpcpush.output.video import default_follow
from mpcpush.sim.objects import OBJECT_GEOM, PushedObject
from mpcpush.sim.render import FrameRenderer, RenderSettings
from mpcpush.sim.scene import Scene

SMALL = (320, 240)


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene.humanoid(extra_bodies=[PushedObject().mjcf()])


def hidden(scene: Scene, keep: tuple[str, ...]) -> mujoco.MjModel:
    """A copy of the scene's model where only the geoms named in ``keep`` are drawn (alpha 0)."""
    model = Scene.from_xml(scene.xml).model
    for i in range(model.ngeom):
        if mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, i) not in keep:
            model.geom_rgba[i, 3] = 0.0
    return model


def test_projection_bounds_the_drawn_box(gl, scene):
    """The box's 8 corners, projected, bound the pixels the box changes (to 1 px)."""
    geom = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_GEOM, OBJECT_GEOM)
    follow = default_follow(scene.model)
    with FrameRenderer(hidden(scene, ("floor",)), SMALL, follow) as empty, \
            FrameRenderer(hidden(scene, ("floor", OBJECT_GEOM)), SMALL, follow) as box:
        floor = empty.render(scene.data.qpos).astype(int)
        drawn = np.abs(box.render(scene.data.qpos).astype(int) - floor).max(axis=2) > 0
        signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)])
        corners = scene.data.geom_xpos[geom] + (signs * scene.model.geom_size[geom]) @ \
            scene.data.geom_xmat[geom].reshape(3, 3).T
        pixels = box.project(corners)
    rows, cols = np.nonzero(drawn)
    assert np.allclose([cols.min(), rows.min()], pixels.min(axis=0), atol=1.0)
    assert np.allclose([cols.max() + 1, rows.max() + 1], pixels.max(axis=0), atol=1.0)


def test_frame_is_a_function_of_qpos(gl, scene):
    """A frame depends on qpos alone: the same qpos gives the same bits, in another renderer and
    after rendering another pose; another pose gives another frame."""
    home = scene.data.qpos.copy()
    moved = home.copy()
    moved[0] += 0.2
    follow = default_follow(scene.model)
    with FrameRenderer(scene.model, SMALL, follow) as first, \
            FrameRenderer(scene.model, SMALL, follow) as second:
        a = first.render(home).copy()
        b = first.render(moved).copy()
        c = first.render(home).copy()
        d = second.render(home).copy()
    assert np.array_equal(a, c) and np.array_equal(a, d)
    assert not np.array_equal(a, b)


def test_rendering_leaves_the_simulation_untouched(gl):
    """Rendering every step from the simulation's data changes none of its state (bitwise)."""
    runs = []
    for render in (False, True):
        scene = Scene.humanoid(extra_bodies=[PushedObject().mjcf()])
        with FrameRenderer(scene.model, (64, 48), default_follow(scene.model)) as renderer:
            for _ in range(20):
                mujoco.mj_step(scene.model, scene.data)
                if render:
                    renderer.render(scene.data.qpos)
        runs.append(np.concatenate([scene.data.qpos, scene.data.qvel, scene.data.sensordata]))
    assert np.array_equal(runs[0], runs[1])


def test_default_settings_are_the_cheap_ones(gl, scene):
    """The default frame is the one with shadows, reflections, skybox and haze off, and differs
    from the full-effects frame."""
    frames = []
    for settings in (None, RenderSettings(), RenderSettings.full()):
        with FrameRenderer(scene.model, SMALL, default_follow(scene.model), settings=settings) as r:
            frames.append(r.render(scene.data.qpos).copy())
    assert np.array_equal(frames[0], frames[1])
    assert not np.array_equal(frames[0], frames[2])


def test_size_beyond_the_offscreen_buffer_is_refused(scene):
    """A frame larger than the scene's offscreen buffer (1280x720) is refused before rendering."""
    with pytest.raises(ScenarioError, match=r"video_size='1920x1080'.*1280x720"):
        FrameRenderer(scene.model, (1920, 1080))


# no display; and no PYOPENGL_PLATFORM, which mujoco's EGL backend set in this process
CLEAN = {"DISPLAY": None, "WAYLAND_DISPLAY": None, "PYOPENGL_PLATFORM": None}


@pytest.mark.parametrize(("env", "expected"), [
    ({"MUJOCO_GL": "egl", "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json"},
     "MUJOCO_GL='egl': offscreen rendering failed (Cannot initialize a EGL device display"),
    ({"MUJOCO_GL": "osmesa"}, "MUJOCO_GL='osmesa': offscreen rendering failed"),
    ({"MUJOCO_GL": "glfw"}, "MUJOCO_GL='glfw': offscreen rendering failed"),
])
def test_rendering_error_names_what_is_missing(env, expected):
    """Without a working backend (EGL without a driver, OSMesa not installed, GLFW without a
    display) the check raises one line naming the backend and how to get one."""
    if env["MUJOCO_GL"] == "osmesa" and ctypes.util.find_library("OSMesa"):
        pytest.skip("libOSMesa is installed here")
    environ = {k: v for k, v in (os.environ | CLEAN | env).items() if v is not None}
    code = ("from mpcpush.errors import MpcpushError\n"
            "from mpcpush.sim.render import check_rendering\n"
            "try:\n    check_rendering()\nexcept MpcpushError as exc:\n"
            "    print(exc)\n    raise SystemExit(2)\n")
    run = subprocess.run([sys.executable, "-c", code], env=environ, capture_output=True,
                         text=True, timeout=60)
    if run.returncode == 0:
        pytest.skip(f"{env} renders here")
    assert run.returncode == 2, run.stderr
    lines = run.stdout.splitlines()
    assert len(lines) == 1 and lines[0].startswith(expected)
    assert "apt install" in lines[0] or "MUJOCO_GL=egl" in lines[0]
