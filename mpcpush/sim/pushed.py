"""The pushed object (a box sliding on the floor) and the hand force measured on it.

The object is a free box whose own friction applies against the floor and the palms: MuJoCo
combines the friction of two geoms by taking the larger one unless one has a higher
``priority`` (SIM-NOTES), so the box geom has ``priority="1"``. Its inertial frame is set
explicitly (MuJoCo 4 leaves ``ipos`` unset otherwise). A box of depth ``d`` pushed at height
``h`` with friction ``mu`` tips before it slides when ``h > d / (2 mu)``;
:meth:`PushedObject.check` refuses such a box.

The hand force of eqs (1) and (3) is the sum over both hands of the force they apply to the
object, measured by the wrist force sensors (:class:`HandForceSensor`); the palm-object
contact forces (:func:`palm_contact_force`) are its ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.lipm import GRAVITY
from mpcpush.scenario import positive_fields

OBJECT_BODY = "pushed_object"
OBJECT_GEOM = "pushed_object_geom"
PALM_GEOMS = ("left_palm", "right_palm")
HAND_SITES = ("left_hand", "right_hand")


@dataclass(frozen=True)
class PushedObject:
    """A box on the floor in front of the robot.

    Attributes:
        mass: [kg].
        friction: object-floor (and object-palm) Coulomb friction coefficient [-].
        depth: extent along x, the pushing direction [m].
        width: extent along y [m].
        height: extent along z [m].
        near_face: x of the face the palms push, at the start [m].
    """

    mass: float = 5.0
    friction: float = 0.3
    depth: float = 0.8
    width: float = 0.7
    height: float = 1.0
    near_face: float = 0.35

    def __post_init__(self) -> None:
        positive_fields(self, {"mass": "kg", "friction": "-", "depth": "m", "width": "m",
                               "height": "m"}, "object.")
        if not math.isfinite(self.near_face):
            raise ScenarioError("object.near_face", self.near_face, "must be finite [m]")

    @property
    def friction_force(self) -> float:
        """Coulomb force ``mu m g`` that a push must exceed to slide the object [N]."""
        return self.friction * self.mass * GRAVITY

    def tipping_height(self) -> float:
        """Push height above which the box tips before it slides, ``d / (2 mu)`` [m]."""
        return self.depth / (2.0 * self.friction)

    def check(self, push_height: float) -> None:
        """Refuse a box that the push at ``push_height`` [m] would tip or miss."""
        if push_height >= self.height:
            raise ScenarioError("object.height", self.height,
                                f"the palms push at {push_height:.3f} m, above the object")
        if push_height >= self.tipping_height():
            raise ScenarioError("object.depth", self.depth,
                                f"a push at {push_height:.3f} m tips it before it slides "
                                f"(needs depth > 2 mu h = {2 * self.friction * push_height:.3f} m)")

    def mjcf(self) -> str:
        """The ``<body>`` element of the box (free joint, explicit inertial, priority 1)."""
        d, w, h, m = self.depth, self.width, self.height, self.mass
        ixx, iyy, izz = (m / 12 * (w**2 + h**2), m / 12 * (d**2 + h**2), m / 12 * (d**2 + w**2))
        x = self.near_face + 0.5 * d
        return (
            f'<body name="{OBJECT_BODY}" pos="{x:.6g} 0 {0.5 * h:.6g}">'
            f'<freejoint name="{OBJECT_BODY}_joint"/>'
            f'<inertial pos="0 0 0" mass="{m:.6g}" diaginertia="{ixx:.6g} {iyy:.6g} {izz:.6g}"/>'
            f'<geom name="{OBJECT_GEOM}" type="box" size="{0.5 * d:.6g} {0.5 * w:.6g} {0.5 * h:.6g}" '
            f'friction="{self.friction:.6g} 0.005 0.0001" priority="1" contype="1" conaffinity="1" '
            'rgba="0.6 0.45 0.3 1"/></body>'
        )


class HandForceSensor:
    """The force the hands apply to the object, from the wrist force sensors (world, N).

    Each hand has a MuJoCo ``<force>`` sensor at its palm site: the force of the forearm on
    the hand link, in the site frame. Rotated to the world and with the hand link's own
    weight removed (as a calibrated wrist F/T sensor), it is the force the palm applies to
    what it touches, up to the hand's inertia (``m_hand a``, below 1 N here). The sensor
    values of a step are those of the last ``mj_step2``, so they can be read from the control
    callbacks that run between ``mj_step1`` and ``mj_step2``.
    """

    def __init__(self, model: mujoco.MjModel, hands: Sequence[str] = HAND_SITES) -> None:
        self._sensors, self._sites, self._weight = [], [], []
        for site in hands:
            sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{site}_force")
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
            if sensor < 0 or sid < 0:
                raise KeyError(f"HandForceSensor: no site {site!r} with a '{site}_force' sensor")
            body = int(model.site_bodyid[sid])
            self._sensors.append(int(model.sensor_adr[sensor]))
            self._sites.append(sid)
            self._weight.append(float(model.body_subtreemass[body]) * model.opt.gravity)

    def per_hand(self, data: mujoco.MjData) -> np.ndarray:
        """Force of each hand on the object (n_hands, 3), world frame [N]."""
        out = np.empty((len(self._sites), 3))
        for k, (adr, sid, weight) in enumerate(zip(self._sensors, self._sites, self._weight,
                                                   strict=True)):
            rot = data.site_xmat[sid].reshape(3, 3)
            out[k] = rot @ data.sensordata[adr:adr + 3] + weight
        return out

    def measure(self, data: mujoco.MjData) -> np.ndarray:
        """Total force of the hands on the object, world frame (x, y, z) [N]."""
        return self.per_hand(data).sum(axis=0)


def palm_contact_force(model: mujoco.MjModel, data: mujoco.MjData,
                       palms: Sequence[str] = PALM_GEOMS, object_geom: str = OBJECT_GEOM) -> np.ndarray:
    """Sum of the palm-object contact forces on the object, world frame [N].

    The ground truth of :class:`HandForceSensor`; valid only after ``mj_step``/``mj_step2``.
    """
    ids = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in palms}
    obj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, object_geom)
    f6, total = np.zeros(6), np.zeros(3)
    for i in range(data.ncon):
        c = data.contact[i]
        if {c.geom1, c.geom2} & ids and obj in (c.geom1, c.geom2):
            mujoco.mj_contactForce(model, data, i, f6)
            world = c.frame.reshape(3, 3).T @ f6[:3]
            total += world if c.geom2 == obj else -world  # the normal points from geom1 to geom2
    return total
