"""The COG reference of the simulation from a plan: exact on the grid, held after the end."""

from __future__ import annotations

import numpy as np
import pytest

import mpcpush
from mpcpush.control.plan_reference import PlanReference


@pytest.fixture
def plan(three_steps: dict) -> mpcpush.Plan:
    return mpcpush.plan(three_steps, "analytic")


def test_reference_is_the_plan_on_the_control_grid(plan: mpcpush.Plan) -> None:
    """On the 2 ms grid COM and velocity equal ``plan.at`` (1e-12 m, m/s)."""
    ref = PlanReference(plan, 0.002)
    for t in (0.0, 0.5, 1.234, plan.t[-1] - 0.002):
        t = round(t / 0.002) * 0.002
        com, vel = ref(t)
        state = plan.at(t)
        np.testing.assert_allclose(com, state.com, atol=1e-12)
        np.testing.assert_allclose(vel, state.com_vel, atol=1e-12)


def test_reference_interpolates_between_grid_points(plan: mpcpush.Plan) -> None:
    """Between grid points it is within 1e-6 m of the plan (linear interpolation error)."""
    ref = PlanReference(plan, 0.002)
    t = np.linspace(0.0, plan.t[-1], 313)[1:-1] + 0.0007
    err = max(np.abs(ref(s)[0] - plan.at(s).com).max() for s in t)
    assert err < 1e-6


def test_reference_holds_the_final_com_after_the_plan(plan: mpcpush.Plan) -> None:
    """After the plan the COM stays at its final value with zero velocity."""
    ref = PlanReference(plan, 0.002)
    com, vel = ref(plan.t[-1] + 1.0)
    np.testing.assert_allclose(com, plan.com[-1], atol=1e-9)
    assert np.all(vel == 0.0)
