"""Arm impedance control of the pushing hands (eqs 3-4).

The target impedance along the walking direction x is ``m x_H'' + c x_H' = f_xd - f_x``
(eq 3), realised on a position-controlled arm by the explicit discretisation of eq (4)::

    x_H(t+dt) = dt^2/m (f_xd - f_x(t) - c (x_H(t) - x_H(t-dt))/dt) + 2 x_H(t) - x_H(t-dt)

In free space the hand reaches ``f_xd / c`` (0.14 m/s with the paper's values); against an
object sliding with Coulomb friction its steady speed is ``(f_xd - mu m_o g) / c``; an object
with ``mu m_o g >= f_xd`` does not move and ``f_x`` settles at ``f_xd``. The law is two-sided:
an object that pushes back harder than ``f_xd`` drives the hand back at ``(f_x - f_xd) / c``, so
the hand force stays near ``f_xd`` (the arm's reach is the only hard limit, see
:class:`ArmImpedance`). When ``f_xd`` ramps down to zero at the end of a pushing phase the
hand backs off until the contact carries no force: the travel of the phase is then the
object's displacement, without the arm's and the contact's compliance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mpcpush.errors import ScenarioError
from mpcpush.scenario.model import positive_fields


@dataclass(frozen=True)
class ImpedanceParams:
    """Target impedance and pushing limits (paper, Section VI).

    Attributes:
        mass: desired mass ``m`` [kg].
        damping: desired damping ``c`` [N s/m].
        desired_force: desired pushing force ``f_xd`` [N].
        max_push: cap of the forward hand travel in one pushing phase, and so of the step
            length [m] (0.17 in the paper).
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
    """Eq (4) on the hand position along x, two-sided, with the push cap of Section VI.

    Eq (3) is integrated as written: the hand advances while ``f_x < f_xd`` and yields (moves
    back, also behind the phase start) while the object pushes harder than ``f_xd``. Two
    limits stop it, each at rest (zero velocity, left as soon as eq (4) points back inside):

    - the arm's reach, ``reach = (lower, upper)`` [m], the world x interval the hand frame may
      occupy in this phase (the caller derives it from the shoulder and chest positions): the
      only hard limit of eq (3), reached only when the object drives the hand into the chest or
      escapes beyond the arm;
    - the push cap: the forward travel ``x_H - x_start`` is at most ``max_push`` (0.17 m),
      counted from the phase start or from the ``origin`` given to :meth:`reset` (the start
      of an earlier phase whose short travel carries over, no step taken since). The cap
      limits the hand travel, not only the step derived from it, so that the step (the push
      amount, eq 4's hand travel) and the hands stay together: after the step the hands are
      where they were at the start of the phase relative to the feet.

    Args:
        params: target impedance.
        dt: control period ``Delta t`` [s].
        x0: hand position at the start of the pushing phase [m].
        reach: world x interval of the hand frame [m] (unbounded by default).
    """

    def __init__(self, params: ImpedanceParams, dt: float, x0: float = 0.0,
                 reach: tuple[float, float] = (-math.inf, math.inf)) -> None:
        if not (math.isfinite(dt) and dt > 0.0):
            raise ScenarioError("impedance.dt", dt, "must be > 0 s")
        self.params = params
        self.dt = dt
        self.reset(x0, reach)

    def reset(self, x0: float, reach: tuple[float, float] = (-math.inf, math.inf),
              origin: float | None = None) -> None:
        """Start a pushing phase at rest at ``x0`` [m], the hand frame limited to ``reach``.

        ``origin`` [m] is where the travel (the push amount) and the push cap count from:
        ``x0`` by default; the start of an earlier phase to carry its travel over (a push
        too short for a step accumulates into the next one, the feet having stayed).
        """
        lower, upper = (float(r) for r in reach)
        if math.isnan(lower) or math.isnan(upper) or not lower <= x0 <= upper:
            raise ScenarioError("impedance.reach", reach, f"must hold the start x0 = {x0!r} m")
        self.x_start = float(x0) if origin is None else float(origin)
        self.x = float(x0)
        self.x_prev = float(x0)
        self.lower = lower
        # never below the start: a carried-over origin never puts the hand beyond the cap
        self.upper = max(min(upper, self.x_start + self.params.max_push), self.x)

    def limit(self, lower: float, upper: float) -> None:
        """Move the hard limits to ``[lower, upper]`` [m] without the push cap: for a gait whose
        pushing never ends (:mod:`mpcpush.control.continuous`), where the arm's reach moves with
        the walking body and the cap limits the steps instead. A hand beyond a limit is held
        there at the next :meth:`step`."""
        self.lower, self.upper = float(lower), float(upper)

    @property
    def travel(self) -> float:
        """Hand travel since the phase start (the push amount, signed: < 0 if it yielded) [m]."""
        return self.x - self.x_start

    @property
    def velocity(self) -> float:
        """The hand's velocity along x over the last step [m/s] (backward difference)."""
        return (self.x - self.x_prev) / self.dt

    def step(self, force: float, desired_force: float | None = None) -> float:
        """One period of eq (4) from the measured force ``f_x`` [N]; returns ``x_H(t+dt)``.

        ``desired_force`` overrides ``f_xd`` (e.g. while it ramps up or down).
        """
        p, dt = self.params, self.dt
        fd = p.desired_force if desired_force is None else desired_force
        x_next = dt * dt / p.mass * (fd - force - p.damping * (self.x - self.x_prev) / dt) \
            + 2.0 * self.x - self.x_prev
        if x_next >= self.upper or x_next <= self.lower:
            x_next = min(max(x_next, self.lower), self.upper)
            self.x_prev = x_next  # held at the limit: at rest
        else:
            self.x_prev = self.x
        self.x = x_next
        return x_next
