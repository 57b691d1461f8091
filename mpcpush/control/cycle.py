"""The push/step cycle of Fig. 2 as gait phases and a ZMP reference.

One cycle, planned when a pushing phase ends and its push amount ``d`` is known:

stepping phase (no pushing), two steps so that the feet are side by side again at each push:
    1. double support ``release``: ZMP to the left foot while the hands let go of the object
       (the desired force is already zero) and back off from it;
    2. single support ``step - step_double_support``: the right foot moves ``d`` forward;
    3. double support ``step_double_support``: ZMP to the right foot;
    4. single support: the left foot moves ``d`` forward, beside the right one;
pushing phase (``push`` = Tp, double support, the hands push by impedance):
    5. ``transfer``: ZMP back to the middle of the feet, no force yet;
    6. ``force_ramp``: the desired force rises from 0 to ``f_xd`` and the virtual ZMP leans
       forward by eq (1)'s offset along the same cubic;
    7. hold: full force, full lean;
    8. ``force_ramp``: force and lean back to zero.

A push amount ``d`` with ``|d| < min_step`` takes no step: the stepping phase is skipped and
the cycle is a pushing phase only (an object too heavy or too slow to move; the controller
carries ``d`` over into the next push amount,
:class:`~mpcpush.control.pushing.PushingController`); a negative push amount (the object
pushed the yielding hands back, eq 3) is a backward step.

Timing against the paper (Tp = 2.7 s, Ts = 0.8 s): the pushing phase lasts Tp and each step
Ts, except the first step of a stepping phase, whose double support is ``release`` = 0.4 s
instead of 0.2 s (that step lasts 1.0 s). The cycle is planned when the pushing phase ends
(Fig. 2), with the COG at rest between the feet, and the connection re-solves its first
section (Section V): with 0.2 s that section must start the COG moving sideways to the stance
foot in 0.2 s, and its ZMP swings 16 mm outside the feet (to y = -0.166 m with the feet at
+-0.09 m); 0.35 s keeps it at least one half sole width (60 mm) inside, and the 0.4 s also
give the hands the time to back off before the foot lifts. :func:`planned_zmp_margin`
measures this from any plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.lipm.model import LIPMState
from mpcpush.lipm.spline import PiecewisePolynomial, from_sections, hermite_cubic
from mpcpush.lipm.support import SupportPolygon, double_support_polygon, foot_polygon
from mpcpush.lipm.trajectory import Trajectory
from mpcpush.planning.interface import PlanningProblem
from mpcpush.scenario.gait import Phase, PhaseKind, PhaseTimeline
from mpcpush.scenario.model import positive_fields
from mpcpush.scenario.types import Side

Point = tuple[float, float]


@dataclass(frozen=True)
class PushingTiming:
    """Durations of the cycle [s] (paper: Tp = 2.7, Ts = 0.8) and the no-step threshold [m].

    Attributes:
        push: pushing phase Tp [s]. step: one step Ts (double plus single support) [s].
        step_double_support: double support of the second step [s].
        release: double support of the first step, in which the hands back off [s] (see the
            module docstring: it must be long enough for the re-solved first section).
        transfer: double support at the start of the pushing phase, before the force rises [s].
        force_ramp: rise and fall of the desired force [s].
        min_step: push amounts with a smaller magnitude take no step [m].
    """

    push: float = 2.7
    step: float = 0.8
    step_double_support: float = 0.2
    release: float = 0.4
    transfer: float = 0.2
    force_ramp: float = 0.3
    min_step: float = 0.01

    def __post_init__(self) -> None:
        positive_fields(self, {"push": "s", "step": "s", "step_double_support": "s", "release": "s",
                               "transfer": "s",
                               "force_ramp": "s", "min_step": "m"}, "timing.")
        for name in ("step_double_support", "release"):
            if getattr(self, name) >= self.step:
                raise ScenarioError(f"timing.{name}", getattr(self, name),
                                    f"must be shorter than the step ({self.step} s)")
        if self.transfer + 2 * self.force_ramp >= self.push:
            raise ScenarioError("timing.push", self.push,
                                "must exceed transfer + 2 force_ramp so that the push holds")

    @property
    def stepping(self) -> float:
        """Duration of the stepping phase (two steps, the first with the release) [s]."""
        return 2.0 * self.step + self.release - self.step_double_support


@dataclass(frozen=True)
class PushingCycle:
    """The phases of one cycle and its desired-force profile.

    Attributes:
        timeline: phases with the *virtual* ZMP reference (leaning by eq 1 while pushing);
            the support polygons of the push phases are those of the virtual ZMP (the real
            polygon moved by the lean).
        force: desired pushing force ``f_xd(t)`` [N], a 1-D spline on the same knots.
        step_length: the step of this cycle [m] (0 when no step is taken).
        push_begin, push_end: the pushing phase [s].
        left, right: foot positions during the pushing phase [m].
        lean: forward shift of the virtual ZMP at full force [m] (eq 1).
        full_force: the desired force ``f_xd`` at which the lean is full [N].
    """

    timeline: PhaseTimeline
    force: PiecewisePolynomial
    step_length: float
    push_begin: float
    push_end: float
    left: Point
    right: Point
    lean: float = 0.0
    full_force: float = 0.0

    def desired_force(self, t: float) -> float:
        """The desired hand force f_xd at time ``t`` [N] (the x part of the cycle's force profile)."""
        return self.force.at(t)[0]

    def lean_at(self, t: np.ndarray) -> np.ndarray:
        """Forward shift of the virtual ZMP at times ``t`` [m]: ``lean f_xd(t) / f_xd``."""
        t = np.asarray(t, dtype=float)
        if self.full_force <= 0.0:
            return np.zeros(t.shape)
        inside = (t >= self.push_begin) & (t <= self.push_end)
        return np.where(inside, self.lean * self.force(t)[:, 0] / self.full_force, 0.0)

    def pushing(self, t: float) -> bool:
        """Whether ``t`` [s] is inside the pushing phase of this cycle."""
        return self.push_begin <= t < self.push_end


def pushing_cycle(t0: float, left: Point, right: Point, zmp_start: Point, step_length: float,
                  lean: float, desired_force: float, timing: PushingTiming,
                  foot_length: float, foot_width: float) -> PushingCycle:
    """The cycle starting at ``t0`` with feet side by side at ``left``/``right``.

    ``step_length`` is the last push amount [m], ``lean`` eq (1)'s forward offset of the
    virtual ZMP at full force [m], ``zmp_start`` the ZMP at ``t0``.
    """
    size = (foot_length, foot_width)
    phases: list[Phase] = []
    forces: list[np.ndarray] = []
    t = t0
    zmp = zmp_start
    feet = {"left": left, "right": right}

    def add(kind: PhaseKind, duration: float, zmp_end: Point, support: SupportPolygon,
            f_begin: float = 0.0, f_end: float = 0.0, swing: Side | None = None,
            landing: Point | None = None) -> None:
        nonlocal t, zmp
        phases.append(Phase(kind, t, t + duration, feet["left"], feet["right"], zmp, zmp_end,
                            support, swing=swing, landing=landing))
        forces.append(hermite_cubic([f_begin], [f_end], duration))
        t += duration
        zmp = zmp_end

    stepping = abs(step_length) >= timing.min_step
    if stepping:
        ss = timing.step - timing.step_double_support
        order: tuple[tuple[Side, Side], ...] = (("right", "left"), ("left", "right"))
        for k, (swing, stance) in enumerate(order):
            both = double_support_polygon(feet["left"], feet["right"], *size)
            add("double", timing.release if k == 0 else timing.step_double_support, feet[stance], both)
            landing = (feet[swing][0] + step_length, feet[swing][1])
            add("single", ss, feet[stance], foot_polygon(feet[stance], *size), swing=swing,
                landing=landing)
            feet[swing] = landing
    middle = (0.5 * (feet["left"][0] + feet["right"][0]), 0.5 * (feet["left"][1] + feet["right"][1]))
    leaned = (middle[0] + lean, middle[1])
    both = double_support_polygon(feet["left"], feet["right"], *size)
    # the virtual ZMP's support: the real polygon moved by the lean (eq 1), and while the
    # force ramps, the hull of both positions
    corners = both.vertices
    moved = corners + np.array([lean, 0.0])
    shifted = SupportPolygon.from_points(moved)
    ramp = SupportPolygon.from_points(np.vstack([corners, moved]))
    push_begin = t
    hold = timing.push - timing.transfer - 2 * timing.force_ramp
    add("double", timing.transfer, middle, both)
    add("push", timing.force_ramp, leaned, ramp, 0.0, desired_force)
    add("push", hold, leaned, shifted, desired_force, desired_force)
    add("push", timing.force_ramp, middle, ramp, desired_force, 0.0)
    timeline = PhaseTimeline(tuple(phases), foot_length, foot_width)
    force = from_sections(timeline.knots, forces)
    return PushingCycle(timeline, force, step_length if stepping else 0.0, push_begin, t,
                        feet["left"], feet["right"], lean, desired_force)


def plan_timeline(cycle: PushingCycle, state: LIPMState) -> PhaseTimeline:
    """The phases a plan of ``cycle`` from ``state`` covers: the cycle's, preceded by a standing
    phase when the state is earlier than the cycle (the first cycle, planned while the robot
    stands and its palms reach the object), which holds the ZMP where it is until then, in
    double support on the cycle's initial feet."""
    timeline = cycle.timeline
    if state.t < timeline.t0 - 1e-12:
        first = timeline.phases[0]
        zmp = (float(state.zmp[0]), float(state.zmp[1]))
        stand = Phase("stop", state.t, timeline.t0, first.left, first.right, zmp, zmp,
                      double_support_polygon(first.left, first.right, timeline.foot_length,
                                             timeline.foot_width))
        timeline = PhaseTimeline((stand, *timeline.phases), timeline.foot_length,
                                 timeline.foot_width)
    return timeline


def cycle_problem(cycle: PushingCycle, state: LIPMState, omega: float, dt: float,
                  terminal: str = "dcm", timeline: PhaseTimeline | None = None) -> PlanningProblem:
    """The planning problem that connects ``cycle`` to ``state`` (Section V), normally at the
    cycle's start (the end of the previous pushing phase), over ``timeline``
    (:func:`plan_timeline` of both, made here if not given)."""
    if timeline is None:
        timeline = plan_timeline(cycle, state)
    return PlanningProblem(initial=state, zmp_reference=timeline.zmp_reference(), omega=omega,
                           dt=dt, supports=timeline.supports(), terminal=terminal)


def real_support(phase: Phase, foot_length: float, foot_width: float) -> SupportPolygon:
    """The polygon of the feet that carry the robot in ``phase`` (not moved by any lean): the
    stance sole in single support, the hull of both soles otherwise."""
    if phase.kind == "single":
        stance = phase.right if phase.swing == "left" else phase.left
        return foot_polygon(stance, foot_length, foot_width)
    return double_support_polygon(phase.left, phase.right, foot_length, foot_width)


def planned_zmp_margins(cycle: PushingCycle, plan: Trajectory, t: np.ndarray) -> np.ndarray:
    """Signed distance [m] of the plan's ZMP to the support at times ``t`` (> 0: inside).

    While pushing the plan follows a virtual ZMP leaning by ``cycle.lean_at(t)`` (eq 1's
    shift for the desired force); it is compared with the real feet polygon moved by that
    lean, i.e. the planned ZMP minus the lean with the real polygon. In the stepping phase
    the polygon is the stance sole or both soles. Times before the cycle (the standing phase
    that precedes the first one) use its first phase's feet.
    """
    t = np.asarray(t, dtype=float)
    zmp = np.array(plan.evaluate(t).zmp(plan.omega), dtype=float)
    zmp[:, 0] -= cycle.lean_at(t)
    tl = cycle.timeline
    idx = np.clip(np.searchsorted(tl.knots, t, side="right") - 1, 0, len(tl.phases) - 1)
    out = np.empty(len(t))
    for j in np.unique(idx):
        sel = idx == j
        out[sel] = real_support(tl.phases[j], tl.foot_length, tl.foot_width).margin(zmp[sel])
    return out


def planned_zmp_margin(cycle: PushingCycle, plan: Trajectory, t_begin: float | None = None,
                       t_end: float | None = None, dt: float = 0.002) -> float:
    """The smallest :func:`planned_zmp_margins` [m] of ``plan`` on ``[t_begin, t_end]``
    (default: the plan's start to the cycle's push end), sampled every ``dt`` [s] and at both
    ends. A controller evaluates each connected plan from its connection to the next one."""
    t0 = plan.t0 if t_begin is None else float(t_begin)
    t1 = min(plan.tf, cycle.push_end) if t_end is None else float(t_end)
    if not (dt > 0.0 and t1 >= t0):
        raise ValueError(f"planned_zmp_margin: need dt > 0 and t_end >= t_begin, got "
                         f"dt={dt!r}, [{t0!r}, {t1!r}]")
    t = np.append(np.arange(t0, t1, dt), t1)
    return float(planned_zmp_margins(cycle, plan, t).min())
