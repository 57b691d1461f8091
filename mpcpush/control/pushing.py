"""The force-controlled pushing controller of Figs 2 and 6.

Cycles of :func:`~mpcpush.control.cycle.pushing_cycle` follow each other: a stepping phase
(two steps of the last push amount, no pushing) then a pushing phase (double support, Tp) in
which only the hands move. In ``"force"`` mode the hands follow the arm impedance (eqs 3-4)
driven by the wrist force sensors; the hand travel of the phase, capped (``max_push``: 0.17 m
as in the paper for the built-in robot), is the push amount. When a pushing phase ends the
controller replans, explicitly and logged
(:attr:`~mpcpush.control.interface.Controller.replans`): the next cycle is built from that
push amount and the selected planner connects its COG trajectory to the current one, from the
current plan state (COG position and velocity, ZMP position and velocity) at the connection
time, so the COG and ZMP commands stay continuous (Section V). While pushing, the pendulum
follows a virtual ZMP leaning forward by eq (1)'s offset for the desired force
(:mod:`mpcpush.control.lean`), bounded inside the toes (:attr:`PushingSetup.lean`), so the hand
force does not push the real ZMP out of the feet.

Beyond the paper (issue 23): ``push_end = "cap"`` ends a pushing phase when the hands reach the
cap (:mod:`mpcpush.control.push_end`); a sole unloading or the measured DCM leaving the feet
while pushing is answered by a capture step (:mod:`mpcpush.control.capture_step`).

In ``"position"`` mode (Fig. 1, the baseline) every step has a fixed length, so the cycles are
those of a gait planned in advance, and the hands move by that length in every pushing phase
whatever the force.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from mpcpush.control.brace import Brace, BraceParams
from mpcpush.control.capture_step import CaptureStep
from mpcpush.control.cycle import (
    PushingCycle,
    cycle_problem,
    plan_timeline,
    planned_zmp_margin,
    pushing_cycle,
)
from mpcpush.control.feet import TimelineFeet, cubic_blend, min_jerk
from mpcpush.control.force_plan import MeasuredPush
from mpcpush.control.hands import PALM_FORWARD, HandTargets
from mpcpush.control.impedance import ArmImpedance
from mpcpush.control.interface import Controller, References, Replan
from mpcpush.control.plan_reference import PlanReference
from mpcpush.control.push_end import SETTLE, ramp_down, should_end
from mpcpush.control.pushed_back import YIELD_SPEED
from mpcpush.control.pushing_setup import PushingSetup, StartPose
from mpcpush.lipm.model import LIPMState, hand_force_zmp_shift
from mpcpush.lipm.trajectory import Trajectory, state_at
from mpcpush.planning.planner import Planner
from mpcpush.scenario.gait import PhaseTimeline
from mpcpush.sim.measurement import Measurement

__all__ = ["PALM_FORWARD", "PushingController", "PushingSetup", "StartPose"]

_STAGE_OF_KIND = {"stop": 0, "double": 1, "single": 2, "push": 3}
"""Code in :data:`~mpcpush.scenario.gait.PHASES` of a gait phase kind outside the pushing phase."""


class PushingController(Controller):
    """COG, feet and hand references of the push/step cycles, replanned at each push end.

    The hands per phase of a cycle (Section III: the robot steps *without* pushing):

    - release (the first double support of a stepping phase): the desired force is already
      zero; the hands back off from the object by ``back_off_gap`` (minimum jerk over
      ``back_off_time``) and their IK weight falls to ``free_hand_weight``;
    - stepping: the hands are held off the object, in the world;
    - transfer (the first double support of the pushing phase): the hands return to where they
      left the object, weight back to ``hand_weight``;
    - pushing: eq (4) from the measured force, from that contact point, within the arms'
      reach (:attr:`PushingSetup.hand_reach`); the forward hand travel, capped at ``max_push``, is
      the push amount and the next step (negative: the object pushed the hands back).

    A cycle without a step (a push amount under ``min_step``: an object too heavy or too slow)
    keeps the hands on the object, where they are, and its push amount accumulates: the next
    push counts from the same origin (the hands' start after the last step, the feet having
    stayed), under the same cap, so a slowly moving object is stepped after once it has moved
    ``min_step``.
    """

    channels: ClassVar[Mapping[str, tuple[int, ...]]] = {
        "hand_force": (3,), "desired_force": (), "zmp_expected": (2,), "hand_target_x": (),
        "pushing": (), "cycle": (), "phase": ()}

    def __init__(self, planner: Planner, setup: PushingSetup, pose: StartPose, dt: float,
                 omega: float) -> None:
        """Args:
            planner: the COG planner of every cycle.
            setup: pushing parameters (object face, mode, impedance, timing, hand placement).
            pose: the robot's starting posture.
            dt: control period [s] (the impedance's sampling period, eq 4).
            omega: LIPM rate of the robot [1/s].
        """
        super().__init__()
        self.planner, self.setup, self.omega = planner, setup, omega
        self.lean = setup.lean
        self.feet_xy = (pose.left_foot, pose.right_foot)
        self.com0 = np.asarray(pose.com, dtype=float)
        self.x_contact = setup.contact_x
        self.impedance = ArmImpedance(setup.impedance, dt, self.x_contact)
        self.hand_x = self.x_contact
        self.contact = self.x_contact  # hand target x at the last push end (touching the object)
        # where the push amount counts from: the hands' start after the last step (None: the
        # next pushing phase's start); a push too short for a step carries over to the next
        self.origin: float | None = None
        self.dt = dt
        self.pieces: list[Trajectory] = []
        self.starts: list[float] = []  # connection time of each piece
        self.timelines: list[PhaseTimeline] = []  # the phases of each piece (from its start)
        self.reference: PlanReference | None = None  # the last piece on the control grid
        self.cycles: list[PushingCycle] = []
        self.push_amounts: list[float] = []
        self.hands = HandTargets(pose.hands, setup.hand_y, setup.hand_height, setup.approach)
        self._pushing = False
        plan = setup.force_plan
        self.force_planned = plan.enabled and setup.mode == "force"
        self.measured = MeasuredPush(plan, setup.hand_height, setup.robot_mass, dt, self.x_contact)
        self.capture = CaptureStep()  # the hands letting go, then the step
        # an object driven at the robot (mpcpush.control.brace): hold, lean for it, give way
        self.brace = Brace(BraceParams(), self.measured.balance, dt, setup.impedance.desired_force,
                           0.5 * setup.sole[0])
        self._new_cycle(LIPMState.make(0.0, self.com0, (0.0, 0.0), self.com0, (0.0, 0.0)), 0.0)

    # --- planning -------------------------------------------------------------------------
    def _new_cycle(self, state: LIPMState, step: float) -> float:
        """Build the next cycle from ``state`` with step ``step`` and plan its COG; returns the
        planner's wall time [s]."""
        s = self.setup
        first = not self.cycles
        left, right = self.feet_xy if first else (self.cycles[-1].left, self.cycles[-1].right)
        t0 = state.t + s.approach if first else state.t
        lean, desired = self.lean, s.impedance.desired_force
        if self.force_planned:
            lean, desired = self.measured.lean(first, left, right, s.sole, desired)
            self.lean = lean
        cycle = pushing_cycle(t0, left, right, tuple(state.zmp), step, lean, desired, s.timing,
                              *s.sole)
        return self._plan(cycle, state)

    def _plan(self, cycle: PushingCycle, state: LIPMState) -> float:
        """Plan the COG of ``cycle`` from ``state`` and make it the current one; returns the
        planner's wall time [s]."""
        s = self.setup
        timeline = plan_timeline(cycle, state)
        problem = cycle_problem(cycle, state, self.omega, s.plan_dt, s.terminal, timeline)
        wall = time.perf_counter()
        piece = self.planner.trajectory(problem)
        solve = time.perf_counter() - wall
        self.pieces.append(piece)
        self.starts.append(state.t)
        self.timelines.append(timeline)
        self.reference = PlanReference(piece, self.dt)
        self.cycles.append(cycle)
        self.feet_schedule = TimelineFeet(timeline, s.step_height)
        return solve

    def replan(self, t: float) -> Replan:
        """End the pushing phase at ``t`` [s]: the push amount is known, plan the next cycle and
        connect it to the current plan at ``t`` (logged in :attr:`replans`); after the hands let
        go for a capture step, the capture cycle instead (:meth:`capture_replan`)."""
        if self.capture.pending:
            return self.capture_replan(t)
        s = self.setup
        cap = s.impedance.max_push
        amount = self.impedance.travel if s.mode == "force" else s.position_step
        amount = min(max(amount, -cap), cap)
        if self.force_planned:
            amount = self.measured.bounded(amount)
        # no step (|amount| < min_step): the feet stay, the amount accumulates into the next
        # push, counted from the same hand position (the impedance's origin is kept)
        short = s.mode == "force" and abs(amount) < s.timing.min_step
        self.origin = self.impedance.x_start if short else None
        # the hand target at the push end carries the arm's compression under the force left
        # then (15-20 N); the hands come back to it, so that the step equals the object's motion
        self.contact = self.hand_x
        self.measured.push_end(self.hand_x, short, self.force_planned)
        self.push_amounts.append(amount)
        old = self.pieces[-1]
        solve = self._new_cycle(state_at(old, t), amount)
        cycle = self.cycles[-1]  # the re-contact within the arms' reach from the new stance
        self.measured.recontact = max(self.measured.recontact,
                                      0.5 * (cycle.left[0] + cycle.right[0]) + s.hand_reach[0])
        event = Replan.between(old, self.pieces[-1], t, solve, "push end", amount)
        self.replans.append(event)
        return event

    def capture_replan(self, t: float) -> Replan:
        """The hands have let go (:meth:`step`): plan the capture cycle
        (:func:`~mpcpush.control.capture_step.capture_cycle`) from the measured COG state at
        ``t`` [s] and the plan's ZMP, for the measured DCM (logged in :attr:`replans`)."""
        s, old = self.setup, self.pieces[-1]
        cycle, state = self.capture.plan(t, self.cycles[-1], state_at(old, t).zmp, self.omega,
                                         self.lean, s.impedance.desired_force, s.timing, s.sole)
        mid, (lower, upper) = 0.5 * (cycle.left[0] + cycle.right[0]), s.hand_reach
        # where the hands come back to: where they let go, within the reach from the new feet
        self.contact = min(max(self.hand_x, mid + lower), mid + upper + self.lean)
        self.origin = None
        solve = self._plan(cycle, state)
        event = Replan.between(old, self.pieces[-1], t, solve, "capture step", cycle.step_length)
        self.replans.append(event)
        return event

    def end_push_at_cap(self, t: float, hold: float = SETTLE, reason: str = "cap reached",
                        ramp: float | None = None, zmp_end: tuple[float, float] | None = None) -> Replan:
        """End the hold ``hold`` [s] after ``t`` [s], the hands reaching the push cap
        (``push_end = "cap"``) or, with ``hold`` = 0, at once for a capture step (the force
        target's ``ramp`` [s], the virtual ZMP to ``zmp_end``): the rest of the pushing phase is
        the hold, then the force's ramp-down (:func:`~mpcpush.control.push_end.ramp_down`),
        planned from the current plan at ``t`` (logged in :attr:`replans`)."""
        old = self.pieces[-1]
        ramp = self.setup.timing.force_ramp if ramp is None else ramp
        cycle = ramp_down(self.cycles[-1], t, ramp, hold, zmp_end)
        solve = self._plan(cycle, state_at(old, t))
        event = Replan.between(old, self.pieces[-1], t, solve, reason, self.impedance.travel)
        self.replans.append(event)
        return event

    def steps_taken(self, t_end: float) -> list[float]:
        """The step lengths [m] of the cycles whose pushing phase began by ``t_end`` [s]."""
        return [c.step_length for c in self.cycles[1:] if c.step_length != 0.0 and c.push_begin <= t_end]

    def gait_summary(self, t_end: float) -> dict[str, object]:
        """What a push summary adds for this gait: its name."""
        return {"gait": "stop-and-push"}

    def planned_margin(self, t_end: float) -> float:
        """The smallest planned ZMP margin [m] of the connected plans up to ``t_end`` [s], each
        from its connection to the next, against the real support (moved by the lean while
        pushing: :func:`~mpcpush.control.cycle.planned_zmp_margin`)."""
        ends = [*self.starts[1:], t_end]
        margins = [planned_zmp_margin(c, p, a, min(b, c.push_end))
                   for c, p, a, b in zip(self.cycles, self.pieces, self.starts, ends, strict=True)
                   if min(b, c.push_end) > a]
        return min(margins) if margins else float("nan")

    # --- one control step -----------------------------------------------------------------
    def start(self) -> References:
        """The references before the first measurement (t = 0)."""
        return self._references(0.0, None)

    def step(self, m: Measurement) -> References:
        """Replan if the pushing phase has ended, then the COG, feet and hand references."""
        s, capture = self.setup, self.capture
        self.measured.observe(m)
        capture.measured = m
        was = self.brace.active
        braced = s.mode == "force" and m.hand_force is not None and self.brace.update(
            m.t, float(m.hand_force[0]), self._pushing and self.impedance.velocity < -YIELD_SPEED)
        if self._pushing and not capture.pending and (braced or was):
            cycle, extend = self.cycles[-1], self.brace.params.extend
            if not braced:  # the person let go: push on, then the ramp-down to the feet's middle
                middle = (0.5 * (cycle.left[0] + cycle.right[0]), 0.5 * (cycle.left[1] + cycle.right[1]))
                self.end_push_at_cap(m.t, extend, "let go by the person", zmp_end=middle)
            elif m.t >= cycle.push_end - s.timing.force_ramp - self.brace.params.lead:
                hold = cycle.timeline.phases[-2].zmp_end  # the hold goes on, leaning
                self.end_push_at_cap(m.t, extend, "held", zmp_end=hold)
        if s.mode == "force" and self._pushing and not capture.pending and not braced and capture.check(
                self.cycles[-1], m, self.omega, s.sole, self.impedance, s.impedance.desired_force):
            # let go for a capture step: the force target ramps down at once, the lean kept
            zmp_end = self.cycles[-1].timeline.phases[-2].zmp_end
            self.end_push_at_cap(m.t, 0.0, "let go", capture.params.release, zmp_end)
        if s.push_end == "cap" and s.mode == "force" and self._pushing and not capture.pending \
                and should_end(self.cycles[-1], s.timing, self.impedance, m.t):
            self.end_push_at_cap(m.t)
        if m.t >= self.cycles[-1].push_end:
            self.replan(self.cycles[-1].push_end)
        return self._references(m.t, m.hand_force)

    def _references(self, t: float, force: np.ndarray | None) -> References:
        assert self.reference is not None
        com, com_vel, zmp = self.reference.sample(t)
        feet = self.feet_schedule(t)
        desired, contact = self._hand_step(t, force)
        if force is not None and self.force_planned:  # with the force error in the stabiliser
            cycle = self.cycles[-1]
            shift = self.measured.com_shift(t, float(force[0]),
                                            self._pushing and desired >= cycle.full_force > 0.0, cycle)
            if shift is not None:
                com = com + shift
        if self.brace.active or self.brace.offset != 0.0:  # lean for the force held
            cycle = self.cycles[-1]
            com = com + np.array([self.brace.com_offset(float(cycle.lean_at(np.array([t]))[0])), 0.0])
        hands = self.hands(t, self.hand_x)
        shift = hand_force_zmp_shift(desired, self.setup.hand_height, self.setup.robot_mass)
        expected = (float(zmp[0]) + shift, float(zmp[1]) + 0.0)
        phase = self.feet_schedule.phase_at(t).kind
        stage = 3 if self.cycles[-1].pushing(t) else _STAGE_OF_KIND[phase]
        self.row = (force if force is not None else np.zeros(3), desired, expected, self.hand_x,
                    float(self._pushing), float(len(self.cycles) - 1), float(stage))
        s = self.setup
        weight = s.free_hand_weight + (s.hand_weight - s.free_hand_weight) * contact
        # the feed-forward carries the low-passed measured push (J^T f)
        carried = self.measured.carried() if self.force_planned else None
        return References(t, com, com_vel, zmp, feet, hands, phase, weight, carried)

    def _hand_step(self, t: float, force: np.ndarray | None) -> tuple[float, float]:
        """The hand target x of this step; returns the desired force [N] and how much the
        hands are in contact, from 0 (backed off) to 1 (on the object)."""
        s, cycle = self.setup, self.cycles[-1]
        begin = cycle.push_begin + s.timing.transfer
        pushing = force is not None and cycle.pushing(t) and t >= begin
        desired = cycle.desired_force(t) if pushing else 0.0
        if pushing and not self._pushing:
            mid = 0.5 * (cycle.left[0] + cycle.right[0])
            lower, upper = s.hand_reach
            if self.force_planned and cycle.step_length != 0.0:  # planned re-contact
                origin = self.contact if self.origin is None else self.origin
                self.impedance.reset(self.hand_x, (mid + lower, mid + upper + self.lean), origin)
            else:
                self.impedance.reset(self.contact, (mid + lower, mid + upper + self.lean), self.origin)
            self.measured.start_push()
        self._pushing = pushing
        contact = 1.0
        if pushing:
            assert force is not None
            if s.mode == "force":
                if self.brace.active:  # give way slowly
                    desired = self.brace.force(desired, float(cycle.lean_at(np.array([t]))[0]))
                self.hand_x = self.impedance.step(float(force[0]), desired)
            else:
                span = cycle.push_end - s.timing.force_ramp - begin
                self.hand_x = self.impedance.x_start + s.position_step * cubic_blend((t - begin) / span)
        elif cycle.step_length != 0.0 and t < begin:
            if t < cycle.push_begin:  # release and stepping: off the object
                contact = 1.0 - min_jerk((t - cycle.timeline.t0) / s.back_off_time)
            else:  # transfer: back onto the object
                contact = min_jerk((t - cycle.push_begin) / s.timing.transfer)
            if t < cycle.push_begin or not self.force_planned:
                self.hand_x = self.contact - s.back_off_gap * (1.0 - contact)
            else:  # to the planned re-contact point (the contact target without the force plan)
                back = self.contact - s.back_off_gap
                self.hand_x = back + (self.measured.recontact - back) * contact
        return desired, contact
