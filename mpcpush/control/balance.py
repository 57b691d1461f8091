"""Balance while pushing on one foot or two: the hand force the support can hold (eq 1).

With ``k = z_H / (M g)`` (hands at ``z_H`` above the ZMP plane, robot mass ``M``), a hand force
``f`` (the paper's, > 0 pushing forward) moves the real ZMP by ``-k f`` (eq 1). The plan leans
for an *expected* force ``f_e``: its pendulum follows the virtual ZMP, the real ZMP reference
plus ``k f_e`` (:meth:`~mpcpush.planning.interface.PlanningProblem.virtual_zmp_reference`), so the real
ZMP is where it was planned while ``f = f_e``. Two things can then happen to a force the plan
did not expect, and the support (the stance sole on one foot, the hull of the soles on two)
must hold both with a ``margin``:

- the force vanishes (the object is released, the hands slip): the real ZMP moves forward by
  ``k f_e``, so the plan may lean for at most ``(d_front - margin) / k``
  (:meth:`ForceBalance.lean_limit`), ``d_front`` the distance from the planned ZMP to the
  support's front edge;
- the force grows (the object sticks or is held, eq 3 then drives ``f`` to the desired force
  ``f_d``): the real ZMP moves back by ``k (f_d - f_e)``, so the impedance's desired force is
  limited to ``f_e + (d_rear - margin) / k`` (:meth:`ForceBalance.push_limit`), ``d_rear`` the
  distance to the rear edge.

On the 0.22 m sole of the built-in humanoid (0.11 m each way from its centre) with hands at
0.95 m, ``k`` = 1.67 mm/N: with a 3 cm margin the plan leans for up to 48 N and the hands may
push up to 48 N more than the plan expects; both grow in double support as the ZMP travels
between the feet. :func:`expected_force` makes the force profile of a plan from the force
measured over the last step within the lean limit of every section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.lipm.model import GRAVITY, hand_force_zmp_shift
from mpcpush.lipm.spline import FloatArray, PiecewisePolynomial, from_sections, hermite_cubic
from mpcpush.lipm.support import SupportPolygon
from mpcpush.scenario.gait import PhaseTimeline

FORWARD = np.array([1.0, 0.0])
"""The pushing direction (x, the walking direction of eq 3)."""


def ray_distance(polygon: SupportPolygon, point: FloatArray, direction: FloatArray) -> float:
    """How far [m] ``point`` can move along the unit ``direction`` inside ``polygon`` (0 if it
    is already outside)."""
    slack = polygon.b - polygon.A @ point
    if slack.min() < 0.0:
        return 0.0
    rate = polygon.A @ direction
    moving = rate > 1e-12
    return float(np.min(slack[moving] / rate[moving])) if moving.any() else math.inf


@dataclass(frozen=True)
class ForceBalance:
    """Eq (1) for the robot's hands and the margin kept inside the support.

    Attributes:
        hand_height: hands above the ZMP plane [m]. mass: the robot's [kg].
        margin: distance kept from the support's edges by the real ZMP whatever the force [m].
        gravity: [m/s^2].
    """

    hand_height: float
    mass: float
    margin: float = 0.03
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        if not (math.isfinite(self.margin) and self.margin >= 0.0):
            raise ScenarioError("balance.margin", self.margin, "must be >= 0 m")

    @cached_property
    def shift_per_newton(self) -> float:
        """``k``: the backward ZMP shift of one newton of pushing force, eq (1) [m/N]."""
        return float(-hand_force_zmp_shift(1.0, self.hand_height, self.mass, self.gravity))

    def lean_limit(self, support: SupportPolygon, zmp: FloatArray) -> float:
        """The largest expected force [N] a plan may lean for with its real ZMP at ``zmp``: the
        one whose loss keeps the ZMP ``margin`` behind the support's front edge."""
        room = ray_distance(support, np.asarray(zmp, dtype=float), FORWARD) - self.margin
        return max(room, 0.0) / self.shift_per_newton

    def push_limit(self, support: SupportPolygon, zmp: FloatArray, expected: float) -> float:
        """The largest hand force [N] with the real ZMP planned at ``zmp`` for the expected
        force ``expected`` [N]: the one that moves it back to ``margin`` from the rear edge."""
        room = ray_distance(support, np.asarray(zmp, dtype=float), -FORWARD) - self.margin
        return expected + max(room, 0.0) / self.shift_per_newton


def section_lean_limits(timeline: PhaseTimeline, balance: ForceBalance,
                        samples: int = 5) -> FloatArray:
    """The :meth:`ForceBalance.lean_limit` of each phase [N]: the smallest over ``samples``
    points of its real ZMP reference, against its support polygon."""
    ref = timeline.zmp_reference()
    out = np.empty(len(timeline.phases))
    for j, p in enumerate(timeline.phases):
        t = np.linspace(p.t_begin, p.t_end, samples)
        zmp = ref(t, side="left" if j else "right")
        out[j] = min(balance.lean_limit(p.support, z) for z in zmp)
    return out


def expected_force(timeline: PhaseTimeline, measured: float, balance: ForceBalance,
                   start: float | None = None) -> PiecewisePolynomial:
    """The force profile [N] (2-D: x, y = 0) a plan of ``timeline`` leans for: ``measured``
    (the hand force measured over the last step) where every adjacent phase's lean limit
    allows it, less where it does not, a cubic with zero end slopes between knots (so it stays
    under both knots' limits). ``start`` is its value at the first knot (default: the same
    rule); it is re-solved with the first section anyway (Section V)."""
    limits = section_lean_limits(timeline, balance)
    m = len(limits)
    knots = np.empty(m + 1)
    knots[0] = limits[0]
    knots[-1] = limits[-1]
    knots[1:-1] = np.minimum(limits[:-1], limits[1:])
    values = np.minimum(max(measured, 0.0), knots)
    if start is not None:
        values[0] = min(max(start, 0.0), limits[0])
    sections = [hermite_cubic([values[j], 0.0], [values[j + 1], 0.0], p.duration)
                for j, p in enumerate(timeline.phases)]
    return from_sections(timeline.knots, sections)
