"""Measured contact states: what the contact solver reports on the soles and the palms.

:class:`ContactRecorder` is a hook of the closed loop (:data:`~mpcpush.loop.closed_loop.Hook`):
after every control step it reads the MuJoCo data, never writes it, and records one row of
:data:`CONTACT_CHANNELS` (described in :data:`~mpcpush.loop.log.CHANNELS`): the floor's force
on each sole, the force of each palm on the object (``mj_contactForce`` over the contacts of
the foot bodies with the floor and of the palm geoms with the object, rotated to the world by
``contact.frame``; the normal points from geom1 to geom2), the pose of each sole frame and of
the object. After ``mj_step2`` the contacts, their forces and the kinematics are all those of
the state the physics step started from: with one MuJoCo step per control step (500 Hz, the
default) that is the state of the log row itself, at ``t``; with ``control_every`` = k steps,
of the control step's last physics step, at ``t + (k - 1) 2 ms``.

The contact states the metrics read (:mod:`mpcpush.jobs.metrics`, ``docs/metrics.md``):

- a sole is **loaded** when the floor's normal (vertical) force on it is at least
  :data:`LOADED` [N]; **single support** is every row, from :data:`SETTLE` on, in which a sole
  is not loaded;
- a **touchdown** is the first row of a loaded interval, from :data:`SETTLE` on, that follows at
  least :data:`MIN_SWING` of unloaded rows;
- a hand is **in contact** when the contact solver reports a palm-object force (non-zero).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import mujoco
import numpy as np

from mpcpush.loop.log import Channels, LogArrays
from mpcpush.models.profile import FOOT_FRAMES
from mpcpush.scenario.gait import PhaseTimeline
from mpcpush.scenario.types import Side
from mpcpush.sim.objects import OBJECT_BODY
from mpcpush.sim.plant import foot_bodies
from mpcpush.sim.scene import Scene
from mpcpush.sim.sensors import PALM_GEOMS, FloorWrenchSensor

LOADED = 20.0
"""[N]: a sole whose normal floor force is at least this is loaded (carries the robot)."""
SETTLE = 0.01  # [s]: the run starts with the soles on the floor and contact forces still zero
MIN_SWING = 0.1
"""[s]: a loaded interval is a touchdown only after the sole was unloaded this long (a sole
that rocks off the floor for a few tens of ms after a landing has not stepped)."""
SIDES: tuple[Side, Side] = ("left", "right")
CONTACT_CHANNELS: dict[str, tuple[int, ...]] = {
    "left_sole_force": (3,), "right_sole_force": (3,), "left_sole_pose": (7,),
    "right_sole_pose": (7,), "left_palm_force": (3,), "right_palm_force": (3,),
    "object_pose": (7,)}
"""The channels of :class:`ContactRecorder`, in row order (the palms' and the object's only in
scenes that have them; a scene without an object logs the palms' forces, zero)."""
PHASE_KINDS = ("double", "single", "stop", "push")
"""Codes of the planned phase kinds in the ``phase_schedule`` array (:func:`phase_schedule`)."""


class ContactRecorder:
    """A hook recording :data:`CONTACT_CHANNELS` after every control step (module docstring)."""

    def __init__(self, scene: Scene, capacity: int = 1024, fast: bool = True) -> None:
        """Args:
            scene: the simulated scene.
            capacity: rows kept in memory before they go to the log's spool
                (:class:`~mpcpush.loop.log.Channels`).
            fast: read the sole forces from the scene's foot contact sensors and write each row
                in place (:meth:`_record`); ``False``, or a scene without those sensors: one
                pass over every contact in Python (:meth:`_record_loop`). Both give the same
                bits.
        """
        model = scene.model
        self.model = model
        self.floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        feet = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in foot_bodies(scene)]
        palms = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in PALM_GEOMS]
        self.object_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        self.hands = min(palms) >= 0  # no object: the palms' forces are zero
        # per geom: the slot it reports to (0, 1 the soles, 2, 3 the palms), -1 for none
        self._foot_slot = [feet.index(int(b)) if int(b) in feet else -1 for b in model.geom_bodyid]
        self._palm_slot = {g: 2 + k for k, g in enumerate(palms)} if self.hands else {}
        self._object_geom = {g for g in range(model.ngeom)
                             if int(model.geom_bodyid[g]) == self.object_body} \
            if self.hands and self.object_body >= 0 else set()
        self._sites = [scene.site_id(f) for f in FOOT_FRAMES]
        shapes = {k: v for k, v in CONTACT_CHANNELS.items()
                  if (self.hands or not k.endswith("palm_force"))
                  and (self.object_body >= 0 or k != "object_pose")}
        self.rows = Channels(shapes, capacity)
        self._f6 = np.zeros(6)
        self._quat = np.zeros(4)
        # the fast path: the sole forces from the scene's per-foot <contact> sensors (the same
        # sums in C, equal bit for bit: tests/test_contact_recorder.py), the palms' contacts
        # found by their geom pair
        sensors = FloorWrenchSensor.foot_sensors(model, foot_bodies(scene))
        self.fast = fast and None not in sensors
        self._sole_adr = [int(model.sensor_adr[i]) + 1 for i in sensors if i is not None]  # after "found"
        self._palm_pairs: dict[tuple[int, int], tuple[int, float]] = {}
        for palm, slot in self._palm_slot.items():  # the force on the object, as in _record_loop
            for geom in self._object_geom:
                self._palm_pairs[palm, geom] = (slot - 2, 1.0)
                self._palm_pairs[geom, palm] = (slot - 2, -1.0)
        self._data: mujoco.MjData | None = None
        self._views: tuple[list[np.ndarray], list[tuple[np.ndarray, np.ndarray]],
                           tuple[np.ndarray, np.ndarray] | None] | None = None

    def _pose(self, pos: np.ndarray, mat: np.ndarray) -> np.ndarray:
        mujoco.mju_mat2Quat(self._quat, mat)
        return np.concatenate([pos, self._quat])

    def __call__(self, t: float, data: mujoco.MjData) -> None:
        """Record the row of the control step that has just ended."""
        if self.fast:
            self._record(data)
        else:
            self._record_loop(data)

    def _record(self, data: mujoco.MjData) -> None:
        """The row written in place: the sole forces copied from the foot contact sensors,
        the poses from MuJoCo's buffers (views bound on the first call), the palm forces
        summed over the palm-object contacts alone, as :meth:`_record_loop` sums them."""
        if data is not self._data:
            self._data, self._views = data, self._bind(data)
        assert self._views is not None
        soles, sites, obj = self._views
        n, buffers = self.rows.append()
        buffers[0][n] = soles[0]
        buffers[1][n] = soles[1]
        for (pos, mat), buffer in zip(sites, buffers[2:4], strict=True):
            row = buffer[n]
            row[:3] = pos
            mujoco.mju_mat2Quat(self._quat, mat)
            row[3:] = self._quat
        k = 4
        if self.hands:
            contact, pairs = data.contact, self._palm_pairs
            hits = [(i, pairs[key]) for i, key in
                    enumerate(zip(contact.geom1.tolist(), contact.geom2.tolist(), strict=True))
                    if key in pairs]
            palms = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
            if hits:
                model, f6, frames = self.model, self._f6, contact.frame
                for i, (slot, sign) in hits:
                    mujoco.mj_contactForce(model, data, i, f6)
                    fn, f1, f2 = f6.tolist()[:3]
                    r0, r1, r2, r3, r4, r5, r6, r7, r8 = frames[i].tolist()  # rows: normal, tangents
                    acc = palms[slot]  # += sign * frame^T f, as numpy computes it
                    acc[0] += sign * (r0 * fn + r3 * f1 + r6 * f2)
                    acc[1] += sign * (r1 * fn + r4 * f1 + r7 * f2)
                    acc[2] += sign * (r2 * fn + r5 * f1 + r8 * f2)
            buffers[4][n] = palms[0]
            buffers[5][n] = palms[1]
            k = 6
        if obj is not None:
            row = buffers[k][n]
            row[:3] = obj[0]
            row[3:] = obj[1]

    def _bind(self, data: mujoco.MjData) -> tuple[list[np.ndarray], list[tuple[np.ndarray, np.ndarray]],
                                                  tuple[np.ndarray, np.ndarray] | None]:
        """Views on ``data``'s buffers (their memory is fixed): the sole force sensors, the sole
        sites' positions and rotations, the object's position and quaternion."""
        soles = [data.sensordata[a:a + 3] for a in self._sole_adr]
        sites = [(data.site_xpos[s], data.site_xmat[s]) for s in self._sites]
        b = self.object_body
        return soles, sites, (data.xpos[b], data.xquat[b]) if b >= 0 else None

    def _record_loop(self, data: mujoco.MjData) -> None:
        """The row from one pass over every contact in Python (any scene)."""
        model, f6, floor = self.model, self._f6, self.floor
        forces = np.zeros((4, 3))
        contact = data.contact
        for i, (g1, g2) in enumerate(zip(contact.geom1.tolist(), contact.geom2.tolist(), strict=True)):
            if g1 == floor or g2 == floor:  # the force on the robot: +f on geom2
                slot, sign = (self._foot_slot[g2], 1.0) if g1 == floor else (self._foot_slot[g1], -1.0)
            elif g1 in self._palm_slot and g2 in self._object_geom:  # the force on the object
                slot, sign = self._palm_slot[g1], 1.0
            elif g2 in self._palm_slot and g1 in self._object_geom:
                slot, sign = self._palm_slot[g2], -1.0
            else:
                continue
            if slot < 0:
                continue
            mujoco.mj_contactForce(model, data, i, f6)
            forces[slot] += sign * (contact.frame[i].reshape(3, 3).T @ f6[:3])
        row = [forces[0], forces[1],
               *(self._pose(data.site_xpos[s], data.site_xmat[s]) for s in self._sites)]
        if self.hands:
            row += [forces[2], forces[3]]
        if self.object_body >= 0:
            b = self.object_body
            row.append(np.concatenate([data.xpos[b], data.xquat[b]]))
        self.rows.add(*row)

    def arrays(self) -> LogArrays:
        """The recorded channels, one row per control step (read from their spool on demand:
        :class:`~mpcpush.loop.log.LogArrays`)."""
        return self.rows.arrays()


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """The maximal runs of true rows of ``mask`` as ``[begin, end)`` row ranges."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], np.asarray(mask, dtype=np.int8), [0]])))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def loaded(arrays: Mapping[str, np.ndarray], side: Side, threshold: float = LOADED) -> np.ndarray:
    """Per row: the ``side`` sole's normal floor force is at least ``threshold`` [N]."""
    return np.asarray(arrays[f"{side}_sole_force"][:, 2] >= threshold)


