"""Sensors of the plant: whole-body COM, floor reaction and measured ZMP, wrist force sensors.

The ZMP is the centre of pressure of the floor contacts of the robot: on a flat floor at
``z = 0`` the tangential contact forces have no horizontal moment about a floor point, so
``p_zmp = sum(p_i f_zi) / sum(f_zi)`` exactly. Contact forces come from ``mj_contactForce``
(contact frame) rotated to the world by ``contact.frame``; the normal points from geom1 to
geom2, so the force on the robot is ``+f`` when the robot is geom2 and ``-f`` when geom1.

The hand force of eqs (1) and (3) is the sum over both hands of the force they apply to the
object, measured by the wrist force sensors (:class:`HandForceSensor`); the palm-object contact
forces (:func:`palm_contact_force`) are its ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from mpcpush.errors import ModelError
from mpcpush.sim.measurement import FloorReaction

PALM_GEOMS = ("left_palm", "right_palm")
"""Palm contact geoms of the hands."""
HAND_SITES = ("left_hand", "right_hand")
"""Palm frames (sites) of the hands, each with a ``<force>`` sensor named ``{site}_force``."""


def measured_com(model: mujoco.MjModel, data: mujoco.MjData,
                 root_body: int) -> tuple[np.ndarray, np.ndarray]:
    """COM position [m] and velocity [m/s] of the subtree of ``root_body`` (world frame).

    Needs the position and velocity stages of the current state (``mj_step1`` or
    ``mj_forward``); calls ``mj_subtreeVel``.
    """
    mujoco.mj_subtreeVel(model, data)
    return data.subtree_com[root_body].copy(), data.subtree_linvel[root_body].copy()


class FloorContactSensor:
    """Sums robot-floor contact forces; reports the measured ZMP and each foot's load."""

    def __init__(self, model: mujoco.MjModel, root_body: int, feet: tuple[str, str],
                 floor_geom: str = "floor") -> None:
        """Args:
            model: compiled model.
            root_body: root body of the robot (its subtree is the robot).
            feet: the left and right foot body names.
            floor_geom: name of the floor geom.
        """
        self.floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, floor_geom)
        if self.floor < 0:
            raise ModelError(f"FloorContactSensor: no geom named {floor_geom!r}")
        robot = {root_body}
        for b in range(model.nbody):
            if int(model.body_parentid[b]) in robot and b != 0:
                robot.add(b)
        self._robot_geom = np.isin(model.geom_bodyid, sorted(robot))
        self._foot_of_body: dict[int, str] = {}
        for name, body in zip(("left", "right"), feet, strict=True):
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
            if i < 0:
                raise ModelError(f"FloorContactSensor: no body named {body!r} ({name} foot)")
            self._foot_of_body[i] = name
        slot = {body: k for k, body in enumerate(self._foot_of_body)}
        # per geom: None off the robot, else the index of its foot in _foot_of_body (-1: no foot)
        self._slot: list[int | None] = [
            slot.get(int(model.geom_bodyid[g]), -1) if self._robot_geom[g] else None
            for g in range(model.ngeom)]
        self._model = model
        self._f6 = np.zeros(6)

    def measure(self, data: mujoco.MjData) -> FloorReaction:
        """Floor reaction of the contacts in ``data`` (consistent after ``mj_step``/``mj_step2``).

        One pass over the contacts in plain floats (sums in contact order, as numpy's reductions
        over so few terms): a tick's handful of contacts costs less than the numpy calls would.
        """
        model, f6, floor, slots = self._model, self._f6, self.floor, self._slot
        contact = data.contact
        # -0.0 + x == x: every sum starts exactly at its first term, as numpy's do
        tx = ty = tz = mx = my = -0.0
        foot = [[-0.0, -0.0, -0.0, 0] for _ in self._foot_of_body]  # fz, x fz, y fz, contacts
        n = 0
        frames: list[list[float]] = []
        pos: list[list[float]] = []
        for i, (g1, g2) in enumerate(zip(contact.geom1.tolist(), contact.geom2.tolist(), strict=True)):
            if g1 == floor and slots[g2] is not None:
                sign, slot = 1.0, slots[g2]
            elif g2 == floor and slots[g1] is not None:
                sign, slot = -1.0, slots[g1]
            else:
                continue
            if not frames:
                frames, pos = contact.frame.tolist(), contact.pos.tolist()
            mujoco.mj_contactForce(model, data, i, f6)
            fn, f1, f2 = f6.tolist()[:3]
            r0, r1, r2, r3, r4, r5, r6, r7, r8 = frames[i]  # rows: normal, tangents
            wx = sign * (r0 * fn + r3 * f1 + r6 * f2)  # world = frame^T f
            wy = sign * (r1 * fn + r4 * f1 + r7 * f2)
            wz = sign * (r2 * fn + r5 * f1 + r8 * f2)
            px, py = pos[i][0], pos[i][1]
            tx, ty, tz = tx + wx, ty + wy, tz + wz
            mx, my = mx + px * wz, my + py * wz
            if slot >= 0:
                acc = foot[slot]
                acc[0] += wz
                acc[1] += px * wz
                acc[2] += py * wz
                acc[3] += 1
            n += 1
        (left, _, _, n_left), (right, _, _, n_right) = foot
        zmp = np.array((mx / tz, my / tz) if n and tz > 1e-6 else (math.nan, math.nan))
        force = np.array((tx, ty, tz)) if n else np.zeros(3)
        return FloorReaction(force, zmp, left if n_left else 0.0, right if n_right else 0.0, n)


class HandForceSensor:
    """The force the hands apply to the object, from the wrist force sensors (world, N).

    Each hand has a MuJoCo ``<force>`` sensor at its palm site: the force of the forearm on
    the hand link, in the site frame. Rotated to the world and with the hand link's own
    weight removed (as a calibrated wrist F/T sensor), it is the force the palm applies to
    what it touches, up to the hand's inertia (``m_hand a``, below 1 N here). The sensor
    values are those of the last ``mj_step2``, so they can be read after ``mj_step1``.
    """

    def __init__(self, model: mujoco.MjModel, hands: Sequence[str] = HAND_SITES) -> None:
        self._sensors, self._sites, self._weight = [], [], []
        for site in hands:
            sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{site}_force")
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
            if sensor < 0 or sid < 0:
                raise ModelError(f"HandForceSensor: no site {site!r} with a '{site}_force' sensor")
            body = int(model.site_bodyid[sid])
            self._sensors.append(int(model.sensor_adr[sensor]))
            self._sites.append(sid)
            self._weight.append(float(model.body_subtreemass[body]) * model.opt.gravity)

    @staticmethod
    def present(model: mujoco.MjModel, hands: Sequence[str] = HAND_SITES) -> bool:
        """Whether ``model`` has every hand site and its force sensor."""
        return all(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{h}_force") >= 0
                   and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, h) >= 0 for h in hands)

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


def palm_contact_force(model: mujoco.MjModel, data: mujoco.MjData, object_geom: str,
                       palms: Sequence[str] = PALM_GEOMS) -> np.ndarray:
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


def sole_corners(data: mujoco.MjData, site: int, length: float, width: float) -> np.ndarray:
    """World (x, y) of the four corners (4, 2) of a sole of ``length`` x ``width`` [m] at ``site``."""
    rot = data.site_xmat[site].reshape(3, 3)
    hl, hw = 0.5 * length, 0.5 * width
    local = np.array([[hl, hw, 0.0], [-hl, hw, 0.0], [-hl, -hw, 0.0], [hl, -hw, 0.0]])
    return (data.site_xpos[site] + local @ rot.T)[:, :2]
