"""A scripted controller: references from functions of time (scripted motions, tests).

No planner, no replan: the COG and the feet follow the given functions; the plan's ZMP is
unknown to it and reported as NaN.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from mpcpush.control.interface import Controller, FeetTarget, References
from mpcpush.sim.measurement import Measurement

ComFunction = Callable[[float], tuple[np.ndarray, np.ndarray]]
"""``com(t) -> (com_xy [m], com_vel_xy [m/s])``."""
FeetFunction = Callable[[float], FeetTarget]
"""``feet(t) -> FeetTarget``."""
HandsFunction = Callable[[float], Mapping[str, "np.ndarray | None"]]
"""``hands(t) -> {frame: 4x4 pose or None}``."""

_NO_ZMP = np.full(2, np.nan)


class ScriptedController(Controller):
    """References ``com(t)``, ``feet(t)`` and optionally ``hands(t)``, whatever is measured."""

    def __init__(self, com: ComFunction, feet: FeetFunction,
                 hands: HandsFunction | None = None) -> None:
        super().__init__()
        self.com, self.feet, self.hands = com, feet, hands

    def _references(self, t: float) -> References:
        com, com_vel = self.com(t)
        return References(t, np.asarray(com, dtype=float), np.asarray(com_vel, dtype=float), _NO_ZMP,
                          self.feet(t), self.hands(t) if self.hands else None, "scripted")

    def start(self) -> References:
        """The references at t = 0."""
        return self._references(0.0)

    def step(self, m: Measurement) -> References:
        """The scripted references at the measurement's time (the measurement is not used otherwise)."""
        return self._references(m.t)