def single_support(arrays: Mapping[str, np.ndarray], threshold: float = LOADED) -> np.ndarray:
    """Per row: measured single support (or no support at all): a sole is not loaded, from
    :data:`SETTLE` on."""
    unloaded = ~loaded(arrays, "left", threshold) | ~loaded(arrays, "right", threshold)
    return unloaded & (arrays["t"] >= SETTLE)


def touchdowns(arrays: Mapping[str, np.ndarray]) -> list[tuple[int, Side]]:
    """The touchdown rows of both soles (module docstring), in time order (ties: left first)."""
    t = arrays["t"]
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    out = []
    for side in SIDES:
        swings = {b: b - a for a, b in runs(~loaded(arrays, side))}  # unloaded runs by their end
        out += [(a, side) for a, _ in runs(loaded(arrays, side))
                if a > 0 and t[a] >= SETTLE and swings.get(a, 0) * dt >= MIN_SWING - 1e-9]
    return sorted(out)


def planned_footsteps(steps: Sequence[tuple[float, Side, tuple[float, float]]]) -> np.ndarray:
    """The ``footsteps_planned`` array (N, 5) of planned ``(touchdown time, side, (x, y))``:
    rows ``t, side code (0 left, 1 right), x, y, yaw`` [s, -, m, m, rad] (the plans do not turn:
    yaw 0)."""
    rows = [(t, float(SIDES.index(side)), xy[0], xy[1], 0.0) for t, side, xy in steps]
    return np.array(rows, dtype=float).reshape(-1, 5)


