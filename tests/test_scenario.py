"""Bad input: a ScenarioError naming the field and the value, raised before any solve."""

from __future__ import annotations

import copy
import math

import pytest

import mpcpush
from mpcpush.errors import PlannerNotFound, ScenarioError


def broken(raw: dict, path: str, value: object) -> dict:
    out = copy.deepcopy(raw)
    *parents, last = path.split(".")
    node = out
    for p in parents:
        node = node[int(p)] if p.isdigit() else node[p]
    if value is KeyError:
        del node[last]
    else:
        node[int(last) if last.isdigit() else last] = value
    return out


CASES = [
    ("com_height", -0.8, "com_height"),
    ("com_height", 0.0, "com_height"),
    ("dt", 0.0, "dt"),
    ("gravity", math.inf, "gravity"),
    ("initial.com", [0.0, math.nan], "initial.com[1]"),
    ("initial.com_vel", [0.0], "initial.com_vel"),
    ("timing.single_support", -0.6, "timing.single_support"),
    ("timing.double_support", 0.0, "timing.double_support"),
    ("timing.final_stop", "long", "timing.final_stop"),
    ("timing.initial_stop", -0.5, "timing.initial_stop"),
    ("footsteps", [], "footsteps"),
    ("footsteps.0.side", "middle", "footsteps[0].side"),
    ("footsteps.1.x", None, "footsteps[1].x"),
    ("footsteps.2.y", KeyError, "footsteps[2].y"),
    ("terminal", "stop", "terminal"),
    ("feet.left", KeyError, "feet.left"),
    ("zmp_velocity_conditions", "yes", "zmp_velocity_conditions"),
]


@pytest.mark.parametrize(("path", "value", "field"), CASES)
def test_bad_field_is_named(three_steps: dict, path: str, value: object, field: str) -> None:
    """Each malformed field raises ScenarioError whose `field` names it."""
    with pytest.raises(ScenarioError) as info:
        mpcpush.plan(broken(three_steps, path, value))
    assert info.value.field == field
    assert field in str(info.value)


def test_replan_outside_plan(replan_shorter: dict) -> None:
    """A replan time after the end of the plan is refused."""
    raw = copy.deepcopy(replan_shorter)
    raw["replans"][0]["t"] = 100.0
    with pytest.raises(ScenarioError, match=r"replans\[0\]\.t=100\.0"):
        mpcpush.plan(raw)


def test_replan_times_must_increase(replan_shorter: dict) -> None:
    """Unordered replan times are refused."""
    raw = copy.deepcopy(replan_shorter)
    raw["replans"] = [raw["replans"][0], {**raw["replans"][0], "t": 1.0}]
    with pytest.raises(ScenarioError, match=r"replans\[1\]\.t"):
        mpcpush.plan(raw)


def test_disturbance_outside_plan(three_steps: dict) -> None:
    """A disturbance after the end of the plan is refused."""
    raw = {**three_steps, "disturbances": [{"t": 50.0, "com_vel_delta": [0.1, 0.0]}]}
    with pytest.raises(ScenarioError, match=r"disturbances\[0\]\.t"):
        mpcpush.plan(raw)


def test_unknown_planner_lists_known_names(three_steps: dict) -> None:
    """An unknown planner name raises PlannerNotFound listing the registered names."""
    with pytest.raises(PlannerNotFound) as info:
        mpcpush.plan(three_steps, planner="magic")
    assert "analytic" in str(info.value)
    assert info.value.known == mpcpush.planner_names()


def test_missing_file() -> None:
    """A missing scenario file is a ScenarioError naming the path."""
    with pytest.raises(ScenarioError, match=r"no_such\.json"):
        mpcpush.load_scenario("no_such.json")


def test_round_trip(replan_shorter: dict) -> None:
    """`Scenario.to_dict` round-trips through `from_dict`."""
    sc = mpcpush.Scenario.from_dict(replan_shorter)
    assert mpcpush.Scenario.from_dict(sc.to_dict()) == sc
