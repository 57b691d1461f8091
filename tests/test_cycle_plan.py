"""Connected push/step cycles, planning only: the planned ZMP stays in the support, replans are continuous."""

from __future__ import annotations

from dataclasses import replace
from itertools import pairwise

import numpy as np
import pytest

from mpcpush.control.cycle import (
    PushingCycle,
    PushingTiming,
    cycle_problem,
    planned_zmp_margin,
    planned_zmp_margins,
    pushing_cycle,
)
from mpcpush.lipm.model import LIPMState, omega
from mpcpush.lipm.trajectory import Trajectory, state_at
from mpcpush.models import humanoid
from mpcpush.solvers import get_planner

OMEGA = omega(0.744)  # the humanoid's COM height [m]
LEFT, RIGHT = (0.02, 0.09), (0.02, -0.09)
COM0 = (0.017, 0.0)
LEAN, FORCE = 0.08, 70.0
TIMING = PushingTiming(transfer=0.4, min_step=0.02)
STEPS = (0.0, 0.17, 0.17, 0.0, 0.1, -0.05, 0.03, 0.17)
"""Push amounts of successive cycles: none, the cap, an object that stopped, a backward step."""


def connected(steps: tuple[float, ...], timing: PushingTiming
              ) -> list[tuple[PushingCycle, Trajectory, float, float]]:
    """Each cycle, its plan connected at the previous push end, and the plan's span in force."""
    planner = get_planner("analytic")
    state = LIPMState.make(0.0, COM0, (0.0, 0.0), COM0, (0.0, 0.0))
    left, right, t0 = LEFT, RIGHT, 1.0  # the first cycle after a 1 s standing approach
    out = []
    for step in steps:
        cycle = pushing_cycle(t0, left, right, (float(state.zmp[0]), float(state.zmp[1])), step,
                              LEAN, FORCE, timing, humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH)
        plan = planner.trajectory(cycle_problem(cycle, state, OMEGA, 0.01))
        out.append((cycle, plan, state.t, cycle.push_end))
        state = state_at(plan, cycle.push_end)
        left, right, t0 = cycle.left, cycle.right, cycle.push_end
    return out


def test_planned_zmp_inside_support_after_every_replan() -> None:
    """Every connected plan keeps its ZMP inside the (lean-moved) support: margin > 20 mm."""
    margins = [planned_zmp_margin(c, plan, a, b) for c, plan, a, b in connected(STEPS, TIMING)]
    assert min(margins) > 0.02, margins


def test_short_release_leaves_the_support() -> None:
    """With the paper's 0.2 s first double support the re-solved section leaves the feet (< -10 mm)."""
    short = replace(TIMING, release=0.2)
    margins = [planned_zmp_margin(c, plan, a, b) for c, plan, a, b in connected(STEPS, short)]
    assert min(margins) < -0.01


@pytest.mark.parametrize("field", ["com", "com_vel", "zmp", "zmp_vel"])
def test_replans_are_continuous(field: str) -> None:
    """At each connection the new plan starts on the old one's state (1e-9)."""
    pieces = connected(STEPS, TIMING)
    for (_, old, _, t), (_, new, _, _) in pairwise(pieces):
        a, b = state_at(old, t), state_at(new, t)
        assert np.abs(getattr(a, field) - getattr(b, field)).max() < 1e-9


def test_lean_is_compared_with_the_moved_polygon() -> None:
    """While the full force is held, the leaning plan measures as the feet's middle: 0.11 m (1e-9)."""
    cycle, plan, _, _ = connected((0.0,), TIMING)[0]
    hold = cycle.push_begin + TIMING.transfer + TIMING.force_ramp
    t = np.linspace(hold + 0.5, cycle.push_end - TIMING.force_ramp - 0.5, 5)
    zmp = plan.evaluate(t).zmp(OMEGA)
    np.testing.assert_allclose(zmp[:, 0], 0.5 * (LEFT[0] + RIGHT[0]) + LEAN, atol=1e-3)
    np.testing.assert_allclose(planned_zmp_margins(cycle, plan, t),
                               0.5 * humanoid.SOLE_LENGTH - np.abs(zmp[:, 0] - LEAN - LEFT[0]),
                               atol=1e-9)
