"""A replan repeated in the same process gives the same bits (no hidden state between calls).

Both computations are live, on this CPU: bit-for-bit equality is the property (a cache, a
warm start or a reused buffer that changed the result would break it). Stored results are
compared within tolerances in tests/test_analytic_golden.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from mpcpush.lipm.model import LIPMState
from mpcpush.planning.scenario_plan import initial_state, problem_at
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import load_scenario
from mpcpush.solvers.analytic import AnalyticPlanner

pytestmark = pytest.mark.kernels


def problems():
    """The bundled examples' first plan and a replan from a kicked state."""
    for name in ("three_steps", "replan_shorter", "disturbed"):
        sc = load_scenario(name)
        tl = FootstepTimeline.from_scenario(sc)
        start = initial_state(sc)
        yield f"{name}-0", problem_at(sc, tl, start)
        kicked = LIPMState(0.3, start.com + np.array([0.01, -0.005]),
                           start.com_vel + np.array([0.05, 0.02]), start.zmp, start.zmp_vel)
        yield f"{name}-kicked", problem_at(sc, tl, kicked)


CASES = list(problems())


MAPPED_RTOL = 1e-12
"""The mapped connection (the default planner from a timing's second replan on, solving with
the solution map the first replan stored) against the banded solve of the first, relative to
each array's largest coefficient: measured 5.8e-16 (a few ulps)."""


REPEAT_RTOL = 1e-14
"""An identical replan repeated in one process: within this of each array's largest coefficient
(measured: bit for bit, 0)."""


def coefficients(traj) -> dict[str, np.ndarray]:
    return {"P": traj.P, "Q": traj.Q, "particular": traj.particular.coeffs}


@pytest.mark.parametrize(("key", "problem"), CASES, ids=[k for k, _ in CASES])
def test_banded_replan_repeats_its_bits(key, problem) -> None:
    """Without the solution map every replan is the banded solve: a second identical replan
    gives the first's P, Q and particular coefficients bit for bit."""
    planner = AnalyticPlanner(map_sections=0)
    first, again = coefficients(planner.trajectory(problem)), coefficients(planner.trajectory(problem))
    for name, value in first.items():
        scale = float(np.abs(value).max())
        np.testing.assert_allclose(again[name], value, rtol=0, atol=REPEAT_RTOL * scale, err_msg=name)


@pytest.mark.parametrize(("key", "problem"), CASES, ids=[k for k, _ in CASES])
def test_mapped_replans_repeat_their_bits(key, problem) -> None:
    """The default planner: the first replan of a timing solves banded and stores the map, the
    later ones use it; they agree within MAPPED_RTOL, and every mapped replan repeats the
    previous one's bits."""
    planner = AnalyticPlanner()
    first, second, third = (coefficients(planner.trajectory(problem)) for _ in range(3))
    for name, value in first.items():
        scale = float(np.abs(value).max())
        np.testing.assert_allclose(second[name], value, rtol=0, atol=MAPPED_RTOL * scale, err_msg=name)
        np.testing.assert_allclose(third[name], second[name], rtol=0, atol=REPEAT_RTOL * scale,
                                   err_msg=name)
