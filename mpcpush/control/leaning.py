"""Leaning into a heavy object (issue 24): the stop-and-push controller with an adaptive desired
force, without the capture step, with the pushing-pose NLP per cycle.

:class:`LeaningController` is the :class:`~mpcpush.control.pushing.PushingController` of
``--lean`` / ``--force adaptive`` (:func:`~mpcpush.jobs.heavy.lean_into`) with three changes:

- **no capture step** (:mod:`~mpcpush.control.capture_step`): with the hands pushing ``f`` the
  pendulum balances over the virtual ZMP, the real one plus ``k f`` (eq 1, ``k = z_H / (M g)``),
  so the measured DCM of a robot leaning into a 130 N push sits 0.2 m ahead of its toes while it
  stands still, and the capture check let go at once for a step toward the object (58 kg at
  188 N: a fall at 7.3 s, palms at 1.4 kN). Checked on the DCM moved back by ``k f`` for the
  low-passed measured force it still fired in the force's dips and fell at 7.5 s; without it
  the lean's plan holds the ZMP (the release share's margin) and the same push stands
  (``python bench/heavy_push.py``);
- **the adaptive desired force** (``--force adaptive``, ``ForcePlan.adaptive_rate`` > 0): each
  pushing phase ramps the desired force, and eq (1)'s lean with it, at ``adaptive_rate`` towards
  the ceiling (the lean's :func:`~mpcpush.jobs.heavy.capacity`, or less if the pose NLP says
  so); once the measured hands move forward faster than ``moving_speed`` for :data:`CONFIRM`
  while they feel at least :data:`CONTACT_FORCE` (the palms are on the object and it gives), or
  reach the push cap, the rest of the phase is replanned (:func:`hold_at`): the desired force
  held at its value then (the force under which the object gave) for ``moving_hold`` with eq
  (1)'s lean for it, then the ramp down. Holding the low-passed measured force instead (it dips
  as the object breaks free: 110 N for 48 kg whose mu m g is 141 N) let the object stop. The
  next phase ramps to :data:`HEADROOM` times the held force; a phase that reaches the ceiling
  without motion is recorded (:attr:`LeaningController.stuck`) and the next one ramps to the
  ceiling again: the object is too heavy, the feet stay (push amounts below ``min_step``);
- **the pushing pose** (:mod:`~mpcpush.control.pushing_pose`, attached by the job): solved at
  each cycle's plan, warm-started; its capacity bounds the ceiling and its pose (lean, ZMP,
  peak torque ratio, binding limit, solve time) is recorded in :attr:`LeaningController.poses`.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from mpcpush.control.balance import ForceBalance
from mpcpush.control.cycle import PushingCycle
from mpcpush.control.force_plan import planned_force
from mpcpush.control.interface import References, Replan
from mpcpush.control.push_end import SETTLE
from mpcpush.control.pushing import PushingController, PushingSetup, StartPose
from mpcpush.control.pushing_pose import PushingPose
from mpcpush.lipm.model import LIPMState
from mpcpush.lipm.spline import from_sections, hermite_cubic
from mpcpush.lipm.support import SupportPolygon, double_support_polygon
from mpcpush.lipm.trajectory import state_at
from mpcpush.planning.planner import Planner
from mpcpush.scenario.gait import Phase, PhaseTimeline
from mpcpush.sim.measurement import Measurement

CONFIRM = 0.1
"""[s]: how long the hands must move for the object to count as moving."""
CONTACT_FORCE = 20.0
"""[N]: the force the hands must feel for their motion to be the object's (closing the 5 mm
re-contact gap they move at ``f_xd / c`` feeling nothing)."""
BLEND = 0.3
"""[s]: the desired force's blend from its value when the object moves to the force held."""
HEADROOM = 1.1
"""[-]: the next phase ramps to this times the force at which the object moved."""
SPEED_FILTER = 0.05
"""[s]: time constant of the measured hands' speed low-pass."""


def hold_at(cycle: PushingCycle, t: float, force: float, hold: float, ramp: float) -> PushingCycle:
    """The rest of ``cycle``'s pushing phase from ``t`` [s]: the desired force goes from its value
    at ``t`` to ``force`` [N] in :data:`BLEND`, is held for ``hold`` [s], then ramps to 0 over
    ``ramp`` [s]; the virtual ZMP leans as the cycle does for that force (eq 1: ``lean f /
    f_xd``) and goes back to the middle of the feet with the force. The cycle's step is already
    taken (``step_length`` 0)."""
    tl = cycle.timeline
    last = tl.phases[-1]
    now = cycle.desired_force(t)
    lean_now = float(cycle.lean_at(np.array([t]))[0])
    lean = lean_now * force / now if now > 0.0 else 0.0
    middle = last.zmp_end
    at, leaned = (middle[0] + lean_now, middle[1]), (middle[0] + lean, middle[1])
    both = double_support_polygon(cycle.left, cycle.right, tl.foot_length, tl.foot_width)
    moved = [both.vertices + np.array([x, 0.0]) for x in (lean_now, lean)]
    t1, t2 = t + BLEND, t + BLEND + hold
    feet = (cycle.left, cycle.right)
    phases = (
        Phase("push", t, t1, *feet, at, leaned, SupportPolygon.from_points(np.vstack(moved))),
        Phase("push", t1, t2, *feet, leaned, leaned, SupportPolygon.from_points(moved[1])),
        Phase("push", t2, t2 + ramp, cycle.left, cycle.right, leaned, middle, last.support),
    )
    timeline = PhaseTimeline(phases, tl.foot_length, tl.foot_width)
    profile = from_sections(
        timeline.knots,
        [
            hermite_cubic([now], [force], BLEND),
            hermite_cubic([force], [force], hold),
            hermite_cubic([force], [0.0], ramp),
        ],
    )
    return PushingCycle(
        timeline, profile, 0.0, cycle.push_begin, t2 + ramp, cycle.left, cycle.right, lean, force
    )


