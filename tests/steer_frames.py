"""How much of the pushed box a video camera shows (tests of the ``turn`` camera,
docs/steering.md): the pixels the box changes in the full scene against those it changes in
the scene of the floor and the box alone."""

from __future__ import annotations

import mujoco
import numpy as np

from mpcpush.output.video import default_follow
from mpcpush.sim.objects import OBJECT_GEOM
from mpcpush.sim.render import VIEWS, FrameRenderer
from mpcpush.sim.scene import Scene

SIZE = (320, 240)


def _model(xml: str, hide: tuple[str, ...], keep: tuple[str, ...] | None) -> mujoco.MjModel:
    """The scene of ``xml`` with the geoms named in ``hide``, and all but those in ``keep``,
    drawn transparent."""
    m = Scene.from_xml(xml).model
    for i in range(m.ngeom):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i)
        if name in hide or (keep is not None and name not in keep):
            m.geom_rgba[i, 3] = 0.0
    return m


def box_visible(xml: str, camera: str, qpos: np.ndarray) -> np.ndarray:
    """The share of the box's unoccluded pixels that ``camera`` (a :data:`VIEWS` name) draws,
    for each row of ``qpos`` (n, nq) [-], 0 when the box is out of the frame."""
    rows = np.atleast_2d(qpos)
    view = VIEWS[camera].camera
    counts = []
    for keep in (None, ("floor", OBJECT_GEOM)):
        with_box, without = _model(xml, (), keep), _model(xml, (OBJECT_GEOM,), keep)
        follow = default_follow(with_box)
        with FrameRenderer(with_box, SIZE, follow, view) as a, \
                FrameRenderer(without, SIZE, follow, view) as b:
            counts.append([int((np.abs(a.render(q).astype(int) - b.render(q).astype(int))
                                .max(axis=2) > 0).sum()) for q in rows])
    seen, alone = np.array(counts, dtype=float)
    return np.where(alone > 0, seen / np.maximum(alone, 1.0), 0.0)
