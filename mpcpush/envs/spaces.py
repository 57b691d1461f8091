"""The observation and action vectors of the Gymnasium environments, named and with units.

**Observation** (``float64``, :data:`OBSERVATION`): the plant's
:class:`~mpcpush.sim.measurement.Measurement` at the start of the next control step, flattened,
then the model-based controller's references of the last control step (what the baseline
policy tracks). A value the plant does not have is 0 (no wrist sensors: ``hand_force``; no
object: ``object_pos``; no floor contact: the ZMP is the COM's ground projection); a non-finite
value (a diverging simulation) is 0.

**Action** (``float32`` in ``[-1, 1]``, :data:`PUSH_ACTION`, :data:`WALK_ACTION`): a residual
on the model-based references, each component scaled by its bound: the COG reference shifted
by up to 3 cm per axis, and (pushing) both hand targets moved along x by up to 5 cm. The zero
action is the model-based controller itself, the documented baseline policy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpcpush.control.interface import References
from mpcpush.sim.measurement import Measurement


@dataclass(frozen=True)
class Component:
    """One named block of a vector: ``size`` entries in ``unit``. For an action, ``bound`` is the
    value of a component at 1.0; for an observation, the space's bound ``|value| <= bound``
    (observations are clipped to it: only a diverging simulation reaches it)."""

    name: str
    size: int
    unit: str
    doc: str
    bound: float = math.inf


POSITION, VELOCITY, FORCE = 1e3, 1e2, 1e5
"""Bounds of the observation's positions [m], velocities [m/s] and forces [N]."""
OBSERVATION: tuple[Component, ...] = (
    Component("t", 1, "s", "time since the episode started", 1e4),
    Component("com", 3, "m", "whole-body COM, world (x, y, z)", POSITION),
    Component("com_vel", 3, "m/s", "COM velocity", VELOCITY),
    Component("base_height", 1, "m", "height of the root body", POSITION),
    Component("base_tilt", 1, "rad", "angle of the root body's z axis to the vertical", math.pi),
    Component("left_sole", 3, "m", "left sole frame position", POSITION),
    Component("right_sole", 3, "m", "right sole frame position", POSITION),
    Component("floor_force", 3, "N", "total floor force on the robot", FORCE),
    Component("zmp", 2, "m", "measured ZMP; the COM's ground projection without contact", POSITION),
    Component("left_force_z", 1, "N", "vertical floor force on the left foot", FORCE),
    Component("right_force_z", 1, "N", "vertical floor force on the right foot", FORCE),
    Component("hand_force", 3, "N", "both hands' force on the object (the paper's f); else 0", FORCE),
    Component("object_pos", 3, "m", "position of the pushed object; 0 without one", POSITION),
    Component("com_ref", 2, "m", "the model-based controller's COG reference (x, y)", POSITION),
    Component("com_vel_ref", 2, "m/s", "its velocity", VELOCITY),
    Component("zmp_ref", 2, "m", "the plan's ZMP (eq 6 of the planned COG)", POSITION),
)
"""The observation vector, in order."""
COM_RESIDUAL = Component("com_residual", 2, "m", "added to the COG reference (x, y)", 0.03)
HAND_RESIDUAL = Component("hand_residual", 1, "m", "added to both hand targets' x", 0.05)
PUSH_ACTION: tuple[Component, ...] = (COM_RESIDUAL, HAND_RESIDUAL)
"""The action vector of ``mpcpush/Push-v0``, in order."""
WALK_ACTION: tuple[Component, ...] = (COM_RESIDUAL,)
"""The action vector of ``mpcpush/Walk-v0``."""


def size(components: tuple[Component, ...]) -> int:
    return sum(c.size for c in components)


def bounds(components: tuple[Component, ...]) -> np.ndarray:
    """The bound of each entry."""
    return np.concatenate([np.full(c.size, c.bound) for c in components])


def names(components: tuple[Component, ...]) -> list[str]:
    """One name per entry: ``com[0]``, ``com[1]``, ... (``t`` for a one-entry block)."""
    return [c.name if c.size == 1 else f"{c.name}[{i}]" for c in components for i in range(c.size)]


def observe(m: Measurement, refs: References) -> np.ndarray:
    """The observation vector of measurement ``m`` and references ``refs`` (a new array)."""
    f = m.floor
    zmp = f.zmp if np.all(np.isfinite(f.zmp)) else m.com[:2]
    zero3 = np.zeros(3)
    obs = np.concatenate([
        [m.t], m.com, m.com_vel, [m.base_height, m.base_tilt], m.left_sole, m.right_sole, f.force, zmp,
        [f.left_force_z, f.right_force_z], zero3 if m.hand_force is None else m.hand_force,
        zero3 if m.object_pos is None else m.object_pos, refs.com, refs.com_vel,
        np.nan_to_num(refs.zmp, nan=0.0)])
    obs = np.nan_to_num(obs.astype(np.float64), nan=0.0, posinf=0.0, neginf=0.0)
    return np.clip(obs, -_BOUNDS, _BOUNDS)


_BOUNDS = bounds(OBSERVATION)


def apply_residual(refs: References, action: np.ndarray, components: tuple[Component, ...]) -> References:
    """``refs`` with the action's residuals added (``action`` in [-1, 1], clipped)."""
    a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
    com = refs.com + COM_RESIDUAL.bound * a[:2]
    hands = refs.hands
    if HAND_RESIDUAL in components and hands is not None:
        dx = HAND_RESIDUAL.bound * float(a[2])
        moved = {}
        for frame, pose in hands.items():
            if pose is not None:
                pose = pose.copy()
                pose[0, 3] += dx
            moved[frame] = pose
        hands = moved
    return References(refs.t, com, refs.com_vel, refs.zmp, refs.feet, hands, refs.phase, refs.hand_weight)