class LeaningController(PushingController):
    """The stop-and-push controller leaning into a heavy object (module docstring).

    Attributes:
        capacity: the desired force's ceiling [N] (``f_xd`` of the setup).
        moved: ``(t, force held)`` each time the measured hands showed the object moving.
        capped: ``(t, force held)`` each time the hand targets reached the push cap first (the
            arms yielding into a heavy object counts too: no evidence of motion).
        stuck: ``(t, force)`` of each pushing phase that ramped to the capacity without motion.
    """

    def __init__(
        self, planner: Planner, setup: PushingSetup, pose: StartPose, dt: float, omega: float
    ) -> None:
        """Args: as :class:`~mpcpush.control.pushing.PushingController`."""
        plan = setup.force_plan
        self.capacity = setup.impedance.desired_force
        self.adaptive = plan.adaptive_rate > 0.0
        self.moved: list[tuple[float, float]] = []
        self.stuck: list[tuple[float, float]] = []
        self.capped: list[tuple[float, float]] = []
        self._felt = 0.0
        self._target = self.capacity
        self._held = False
        self._moving_for = 0.0
        self._speed = 0.0
        self._last_x: float | None = None
        self._alpha = dt / (SPEED_FILTER + dt)
        self.pose: PushingPose | None = None  # the pushing-pose NLP (attached by the job)
        self.poses: list[dict[str, object]] = []
        super().__init__(planner, setup, pose, dt, omega)
        # no capture step while leaning (module docstring): the lean's plan keeps the real ZMP in
        # the feet for the loss of ``release_share`` of the force, and a step taken with the COG
        # 0.2-0.3 m ahead of the toes falls onto the object
        self.capture.enabled = False

    def _solve_pose(self, t: float) -> float:
        """The pose NLP's capacity for this cycle (warm-started; :mod:`~mpcpush.control.
        pushing_pose`), recorded in :attr:`poses`; the desired force's ceiling [N] is the smaller
        of it and the plan's :attr:`capacity`."""
        if self.pose is None:
            return self.capacity
        wall = time.perf_counter()
        best = self.pose.capacity()
        pose = self.pose.solve(min(self._target, best.force))
        solve = time.perf_counter() - wall
        self.poses.append(
            {
                "t": t,
                "solve_ms": 1e3 * solve,
                "capacity_n": best.force,
                "binding": best.binding,
                "force_n": pose.force,
                "lean_m": pose.lean,
                "zmp_m": pose.zmp,
                "hand_z_m": pose.hand_z,
                "stagger_m": pose.stagger,
                "torque_ratio": pose.torque_ratio,
                "ok": pose.ok and best.ok,
            }
        )
        return min(self.capacity, best.force)

    def _new_cycle(self, state: LIPMState, step: float) -> float:
        """The next cycle; with the adaptive force, ramping at ``adaptive_rate`` to the force
        that kept the object moving (times :data:`HEADROOM`) or to the capacity."""
        if not self.adaptive:
            return super()._new_cycle(state, step)
        base, plan = self.setup, self.setup.force_plan
        self._target = min(self._target, self._solve_pose(state.t))
        ramp = max(base.timing.force_ramp, self._target / plan.adaptive_rate)
        push = base.timing.transfer + 2 * ramp + plan.moving_hold
        timing = replace(base.timing, force_ramp=ramp, push=push)
        self.setup = replace(
            base, impedance=replace(base.impedance, desired_force=self._target), timing=timing
        )
        self._held, self._moving_for, self._felt = False, 0.0, 0.0
        try:
            return super()._new_cycle(state, step)
        finally:
            self.setup = base

    def replan(self, t: float) -> Replan:
        """The push end (:meth:`PushingController.replan`); a phase of the adaptive force that
        ended without the measured hands showing motion (held only at the cap, or not at all)
        is recorded in :attr:`stuck` and raises the next one's target to the ceiling."""
        capped = bool(self.capped) and self.capped[-1][0] >= self.cycles[-1].push_begin
        if self.adaptive and not self.capture.pending and (not self._held or capped):
            cycle = self.cycles[-1]
            self.stuck.append((t, cycle.full_force))
            self._target = self.capacity
        return super().replan(t)

    def step(self, m: Measurement) -> References:
        """Detect the object's motion from the measured hands while the force rises (adaptive
        force), then the controller's step."""
        if self.adaptive and m.left_hand is not None and m.right_hand is not None:
            x = 0.5 * (float(m.left_hand[0]) + float(m.right_hand[0]))
            if self._last_x is not None:
                self._speed += self._alpha * ((x - self._last_x) / self.dt - self._speed)
            self._last_x = x
            if self._pushing and not self.capture.pending and not self._held and m.hand_force is not None:
                self._watch(m.t, float(m.hand_force[0]))
        return super().step(m)

    def _watch(self, t: float, force: float) -> None:
        """Hold the force once the hands have moved the object for :data:`CONFIRM`."""
        cycle, plan = self.cycles[-1], self.setup.force_plan
        desired = cycle.desired_force(t)
        self._felt = max(self._felt, self.measured.error.value or 0.0)
        if desired > 0.0 and force >= CONTACT_FORCE and self._speed > plan.moving_speed:
            self._moving_for += self.dt
        else:
            self._moving_for = 0.0
        if self._moving_for < CONFIRM or t >= cycle.push_end - self.setup.timing.force_ramp:
            return
        self._hold(t, self.moved)

    def _hold(self, t: float, record: list[tuple[float, float]], force: float | None = None) -> None:
        """Replan the rest of the pushing phase at ``t`` [s] to hold :data:`HEADROOM` times the
        largest low-passed force the hands measured in it (the object's breakaway force; the
        desired force runs 30 N ahead of it on the ramp, and the measured force dips as the object
        breaks free), at most the desired force then (:func:`hold_at`); noted in ``record``; the
        next phase ramps to ``HEADROOM`` times the held force. ``force``: hold that instead [N]."""
        cycle, plan = self.cycles[-1], self.setup.force_plan
        held = min(cycle.desired_force(t), HEADROOM * self._felt) if force is None else force
        self._held = True
        record.append((t, held))
        self._target = min(self.capacity, HEADROOM * held)
        old = self.pieces[-1]
        rest = hold_at(cycle, t, held, plan.moving_hold, self.setup.timing.force_ramp)
        solve = self._plan(rest, state_at(old, t))
        self.replans.append(
            Replan.between(old, self.pieces[-1], t, solve, "object moves", self.impedance.travel)
        )

    def end_push_at_cap(
        self,
        t: float,
        hold: float = SETTLE,
        reason: str = "cap reached",
        ramp: float | None = None,
        zmp_end: tuple[float, float] | None = None,
    ) -> Replan:
        """The hold's end before the hands reach the cap (:meth:`PushingController.
        end_push_at_cap`); while the adaptive force still rises, the hands reaching the cap is
        the object moving: the force is held first (:meth:`_hold`), so that the ramp down starts
        from the lean for the force there."""
        if self.adaptive and not self._held and hold > 0.0:  # the ramp down holds the force at t
            self._hold(t, self.capped, self.cycles[-1].desired_force(t))
        return super().end_push_at_cap(t, hold, reason, ramp, zmp_end)

    def gait_summary(self, t_end: float) -> dict[str, object]:
        """The gait's name and the adaptive force's record (forces [N], times [s])."""
        return {
            **super().gait_summary(t_end),
            "lean": {
                "adaptive": self.adaptive,
                "capacity_n": self.capacity,
                "moved_at": [{"t": t, "force_n": f} for t, f in self.moved],
                "capped_at": [{"t": t, "force_n": f} for t, f in self.capped],
                "stuck_at": [{"t": t, "force_n": f} for t, f in self.stuck],
                "poses": self.poses,
            },
        }


def lean_controller(setup: PushingSetup) -> type[PushingController]:
    """The stop-and-push controller class of ``setup``: :class:`LeaningController` with
    ``force_plan.lean``, else the paper's :class:`~mpcpush.control.pushing.PushingController`."""
    return LeaningController if setup.force_plan.lean else PushingController


def first_lean(setup: PushingSetup) -> float:
    """The COG's forward lean of the first push [m]: eq (1)'s offset for the force
    :func:`~mpcpush.control.force_plan.planned_force` leans for with the feet side by side
    (:attr:`PushingSetup.lean` for the paper's plan)."""
    if not setup.force_plan.lean:
        return setup.lean
    plan = setup.force_plan
    balance = ForceBalance(setup.hand_height, setup.robot_mass, plan.margin)
    # the room along x from the middle of side-by-side feet does not depend on their spacing
    support = double_support_polygon((0.0, setup.sole[1]), (0.0, -setup.sole[1]), *setup.sole)
    force = setup.impedance.desired_force
    expected, _ = planned_force(force, force, balance, support, np.zeros(2), plan.release_share)
    return balance.shift_per_newton * expected
