"""What crosses the boundary of the plant: one :class:`Measurement` per control step in, one
:class:`JointCommand` out.

Pure data (numpy only): the controllers and the whole body read measurements and write
commands without importing MuJoCo. They are immutable named tuples (built once per control
step: a tuple costs a quarter of a frozen dataclass); their arrays are not to be written.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

LOADED = 1.0
"""[N]: a sole carrying more than this vertical force is in contact and belongs to the support
polygon (a noise floor: the measured ZMP, a weighted mean over all contacts, includes a lifting
sole's last newtons, so a higher threshold would put it outside a polygon that lacks that sole)."""
FORCE_WINDOW = 0.05
"""Width of the centred moving average the hand force is shown with [s] (figures, videos): the
raw contact force chatters from one 2 ms step to the next."""


def moving_average(values: np.ndarray, period: float, window: float = FORCE_WINDOW) -> np.ndarray:
    """Centred moving average along the first axis of ``values`` sampled every ``period`` [s]
    over ``window`` [s] (an odd number of samples; the ends repeat the first and last value)."""
    n = 2 * round(0.5 * window / period) + 1
    v = np.asarray(values, dtype=float)
    padded = np.pad(v, [(n // 2, n // 2)] + [(0, 0)] * (v.ndim - 1), mode="edge")
    sums = np.concatenate([np.zeros((1, *v.shape[1:])), np.cumsum(padded, axis=0)])
    return (sums[n:] - sums[:-n]) / n


class FloorReaction(NamedTuple):
    """Floor contact forces on the robot over the last physics step.

    Attributes:
        force: total force of the floor on the robot, world frame (x, y, z) [N].
        zmp: centre of pressure on the floor (x, y) [m]; NaN without contact.
        left_force_z, right_force_z: vertical floor force on each foot [N].
        n_contacts: number of robot-floor contacts.
    """

    force: np.ndarray
    zmp: np.ndarray
    left_force_z: float
    right_force_z: float
    n_contacts: int


class Measurement(NamedTuple):
    """The plant's state at the start of a control step (time ``t`` since the run started).

    Positions and velocities are those of the state at ``t``; forces (floor reaction, wrist
    sensors) are what the sensors hold at ``t``: the last physics step's.

    Attributes:
        t: time since the start of the run [s].
        com, com_vel: whole-body COM position [m] and velocity [m/s], world (x, y, z).
        base_height: height of the root body [m]. base_tilt: angle between the root body's z
            axis and the vertical [rad].
        left_sole, right_sole: positions of the sole frames (x, y, z) [m].
        floor: the floor reaction.
        hand_force: total force of the hands on the object from the wrist sensors, world
            (x, y, z) [N] (the paper's ``f``); ``None`` without wrist sensors.
        left_hand, right_hand: palm frame positions [m]; ``None`` without hand frames.
        object_pos: position of the pushed object [m]; ``None`` without an object.
        hand_forces: each hand's force on the object (n_hands, 3), world [N]; only for
            controllers that ask for it (``Plant.per_hand``), else ``None``.
        object_quat: orientation of the pushed object (w, x, y, z); ``None`` without one.
    """

    t: float
    com: np.ndarray
    com_vel: np.ndarray
    base_height: float
    base_tilt: float
    left_sole: np.ndarray
    right_sole: np.ndarray
    floor: FloorReaction
    hand_force: np.ndarray | None = None
    left_hand: np.ndarray | None = None
    right_hand: np.ndarray | None = None
    object_pos: np.ndarray | None = None
    hand_forces: np.ndarray | None = None
    object_quat: np.ndarray | None = None


class JointCommand(NamedTuple):
    """What the whole body asks of the plant for one control step.

    Attributes:
        q: target configuration in pinocchio order (free flyer first); the plant sends its
            joint values to the position servos.
        tau: feed-forward generalised forces in pinocchio velocity order [N, N m] (the
            free-flyer rows are ignored), or ``None`` for none.
    """

    q: np.ndarray
    tau: np.ndarray | None = None
