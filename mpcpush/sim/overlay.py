"""What a run's video shows besides the bodies: the ZMP, the support polygon, the COG ground
projection and the hand force drawn in the scene, and the time, the phase and a legend burned
into the frame.

:class:`RunMarks` reads them from a run's log arrays (plain arrays: ``t``, ``zmp``, ``com``, the
soles' ``left_foot``/``right_foot`` and their loads ``left_force_z``/``right_force_z``; a push's
``hand_force``, ``left_hand``/``right_hand`` and ``phase`` when present), so that the live video
and ``mpcpush render`` (from ``log.npz``) draw the same marks. :meth:`RunMarks.decorate` adds
them to a rendered ``mujoco.MjvScene`` as user geoms (after ``update_scene``, before
``render``); :meth:`RunMarks.caption` writes the text into the RGB frame (Pillow).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from PIL import ImageFont

from mpcpush.lipm.support import double_support_polygon
from mpcpush.sim.measurement import LOADED, moving_average

COLORS: dict[str, tuple[int, int, int]] = {"zmp": (230, 40, 40), "support": (40, 210, 80),
                                           "com": (40, 110, 255), "force": (255, 150, 0)}
"""RGB of each mark [0-255], in the scene and in the legend."""
FORCE_SCALE = 0.005
"""Length of the hand-force arrow per newton [m/N] (70 N: 0.35 m)."""
ARROW_LIFT = np.array([0.0, 0.0, 0.12])
"""The hand-force arrow is drawn this far above the palms, ending over them [m]."""
FLOOR_Z = 0.004
"""Height of the floor marks above the floor plane [m] (no z-fighting)."""
TEXT_HEIGHT = 0.045
"""Height of the text lines as a share of the frame height."""


@dataclass(frozen=True)
class FrameMarks:
    """The marks of one frame.

    Attributes:
        t: simulated time [s]. phase: the gait phase in words. zmp: measured ZMP (x, y) [m]
        (NaN in the air). com: measured COG (x, y, z) [m]. support: vertices (k, 2) of the
        loaded soles' hull [m] (none loaded: empty). force: total hand force (x, y, z) [N],
        its centred mean over :data:`~mpcpush.sim.measurement.FORCE_WINDOW` (as the figures
        show it), and origin: where it acts (the palms' middle) [m], ``None`` for runs without
        hands.
    """

    t: float
    phase: str
    zmp: np.ndarray
    com: np.ndarray
    support: np.ndarray
    force: np.ndarray | None = None
    origin: np.ndarray | None = None


class RunMarks:
    """The marks of every frame of a run, from its log ``arrays`` and its soles' size."""

    def __init__(self, arrays: Mapping[str, np.ndarray], sole: tuple[float, float],
                 phases: Sequence[str] = ()) -> None:
        """Args:
            arrays: the run's log channels (a ``log.npz`` or ``RunLog.arrays()``).
            sole: sole (length, width) [m].
            phases: the names of the log channel ``phase``'s codes (a push's
                :data:`mpcpush.control.pushing.PHASES`); without them (or that channel) the
                phase is named from the soles' loads.
        """
        self.phases = tuple(phases)
        self.t = np.asarray(arrays["t"], dtype=float)
        self.arrays = {k: np.asarray(arrays[k]) for k in
                       ("zmp", "com", "left_foot", "right_foot", "left_force_z", "right_force_z",
                        "hand_force", "left_hand", "right_hand", "phase") if k in arrays}
        if "hand_force" in self.arrays and len(self.t) > 1:
            self.arrays["hand_force"] = moving_average(self.arrays["hand_force"],
                                                       float(self.t[1] - self.t[0]))
        self.sole = (float(sole[0]), float(sole[1]))

    def at(self, t: float) -> FrameMarks:
        """The marks of the last log row at or before ``t`` [s]."""
        a = self.arrays
        i = int(np.clip(np.searchsorted(self.t, t + 1e-9) - 1, 0, len(self.t) - 1))
        loaded = {s: bool(a[f"{s}_force_z"][i] > LOADED) for s in ("left", "right")}
        feet = {s: a[f"{s}_foot"][i, :2] for s in ("left", "right")}
        length, width = self.sole
        if all(loaded.values()):
            support = double_support_polygon(feet["left"], feet["right"], length, width).vertices
        elif any(loaded.values()):
            x, y = feet["left" if loaded["left"] else "right"]
            support = np.array([[x - length / 2, y - width / 2], [x + length / 2, y - width / 2],
                                [x + length / 2, y + width / 2], [x - length / 2, y + width / 2]])
        else:
            support = np.zeros((0, 2))
        if "phase" in a and self.phases:
            phase = self.phases[int(a["phase"][i])]
        else:
            phase = "double support" if all(loaded.values()) else \
                f"single support ({'left' if loaded['left'] else 'right'})" if any(loaded.values()) \
                else "no sole loaded"
        force = origin = None
        if "hand_force" in a and "left_hand" in a:
            force = np.asarray(a["hand_force"][i], dtype=float)
            origin = 0.5 * (a["left_hand"][i] + a["right_hand"][i])
        return FrameMarks(float(t), phase, np.asarray(a["zmp"][i], dtype=float),
                          np.asarray(a["com"][i], dtype=float), np.asarray(support, dtype=float),
                          force, origin)

    def decorate(self, scene: mujoco.MjvScene, t: float) -> FrameMarks:
        """Add the marks at ``t`` [s] to ``scene`` as user geoms; return them."""
        marks = self.at(t)
        rgba = {k: np.array([*(c / 255 for c in v), 1.0], dtype=np.float32) for k, v in COLORS.items()}
        support = marks.support
        for k in range(len(support)):
            a, b = support[k], support[(k + 1) % len(support)]
            _connector(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.008, (*a, FLOOR_Z), (*b, FLOOR_Z),
                       rgba["support"])
        if np.all(np.isfinite(marks.zmp)):
            _disc(scene, (*marks.zmp, FLOOR_Z + 0.002), 0.03, rgba["zmp"])
        _disc(scene, (*marks.com[:2], FLOOR_Z + 0.001), 0.04, rgba["com"])
        _connector(scene, mujoco.mjtGeom.mjGEOM_LINE, 2.0, (*marks.com[:2], FLOOR_Z), marks.com,
                   rgba["com"])
        if marks.force is not None and marks.origin is not None and np.linalg.norm(marks.force) > 1.0:
            head = marks.origin + ARROW_LIFT  # above the forearms, its head over the palms
            _connector(scene, mujoco.mjtGeom.mjGEOM_ARROW, 0.012, head - FORCE_SCALE * marks.force,
                       head, rgba["force"])
        return marks

    def caption(self, frame: np.ndarray, marks: FrameMarks,
                project: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        """Burn the time, the phase, the hand force and the legend into ``frame`` (h, w, 3),
        and a ring around the ZMP where ``project`` (world points (n, 3) [m] -> pixels (n, 2))
        puts it, seen even through a sole."""
        from PIL import Image, ImageDraw  # the video extra

        height = frame.shape[0]
        size = max(10, round(TEXT_HEIGHT * height))
        font = _font(size)
        top = f"t = {marks.t:5.2f} s   {marks.phase}"
        if marks.force is not None:
            top += f"   hand force f_x = {marks.force[0]:5.1f} N"  # its FORCE_WINDOW mean
        band = round(1.5 * size)
        frame[:band] //= 3  # a dark band behind the text
        frame[height - band:] //= 3
        image = Image.fromarray(frame)
        draw = ImageDraw.Draw(image)
        draw.text((round(0.3 * size), round(0.2 * size)), top, fill=(255, 255, 255), font=font)
        x = round(0.3 * size)
        y = height - band + round(0.2 * size)
        names = {"zmp": "ZMP", "support": "support polygon", "com": "COG (floor)", "force": "hand force"}
        for key, name in names.items():
            if key == "force" and marks.force is None:
                continue
            draw.rectangle((x, y + size // 4, x + size // 2, y + 3 * size // 4), fill=COLORS[key])
            x += size // 2 + size // 4
            draw.text((x, y), name, fill=(255, 255, 255), font=font)
            x += round(draw.textlength(name, font=font)) + size
        if project is not None and np.all(np.isfinite(marks.zmp)):
            (u, v), = project(np.array([[*marks.zmp, FLOOR_Z]]))
            r = max(4, size // 3)
            draw.ellipse((u - r, v - r, u + r, v + r), outline=COLORS["zmp"], width=2)
        frame[:] = np.asarray(image)


def _font(size: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    from PIL import ImageFont  # the video extra

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: the fixed bitmap font
        return ImageFont.load_default()


def _geom(scene: mujoco.MjvScene) -> mujoco.MjvGeom | None:
    if scene.ngeom >= scene.maxgeom:
        return None  # the scene is full: the mark is left out rather than failing the video
    geom = scene.geoms[scene.ngeom]
    scene.ngeom += 1
    return geom


def _connector(scene: mujoco.MjvScene, kind: int, width: float, start: object, end: object,
               rgba: np.ndarray) -> None:
    geom = _geom(scene)
    if geom is None:
        return
    mujoco.mjv_initGeom(geom, kind, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
    mujoco.mjv_connector(geom, kind, width, np.asarray(start, dtype=float), np.asarray(end, dtype=float))


def _disc(scene: mujoco.MjvScene, pos: object, radius: float, rgba: np.ndarray) -> None:
    geom = _geom(scene)
    if geom is None:
        return
    mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CYLINDER, np.array([radius, radius, 0.002]),
                        np.asarray(pos, dtype=float), np.eye(3).ravel(), rgba)
