"""When a pushing phase ends: after Tp (the paper's fixed timing) or once the hands reach the cap.

With the paper's timing every pushing phase lasts Tp = 2.7 s, so every object that the hands
follow to the push cap (0.17 m) in less than the hold is stepped after at the same pace: 0, 5
and 8 kg all walk at 34 mm/s and the cap hides the mass. With ``push_end = "cap"`` the hold
ends when the hands reach the cap: :data:`SETTLE` before they get there at their current speed
(:func:`reaches_cap`) the rest of the pushing phase is replanned (:func:`ramp_down`): the hold
until then, then the cycle's own ``force_ramp`` down, eq (1)'s lean following the force. The
push amount is known at the end of that ramp, so a lighter object is pushed for a shorter time
and cycles faster. An object the hands do not follow to the cap keeps the fixed timing.
"""

from __future__ import annotations

from mpcpush.control.cycle import PushingCycle, PushingTiming
from mpcpush.control.impedance import ArmImpedance
from mpcpush.lipm.spline import from_sections, hermite_cubic
from mpcpush.scenario.gait import Phase, PhaseTimeline

PUSH_ENDS = ("fixed", "cap")
"""``"fixed"``: the pushing phase lasts Tp (the paper's); ``"cap"``: it ends ``force_ramp`` after
the hands reach the push cap."""

SETTLE = 0.6
"""[s]: how long before the hands reach the cap (at their current speed) the pushing phase is
cut: the hold goes on that long, then the force ramps down. The cut is a replan from a COG at
rest over the leaned ZMP, and to start it back the plan's ZMP must first move forward (the
LIPM's non-minimum phase): over 0.3 s it rose 15 mm ahead of the lean and the measured ZMP came
within 6 mm of the toes without an object; over 0.6 s the measured margin stays 18 mm (16 mm
with the fixed timing), measured with ``mpcpush push --mass 0 --push-end cap``."""

CAP_TOLERANCE = 1e-9
"""[m]: the hand travel counts as at the cap within this (the impedance holds it exactly there)."""


def hold_begin(cycle: PushingCycle, timing: PushingTiming) -> float:
    """When the desired force of ``cycle`` reaches ``f_xd`` (after the transfer and the ramp) [s]."""
    return cycle.push_begin + timing.transfer + timing.force_ramp


def at_cap(impedance: ArmImpedance) -> bool:
    """Whether the hands are at the push cap: their travel since the push amount's origin is
    ``max_push`` (eq 4's hand held at the cap, :class:`~mpcpush.control.impedance.ArmImpedance`)."""
    return impedance.travel >= impedance.params.max_push - CAP_TOLERANCE


def reaches_cap(impedance: ArmImpedance, within: float) -> bool:
    """Whether the hands reach the push cap within ``within`` [s] at their current speed (eq 4's
    last step), or are there already."""
    left = impedance.params.max_push - impedance.travel
    return left <= CAP_TOLERANCE or left <= impedance.velocity * within


def should_end(cycle: PushingCycle, timing: PushingTiming, impedance: ArmImpedance, t: float) -> bool:
    """Whether the pushing phase of ``cycle`` is cut short at ``t`` [s] with ``push_end = "cap"``:
    its hold has begun, the hands reach the cap within :data:`SETTLE` and cutting ends the phase
    earlier than Tp does."""
    return hold_begin(cycle, timing) <= t < cycle.push_end - timing.force_ramp - SETTLE \
        and reaches_cap(impedance, SETTLE)


def ramp_down(cycle: PushingCycle, t: float, ramp: float, settle: float,
              zmp_end: tuple[float, float] | None = None) -> PushingCycle:
    """The rest of ``cycle`` when its hold ends at ``t`` [s]: one phase of ``ramp`` [s] in which
    the desired force falls from its value at ``t`` to 0 and the virtual ZMP from where the hold
    puts it back to the middle of the feet (eq 1's lean follows the force), on the support of the
    cycle's own ramp-down. The step of the cycle is already taken: ``step_length`` is 0.
    ``settle`` = 0: the ramp at once. ``zmp_end``: where the virtual ZMP goes in the ramp
    instead (the hold's, for hands that let go of an object the robot leans on: the real ZMP
    then stays under the leaning COG)."""
    tl = cycle.timeline
    hold = tl.phases[-2]
    last = tl.phases[-1]
    f = cycle.desired_force(t)
    keep = Phase("push", t, t + settle, hold.left, hold.right, hold.zmp_end, hold.zmp_end,
                 hold.support)
    fall = Phase("push", t + settle, t + settle + ramp, hold.left, hold.right, hold.zmp_end,
                 last.zmp_end if zmp_end is None else zmp_end, last.support)
    phases, sections = [fall], [hermite_cubic([f], [0.0], ramp)]
    if settle > 0.0:  # else the ramp at once (a capture step lets go)
        phases, sections = [keep, fall], [hermite_cubic([f], [f], settle), *sections]
    timeline = PhaseTimeline(tuple(phases), tl.foot_length, tl.foot_width)
    force = from_sections(timeline.knots, sections)
    return PushingCycle(timeline, force, 0.0, cycle.push_begin, t + settle + ramp, cycle.left,
                        cycle.right, cycle.lean, cycle.full_force)
