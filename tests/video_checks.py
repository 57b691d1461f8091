"""What the video tests check in decoded frames: the robot and the object stand out from the
empty scene (floor only) rendered at the same qpos, and a floor-only corner does not."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from mpcpush.output.video import default_follow
from mpcpush.sim.objects import OBJECT_GEOM
from mpcpush.sim.render import FrameRenderer
from mpcpush.sim.scene import Scene

SHOWN = ("torso", "head", OBJECT_GEOM)
"""Geoms that must be visible: the robot's torso and head, the pushed box."""


def decode(path: Path) -> np.ndarray:
    """Every frame of an MP4, (n, height, width, 3) uint8."""
    import imageio.v3 as iio

    return iio.imread(path, plugin="FFMPEG")


def contrast(xml: str, size: tuple[int, int], frames: np.ndarray, qpos: np.ndarray,
             names: tuple[str, ...] = SHOWN) -> tuple[np.ndarray, np.ndarray]:
    """Mean absolute difference [levels of 255] of ``frames`` to the floor-only scene at the
    same ``qpos`` rows: around each named geom's projected centre (a square of width / 70
    px), per frame and geom; and in the bottom-right corner (floor only), per frame."""
    model = Scene.from_xml(xml).model
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    model.geom_rgba[np.arange(model.ngeom) != floor, 3] = 0.0
    geoms = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in names]
    half = max(2, size[0] // 140)
    data = mujoco.MjData(model)
    shown, corner = np.zeros((len(frames), len(names))), np.zeros(len(frames))
    with FrameRenderer(model, size, default_follow(model)) as empty:
        for k, (frame, q) in enumerate(zip(frames, qpos, strict=True)):
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            diff = np.abs(frame.astype(int) - empty.render(q).astype(int)).mean(axis=2)
            for j, (col, row) in enumerate(empty.project(data.geom_xpos[geoms])):
                c, r = round(col), round(row)
                shown[k, j] = diff[r - half:r + half + 1, c - half:c + half + 1].mean()
            corner[k] = diff[-size[1] // 24:, -size[0] // 10:].mean()
    return shown, corner


def logged_state_matches(xml: str, log: dict[str, np.ndarray], dt: float) -> float:
    """Largest distance [m] between the COG of each ``qpos_video`` row (the root body's subtree,
    by ``mj_forward``) and the measured COG logged at its instant ``t_video`` (the next control
    step measures the state a hook saw); raises if a frame instant is not on the control grid."""
    model = Scene.from_xml(xml).model
    data = mujoco.MjData(model)
    root = default_follow(model)[0]
    rows = np.rint(log["t_video"] / dt).astype(int)
    assert np.allclose(rows * dt, log["t_video"], atol=1e-9)
    err = 0.0
    for q, i in zip(log["qpos_video"], rows, strict=True):
        if i < len(log["com"]):
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            err = max(err, float(np.abs(data.subtree_com[root] - log["com"][i]).max()))
    return err
