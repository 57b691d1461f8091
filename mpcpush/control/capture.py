"""Capture-point step adjustment: where a step lands when the robot is off its plan.

The divergent component of motion ``xi = x + x_dot / omega`` (:func:`~mpcpush.lipm.model.dcm`)
runs away from the ZMP (``xi_dot = omega (xi - p)``): a DCM error the ankles cannot take back
must be caught by the next footstep, moved with it. :func:`capture_offset` moves a landing by
``gain`` times the part of the error (measured minus planned DCM) beyond a dead band left to the
stabilizer, at most ``max_adjust``, and says how much more was wanted (a quicker step then
helps: the error grows as ``e^{omega t}``). :func:`place_landing` keeps the result within the
legs' reach and clear of the stance sole. :class:`Adaptation` records one adjustment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpcpush.scenario.types import Side

Point = tuple[float, float]


@dataclass(frozen=True)
class Adaptation:
    """One step adjustment: when, which step, where it would have landed and where it lands.

    Attributes:
        t: replan time [s]. reason: ``"lift-off"``, ``"swing"`` (a large error mid-swing) or
            ``"placed"`` (by a footstep-placing planner). swing: the moving foot.
        nominal, landing: landing without and with the adjustment (x, y) [m].
        dcm_error: measured minus planned DCM (x, y) [m]. single_support: of the step [s].
        touchdown: when the step lands [s].
    """

    t: float
    reason: str
    swing: Side
    nominal: Point
    landing: Point
    dcm_error: tuple[float, float]
    single_support: float
    touchdown: float


def capture_offset(error: np.ndarray, gain: float, deadband: float, max_adjust: float
                   ) -> tuple[np.ndarray, float]:
    """The landing offset (x, y) [m] for the DCM ``error`` [m]: ``gain`` times its excess over
    ``deadband`` per axis, clipped to ``max_adjust``; and the ratio of the largest wanted
    offset to ``max_adjust`` (> 1: the step could not move as far as wanted)."""
    excess = np.sign(error) * np.maximum(np.abs(error) - deadband, 0.0)
    wanted = gain * excess
    ratio = float(np.abs(wanted).max() / max_adjust) if max_adjust > 0 else 0.0
    return np.clip(wanted, -max_adjust, max_adjust), ratio


def place_landing(swing: Side, stance: Point, length: float, line_y: float, adjust: np.ndarray,
                  max_back: float, max_reach: float, min_gap: float) -> Point:
    """Where ``swing`` lands: ``length`` [m] ahead of ``stance`` on its own line ``y = line_y``,
    moved by ``adjust`` (x, y), at most ``max_back`` behind and ``max_reach`` ahead of the
    stance foot, at least ``min_gap`` from it sideways on its own side [m]."""
    x = stance[0] + min(max(length + float(adjust[0]), -max_back), max_reach)
    y = line_y + float(adjust[1])
    side = 1.0 if swing == "left" else -1.0
    y = stance[1] + side * max(side * (y - stance[1]), min_gap)
    return (float(x), float(y))
