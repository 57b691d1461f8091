"""The continuous pushing gait: the hands push by impedance (eqs 3-4) while the robot walks.

Beyond the paper, which stops to push and steps without pushing (:mod:`.pushing`). Here the
arm impedance never stops: the hands follow eq (4) from the wrist force at every control step
(desired force ramped in once after the approach), and the gait follows the object:

- **Steps from the object's progress.** At every touchdown the next step's length is the hand
  travel since the last step (the object's progress, as the paper's push amount) plus
  ``step_gain`` times the hands' offset error (the hands' distance ahead of the planned COG
  minus its value when the push began), within ``[0, max_step]`` (0.17 m, the paper's cap):
  the body keeps pace with the hands. A step shorter than ``StepTiming.min_step`` closes the
  feet and the robot stands, still pushing; while standing it starts again when the hands are
  ``start_offset`` ahead of their place.
- **The hand force in the analytic plan** (eq 1). Every plan carries the force expected in
  each section, the mean force measured over the last step within what the support can hold
  (:func:`~.balance.expected_force`): the pendulum follows the virtual ZMP, the real ZMP
  reference plus its shift, so the COG is still the closed form of eqs 5-17 and the
  connection joins it to the current plan with COG position and velocity and ZMP position
  and velocity continuous (:meth:`~mpcpush.planning.interface.PlanningProblem.virtual_zmp_reference`).
- **Balance on one foot** (:mod:`.balance`): the impedance's desired force is limited at every
  control step to the force whose shift the support of that phase (the stance sole in single
  support) holds with ``force_margin``, for the planned ZMP and the expected force.
- **Steps that adapt** (capture-point step adjustment). When a foot lifts, the measured DCM
  is compared with the planned one; beyond ``capture_deadband`` the landing moves by
  ``capture_gain`` times the error beyond it (at most ``max_adjust``), and the swing is made
  quicker (down to ``StepTiming.min_single_support``) when more was wanted. Later in the swing
  an error beyond ``adjust_threshold`` (a push) moves the landing again. Both are replans from
  the swing's start, logged (:attr:`adaptations`). The lift-off, not the touchdown, is where
  the error is read: the object's sticking or release shows in the DCM during the double
  support after a touchdown. A planner that places footsteps itself (``herdt``, Herdt et al.
  2010) replaces this rule: the controller lands where its plan puts the footholds.

Every replan is connected from the current plan's state (Section V), so the COG, COG velocity
and ZMP commands are continuous; the measured state enters through the force and the step
adjustment, never as a jump of the reference.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from mpcpush.control.balance import ForceBalance, expected_force
from mpcpush.control.capture import Adaptation, capture_offset, place_landing
from mpcpush.control.feet import SwitchedFeet, TimelineFeet, cubic_blend
from mpcpush.control.hands import HandTargets
from mpcpush.control.impedance import ArmImpedance
from mpcpush.control.interface import Controller, References, Replan
from mpcpush.control.plan_reference import PlanReference
from mpcpush.control.pushing import PushingSetup, StartPose
from mpcpush.control.steps import ContinuousGait, Point, Step, step_timeline

__all__ = ["STAGES", "Adaptation", "ContinuousGait", "ContinuousPushingController"]
from mpcpush.lipm.model import LIPMState, dcm
from mpcpush.lipm.spline import PiecewisePolynomial
from mpcpush.lipm.trajectory import Trajectory, state_at
from mpcpush.planning.interface import HandForce, PlanningProblem
from mpcpush.planning.planner import Planner
from mpcpush.scenario.footholds import Footholds
from mpcpush.scenario.gait import PhaseTimeline
from mpcpush.scenario.types import Side
from mpcpush.sim.measurement import Measurement

PLACED = 0.005
"""A footstep the planner placed this far [m] from the nominal one is logged as adapted."""
STAGES = ("approach", "walking, double support", "walking, single support", "standing")
"""The stages of the continuous gait by the code of the log channel ``phase``."""


@dataclass
class _Pending:
    """The step in progress (or planned next): its foot, landing, touchdown time."""

    step: Step
    touchdown: float
    closing: bool
    adjusted: bool = False
    lifted: bool = False


def _point(v: Any) -> Point:
    return (float(v[0]), float(v[1]))


def _other(side: Side) -> Side:
    return "right" if side == "left" else "left"


class ContinuousPushingController(Controller):
    """COG, feet and hand references of the continuous pushing gait (module docstring)."""

    channels: ClassVar[Mapping[str, tuple[int, ...]]] = {
        "hand_force": (3,), "desired_force": (), "zmp_expected": (2,), "hand_target_x": (),
        "pushing": (), "cycle": (), "phase": (), "force_expected": (), "force_limit": (),
        "dcm_error": (2,)}

    def __init__(self, planner: Planner, setup: PushingSetup, gait: ContinuousGait,
                 pose: StartPose, dt: float, omega: float) -> None:
        """Args:
            planner: the COG planner of every replan.
            setup: pushing parameters shared with the stop-and-push gait (object face,
                impedance, hand placement and reach, approach, planner period).
            gait: the continuous gait's own parameters.
            pose: the robot's starting posture.
            dt: control period [s] (the impedance's sampling period, eq 4).
            omega: LIPM rate of the robot [1/s].
        """
        super().__init__()
        self.planner, self.setup, self.gait, self.omega, self.dt = planner, setup, gait, omega, dt
        self.timing = gait.steps
        self.balance = ForceBalance(setup.hand_height, setup.robot_mass, gait.force_margin)
        self.x_contact = setup.contact_x
        self.impedance = ArmImpedance(replace(setup.impedance, damping=gait.damping), dt,
                                      self.x_contact)
        self.hands = HandTargets(pose.hands, setup.hand_y, setup.hand_height, setup.approach)
        self.hand_x = self.x_contact
        com0 = np.asarray(pose.com, dtype=float)
        self.offset0 = self.x_contact - float(com0[0])  # hands ahead of the COG at the start
        self.feet: dict[Side, Point] = {"left": _point(pose.left_foot), "right": _point(pose.right_foot)}
        self.nominal_y = {s: self.feet[s][1] for s in ("left", "right")}
        self.pending: _Pending | None = None
        self.swing: Side = "right"
        self.next_check = setup.approach
        self.pieces: list[Trajectory] = []
        self.starts: list[float] = []
        self.timelines: list[PhaseTimeline] = []
        self.forces: list[PiecewisePolynomial] = []
        self.push_amounts: list[float] = []
        self.adaptations: list[Adaptation] = []
        self.landed: list[tuple[float, Side, Point, float]] = []  # (t, foot, landing, step length)
        self.reference: PlanReference | None = None
        self.feet_schedule: SwitchedFeet | None = None
        self._since = (0.0, self.x_contact, 0.0, 0)  # last replan: t, hand x, force sum, samples
        self._pushing = False
        self._dcm_error = np.zeros(2)
        self._history: deque[tuple[float, float]] = deque([(0.0, self.hand_x)])
        state = LIPMState.make(0.0, com0, (0.0, 0.0), com0, (0.0, 0.0))
        self._plan(0.0, 0.0, state, [], (float(com0[0]), float(com0[1])), 0.0, "start")

    # --- planning -------------------------------------------------------------------------
    @property
    def walking(self) -> bool:
        """Whether a step is pending (the gait walks), as opposed to holding the push."""
        return self.pending is not None

    def force_expected(self, t: float) -> float:
        """The hand force [N] the plan in force at ``t`` leans for."""
        f = self.forces[-1]
        return float(f.at(min(max(t, f.t0), f.tf))[0])

    def _plan(self, t: float, t_begin: float, state: LIPMState, steps: list[Step], zmp_begin: Point,
              measured: float, reason: str, detail: float = math.nan, closing: bool = False) -> None:
        """Plan ``steps`` from the feet at ``t_begin`` (the timeline's start, <= ``t``), connected
        at ``t`` to ``state`` (Section V), with the force ``measured`` expected."""
        s, tm = self.setup, self.timing
        feet = self.feet  # they change at touchdowns only: a swing's feet at its lift-off
        timeline = step_timeline(t_begin, feet["left"], feet["right"], zmp_begin, steps, tm,
                                 *s.sole)
        start = self.force_expected(t) if self.forces else 0.0
        force = expected_force(timeline, measured, self.balance, start=start)
        ref, supports = timeline.from_time(t)
        moves_feet = getattr(self.planner, "uses_footholds", False)
        footholds = Footholds.of_timeline(timeline) if moves_feet else None
        if t > t_begin + 1e-12:
            force = force.restrict(t)
            footholds = None if footholds is None else footholds.restrict(t)
        hf = HandForce(force, s.hand_height, s.robot_mass)
        problem = PlanningProblem(state, ref, self.omega, s.plan_dt, supports, s.terminal,
                                  hand_force=hf, footholds=footholds)
        wall = time.perf_counter()
        piece = self.planner.trajectory(problem)
        solve = time.perf_counter() - wall
        chosen = getattr(piece, "landings", None)
        if chosen is not None and steps:  # the planner placed the footsteps: land there
            first = steps[0]
            if np.abs(np.asarray(chosen[0]) - first.landing).max() > PLACED:
                ph = timeline.phases[1 if first.double_support > 0.0 else 0]
                self.adaptations.append(Adaptation(
                    t, "placed", first.swing, first.landing, _point(chosen[0]),
                    (float(self._dcm_error[0]), float(self._dcm_error[1])), ph.duration, ph.t_end))
            steps = [replace(st, landing=_point(chosen[k])) if k < len(chosen) else st
                     for k, st in enumerate(steps)]
            timeline = step_timeline(t_begin, feet["left"], feet["right"], zmp_begin, steps, tm,
                                     *s.sole)
        old = self.pieces[-1] if self.pieces else None
        self.pieces.append(piece)
        self.starts.append(t)
        self.timelines.append(timeline)
        self.forces.append(force)
        self.reference = PlanReference(piece, self.dt)
        new_feet = TimelineFeet(timeline, s.step_height)
        schedules = [] if self.feet_schedule is None else \
            [(self.starts[-2], self.feet_schedule.schedules[-1])]
        self.feet_schedule = SwitchedFeet([*schedules, (t, new_feet)])
        if steps:
            first = steps[0]
            touchdown = timeline.phases[1 if first.double_support > 0.0 else 0].t_end
            self.pending = _Pending(first, touchdown, closing)
        else:
            self.pending = None
        if old is not None:
            self.replans.append(Replan.between(old, piece, t, solve, reason, detail))
        self._since = (t, self.hand_x, 0.0, 0)

    def _measured_force(self) -> float:
        _, _, total, n = self._since
        return total / n if n else 0.0

    def _offset_error(self, t: float) -> float:
        """The hands' distance ahead of the planned COG minus its value at the start [m]."""
        assert self.reference is not None
        com, _ = self.reference(t)
        return self.hand_x - float(com[0]) - self.offset0

    def _progress_step(self, t: float) -> float:
        """The step length from the object's progress: the hand travel since the last replan
        per step duration (or over the last ``recent`` seconds, if less: an object that has
        just stuck), plus the offset correction, within [0, max_step] and at most
        ``max_step_increase`` longer than the previous step [m]."""
        t_last, x_last, _, _ = self._since
        elapsed = max(t - t_last, self.dt)
        travel = (self.hand_x - x_last) * self.timing.step / elapsed
        t_old, x_old = self._history[0]
        if t - t_old > 0.5 * self.gait.recent:
            travel = min(travel, (self.hand_x - x_old) * self.timing.step / (t - t_old))
        step = travel + self.gait.step_gain * self._offset_error(t)
        previous = self.push_amounts[-1] if self.walking and self.push_amounts else 0.0
        return min(max(step, 0.0), self.gait.max_step, previous + self.gait.max_step_increase)

    def _capture(self, error: np.ndarray) -> tuple[np.ndarray, float]:
        """Landing offset (x, y) [m] for the DCM ``error`` and the ratio wanted / allowed."""
        g = self.gait
        return capture_offset(error, g.capture_gain, g.capture_deadband, g.max_adjust)

    def _landing(self, swing: Side, stance: Point, length: float, adjust: np.ndarray) -> Point:
        """Where ``swing`` lands: ``length`` ahead of ``stance`` moved by ``adjust``."""
        g = self.gait
        return place_landing(swing, stance, length, self.nominal_y[swing], adjust, g.max_back,
                             g.max_reach, g.min_gap)

    def _dcm_error_at(self, t: float, m: Measurement) -> np.ndarray:
        assert self.reference is not None
        com, vel = self.reference(t)
        return np.asarray(dcm(m.com[:2], m.com_vel[:2], self.omega) - dcm(com, vel, self.omega))

    def _connection_state(self, t: float, m: Measurement) -> LIPMState:
        """The state a touchdown's or a standing check's replan connects from at ``t``
        (``ContinuousGait.connect``): the current plan's, or the measured COG position and
        velocity with the plan's ZMP and ZMP velocity (the measured ZMP is a contact
        estimate, too noisy to differentiate)."""
        planned = state_at(self.pieces[-1], t)
        if self.gait.connect == "plan":
            return planned
        return LIPMState(t, np.array(m.com[:2], dtype=float), np.array(m.com_vel[:2], dtype=float),
                         planned.zmp, planned.zmp_vel)

    def _touchdown(self, t: float, m: Measurement) -> None:
        """The pending step has landed at ``t``: plan the next one (or stand)."""
        assert self.pending is not None
        p = self.pending
        stance_side = p.step.swing
        self.feet[stance_side] = p.step.landing
        length = p.step.landing[0] - self.feet[_other(stance_side)][0]
        self.landed.append((t, stance_side, p.step.landing, length))
        state = self._connection_state(t, m)
        zmp = _point(self.timelines[-1].zmp_reference()(t))
        measured = self._measured_force()
        self.swing = _other(stance_side)
        if p.closing:
            self.pending = None
            self.next_check = t + self.timing.stand
            self._plan(t, t, state, [], zmp, measured, "touchdown", 0.0)
            return
        nominal = self._progress_step(t)
        tm = self.timing
        stance = self.feet[stance_side]
        if nominal < tm.min_step:
            closing = Step(self.swing, (stance[0], self.nominal_y[self.swing]), tm.double_support,
                           tm.single_support)
            self._plan(t, t, state, [closing], zmp, measured, "touchdown", 0.0, closing=True)
            self.push_amounts.append(0.0)
            return
        self._walk(t, state, zmp, measured, nominal, tm.double_support, "touchdown")

    def _walk(self, t: float, state: LIPMState, zmp: Point, measured: float, length: float,
              first_double: float, reason: str) -> None:
        """Plan steps of ``length`` [m] from the feet now, the first (of :attr:`swing`) after
        ``first_double`` [s] of double support, the others up to the horizon."""
        stance_side = _other(self.swing)
        first = Step(self.swing, self._landing(self.swing, self.feet[stance_side], length,
                                               np.zeros(2)), first_double, self.timing.single_support)
        steps = [first, *self._following(first, stance_side, length)]
        self.push_amounts.append(length)
        self._plan(t, t, state, steps, zmp, measured, reason, length)

    def _following(self, first: Step, stance_side: Side, length: float) -> list[Step]:
        """The steps planned after ``first`` (same length, nominal lines) up to the horizon."""
        tm = self.timing
        feet = dict(self.feet)
        feet[first.swing] = first.landing
        out: list[Step] = []
        swing = stance_side
        for _ in range(tm.horizon - 1):
            stance = feet[_other(swing)]
            landing = (stance[0] + length, self.nominal_y[swing])
            out.append(Step(swing, landing, tm.double_support, tm.single_support))
            feet[swing] = landing
            swing = _other(swing)
        return out

    def _stand_check(self, t: float, m: Measurement) -> None:
        """Standing: start walking if the hands went ahead, else renew the standing plan."""
        state = self._connection_state(t, m)
        zmp = _point(self.timelines[-1].zmp_reference()(min(t, self.timelines[-1].tf)))
        measured = self._measured_force()
        tm = self.timing
        if self._pushing and self._offset_error(t) > self.gait.start_offset:
            self._walk(t, state, zmp, measured, max(self._progress_step(t), tm.min_step), tm.start,
                       "start")
            return
        self.next_check = t + tm.stand
        self._plan(t, t, state, [], zmp, measured, "stand", 0.0)

    def _swing_adjust(self, t: float, error: np.ndarray, reason: str) -> None:
        """Capture-point step adjustment of the swing in progress from the DCM ``error``
        (measured minus planned): its landing moves by :meth:`_capture`; at the lift-off
        (``reason == "lift-off"``) the swing is also made quicker when more was wanted than
        ``max_adjust``. Replanned at ``t`` from the swing's start (logged)."""
        assert self.pending is not None and self.feet_schedule is not None
        p, tm = self.pending, self.timing
        phase = self.feet_schedule.phase_at(t)
        adjust, ratio = self._capture(error)
        single = phase.duration
        if reason == "lift-off" and ratio > 1.0:
            single = max(tm.min_single_support, single / ratio, t - phase.t_begin + 2 * self.dt)
        stance_side = _other(p.step.swing)
        stance = self.feet[stance_side]
        nominal = p.step.landing
        landing = self._landing(p.step.swing, stance, nominal[0] - stance[0],
                                np.array([adjust[0], nominal[1] - self.nominal_y[p.step.swing] + adjust[1]]))
        first = Step(p.step.swing, landing, 0.0, single)
        length = self.push_amounts[-1] if self.push_amounts else 0.0
        steps = [first] if p.closing else [first, *self._following(first, stance_side, length)]
        self.adaptations.append(Adaptation(t, reason, p.step.swing, nominal, landing,
                                           (float(error[0]), float(error[1])), single,
                                           phase.t_begin + single))
        state = state_at(self.pieces[-1], t)
        zmp = (float(stance[0]), float(stance[1]))
        self._plan(t, phase.t_begin, state, steps, zmp, self._measured_force(), reason, 0.0,
                   closing=p.closing)
        assert self.pending is not None
        self.pending.lifted = True
        self.pending.adjusted = p.adjusted or reason == "swing"

    # --- one control step -----------------------------------------------------------------
    def start(self) -> References:
        """The references before the first measurement (t = 0)."""
        return self._references(0.0, None)

    def step(self, m: Measurement) -> References:
        """Replan at a touchdown, a standing check or a large DCM error, then the references."""
        p = self.pending
        if p is not None and m.t >= p.touchdown:
            self._touchdown(p.touchdown, m)
        elif p is None and m.t >= self.next_check:
            self._stand_check(self.next_check, m)
        else:
            self._dcm_error = error = self._dcm_error_at(m.t, m)
            if p is not None and not p.adjusted and self._swinging(m.t):
                if not p.lifted:  # the foot lifts: its landing adapts to the DCM error
                    p.lifted = True
                    if np.abs(error).max() > self.gait.capture_deadband:
                        self._swing_adjust(m.t, error, "lift-off")
                elif np.abs(error).max() > self.gait.adjust_threshold:  # a push mid-swing
                    self._swing_adjust(m.t, error, "swing")
        return self._references(m.t, m)

    def _swinging(self, t: float) -> bool:
        """In a single support, with time left to move the landing (a quarter of it)."""
        assert self.feet_schedule is not None
        ph = self.feet_schedule.phase_at(t)
        return ph.kind == "single" and t < ph.t_end - 0.25 * ph.duration

    def _references(self, t: float, m: Measurement | None) -> References:
        assert self.reference is not None and self.feet_schedule is not None
        s, g = self.setup, self.gait
        com, com_vel, zmp = self.reference.sample(t)
        feet = self.feet_schedule(t)
        phase = self.feet_schedule.phase_at(t)
        expected = self.force_expected(t)
        k = self.balance.shift_per_newton
        real = np.array([float(zmp[0]) - k * expected, float(zmp[1])])
        limit = self.balance.push_limit(phase.support, real + g.dcm_zmp * self._dcm_error, expected)
        force = None if m is None else m.hand_force
        pushing = force is not None and t >= s.approach
        desired = 0.0
        if pushing:
            assert force is not None
            if not self._pushing:
                self.impedance.reset(self.hand_x)
            ramp = cubic_blend((t - s.approach) / g.force_ramp)
            desired = min(s.impedance.desired_force, limit) * ramp
            lower, upper = s.hand_reach
            self.impedance.limit(float(com[0]) + lower, float(com[0]) + upper)
            self.hand_x = self.impedance.step(float(force[0]), desired)
            self._history.append((t, self.hand_x))
            while t - self._history[0][0] > g.recent:
                self._history.popleft()
            t_last, x_last, total, n = self._since
            self._since = (t_last, x_last, total + float(force[0]), n + 1)
        self._pushing = pushing
        hands = self.hands(t, self.hand_x)
        if t < s.approach:
            stage = 0
        elif self.pending is None:
            stage = 3
        else:
            stage = 2 if phase.kind == "single" else 1
        self.row = (force if force is not None else np.zeros(3), desired, real, self.hand_x,
                    float(pushing), float(len(self.pieces) - 1), float(stage), expected, limit,
                    self._dcm_error)
        return References(t, com, com_vel, zmp, feet, hands, phase.kind, g.hand_weight)

    # --- after the run --------------------------------------------------------------------
    def steps_taken(self, t_end: float) -> list[float]:
        """The length [m] of every step landed by ``t_end`` [s] (ahead of the other foot)."""
        return [length for t, _, _, length in self.landed if t <= t_end]

    def planned_margin(self, t_end: float) -> float:
        """The smallest margin [m] of the planned *real* ZMP (the plan's virtual ZMP minus eq
        (1)'s shift for the expected force) to the support of each plan's phases, each plan
        from its connection to the next, up to ``t_end`` [s]."""
        ends = [*self.starts[1:], t_end]
        out = math.inf
        for piece, tl, f, a, b in zip(self.pieces, self.timelines, self.forces, self.starts, ends,
                                      strict=True):
            b = min(b, t_end, tl.tf)
            if b <= a:
                continue
            t = np.append(np.arange(a, b, 0.002), b)
            zmp = np.array(piece.evaluate(t).zmp(piece.omega), dtype=float)
            zmp[:, 0] -= self.balance.shift_per_newton * f(np.clip(t, f.t0, f.tf))[:, 0]
            out = min(out, float(tl.zmp_margin(t, zmp).min()))
        return out if math.isfinite(out) else math.nan

    def gait_summary(self, t_end: float) -> dict[str, Any]:
        """What a push summary adds for this gait: its name and the adapted steps."""
        return {"gait": "continuous",
                "adapted_steps": [{"t": a.t, "reason": a.reason, "swing": a.swing,
                                   "nominal": list(a.nominal), "landing": list(a.landing),
                                   "dcm_error": list(a.dcm_error),
                                   "single_support": a.single_support, "touchdown": a.touchdown}
                                  for a in self.adaptations if a.t <= t_end],
                "landings": [[t, side, list(p)] for t, side, p, _ in self.landed if t <= t_end]}
