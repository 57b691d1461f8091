"""Leaning into a heavy object: the stop-and-push gait's options for a desired force above what
the paper's plan carries (eq 1), and the capacity of that lean.

The paper's plan leans for at most the force whose sudden loss keeps the real ZMP 3 cm behind the
toes (48 N on the built-in robot) and lowers ``f_xd`` to what the support carries both ways
(96 N, :func:`~mpcpush.control.force_plan.planned_force`): 24 kg at mu 0.3 is too heavy. A
heavy object keeps the hand force at ``f_xd`` whether it sticks or slides (eq 3), so
:func:`lean_into` plans for losing only ``RELEASE_SHARE`` of it at once, the lean then reaching
eq (1)'s full offset for up to 4 x 48 = 192 N (0.32 m), and adapts the cycle to that lean
(measured on the built-in robot, ``python bench/heavy_push.py``):

- the force and the lean ramp over ``FORCE_RAMP`` (1.2 s; 0.3 s made the COG lag its plan by
  5 cm at 125 N, the stabiliser's saturation, and rock the robot onto its heels), in a pushing
  phase of ``PUSH`` (4.8 s: 1.6 s holding the force);
- the object starts ``DISTANCE`` (0.36 m) ahead of the feet instead of 0.28 m, the hands' travel
  capped at ``MAX_PUSH`` (0.12 m) to stay in reach: at 0.28 m the chest leaning 0.2 m forward
  crowded the arms, the palm force oscillated at 10 Hz between 0 and 160 N and hit 545 N;
- the push amount is at most the palms' measured travel
  (:attr:`~mpcpush.control.force_plan.ForcePlan.measured_travel`): at 188 N the arms' servos
  yield and the hand targets travelled 8 to 12 cm into a 100 kg object that moved 7 mm, and
  the robot stepped into it and fell.

:func:`capacity` is the largest force that lean carries on the robot's support (the binding
limit is the ZMP: the reach and the torques were not binding in the cases measured).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from mpcpush.control.balance import ForceBalance
from mpcpush.control.cycle import PushingTiming
from mpcpush.control.force_plan import planned_force
from mpcpush.control.impedance import ImpedanceParams
from mpcpush.jobs.push_options import MIN_STEP, TRANSFER, PushOptions
from mpcpush.lipm.support import double_support_polygon

RELEASE_SHARE = 0.25
"""Share of the expected force whose sudden loss the heavy lean must survive [-]."""
FORCE_RAMP = 1.2
"""Rise and fall of the desired force and the lean [s]."""
PUSH = 4.8
"""The pushing phase [s]."""
DISTANCE = 0.36
"""The object's near face ahead of the feet's sole centres [m]."""
MAX_PUSH = 0.12
"""Cap of the hands' travel per pushing phase [m]."""


def lean_into(options: PushOptions, force: float) -> PushOptions:
    """``options`` made to lean into the push with the desired force ``force`` [N] (module
    docstring); the object distance is :data:`DISTANCE` unless ``options`` gives one."""
    timing = PushingTiming(push=PUSH, transfer=TRANSFER, force_ramp=FORCE_RAMP, min_step=MIN_STEP)
    plan = replace(options.force_plan, release_share=RELEASE_SHARE, measured_travel=True)
    return replace(options, impedance=ImpedanceParams(desired_force=force, max_push=MAX_PUSH),
                   timing=timing, force_plan=plan,
                   distance=DISTANCE if options.distance is None else options.distance)


def capacity(options: PushOptions) -> tuple[float, float]:
    """The largest hand force [N] ``options``' lean carries with the feet side by side, and the
    force it leans for then (:func:`~mpcpush.control.force_plan.planned_force` of an unbounded
    desired force): ``f_xd`` beyond the first is lowered to it (the ZMP is the binding limit)."""
    setup = options.setup()
    plan = setup.force_plan
    balance = ForceBalance(setup.hand_height, setup.robot_mass, plan.margin)
    # the room along x from the middle of side-by-side feet does not depend on their spacing
    support = double_support_polygon((0.0, setup.sole[1]), (0.0, -setup.sole[1]), *setup.sole)
    expected, force = planned_force(np.inf, np.inf, balance, support, np.zeros(2), plan.release_share)
    return force, expected
