"""The continuous pushing gait's parameters (:class:`ContinuousGait`, :class:`StepTiming`) and
its steps as gait phases and a ZMP reference.

Where the paper's cycle (:mod:`mpcpush.control.cycle`) stops to push and steps without
pushing, the continuous gait walks while the hands push. Each plan, made at a touchdown (or
while standing, or when a step is adjusted), is a list of :class:`Step`\\ s from the current
feet followed by a closing double support to the middle of the feet and a final stop:

    for each step: double support ``double_support`` (the ZMP moves to the stance foot, the
    other foot's centre), then single support ``single_support`` (the ``swing`` foot moves to
    ``landing``); then double support ``final_double`` to the middle of the feet and a stop
    ``final_stop``.

A step whose ``double_support`` is 0 is the single support in progress (a plan made during a
swing, the timeline starting at its lift-off). Without steps the plan is standing: the ZMP
moves to the middle of the feet and stays there. The ZMP reference is that of the real ZMP
(the hand force's shift, eq 1, enters the plan through the force profile,
:mod:`mpcpush.control.balance`); the support polygons are the real ones.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from mpcpush.errors import ScenarioError
from mpcpush.lipm.support import SupportPolygon, double_support_polygon, foot_polygon
from mpcpush.scenario.gait import Phase, PhaseKind, PhaseTimeline
from mpcpush.scenario.model import positive_fields
from mpcpush.scenario.types import Side

Point = tuple[float, float]


@dataclass(frozen=True)
class StepTiming:
    """Durations of the continuous gait [s] and its step limits [m].

    Attributes:
        double_support: double support of each step while walking (paper: Ts = 0.8 s per step,
            the 0.2 s of the stop-and-push gait's second step) [s].
        single_support: single support of each step [s].
        start: first double support when walking starts from standing [s]: the COG must start
            its sideways motion to the stance foot from rest (the stop-and-push gait's 0.4 s
            release, for the same reason).
        min_single_support: the shortest single support of an adapted step [s].
        final_double: double support to the middle of the feet after the last planned step [s].
        final_stop: the stop closing every plan (terminal condition) [s].
        stand: how often the plan is renewed while standing [s].
        horizon: steps planned ahead at every replan [-].
        min_step: a step shorter than this is not taken: the gait closes its feet and stands [m].
    """

    double_support: float = 0.2
    single_support: float = 0.6
    start: float = 0.6
    min_single_support: float = 0.45
    final_double: float = 0.2
    final_stop: float = 1.0
    stand: float = 0.5
    horizon: int = 3
    min_step: float = 0.02

    def __post_init__(self) -> None:
        positive_fields(self, {"double_support": "s", "single_support": "s", "start": "s",
                               "min_single_support": "s", "final_double": "s", "final_stop": "s",
                               "stand": "s", "min_step": "m"}, "steps.")
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int) or self.horizon < 1:
            raise ScenarioError("steps.horizon", self.horizon, "expected an integer >= 1")
        if self.min_single_support > self.single_support:
            raise ScenarioError("steps.min_single_support", self.min_single_support,
                                f"must be <= single_support ({self.single_support} s)")

    @property
    def step(self) -> float:
        """One step while walking (Ts) [s]."""
        return self.double_support + self.single_support


@dataclass(frozen=True)
class Step:
    """One step: ``swing`` lands on ``landing`` after ``double_support`` then ``single_support``.

    Attributes:
        swing: the moving foot.
        landing: where it lands (x, y) [m].
        double_support: before it lifts [s] (0: the timeline starts at its lift-off).
        single_support: its swing [s].
    """

    swing: Side
    landing: Point
    double_support: float
    single_support: float


def step_timeline(t0: float, left: Point, right: Point, zmp_start: Point, steps: Sequence[Step],
                  timing: StepTiming, foot_length: float, foot_width: float) -> PhaseTimeline:
    """The phases of ``steps`` from ``t0`` with the feet at ``left``/``right`` and the ZMP at
    ``zmp_start``, then the closing double support and the final stop (module docstring)."""
    size = (foot_length, foot_width)
    feet: dict[Side, Point] = {"left": left, "right": right}
    phases: list[Phase] = []
    t, zmp = t0, zmp_start

    def add(kind: PhaseKind, duration: float, zmp_end: Point, support: SupportPolygon,
            swing: Side | None = None, landing: Point | None = None) -> None:
        nonlocal t, zmp
        phases.append(Phase(kind, t, t + duration, feet["left"], feet["right"], zmp, zmp_end,
                            support, swing=swing, landing=landing))
        t += duration
        zmp = zmp_end

    for k, s in enumerate(steps):
        stance: Side = "right" if s.swing == "left" else "left"
        if s.double_support > 0.0:
            add("double", s.double_support, feet[stance],
                double_support_polygon(feet["left"], feet["right"], *size))
        elif k > 0:
            raise ScenarioError("steps", k, "only the first step may start at its lift-off")
        add("single", s.single_support, feet[stance], foot_polygon(feet[stance], *size),
            swing=s.swing, landing=s.landing)
        feet[s.swing] = s.landing
    middle = (0.5 * (feet["left"][0] + feet["right"][0]), 0.5 * (feet["left"][1] + feet["right"][1]))
    both = double_support_polygon(feet["left"], feet["right"], *size)
    add("double", timing.final_double if steps else timing.stand, middle, both)
    add("stop", timing.final_stop, middle, both)
    return PhaseTimeline(tuple(phases), foot_length, foot_width)


def walking_steps(first_swing: Side, left: Point, right: Point, lengths: Sequence[float],
                  timing: StepTiming, first_double: float, lateral: Sequence[float] | None = None,
                  first_single: float | None = None) -> list[Step]:
    """Steps of ``lengths`` [m] (each landing ahead of the stance foot), alternating from
    ``first_swing``; ``lateral`` [m] moves each landing sideways from the swing foot's current
    y; the first step's double and single supports are ``first_double`` and ``first_single``
    (default ``timing.single_support``)."""
    feet: dict[Side, Point] = {"left": left, "right": right}
    out: list[Step] = []
    swing = first_swing
    for k, length in enumerate(lengths):
        stance: Side = "right" if swing == "left" else "left"
        dy = 0.0 if lateral is None else float(lateral[k])
        landing = (feet[stance][0] + float(length), feet[swing][1] + dy)
        ds = first_double if k == 0 else timing.double_support
        ss = timing.single_support if (k > 0 or first_single is None) else first_single
        out.append(Step(swing, landing, ds, ss))
        feet[swing] = landing
        swing = stance
    return out


CONNECTIONS = ("plan", "measured")
"""The states a continuous gait's replan may connect from (``ContinuousGait.connect``)."""
SOLE_GAP = 0.03
"""The least clearance [m] between the soles' inner edges (the continuous gait's ``min_gap``
is the sole width plus this: 0.15 m on the built-in humanoid)."""


@dataclass(frozen=True)
class ContinuousGait:
    """Parameters of the continuous pushing gait (:mod:`mpcpush.control.continuous`).

    Attributes:
        steps: step timing and the no-step threshold.
        damping: the impedance's damping ``c`` in this gait [N s/m]: the hands' steady speed
            behind a sliding object is ``(f_xd - mu m_o g) / c`` (eq 3) and the gait walks at it;
            the paper's 500 N s/m gives the 5 kg object 0.11 m/s, 300 N s/m 0.18 m/s.
        max_step: the longest step from the hand travel (the paper's 0.17 m push cap) [m].
        max_reach: the longest distance between the soles in double support (the legs'
            reach, also for adapted steps) [m].
        step_gain: step length per metre of the hands' offset error [-].
        max_step_increase: the most a step may be longer than the previous one (0 when
            standing) [m]: the gait accelerates over a few steps.
        recent: the window of the hands' recent progress [s]: a step is no longer than that
            progress allows (the object stuck or held since the last step).
        start_offset: the hands' offset error at which a standing robot starts walking [m].
        force_margin: distance the real ZMP keeps from the support's edges whatever the hand
            force (:class:`~mpcpush.control.balance.ForceBalance`) [m].
        force_ramp: rise of the desired force when the push begins [s].
        capture_gain: landing offset per metre of DCM error beyond the dead band [-].
        capture_deadband: DCM error at lift-off the stabilizer is left to correct [m] (walking
            at 0.17 m/s leaves up to 2 cm, mostly in single support).
        max_adjust: largest landing offset of one step adjustment [m].
        max_back: how far behind the stance foot an adjusted step may land [m].
        adjust_threshold: DCM error that moves the swinging foot's landing mid-swing [m].
        min_gap: the smallest lateral distance between the soles' centres [m].
        hand_weight: IK weight of the hand position tasks in this gait [-] (the hands stay on
            the object while the feet move: softer than the stop-and-push gait's 30, so that
            the landing jolts the arms less).
        connect: the state a touchdown's (or a standing check's) replan connects from:
            ``"plan"``, the current plan's (the COG, COG velocity, ZMP and ZMP velocity
            commands continuous; the measured state enters through the force and the step
            adjustment), or ``"measured"``, the measured COG position and velocity with the
            plan's ZMP (the commands jump by the tracking error at each touchdown).
        dcm_zmp: how far the DCM stabilizer moves the real ZMP per metre of DCM error [-]
            (about 1 + its gain): the desired force's limit is computed at the planned ZMP
            moved so, since a robot behind its plan has its ZMP pulled back and less room left
            for the hand force's shift.
    """

    steps: StepTiming = field(default_factory=StepTiming)
    damping: float = 260.0
    max_step: float = 0.17
    max_reach: float = 0.28
    step_gain: float = 0.5
    max_step_increase: float = 0.05
    recent: float = 0.2
    start_offset: float = 0.02
    force_margin: float = 0.03
    force_ramp: float = 0.3
    capture_gain: float = 2.0
    capture_deadband: float = 0.02
    max_adjust: float = 0.08
    max_back: float = 0.08
    adjust_threshold: float = 0.05
    min_gap: float = 0.15
    hand_weight: float = 30.0
    dcm_zmp: float = 2.0
    connect: str = "plan"

    @classmethod
    def for_robot(cls, max_step: float, max_reach: float, sole_width: float, step_time: float,
                  double_support: float, **options: Any) -> ContinuousGait:
        """The gait scaled to a robot: steps up to its push cap ``max_step`` [m] within its
        legs' reach ``max_reach`` [m], the soles' centres at least ``SOLE_GAP`` beyond its
        ``sole_width`` [m] apart, each step ``step_time`` [s] with ``double_support`` [s] (the
        stop-and-push gait's step); ``options`` the other fields. For the built-in humanoid
        (0.17, 0.279, 0.12, 0.8, 0.2) these are the defaults but ``max_reach`` (0.28: a bound
        its steps, at most 0.17 + ``max_adjust`` = 0.25 m, do not reach)."""
        single = round(step_time - double_support, 9)  # [s] to the ns: 0.8 - 0.2 is 0.6
        steps = StepTiming(double_support=double_support, single_support=single,
                           min_single_support=min(StepTiming.min_single_support, single))
        return cls(steps=steps, max_step=max_step, max_reach=max_reach,
                   min_gap=sole_width + SOLE_GAP, **options)

    def __post_init__(self) -> None:
        positive_fields(self, {"damping": "N s/m", "max_step": "m", "max_reach": "m",
                               "start_offset": "m", "max_step_increase": "m", "recent": "s",
                               "force_ramp": "s", "max_adjust": "m", "adjust_threshold": "m",
                               "min_gap": "m", "hand_weight": "-"}, "continuous.")
        for name in ("step_gain", "force_margin", "capture_gain", "capture_deadband", "max_back",
                     "dcm_zmp"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ScenarioError(f"continuous.{name}", v, "must be >= 0")
        if self.connect not in CONNECTIONS:
            raise ScenarioError("continuous.connect", self.connect, f"expected one of {list(CONNECTIONS)}")
        if self.max_step > self.max_reach:
            raise ScenarioError("continuous.max_step", self.max_step,
                                f"must be <= max_reach ({self.max_reach} m)")
