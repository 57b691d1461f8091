"""Arm impedance control of the pushing hands (eqs 3-4).

The target impedance along the walking direction x is ``m x_H'' + c x_H' = f_xd - f_x``
(eq 3), realised on a position-controlled arm by the explicit discretisation of eq (4)::

    x_H(t+dt) = dt^2/m (f_xd - f_x(t) - c (x_H(t) - x_H(t-dt))/dt) + 2 x_H(t) - x_H(t-dt)

In free space the hand reaches ``f_xd / c`` (0.14 m/s with the paper's values); against an
object sliding with Coulomb friction its steady speed is ``(f_xd - mu m_o g) / c``; an object
with ``mu m_o g >= f_xd`` does not move and ``f_x`` settles at ``f_xd``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mpcpush.errors import ScenarioError
from mpcpush.scenario import positive_fields


@dataclass(frozen=True)
class ImpedanceParams:
    """Target impedance and pushing limits (paper, Section VI).

    Attributes:
        mass: desired mass ``m`` [kg].
        damping: desired damping ``c`` [N s/m].
        desired_force: desired pushing force ``f_xd`` [N].
        max_push: cap of the hand travel in one pushing phase [m] (0.17 in the paper).
    """

    mass: float = 10.0
    damping: float = 500.0
    desired_force: float = 70.0
    max_push: float = 0.17

    def __post_init__(self) -> None:
        positive_fields(self, {"mass": "kg", "damping": "N s/m", "max_push": "m"}, "impedance.")
        if not (math.isfinite(self.desired_force) and self.desired_force >= 0.0):
            raise ScenarioError("impedance.desired_force", self.desired_force, "must be >= 0 N")



class ArmImpedance:
    """Eq (4) on the hand position along x, with the push cap of Section VI.

    Args:
        params: target impedance.
        dt: control period ``Delta t`` [s].
        x0: hand position at the start of the pushing phase [m].
    """

    def __init__(self, params: ImpedanceParams, dt: float, x0: float = 0.0) -> None:
        if not (math.isfinite(dt) and dt > 0.0):
            raise ScenarioError("impedance.dt", dt, "must be > 0 s")
        self.params = params
        self.dt = dt
        self.reset(x0)

    def reset(self, x0: float) -> None:
        """Start a pushing phase at rest at ``x0`` [m]."""
        self.x_start = float(x0)
        self.x = float(x0)
        self.x_prev = float(x0)

    @property
    def travel(self) -> float:
        """Hand travel since the phase start (the push amount) [m]."""
        return self.x - self.x_start

    @property
    def velocity(self) -> float:
        return (self.x - self.x_prev) / self.dt

    def step(self, force: float, desired_force: float | None = None) -> float:
        """One period of eq (4) from the measured force ``f_x`` [N]; returns ``x_H(t+dt)``.

        ``desired_force`` overrides ``f_xd`` (e.g. while it ramps up or down). The hand
        never moves back behind the phase start nor beyond the push cap.
        """
        p, dt = self.params, self.dt
        fd = p.desired_force if desired_force is None else desired_force
        x_next = dt * dt / p.mass * (fd - force - p.damping * (self.x - self.x_prev) / dt) \
            + 2.0 * self.x - self.x_prev
        lo, hi = self.x_start, self.x_start + p.max_push
        if x_next >= hi or x_next <= lo:
            x_next = min(max(x_next, lo), hi)
            self.x_prev = x_next  # held at the limit: at rest
        else:
            self.x_prev = self.x
        self.x = x_next
        return x_next
