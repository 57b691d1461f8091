"""A person who pushes back: the stop-and-push gait braces against an object driven at it.

The paper's pushing phase assumes the object resists, never that it is driven at the robot.
When a person pushes the object toward the robot (``--hold T0:T1:FMAX:active``) the hands feel
more than ``f_xd`` and the arm impedance (eq 3) gives way at ``(f_x - f_xd) / c``; the plan leans
(eq 1) for the force of the last push (22 N for the default 5 kg box), so the real ZMP, at
``c - k f_x`` (``k`` = 1.67 mm/N for the built-in robot), goes behind the heels at 78 N: the
robot tipped back, its pushing phase ended into steps with the hands off the object, which was
driven into it (fall at 8.15 s with ``--hold 6.3:10.3:100:active``).

While the low-passed hand force is above :attr:`BraceParams.enter` ``f_xd`` and the hands
yield (eq 4 driving them back faster than
:data:`~mpcpush.control.pushed_back.YIELD_SPEED`), and until it falls under
:attr:`BraceParams.leave` ``f_xd`` (:class:`Brace`), the controller
(:class:`~mpcpush.control.pushing.PushingController`):

- **holds** in double support: the pushing phase is extended by :attr:`BraceParams.extend`
  whenever its ramp-down comes near (:func:`~mpcpush.control.push_end.ramp_down` with a hold),
  and no capture step lets go of the object;
- **leans for the force it holds** (eq 1): the COG reference moves forward by
  :meth:`Brace.com_offset`, the least lean that keeps the real ZMP ``heel_margin`` in front of
  the heels for the low-passed force, at most ``front_margin`` behind the toes in all (so the
  ZMP stays in the feet if the person lets go at once), at ``lean_rate`` at most;
- **gives way slowly**: eq (4)'s ``f_xd`` is raised by ``gain`` times the low-passed force's
  excess over ``f_xd``, up to the force the leaning support carries with the real ZMP
  ``min_heel_margin`` from the heels (:meth:`Brace.force`): the hands yield along eq (4) at
  ``(1 - gain)`` of the paper's speed (and at its full speed beyond what the support carries),
  down to the arms' reach; against an object that only resists, eq (4) then settles at
  ``f_xd`` itself, under ``leave``, so the brace cannot hold itself on;
- **resumes** when the low-passed force falls under :attr:`BraceParams.leave` ``f_xd`` (the
  person let go): the hold goes on for ``extend`` (the hands push the object on), then the force
  ramps down with the virtual ZMP back to the feet's middle, and the cycle steps.

Not built: a step back when the hands reach their reach. The person's force is applied whatever
the object does, so with the palms under 10 N (the rule of a step) a 100 N push would drive a
5 kg box at 17 m/s^2 into the robot: a back-step can only be taken with the hands carrying the
push, in single support.
"""

from __future__ import annotations

from dataclasses import dataclass

from mpcpush.control.balance import ForceBalance
from mpcpush.control.force_plan import ForceError, ForcePlan
from mpcpush.errors import ScenarioError
from mpcpush.scenario.model import positive_fields


@dataclass(frozen=True)
class BraceParams:
    """When and how the stop-and-push gait braces against an object driven at it.

    Attributes:
        enter: the low-passed hand force above this times ``f_xd`` starts the brace [-].
        leave: below this times ``f_xd`` it ends (the person let go) [-].
        gain: share of the low-passed force's excess over ``f_xd`` added to eq (4)'s ``f_xd``
            while braced [-] (0: the paper's impedance yields at ``(f_x - f_xd) / c``).
        filter_time: time constant of the hand force's low-pass [s].
        extend: each extension of the hold [s].
        lead: how long before the ramp-down of the pushing phase the hold is extended [s].
        heel_margin: the lean keeps the real ZMP this far in front of the heels for the
            low-passed force [m].
        min_heel_margin: the force the hands hold (eq 4's raised ``f_xd``) keeps it this far [m].
        front_margin: the plan's lean plus the brace's stays this far behind the toes [m].
        lean_rate: fastest change of the brace's COG offset [m/s].
    """

    enter: float = 1.15
    leave: float = 1.05
    gain: float = 0.9
    filter_time: float = 0.1
    extend: float = 1.5
    lead: float = 0.8
    heel_margin: float = 0.03
    min_heel_margin: float = 0.01
    front_margin: float = 0.02
    lean_rate: float = 0.1

    def __post_init__(self) -> None:
        positive_fields(self, {"enter": "-", "leave": "-", "filter_time": "s", "extend": "s",
                               "lead": "s", "heel_margin": "m", "min_heel_margin": "m",
                               "front_margin": "m", "lean_rate": "m/s"}, "brace.")
        if not self.gain < 1.0:
            raise ScenarioError("brace.gain", self.gain, "must be < 1")
        if not self.leave < self.enter:
            raise ScenarioError("brace.leave", self.leave, f"must be < enter ({self.enter})")


class Brace:
    """The brace's state: the low-passed hand force, whether it braces, its COG offset."""

    def __init__(self, params: BraceParams, balance: ForceBalance, dt: float, desired_force: float,
                 half_sole: float) -> None:
        """Args:
            params: thresholds and margins.
            balance: eq (1)'s shift per newton.
            dt: control period [s].
            desired_force: the push's ``f_xd`` [N].
            half_sole: half the sole's length [m] (the heels and toes from the feet's middle).
        """
        self.params, self.balance, self.dt = params, balance, dt
        self.filter = ForceError(ForcePlan(filter_time=params.filter_time), balance, dt)
        self.desired, self.half = desired_force, half_sole
        self.active = False
        self.offset = 0.0  # the COG reference's forward shift [m]
        self.events: list[tuple[float, bool]] = []  # (t [s], braced) at each change

    def update(self, t: float, force: float, yielding: bool) -> bool:
        """Filter the measured hand force ``force`` [N] at ``t`` [s] (``yielding``: eq 4 drives
        the hands back); returns :attr:`active`."""
        value = self.filter.update(force, False)
        p = self.params
        if self.active != (value > (p.leave if self.active else p.enter) * self.desired
                           and (self.active or yielding)):
            self.active = not self.active
            self.events.append((t, self.active))
        return self.active

    @property
    def value(self) -> float:
        """The low-passed hand force [N] (0 before any sample)."""
        return 0.0 if self.filter.value is None else self.filter.value

    def com_offset(self, lean: float) -> float:
        """The COG reference's forward shift [m] on top of the plan's ``lean`` [m]: while
        braced, the least that keeps the real ZMP (``c - k f``, eq 1) ``heel_margin`` in front
        of the heels for the low-passed force, within ``[0, half_sole - front_margin - lean]``;
        0 otherwise; changing at ``lean_rate`` at most."""
        p = self.params
        target = 0.0
        if self.active:
            need = self.balance.shift_per_newton * self.value - (self.half - p.heel_margin) - lean
            target = min(max(need, 0.0), max(self.half - p.front_margin - lean, 0.0))
        step = p.lean_rate * self.dt
        self.offset += min(max(target - self.offset, -step), step)
        return self.offset

    def force(self, desired: float, lean: float) -> float:
        """Eq (4)'s ``f_xd`` while braced [N]: ``desired`` plus ``gain`` times the low-passed
        force's excess over it, at most what the support carries with the COG ``lean`` [m]
        ahead of the feet's middle (the real ZMP ``min_heel_margin`` from the heels), never
        below ``desired``."""
        p = self.params
        raised = desired + p.gain * max(self.value - desired, 0.0)
        carried = (lean + self.half - p.min_heel_margin) / self.balance.shift_per_newton
        return max(min(raised, carried), desired)
