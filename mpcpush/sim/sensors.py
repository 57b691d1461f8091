"""Sensors of the plant: whole-body COM, floor reaction and measured ZMP, wrist force sensors.

The measured ZMP is the centre of pressure of the floor reaction: the point of the floor plane
``z = 0`` about which the floor's forces on the robot have no horizontal moment. MuJoCo applies
each contact force ``w_i`` at its contact point ``p_i``, half-way into the penetration (0.03 to
0.6 mm below the floor here), so the horizontal forces have a moment about the floor too::

    zmp_x = sum(x_i w_zi - z_i w_xi) / sum(w_zi),   zmp_y = sum(y_i w_zi - z_i w_yi) / sum(w_zi)

(:func:`floor_zmp`; neglecting the ``z_i`` terms moves it by up to 0.12 mm on the default push).
Two sensors compute the same floor reaction: :class:`FloorWrenchSensor` reads the scene's
MuJoCo ``<contact>`` sensors (:func:`models.mjcf.floor_sensors`, summed in C at every step),
:class:`FloorContactSensor` loops over the contacts in Python (any scene); :func:`floor_sensor`
picks the first the scene allows. Contact forces come from ``mj_contactForce`` (contact frame)
rotated to the world by ``contact.frame``; the normal points from geom1 to geom2, so the force
on the robot is ``+f`` when the robot is geom2 and ``-f`` when geom1.

The hand force of eqs (1) and (3) is the sum over both hands of the force they apply to the
object, measured by the wrist force sensors (:class:`HandForceSensor`); the palm-object contact
forces (:func:`palm_contact_force`) are its ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np
from numpy.lib.stride_tricks import as_strided

from mpcpush.errors import ModelError
from mpcpush.models.mjcf import FLOOR_CONTACT, FOOT_CONTACT
from mpcpush.models.profile import FOOT_FRAMES, HAND_FRAMES
from mpcpush.sim.measurement import FloorReaction

PALM_GEOMS = ("left_palm", "right_palm")
"""Palm contact geoms of the hands."""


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
        tx = ty = tz = sx = sy = -0.0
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
            px, py, pz = pos[i]
            tx, ty, tz = tx + wx, ty + wy, tz + wz
            sx, sy = sx + (px * wz - pz * wx), sy + (py * wz - pz * wy)
            if slot >= 0:
                acc = foot[slot]
                acc[0] += wz
                acc[1] += px * wz
                acc[2] += py * wz
                acc[3] += 1
            n += 1
        (left, _, _, n_left), (right, _, _, n_right) = foot
        force = np.array((tx, ty, tz)) if n else np.zeros(3)
        return FloorReaction(force, floor_zmp(sx, sy, tz, n), left if n_left else 0.0,
                             right if n_right else 0.0, n)


def floor_zmp(sx: float, sy: float, fz: float, n: int) -> np.ndarray:
    """The centre of pressure on the floor plane (x, y) [m] from its moment numerators
    ``sx = sum(x_i w_zi - z_i w_xi)``, ``sy = sum(y_i w_zi - z_i w_yi)`` [N m] and the vertical
    force ``fz`` [N] of ``n`` contacts; NaN without contact (or a vertical force below 1e-6 N)."""
    return np.array((sx / fz, sy / fz) if n and fz > 1e-6 else (math.nan, math.nan))


class FloorWrenchSensor:
    """The floor reaction from the scene's MuJoCo ``<contact>`` sensors (one ``sensordata`` slice).

    :data:`~models.mjcf.FLOOR_CONTACT` gives the number of robot-floor contacts, their net force
    and its torque about their force-weighted centroid ``p``, from which the centre of pressure
    follows (moment about the world origin ``tau + p x f``); one
    :data:`~models.mjcf.FOOT_CONTACT` sensor per foot gives its net force. MuJoCo sums the forces
    as :class:`FloorContactSensor` does (contact order, the same rotation): the forces are the
    same bits, the ZMP the same to rounding (1e-12 m). (Contact torques, zero with the scene's
    three-dimensional contacts, would enter the sensor's moment and not the loop's.)
    """

    def __init__(self, model: mujoco.MjModel, root_body: int, feet: tuple[str, str]) -> None:
        """Args: as :class:`FloorContactSensor` (the sensors must cover exactly these bodies)."""
        robot, *soles = self._sensors(model, root_body, feet)
        if robot is None or None in soles:
            raise ModelError("FloorWrenchSensor: the scene has no floor contact sensors of this "
                             f"robot ({FLOOR_CONTACT!r}, one per foot {list(feet)})")
        adr = [int(model.sensor_adr[i]) for i in (robot, *soles)]
        lo = min(adr)
        self._span = (lo, max(int(model.sensor_adr[i] + model.sensor_dim[i]) for i in (robot, *soles)))
        # offsets in the slice: found, force, torque, pos of the robot; found and force z per foot
        self._at = (adr[0] - lo, adr[1] - lo, adr[2] - lo)
        self._view: np.ndarray | None = None
        self._data: mujoco.MjData | None = None

    @staticmethod
    def _sensors(model: mujoco.MjModel, root_body: int,
                 feet: tuple[str, str]) -> tuple[int | None, int | None, int | None]:
        """Sensor ids of the robot and of each foot, ``None`` where the scene has none that fits."""
        condata = mujoco.mjtConDataField
        bits = [1 << int(f) for f in (condata.mjCONDATA_FOUND, condata.mjCONDATA_FORCE,
                                      condata.mjCONDATA_TORQUE, condata.mjCONDATA_POS)]
        robot = _floor_sensor(model, FLOOR_CONTACT, sum(bits), mujoco.mjtObj.mjOBJ_XBODY, root_body)
        left, right = FloorWrenchSensor.foot_sensors(model, feet)
        return robot, left, right

    @staticmethod
    def foot_sensors(model: mujoco.MjModel, feet: tuple[str, str]) -> tuple[int | None, int | None]:
        """Sensor ids of the left and right foot's :data:`~models.mjcf.FOOT_CONTACT` sensors
        (``found force``: the floor's net force on the foot body, world axes, after the count),
        ``None`` where the scene has none that fits."""
        condata = mujoco.mjtConDataField
        spec = (1 << int(condata.mjCONDATA_FOUND)) + (1 << int(condata.mjCONDATA_FORCE))
        left, right = (_floor_sensor(model, FOOT_CONTACT.format(frame=frame), spec, mujoco.mjtObj.mjOBJ_BODY,
                                     mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body))
                       for frame, body in zip(FOOT_FRAMES, feet, strict=True))
        return left, right

    @classmethod
    def present(cls, model: mujoco.MjModel, root_body: int, feet: tuple[str, str]) -> bool:
        """Whether ``model`` has the floor contact sensors of this robot and these feet."""
        return None not in cls._sensors(model, root_body, feet)

    def measure(self, data: mujoco.MjData) -> FloorReaction:
        """Floor reaction held by the sensors of ``data`` (those of the last ``mj_step2`` or
        ``mj_forward``)."""
        if data is not self._data:  # a view on this data's sensordata (its memory is fixed)
            self._data, self._view = data, data.sensordata[self._span[0]:self._span[1]]
        assert self._view is not None
        s = self._view.tolist()
        r, left, right = self._at
        n = int(s[r])
        fx, fy, fz, tx, ty, _, px, py, pz = s[r + 1:r + 10]
        force = np.array((fx, fy, fz)) if n else np.zeros(3)
        # moment about the origin: tau + p x f; its numerators on the floor plane
        sx = px * fz - pz * fx - ty
        sy = py * fz - pz * fy + tx
        return FloorReaction(force, floor_zmp(sx, sy, fz, n), s[left + 3] if s[left] else 0.0,
                             s[right + 3] if s[right] else 0.0, n)


def _floor_sensor(model: mujoco.MjModel, name: str, spec: int, objtype: int, objid: int) -> int | None:
    """The id of the ``<contact>`` sensor ``name`` if it is the floor's (``geom1``) against
    the object ``objtype``/``objid`` with the data fields ``spec`` and ``reduce="netforce"``."""
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    ok = (i >= 0 and model.sensor_type[i] == mujoco.mjtSensor.mjSENS_CONTACT
          and int(model.sensor_intprm[i, 0]) == spec
          and int(model.sensor_intprm[i, 1]) == 3  # reduce="netforce"
          and model.sensor_objtype[i] == mujoco.mjtObj.mjOBJ_GEOM and model.sensor_objid[i] == floor
          and model.sensor_reftype[i] == objtype and model.sensor_refid[i] == objid)
    return i if ok else None


def floor_sensor(model: mujoco.MjModel, root_body: int,
                 feet: tuple[str, str]) -> FloorWrenchSensor | FloorContactSensor:
    """The floor reaction sensor of a scene: :class:`FloorWrenchSensor` if it has the MuJoCo
    contact sensors, else :class:`FloorContactSensor`."""
    if FloorWrenchSensor.present(model, root_body, feet):
        return FloorWrenchSensor(model, root_body, feet)
    return FloorContactSensor(model, root_body, feet)


class HandForceSensor:
    """The force the hands apply to the object, from the wrist force sensors (world, N).

    Each hand has a MuJoCo ``<force>`` sensor at its palm site: the force of the forearm on
    the hand link, in the site frame. Rotated to the world and with the hand link's own
    weight removed (as a calibrated wrist F/T sensor), it is the force the palm applies to
    what it touches, up to the hand's inertia (``m_hand a``, below 1 N here). The sensor
    values are those of the last ``mj_step2``, so they can be read after ``mj_step1``.
    """

    def __init__(self, model: mujoco.MjModel, hands: Sequence[str] = HAND_FRAMES) -> None:
        sensors: list[int] = []
        sites: list[int] = []
        weights: list[np.ndarray] = []
        for site in hands:
            sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{site}_force")
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
            if sensor < 0 or sid < 0:
                raise ModelError(f"HandForceSensor: no site {site!r} with a '{site}_force' sensor")
            body = int(model.site_bodyid[sid])
            adr = int(model.sensor_adr[sensor])
            sensors += range(adr, adr + 3)
            sites.append(sid)
            weights.append(float(model.body_subtreemass[body]) * model.opt.gravity)
        self._sensors, self._sites = np.array(sensors), np.array(sites)
        self._weight = np.array(weights)
        self._data: mujoco.MjData | None = None
        self._strided: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @staticmethod
    def present(model: mujoco.MjModel, hands: Sequence[str] = HAND_FRAMES) -> bool:
        """Whether ``model`` has every hand site and its force sensor."""
        return all(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{h}_force") >= 0
                   and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, h) >= 0 for h in hands)

    def per_hand(self, data: mujoco.MjData) -> np.ndarray:
        """Force of each hand on the object (n_hands, 3), world frame [N]: the site rotation
        times the sensor value plus the hand's weight, ``R_k f_k + m_k g``, for all hands in one
        stacked product (the same BLAS products, the same bits as one hand at a time)."""
        n = len(self._sites)
        rot = data.site_xmat[self._sites].reshape(n, 3, 3)
        force = data.sensordata[self._sensors].reshape(n, 3, 1)
        return (rot @ force)[:, :, 0] + self._weight

    def measure(self, data: mujoco.MjData) -> np.ndarray:
        """Total force of the hands on the object, world frame (x, y, z) [N].

        For two hands (whose sites and sensors ``data`` stores in increasing order) the product
        runs on strided views of ``data``'s buffers bound on the first call, into a buffer: the
        same product and sums as :meth:`per_hand` without its gathers.
        """
        if data is not self._data:
            self._data, self._strided = data, self._bind(data)
        if self._strided is None:
            return self.per_hand(data).sum(axis=0)
        rot, force, out = self._strided
        np.matmul(rot, force, out=out)
        hands = out[:, :, 0] + self._weight
        return hands[0] + hands[1]  # = hands.sum(axis=0), the same additions

    def _bind(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        if len(self._sites) != 2:
            return None
        (s0, s1), adr = self._sites.tolist(), self._sensors.tolist()
        if not (s1 > s0 and adr[3] > adr[0]):
            return None
        xmat, values = data.site_xmat, data.sensordata
        rot = as_strided(xmat[s0:], (2, 3, 3), ((s1 - s0) * xmat.strides[0], 24, 8), writeable=False)
        force = as_strided(values[adr[0]:], (2, 3, 1), ((adr[3] - adr[0]) * 8, 8, 8), writeable=False)
        return rot, force, np.empty((2, 3, 1))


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
