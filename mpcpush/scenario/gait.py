"""The footstep timeline: phases, support polygons and the ZMP reference spline (eq 5).

Timing of the scenario contract: an optional ``initial_stop`` holds the ZMP at its initial
position (a ``"stop"`` phase) before the first transfer; each footstep takes one double
support (the ZMP moves to the stance foot) and then one single support (the ``side`` foot
swings and lands at its end).
After the last landing a double support moves the ZMP to the middle of the feet and
``final_stop`` holds it there. In double support the ZMP follows a cubic with zero end
velocities, so the reference ZMP is continuous with a continuous velocity at every knot.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.lipm.spline import FloatArray, PiecewisePolynomial, from_sections, hermite_cubic
from mpcpush.lipm.support import SupportPolygon, double_support_polygon, foot_polygon
from mpcpush.scenario.model import Scenario
from mpcpush.scenario.types import BUILTIN_SOLE, Footstep, Side, Timing

PhaseKind = Literal["double", "single", "stop", "push"]

PHASES = ("stand", "stepping, double support", "stepping, single support", "pushing")
"""The stages of the cycles, by the code of the log channel ``phase``: 0 standing while the
palms reach the object, 1 and 2 the stepping phase's double and single supports, 3 the pushing
phase (double support: transfer, force ramps and hold)."""


@dataclass(frozen=True)
class Phase:
    """One section of the gait: the feet, the ZMP end points and the support polygon.

    ``left``/``right`` are the foot positions at the phase start [m]; in single support
    ``swing`` names the moving foot, which lands on ``landing`` at ``t_end``. ``kind`` is
    ``"double"``, ``"single"``, ``"stop"`` (the initial or final hold) or ``"push"`` (double
    support while the hands push; see :mod:`mpcpush.control.cycle`). The ZMP moves from
    ``zmp_begin`` to ``zmp_end`` along a cubic with zero end velocities.
    """

    kind: PhaseKind
    t_begin: float
    t_end: float
    left: tuple[float, float]
    right: tuple[float, float]
    zmp_begin: tuple[float, float]
    zmp_end: tuple[float, float]
    support: SupportPolygon
    swing: Side | None = None
    landing: tuple[float, float] | None = None
    step_index: int | None = None

    @property
    def duration(self) -> float:
        """Length of the phase [s]."""
        return self.t_end - self.t_begin


@dataclass(frozen=True)
class PhaseTimeline:
    """Consecutive gait phases: knots, the reference ZMP spline and the support polygons."""

    phases: tuple[Phase, ...]
    foot_length: float
    foot_width: float

    @property
    def knots(self) -> FloatArray:
        """Phase boundaries [s]."""
        return np.array([p.t_begin for p in self.phases] + [self.phases[-1].t_end])

    @property
    def t0(self) -> float:
        """Start of the first phase [s]."""
        return self.phases[0].t_begin

    @property
    def tf(self) -> float:
        """End of the last phase [s]."""
        return self.phases[-1].t_end

    @property
    def final_zmp(self) -> FloatArray:
        """The ZMP at the end of the last phase [m]."""
        return np.asarray(self.phases[-1].zmp_end)

    def zmp_reference(self) -> PiecewisePolynomial:
        """The reference ZMP spline (eq 5), both axes: a cubic with zero end velocities from
        ``zmp_begin`` to ``zmp_end`` in every phase (a constant where they are equal)."""
        sections = [
            hermite_cubic(p.zmp_begin, p.zmp_end, p.duration) if p.zmp_begin != p.zmp_end
            else np.asarray([p.zmp_begin, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)])
            for p in self.phases
        ]
        return from_sections(self.knots, sections)

    @cached_property
    def _knot_list(self) -> list[float]:
        return self.knots.tolist()

    def phase_index(self, t: float) -> int:
        """Index of the phase holding time ``t`` (the later one on a knot)."""
        idx = bisect.bisect_right(self._knot_list, t) - 1  # np.searchsorted(side="right") - 1
        return min(max(idx, 0), len(self.phases) - 1)

    def phase_at(self, t: float) -> Phase:
        """The phase holding time ``t`` (the later one on a knot)."""
        return self.phases[self.phase_index(t)]

    def supports(self) -> tuple[SupportPolygon, ...]:
        """The support polygon of each phase."""
        return tuple(p.support for p in self.phases)

    def from_time(self, t: float) -> tuple[PiecewisePolynomial, tuple[SupportPolygon, ...]]:
        """The ZMP reference from ``t`` [s] on (its first section cut at ``t``) and the support
        polygon of each of its sections: what a replan at ``t`` plans over."""
        ref, supports = self.zmp_reference(), self.supports()
        if t <= ref.t0 + 1e-12:
            return ref, supports
        ref = ref.restrict(t)
        mids = 0.5 * (ref.knots[:-1] + ref.knots[1:])
        idx = np.searchsorted(self.knots, mids, side="right") - 1
        return ref, tuple(supports[i] for i in idx)

    def zmp_margin(self, t: np.ndarray, zmp: np.ndarray) -> FloatArray:
        """Signed distance of ``zmp`` (N, 2) at times ``t`` to the support polygon [m]."""
        idx = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.phases) - 1)
        out = np.empty(len(t))
        for j in np.unique(idx):
            sel = idx == j
            out[sel] = self.phases[j].support.margin(zmp[sel])
        return out


@dataclass(frozen=True)
class FootstepTimeline(PhaseTimeline):
    """Footsteps placed on the gait timing, from ``t0``."""

    footsteps: tuple[Footstep, ...] = ()
    timing: Timing | None = None

    @classmethod
    def build(
        cls,
        footsteps: Sequence[Footstep],
        timing: Timing,
        left: Sequence[float],
        right: Sequence[float],
        initial_zmp: Sequence[float],
        foot_length: float = BUILTIN_SOLE.length,
        foot_width: float = BUILTIN_SOLE.width,
        t0: float = 0.0,
    ) -> FootstepTimeline:
        """The timeline of walking ``footsteps`` with ``timing`` from the given feet and ZMP [m]."""
        if not footsteps:
            raise ScenarioError("footsteps", [], "the footstep list is empty")
        feet = {"left": (float(left[0]), float(left[1])), "right": (float(right[0]), float(right[1]))}
        size = (foot_length, foot_width)
        zmp = (float(initial_zmp[0]), float(initial_zmp[1]))
        phases: list[Phase] = []
        t = t0
        if timing.initial_stop > 0.0:
            poly = double_support_polygon(feet["left"], feet["right"], *size)
            phases.append(Phase("stop", t, t + timing.initial_stop, feet["left"], feet["right"],
                                zmp, zmp, poly))
            t += timing.initial_stop
        for k, step in enumerate(footsteps):
            stance = "right" if step.side == "left" else "left"
            ds = timing.first_double_support if k == 0 else timing.double_support
            poly = double_support_polygon(feet["left"], feet["right"], *size)
            phases.append(Phase("double", t, t + ds, feet["left"], feet["right"], zmp,
                                feet[stance], poly, step_index=k))
            t += ds
            zmp = feet[stance]
            phases.append(Phase("single", t, t + timing.single_support, feet["left"], feet["right"],
                                zmp, zmp, foot_polygon(feet[stance], *size), swing=step.side,
                                landing=(step.x, step.y), step_index=k))
            t += timing.single_support
            feet[step.side] = (step.x, step.y)
        middle = (0.5 * (feet["left"][0] + feet["right"][0]), 0.5 * (feet["left"][1] + feet["right"][1]))
        poly = double_support_polygon(feet["left"], feet["right"], *size)
        phases.append(Phase("double", t, t + timing.double_support, feet["left"], feet["right"],
                            zmp, middle, poly))
        t += timing.double_support
        phases.append(Phase("stop", t, t + timing.final_stop, feet["left"], feet["right"],
                            middle, middle, poly))
        return cls(tuple(phases), foot_length, foot_width, tuple(footsteps), timing)

    @classmethod
    def from_scenario(cls, sc: Scenario) -> FootstepTimeline:
        """The timeline of a scenario's footsteps, timing, feet and soles."""
        return cls.build(sc.footsteps, sc.timing, sc.left_foot, sc.right_foot, sc.initial_zmp,
                         sc.foot_length, sc.foot_width)

    @property
    def landing_times(self) -> FloatArray:
        """Landing time of each footstep [s]."""
        return np.array([p.t_end for p in self.phases if p.kind == "single"])

    def replan(self, t: float, footsteps: Sequence[Footstep]) -> FootstepTimeline:
        """Replace the footsteps landing after ``t`` by ``footsteps`` (same timing and start)."""
        if not (self.t0 < t < self.tf):
            raise ScenarioError("replans.t", t, f"outside the plan ({self.t0}, {self.tf})")
        if not footsteps:
            raise ScenarioError("replans.footsteps", [], "the footstep list is empty")
        if self.timing is None:
            raise ScenarioError("replans", t, "this timeline has no gait timing to replan with")
        landed = int(np.sum(self.landing_times <= t))
        first = self.phases[0]
        return self.build(self.footsteps[:landed] + tuple(footsteps), self.timing, first.left,
                          first.right, first.zmp_begin, self.foot_length, self.foot_width, self.t0)
