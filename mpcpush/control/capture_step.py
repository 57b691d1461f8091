"""A capture step in the stop-and-push gait: let go, step where the DCM goes, re-contact, resume.

The paper's gait pushes in double support and has no answer to a push on the robot itself
beyond the ankles and the DCM stabilizer. When the measured DCM ``xi = c + c_dot / omega``
comes closer than :attr:`CaptureParams.margin` to the edge of the feet (or leaves them) during a
pushing phase (:func:`needs_capture`), the controller
(:class:`~mpcpush.control.pushing.PushingController`):

1. lets go: the pushing phase is cut (:func:`~mpcpush.control.push_end.ramp_down`): the arm
   impedance's force target ramps from its value to 0 over :attr:`CaptureParams.release`
   (eq 3 with a falling ``f_xd``: the hands yield until the contact carries no force), eq (1)'s
   lean with it;
2. then replans from the *measured* COG state (the plan knew nothing of the push) the cycle of
   :func:`capture_cycle`: a double support in which the ZMP goes to the stance foot and the
   hands back off the object, the capture step (the foot on the side the DCM went to lands at
   the capture point predicted at touchdown, :func:`capture_landing`), a double support to the
   middle of the new feet, and a pushing phase there (the transfer brings the hands back onto
   the object, the force ramps up again: re-contact and resume).

The palms are off the object while a foot is lifted (the rule of the stop-and-push gait).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpcpush.control.capture import place_landing
from mpcpush.control.cycle import PushingCycle, PushingTiming, pushing_cycle
from mpcpush.control.impedance import ArmImpedance
from mpcpush.control.pushed_back import pushed_back
from mpcpush.errors import ScenarioError
from mpcpush.lipm.model import LIPMState, dcm
from mpcpush.lipm.spline import from_sections, hermite_cubic
from mpcpush.lipm.support import double_support_polygon, foot_polygon
from mpcpush.scenario.gait import Phase, PhaseTimeline
from mpcpush.scenario.model import positive_fields
from mpcpush.scenario.types import Side
from mpcpush.sim.measurement import Measurement

Point = tuple[float, float]
TINY_STEP = 1e-9
"""[m]: the ``step_length`` of a capture cycle whose foot lands exactly beside (a cycle with a
step for the hands; the step itself is sideways)."""


@dataclass(frozen=True)
class CaptureParams:
    """When and how the stop-and-push gait takes a capture step.

    Attributes:
        margin: the measured DCM closer than this to the feet's edge triggers the step [m]
            (0: the DCM outside the feet; the default push keeps it >= 18 mm inside, ahead,
            while pushing).
        unloaded: a sole carrying less than this while pushing (the robot on one foot) triggers
            the step [N] (``mpcpush.loop.contacts.LOADED``).
        inset: how far inside the stance sole's edges its ZMP is held [m].
        release: the force target's ramp to 0, in double support [s].
        shift: double support after it: the ZMP to the stance foot, the hands back off
            (at least the controller's ``back_off_time``) [s].
        swing: single support of the capture step [s].
        settle: double support after it, the ZMP to the middle of the new feet [s].
        max_reach: farthest the swing foot lands from the stance foot, along x and y [m].
        min_gap: closest the swing foot lands to the stance foot sideways [m].
    """

    margin: float = 0.0
    unloaded: float = 20.0
    inset: float = 0.02
    release: float = 0.15
    shift: float = 0.3
    swing: float = 0.5
    settle: float = 0.4
    max_reach: float = 0.3
    min_gap: float = 0.16

    def __post_init__(self) -> None:
        positive_fields(self, {"unloaded": "N", "inset": "m", "release": "s", "shift": "s",
                               "swing": "s", "settle": "s", "max_reach": "m", "min_gap": "m"},
                        "capture.")
        if not (math.isfinite(self.margin) and abs(self.margin) < 0.1):
            raise ScenarioError("capture.margin", self.margin, "must be within +-0.1 m")


Edges = tuple[tuple[float, float, float], ...]
"""A support polygon's edge lines ``(n_x, n_y, h)``: unit outward normal and offset [m]."""


def capture_support(cycle: PushingCycle, foot_length: float, foot_width: float) -> Edges:
    """The edge lines of the feet of ``cycle``'s pushing phase (both soles), where the measured
    DCM must stay, as plain floats (checked at every control step)."""
    support = double_support_polygon(cycle.left, cycle.right, foot_length, foot_width)
    return tuple((float(a[0]), float(a[1]), float(h)) for a, h in zip(support.A, support.b, strict=True))


def needs_capture(edges: Edges, dcm: tuple[float, float], loads: tuple[float, float],
                  params: CaptureParams) -> bool:
    """Whether a pushing phase on the feet of ``edges`` needs a capture step: a sole carries less
    than ``unloaded`` of the vertical ``loads`` (left, right) [N] (the robot is on one foot), or
    the measured ``dcm`` (x, y) [m] is closer than ``margin`` to the feet's edge (the margin of
    :meth:`~mpcpush.lipm.support.SupportPolygon.margin`)."""
    if min(loads) < params.unloaded:
        return True
    x, y = dcm
    return min(h - nx * x - ny * y for nx, ny, h in edges) < params.margin


def swing_side(cycle: PushingCycle, dcm: np.ndarray, loads: tuple[float, float]) -> Side:
    """The foot that steps: the unloaded one if the robot is on one foot (``loads`` (left,
    right) [N]: the lighter), else the one on the side the DCM has gone to."""
    if loads[0] != loads[1] and min(loads) < max(loads) * 0.5:
        return "left" if loads[0] < loads[1] else "right"
    middle_y = 0.5 * (cycle.left[1] + cycle.right[1])
    return "left" if float(dcm[1]) >= middle_y else "right"


def stance_zmp(stance: Point, dcm: np.ndarray, foot_length: float, foot_width: float,
               inset: float) -> Point:
    """The ZMP the stance sole holds: the point of the sole, ``inset`` [m] inside its edges,
    nearest the DCM (the ankles hold the ZMP there, the DCM moves least)."""
    half = np.array([0.5 * foot_length - inset, 0.5 * foot_width - inset])
    p = np.clip(np.asarray(dcm, dtype=float), np.asarray(stance) - half, np.asarray(stance) + half)
    return (float(p[0]), float(p[1]))


def capture_landing(cycle: PushingCycle, dcm: np.ndarray, swing: Side, zmp: Point, omega: float,
                    delay: float, params: CaptureParams) -> Point:
    """Where the swing foot lands: the DCM predicted ``delay`` [s] ahead (at touchdown) with the
    ZMP held at ``zmp`` on the stance sole, ``p + (xi - p) e^{omega delay}``, within
    :attr:`CaptureParams.max_reach` of the stance foot and at least ``min_gap`` beside it."""
    stance = cycle.right if swing == "left" else cycle.left
    p = np.asarray(zmp, dtype=float)
    predicted = p + (np.asarray(dcm, dtype=float) - p) * math.exp(omega * delay)
    y = float(np.clip(predicted[1], stance[1] - params.max_reach, stance[1] + params.max_reach))
    return place_landing(swing, stance, float(predicted[0] - stance[0]), y, np.zeros(2),
                         params.max_reach, params.max_reach, params.min_gap)


def capture_cycle(t: float, cycle: PushingCycle, zmp: Point, dcm: np.ndarray, swing: Side,
                  omega: float, lean: float, desired_force: float, timing: PushingTiming,
                  foot_length: float, foot_width: float, params: CaptureParams) -> PushingCycle:
    """The cycle from ``t`` [s] (the hands let go, the feet of ``cycle``) with a capture step
    for the measured ``dcm`` [m]: ``shift`` of double support (the ZMP from ``zmp`` to the
    stance sole's point nearest the DCM, :func:`stance_zmp`; the hands back off), the step of
    ``swing``, ``settle``, then a pushing phase on the new feet
    (eq 1's ``lean`` [m] at ``desired_force`` [N]). Its ``step_length`` is the swing foot's
    travel along x (nonzero: a cycle with a step, whose hands are off the object while it
    steps)."""
    stance = cycle.right if swing == "left" else cycle.left
    hold = stance_zmp(stance, dcm, foot_length, foot_width, params.inset)
    landing = capture_landing(cycle, dcm, swing, hold, omega, params.shift + params.swing, params)
    feet = {"left": cycle.left, "right": cycle.right}
    both = double_support_polygon(feet["left"], feet["right"], foot_length, foot_width)
    shift = Phase("double", t, t + params.shift, feet["left"], feet["right"], zmp, hold, both)
    t1 = t + params.shift
    step = Phase("single", t1, t1 + params.swing, feet["left"], feet["right"], hold, hold,
                 foot_polygon(stance, foot_length, foot_width), swing=swing, landing=landing)
    feet[swing] = landing
    t2 = t1 + params.swing
    middle = (0.5 * (feet["left"][0] + feet["right"][0]), 0.5 * (feet["left"][1] + feet["right"][1]))
    settle = Phase("double", t2, t2 + params.settle, feet["left"], feet["right"], hold, middle,
                   double_support_polygon(feet["left"], feet["right"], foot_length, foot_width))
    push = pushing_cycle(t2 + params.settle, feet["left"], feet["right"], middle, 0.0, lean,
                         desired_force, timing, foot_length, foot_width)
    timeline = PhaseTimeline((shift, step, settle, *push.timeline.phases), foot_length, foot_width)
    zero = [hermite_cubic([0.0], [0.0], d) for d in (params.shift, params.swing, params.settle)]
    sections = zero + [hermite_cubic([push.desired_force(p.t_begin)], [push.desired_force(p.t_end)],
                                     p.t_end - p.t_begin) for p in push.timeline.phases]
    force = from_sections(timeline.knots, sections)
    travel = landing[0] - (cycle.left[0] if swing == "left" else cycle.right[0])
    return PushingCycle(timeline, force, travel if travel != 0.0 else TINY_STEP, push.push_begin,
                        push.push_end, feet["left"], feet["right"], lean, desired_force)


class CaptureStep:
    """The capture-step state of the stop-and-push controller
    (:class:`~mpcpush.control.pushing.PushingController` owns one): the trigger
    (:meth:`check`), the hands letting go (:attr:`pending`), then the capture cycle
    (:meth:`plan`) from the last measurement (:attr:`measured`)."""

    def __init__(self, params: CaptureParams | None = None) -> None:
        self.params = CaptureParams() if params is None else params
        self.enabled = True  # False: never let go (the leaning controller's heavy pushes)
        self.pending = False  # the hands are letting go; the capture cycle is planned after
        self.swing: Side = "left"
        self.measured: Measurement | None = None  # the last measurement
        self._support: tuple[PushingCycle | None, Edges] = (None, ())

    def check(self, cycle: PushingCycle, m: Measurement, omega: float, sole: Point,
              impedance: ArmImpedance, desired_force: float) -> bool:
        """Whether to let go now, in the pushing phase of ``cycle``: :func:`needs_capture` for
        the measured DCM ``c + c_dot / omega`` and sole loads of ``m``, and the object is not
        pushed at the robot (:func:`~mpcpush.control.pushed_back.pushed_back`); then
        :attr:`pending` and the swing foot (:func:`swing_side`) are set."""
        if not self.enabled:
            return False
        if self._support[0] is not cycle:
            self._support = (cycle, capture_support(cycle, *sole))
        com, vel, w = m.com, m.com_vel, omega
        xi = (float(com[0]) + float(vel[0]) / w, float(com[1]) + float(vel[1]) / w)  # the DCM
        loads = (m.floor.left_force_z, m.floor.right_force_z)
        if needs_capture(self._support[1], xi, loads, self.params) \
                and not pushed_back(impedance, m.hand_force, desired_force):
            self.pending, self.swing = True, swing_side(cycle, np.array(xi), loads)
            return True
        return False

    def plan(self, t: float, cycle: PushingCycle, zmp: np.ndarray, omega: float, lean: float,
             desired_force: float, timing: PushingTiming, sole: Point) -> tuple[PushingCycle, LIPMState]:
        """The hands have let go at ``t`` [s]: the capture cycle (:func:`capture_cycle`) from
        the feet of ``cycle``, the plan's ``zmp`` and the measured DCM, and the measured COG
        state it is planned from."""
        m = self.measured
        assert m is not None
        self.pending = False
        xi = dcm(m.com[:2], m.com_vel[:2], omega)
        new = capture_cycle(t, cycle, (float(zmp[0]), float(zmp[1])), xi, self.swing, omega, lean,
                            desired_force, timing, *sole, self.params)
        return new, LIPMState.make(t, m.com[:2], m.com_vel[:2], zmp)