def timeline_footsteps(timelines: Sequence[tuple[float, PhaseTimeline]],
                       t_end: float) -> list[tuple[float, Side, tuple[float, float]]]:
    """The planned footsteps of ``timelines``, each ``(t_from, timeline)`` in force from
    ``t_from`` to the next one's (the last to ``t_end``): the single supports that end, so
    that the foot lands, while their timeline is in force."""
    out = []
    for (a, tl), (b, _) in zip(timelines, [*timelines[1:], (t_end, None)], strict=True):
        for p in tl.phases:
            if p.kind == "single" and p.swing is not None and p.landing is not None \
                    and a < p.t_end <= max(b, a):
                out.append((p.t_end, p.swing, p.landing))
    return out


def phase_schedule(timelines: Sequence[tuple[float, PhaseTimeline]], t_end: float) -> np.ndarray:
    """The ``phase_schedule`` array (N, 3): the planned phases in force, each timeline from its
    ``t_from`` to the next one's (the last to ``t_end``), rows ``t_begin, t_end, kind code``
    (:data:`PHASE_KINDS`) [s, s, -]."""
    rows = []
    for (a, tl), (b, _) in zip(timelines, [*timelines[1:], (t_end, None)], strict=True):
        for p in tl.phases:
            lo, hi = max(p.t_begin, a), min(p.t_end, b)
            if hi > lo:
                rows.append((lo, hi, float(PHASE_KINDS.index(p.kind))))
    return np.array(rows, dtype=float).reshape(-1, 3)
