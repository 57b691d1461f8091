"""Fitting walks to the humanoid: leg reach, placement on its soles, generated walks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mpcpush.errors import ScenarioError
from mpcpush.jobs.reach import LegReach, generated_walk, place_on_robot
from mpcpush.scenario.model import Scenario
from mpcpush.wholebody.robot import load_robot


@pytest.fixture(scope="module")
def robot_feet() -> tuple[LegReach, np.ndarray, np.ndarray]:
    robot = load_robot()
    return LegReach.of(robot), robot.get_T_world_left()[:2, 3], robot.get_T_world_right()[:2, 3]


def test_max_step_length_from_the_leg_geometry(robot_feet) -> None:
    """At the home COM height the longest step is 2 sqrt((0.95 l)² - h²), about 0.279 m (1e-3)."""
    reach, _, _ = robot_feet
    h = reach.home_hip_height
    assert reach.max_step_length(reach.home_com_height) == pytest.approx(
        2 * np.sqrt((0.95 * 0.6) ** 2 - h**2), abs=1e-12)
    assert reach.max_step_length(reach.home_com_height) == pytest.approx(0.279, abs=1e-3)
    assert reach.max_step_length(reach.max_com_height) == pytest.approx(0.0, abs=1e-6)


def test_generated_walk_steps_step_length_ahead_then_closes(robot_feet) -> None:
    """Each footstep lands one step length ahead of the stance foot; the last closes beside."""
    reach, left, right = robot_feet
    sc = generated_walk(left, right, reach.home_com_height, steps=4, step_length=0.12)
    xs = [f.x for f in sc.footsteps]
    assert len(xs) == 5 and [f.side for f in sc.footsteps[:2]] == ["right", "left"]
    np.testing.assert_allclose(np.diff([left[0], *xs[:4]]), 0.12, atol=1e-12)
    assert xs[4] == pytest.approx(xs[3], abs=1e-12)
    reach.check(sc)


@pytest.mark.parametrize(("steps", "length", "field"), [(0, 0.17, "steps"), (3, 0.0, "step_length")])
def test_generated_walk_rejects_bad_sizes(robot_feet, steps: int, length: float, field: str) -> None:
    """No steps or a non-positive step length raise a ScenarioError naming the field."""
    reach, left, right = robot_feet
    with pytest.raises(ScenarioError) as err:
        generated_walk(left, right, reach.home_com_height, steps=steps, step_length=length)
    assert err.value.field == field


def test_step_beyond_reach_is_rejected(robot_feet) -> None:
    """A 0.3 m step (reach 0.279 m) raises, naming the footstep."""
    reach, left, right = robot_feet
    sc = generated_walk(left, right, reach.home_com_height, steps=2, step_length=0.3)
    with pytest.raises(ScenarioError, match="longer than the legs reach") as err:
        reach.check(sc)
    assert err.value.field == "footsteps[0]"


def test_crossing_feet_are_rejected(robot_feet) -> None:
    """A right foot landing left of the left foot raises."""
    reach, left, right = robot_feet
    raw = generated_walk(left, right, reach.home_com_height, steps=2, step_length=0.1).to_dict()
    raw["footsteps"][0]["y"] = 0.15
    with pytest.raises(ScenarioError, match="overlap or cross"):
        reach.check(Scenario.from_dict(raw))


def test_com_height_out_of_reach_is_rejected(robot_feet) -> None:
    """The paper's 0.8 m COG height is above this humanoid's reach (0.762 m)."""
    reach, left, right = robot_feet
    with pytest.raises(ScenarioError, match="COM reaches") as err:
        reach.check(generated_walk(left, right, 0.8))
    assert err.value.field == "com_height"


def test_placement_translates_the_scenario_onto_the_soles(robot_feet) -> None:
    """A walk written from (0, ±0.09) is moved by the soles' offset, steps included (1e-12 m)."""
    _, left, right = robot_feet
    sc = generated_walk(np.array([0.0, 0.09]), np.array([0.0, -0.09]), 0.74)
    placed = place_on_robot(sc, left, right)
    offset = 0.5 * (left + right)
    np.testing.assert_allclose(placed.left_foot, left, atol=1e-12)
    np.testing.assert_allclose(placed.initial_com, np.asarray(sc.initial_com) + offset, atol=1e-12)
    np.testing.assert_allclose([placed.footsteps[-1].x, placed.footsteps[-1].y],
                               [sc.footsteps[-1].x + offset[0], sc.footsteps[-1].y], atol=1e-12)
    json.dumps(placed.to_dict())


def test_placement_rejects_other_foot_spacing(robot_feet) -> None:
    """Feet 0.2 m apart cannot be placed on soles 0.18 m apart."""
    _, left, right = robot_feet
    sc = generated_walk(np.array([0.0, 0.1]), np.array([0.0, -0.1]), 0.74)
    with pytest.raises(ScenarioError, match="soles") as err:
        place_on_robot(sc, left, right)
    assert err.value.field == "feet"
