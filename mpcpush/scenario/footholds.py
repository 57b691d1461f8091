"""Footholds: the footstep positions of a ZMP reference as its variables.

A gait's ZMP reference (eq 5) moves from foot to foot: in single support it is the stance
foot's centre, in double support a cubic with zero end velocities from one foot to the next
(or to the middle of the feet), at a stop it is held. It is therefore affine in the foot
positions ``F`` (n, 2)::

    zmp_ref(t) = offset(t) + weights(t) @ F

with ``weights`` (n weights per time, summing to 1 where the reference lies on the feet) and
``offset`` (the parts that are not on a foot, e.g. an initial ZMP) splines on the reference's
sections. :class:`Footholds` holds both with the nominal positions, each foothold's side, its
landing time and the foothold it is stepped from, so that a planner can make the footsteps
decision variables (Herdt et al. 2010: :mod:`mpcpush.solvers.herdt`) and keep the ZMP
reference, the support and the kinematic limits consistent with them. Planners that do not
move footsteps ignore it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.lipm.spline import FloatArray, PiecewisePolynomial, from_sections, hermite_cubic
from mpcpush.scenario.gait import PhaseTimeline
from mpcpush.scenario.types import Side

MATCH = 1e-12
"""A ZMP end point within this distance of a foot (or of the middle of both) is on it [m]."""


@dataclass(frozen=True)
class Footholds:
    """Foot positions and the affine map from them to the ZMP reference.

    Attributes:
        positions: (n, 2) nominal foothold positions [m]: the two initial feet first.
        sides: side of each foothold.
        landings: (n,) landing time of each foothold [s] (``-inf`` for the initial feet).
        previous: for each foothold, the index of the other foot's foothold it is stepped
            from (the stance foot of its step), -1 for the initial feet.
        weights: (n-D) spline of the weight of each foothold in the ZMP reference.
        offset: (2-D) spline of the part of the ZMP reference on no foothold [m].
    """

    positions: FloatArray
    sides: tuple[Side, ...]
    landings: FloatArray
    previous: tuple[int, ...]
    weights: PiecewisePolynomial
    offset: PiecewisePolynomial

    def __post_init__(self) -> None:
        n = len(self.positions)
        if not (len(self.sides) == len(self.landings) == len(self.previous) == n == self.weights.dim):
            raise ScenarioError("footholds", n, "positions, sides, landings, previous and weights "
                                "must describe the same footholds")
        if self.offset.dim != 2 or np.abs(self.offset.knots - self.weights.knots).max() > 1e-12:
            raise ScenarioError("footholds.offset", self.offset.dim, "expected a 2-D spline on "
                                "the weights' knots")

    @property
    def count(self) -> int:
        """Number of footholds."""
        return len(self.positions)

    def free(self, t: float) -> np.ndarray:
        """Indices of the footholds not yet landed at ``t`` [s] (the decision variables)."""
        return np.flatnonzero(self.landings > t + 1e-12)

    def reference(self, positions: FloatArray | None = None) -> PiecewisePolynomial:
        """The ZMP reference with the footholds at ``positions`` (n, 2) (default: nominal)."""
        F = self.positions if positions is None else np.asarray(positions, dtype=float)
        coeffs = self.offset.coeffs + np.einsum("jin,nd->jid", self.weights.coeffs, F)
        return PiecewisePolynomial(self.offset.knots, coeffs)

    def at(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(offset (..., 2), weights (..., n))`` at times ``t`` [s] (held at the ends)."""
        tc = np.clip(t, self.offset.t0, self.offset.tf)
        return self.offset(tc), self.weights(tc)

    def restrict(self, t_start: float) -> Footholds:
        """The same footholds on the reference from ``t_start`` on
        (:meth:`~mpcpush.lipm.spline.PiecewisePolynomial.restrict`)."""
        return Footholds(self.positions, self.sides, self.landings, self.previous,
                         self.weights.restrict(t_start), self.offset.restrict(t_start))

    @classmethod
    def of_timeline(cls, timeline: PhaseTimeline) -> Footholds:
        """The footholds of a gait timeline: its two initial feet and each landing.

        Every phase's ZMP end points are matched (within :data:`MATCH`) to a foot, the middle
        of both feet, or left as constants; the reference of each phase is then the same
        cubic as :meth:`~mpcpush.scenario.gait.PhaseTimeline.zmp_reference` of those combinations.
        """
        first = timeline.phases[0]
        positions: list[tuple[float, float]] = [first.left, first.right]
        sides: list[Side] = ["left", "right"]
        landings = [-np.inf, -np.inf]
        previous = [-1, -1]
        current = {"left": 0, "right": 1}
        begin_end: list[tuple[tuple[dict[int, float], FloatArray], ...]] = []
        for p in timeline.phases:
            feet = {"left": np.asarray(p.left), "right": np.asarray(p.right)}
            pair = tuple(_on_feet(np.asarray(z), feet, current) for z in (p.zmp_begin, p.zmp_end))
            begin_end.append(pair)
            if p.swing is not None and p.landing is not None:
                other: Side = "right" if p.swing == "left" else "left"
                positions.append(p.landing)
                sides.append(p.swing)
                landings.append(p.t_end)
                previous.append(current[other])
                current[p.swing] = len(positions) - 1
        n = len(positions)
        w_sections, o_sections = [], []
        for p, ((wb, cb), (we, ce)) in zip(timeline.phases, begin_end, strict=True):
            vb, ve = _dense(wb, n), _dense(we, n)
            w_sections.append(hermite_cubic(vb, ve, p.duration))
            o_sections.append(hermite_cubic(cb, ce, p.duration))
        knots = timeline.knots
        return cls(np.array(positions, dtype=float), tuple(sides), np.array(landings),
                   tuple(previous), from_sections(knots, w_sections), from_sections(knots, o_sections))


def _on_feet(z: FloatArray, feet: dict[str, FloatArray], current: dict[str, int]
             ) -> tuple[dict[int, float], FloatArray]:
    """A ZMP point as weights on the current footholds plus a constant."""
    for side in ("left", "right"):
        if np.abs(z - feet[side]).max() <= MATCH:
            return {current[side]: 1.0}, np.zeros(2)
    middle = 0.5 * (feet["left"] + feet["right"])
    if np.abs(z - middle).max() <= MATCH:
        return {current["left"]: 0.5, current["right"]: 0.5}, np.zeros(2)
    return {}, np.asarray(z, dtype=float)


def _dense(weights: dict[int, float], n: int) -> FloatArray:
    out = np.zeros(n)
    for k, v in weights.items():
        out[k] = v
    return out


def stack_positions(footholds: Footholds, free: Sequence[int], values: FloatArray) -> FloatArray:
    """The nominal positions with ``values`` (len(free), 2) at the indices ``free``."""
    F = footholds.positions.copy()
    F[list(free)] = values
    return F
