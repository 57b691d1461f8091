"""The hand force in the stop-and-push plan: planned re-contact and eq (1) with the measured force.

The paper plans each cycle's lean (eq 1) for the desired force ``f_xd`` and brings the hands
back onto the object, after the steps, to where they left it. Measured on the built-in robot,
both leave the real ZMP to the stabiliser (``docs/pushing.md``): the hands came back at
0.2 m/s into a target the arms had compressed under the force left at the push end and hit a
15 kg object at 82 N with no force planned (the plan's ZMP shifted by eq 1 for that force 28 mm
behind the heels), and a 5 kg object, which the hands push at 15 N, was leaned for 48 N.
:class:`ForcePlan` makes both part of the plan:

- **planned re-contact** (:func:`recontact_x`): in the transfer the hands return to ``standoff``
  short of where they *measured* the object's face at the push end (the hand frame then), not
  to the compressed target; the impedance (eq 4) starts there, so the palms close the gap under
  the cycle's desired-force ramp (0 to ``f_xd`` in ``force_ramp``: the force profile of
  :func:`~mpcpush.control.cycle.pushing_cycle`) at ``f_xd(t) / c`` and the contact force
  rises along it; the push amount still counts from the target at the push end, so the steps
  stay equal to the object's motion;
- **eq (1) with the measured force** (:func:`planned_force`): each replan leans the next push for
  the force the hands measured while holding ``f_xd`` in the last one (its mean, a low-pass of
  the 53 Hz palm chatter), kept within what the support carries
  (:class:`~mpcpush.control.balance.ForceBalance`): the lean may not exceed the force whose loss
  keeps the real ZMP ``margin`` behind the toes, and must be at least the one for which
  ``f_xd`` (an object that sticks, eq 3 driving the force to ``f_xd``) keeps it ``margin`` in
  front of the heels; when no lean satisfies both, ``f_xd`` is lowered to what the support
  carries;
- **the force error in the stabiliser** (:meth:`ForceError.lean`): while pushing, the COG
  reference moves by eq (1)'s shift of the difference between the low-passed measured force
  and the force the plan leans for (forward when the hands feel more), bounded by ``max_error_lean``:
  the steady real ZMP then stays where the plan put it whatever the object does (the approach
  of mc_rtc's stabiliser with external contacts).

For the built-in robot (58 kg, hands at 0.95 m, 0.22 m soles, margin 0.03 m: 1.67 mm/N, 48 N
each way), the first push leans for min(70, 48) = 48 N (0.08 m, the former fixed cap) and the
later ones for the measured force within [70 - 48, 48] = [22, 48] N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpcpush.control.balance import ForceBalance
from mpcpush.control.cycle import PushingCycle
from mpcpush.errors import ScenarioError
from mpcpush.lipm.support import SupportPolygon, double_support_polygon
from mpcpush.sim.measurement import Measurement

Point = tuple[float, float]


@dataclass(frozen=True)
class ForcePlan:
    """What :mod:`mpcpush.control.force_plan` does; ``enabled = False`` is the paper's plan (a
    lean for ``f_xd`` capped at ``margin`` inside the toes, re-contact at the push end's target).

    Attributes:
        enabled: plan the re-contact, lean for the measured force, correct the force error.
        standoff: how far short of the measured contact the hands return in the transfer [m].
        margin: distance the real ZMP keeps from the support's edges whether the hand force
            vanishes or grows to ``f_xd`` [m] (eq 1, :class:`ForceBalance`).
        filter_time: time constant of the measured force's low-pass [s].
        max_error_lean: bound of the COG reference's correction for the force error [m].
        measured_travel: the push amount is at most the palms' measured travel (the hand frames'
            world x at this push end minus at the push end of the last step, or at the first
            push's start): under a heavy load the arms' servos yield, and the hand *target*
            travels 5 to 8 cm into an object that does not move (100 kg at 188 N).
        feedforward: the static feed-forward carries the low-passed measured hand force
            (J^T f, :mod:`~mpcpush.wholebody.hand_wrench`).
        release_share: the share of the expected force whose sudden loss the lean must survive
            [-]: 1 (any force may vanish: an object sliding away) bounds the lean by the front
            room alone; a smaller share lets a heavy object, which keeps the hand force at
            ``f_xd`` whether it sticks or slides (eq 3), be leaned for up to ``1 / share`` times
            that force (the measured force's dips are then what the margin must hold).
        reserve: the hand force, as a share of ``f_xd``, for which the lean must keep the real
            ZMP ``margin`` in front of the heels [-]: 1 (``f_xd``: an object that sticks); more
            for an object pushed back at the robot (``mpcpush.control.brace``: with 1.2 the
            robot holds a 100 N active hold on the 5 kg box, with 1 its lean carries 78 N).
        lean: the leaning controller of heavy pushes
            (:class:`~mpcpush.control.leaning.LeaningController`, ``--lean``).
        adaptive_rate: with ``lean``, the adaptive desired force's ramp [N/s]
            (:mod:`mpcpush.control.leaning`; 0: the fixed ``f_xd``).
        moving_speed: the measured hands' speed above which the object counts as moving [m/s].
        moving_hold: how long the adaptive force holds once the object moves [s].
    """

    enabled: bool = True
    standoff: float = 0.005
    margin: float = 0.03
    filter_time: float = 0.1
    max_error_lean: float = 0.0
    release_share: float = 1.0
    feedforward: bool = False
    measured_travel: bool = False
    reserve: float = 1.0
    lean: bool = False
    adaptive_rate: float = 0.0
    moving_speed: float = 0.03
    moving_hold: float = 2.0

    def __post_init__(self) -> None:
        for name, unit in (("adaptive_rate", "N/s"), ("moving_speed", "m/s"), ("moving_hold", "s")):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ScenarioError(f"force_plan.{name}", v, f"must be >= 0 {unit}")
        for name in ("standoff", "margin", "max_error_lean"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ScenarioError(f"force_plan.{name}", v, "must be >= 0 m")
        if not (math.isfinite(self.release_share) and 0.0 < self.release_share <= 1.0):
            raise ScenarioError("force_plan.release_share", self.release_share, "must be in (0, 1]")
        if not (math.isfinite(self.reserve) and 1.0 <= self.reserve <= 2.0):
            raise ScenarioError("force_plan.reserve", self.reserve, "must be in [1, 2]")
        if not (math.isfinite(self.filter_time) and self.filter_time > 0.0):
            raise ScenarioError("force_plan.filter_time", self.filter_time, "must be > 0 s")


def recontact_x(target: float, measured: float | None, standoff: float) -> float:
    """Where the hands return in the transfer [m]: ``standoff`` short of the hand frame measured
    at the push end (``measured``; the target ``target`` when not measured), never beyond the
    target (the arms' compression under the force left at the push end)."""
    contact = target if measured is None else min(target, measured)
    return contact - standoff


def planned_force(measured: float, desired: float, balance: ForceBalance,
                  support: SupportPolygon, zmp: np.ndarray,
                  release_share: float = 1.0, reserve: float = 1.0) -> tuple[float, float]:
    """The force the next push leans for and its desired force ``(f_e, f_xd)`` [N].

    ``measured`` is the force the hands felt holding ``desired`` in the last push (``desired``
    before any push), ``support`` the pushing phase's double support, ``zmp`` the plan's real
    ZMP there (the middle of the feet). ``f_e`` is ``measured`` clipped to
    ``[desired - R, F]`` with ``F`` = :meth:`ForceBalance.lean_limit` (the force whose loss
    keeps the ZMP ``margin`` behind the front edge) and ``R`` the rear room
    (:meth:`ForceBalance.push_limit` minus the expected force); when ``desired - R > F`` the
    desired force is lowered to ``F + R`` and ``f_e = F``. With ``release_share`` < 1 only that
    share of ``f_e`` is assumed lost at once: ``F`` is divided by it (:class:`ForcePlan`); with
    ``reserve`` > 1 the lower bound is ``reserve f_xd - R`` (an object pushed back harder).
    """
    front = balance.lean_limit(support, zmp) / release_share
    rear = balance.push_limit(support, zmp, 0.0)
    force = min(desired, front + rear)
    expected = min(max(measured, reserve * force - rear, 0.0), front)
    return expected, force


class ForceError:
    """The low-passed measured hand force and the COG correction for its error (eq 1)."""

    def __init__(self, plan: ForcePlan, balance: ForceBalance, dt: float) -> None:
        """Args:
            plan: the filter's time constant and the correction's bound.
            balance: eq (1)'s shift per newton.
            dt: control period [s].
        """
        self.plan, self.balance = plan, balance
        self.alpha = dt / (plan.filter_time + dt)
        self.value: float | None = None
        self._sum, self._count = 0.0, 0

    def update(self, force: float, holding: bool) -> float:
        """Filter one measured force along x [N]; ``holding``: the desired force is at its full
        value (counted in :meth:`mean`). Returns the filtered force [N]."""
        self.value = force if self.value is None else self.value + self.alpha * (force - self.value)
        if holding:
            self._sum += force
            self._count += 1
        return self.value

    def mean(self) -> float | None:
        """The mean measured force while holding since the last :meth:`restart_mean` [N] (``None``:
        no sample)."""
        return self._sum / self._count if self._count else None

    def restart_mean(self) -> None:
        """Start a new :meth:`mean` (a new push; the filter runs on)."""
        self._sum, self._count = 0.0, 0

    def lean(self, expected: float) -> float:
        """The COG shift [m] for the filtered force minus ``expected`` (the force the plan leans
        for now) [N], eq (1), within ``max_error_lean``; 0 before any sample."""
        if self.value is None:
            return 0.0
        shift = self.balance.shift_per_newton * (self.value - expected)
        bound = self.plan.max_error_lean
        return min(max(shift, -bound), bound)


class MeasuredPush:
    """The stop-and-push controller's side of the force plan
    (:class:`~mpcpush.control.pushing.PushingController` owns one): the hands as measured, where
    the measured push amount counts from, the re-contact point of the next transfer and the
    low-passed hand force (:class:`ForceError`)."""

    def __init__(self, plan: ForcePlan, hand_height: float, robot_mass: float, dt: float,
                 contact_x: float) -> None:
        """Args:
            plan: the force plan's parameters.
            hand_height: palm centre height [m] (eq 1). robot_mass: the robot's mass [kg].
            dt: control period [s].
            contact_x: x of the hand frames on the object's near face at the start [m].
        """
        self.plan = plan
        self.balance = ForceBalance(hand_height, robot_mass, plan.margin)
        self.error = ForceError(plan, self.balance, dt)
        self.hand_measured: float | None = None  # the hand frames' mean x, last measured
        self.recontact = contact_x  # where the transfer brings the hands back
        self.origin: float | None = None  # measured hands where the push amount counts from

    def observe(self, m: Measurement) -> None:
        """Record the hand frames' mean x of the measurement ``m`` (when measured)."""
        if m.left_hand is not None and m.right_hand is not None:
            self.hand_measured = 0.5 * (float(m.left_hand[0]) + float(m.right_hand[0]))

    def lean(self, first: bool, left: Point, right: Point, sole: Point,
             desired: float) -> tuple[float, float]:
        """Eq (1)'s lean [m] and the desired force [N] of the next push on the feet ``left``,
        ``right`` (soles ``sole`` [m]): for ``desired`` on the ``first`` push, else for the
        force the hands measured while holding in the last one (:func:`planned_force`)."""
        support = double_support_polygon(left, right, *sole)
        middle = 0.5 * (np.asarray(left, dtype=float) + np.asarray(right, dtype=float))
        felt = self.error.mean()
        expected, desired = planned_force(desired if first or felt is None else felt, desired,
                                          self.balance, support, middle, self.plan.release_share,
                                          self.plan.reserve)
        return self.balance.shift_per_newton * expected, desired

    def bounded(self, amount: float) -> float:
        """The push amount [m], at most the palms' measured travel with ``measured_travel``."""
        if self.plan.measured_travel and self.origin is not None and self.hand_measured is not None:
            return min(amount, self.hand_measured - self.origin)
        return amount

    def push_end(self, target: float, short: bool, planned: bool) -> None:
        """At a push end with the hand target at ``target`` [m]: a step (not ``short``) moves the
        measured origin to the hands; the transfer returns to :func:`recontact_x` (``planned``)
        or to the target."""
        if not short:
            self.origin = self.hand_measured
        self.recontact = recontact_x(target, self.hand_measured, self.plan.standoff) if planned else target

    def start_push(self) -> None:
        """A push starts: a new mean; the first push's measured origin is the palms on the object."""
        self.error.restart_mean()
        if self.origin is None:
            self.origin = self.hand_measured

    def com_shift(self, t: float, force: float, holding: bool, cycle: PushingCycle) -> np.ndarray | None:
        """Filter the measured force ``force`` [N] (``holding``: the desired force at its full
        value); the COG reference's shift [m] for the force error at ``t`` [s] against the lean
        of ``cycle`` (:meth:`ForceError.lean`), ``None`` without ``max_error_lean``."""
        self.error.update(force, holding)
        if self.plan.max_error_lean <= 0.0:
            return None
        leaned_for = float(cycle.lean_at(np.array([t]))[0]) / self.balance.shift_per_newton
        return np.array([self.error.lean(leaned_for), 0.0])

    def carried(self) -> np.ndarray | None:
        """The hand force the feed-forward carries (J^T f) [N], with ``feedforward``: the filtered one."""
        if self.plan.feedforward and self.error.value is not None:
            return np.array([self.error.value, 0.0, 0.0])
        return None
