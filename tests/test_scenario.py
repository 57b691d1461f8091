"""Bad input: a ScenarioError naming the field and the value, raised before any solve."""

from __future__ import annotations

import copy
import math
from pathlib import Path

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


# --- every error of one input, together; hostile inputs of issue 16 -----------------------


def test_all_errors_reported_together(three_steps: dict) -> None:
    """Three bad fields: one ScenarioError, one line, each error with its path; the first one is
    `.field`/`.value`."""
    raw = broken(broken(broken(three_steps, "com_height", -1.0), "footsteps.2.x", "far"),
                 "timing.final_stop", 0.0)
    with pytest.raises(ScenarioError) as info:
        mpcpush.plan(raw)
    err = info.value
    assert [e.field for e in err.errors] == ["footsteps[2].x", "timing.final_stop", "com_height"]
    assert (err.field, err.value) == ("footsteps[2].x", "far")
    assert str(err) == ("footsteps[2].x='far': expected a number; timing.final_stop=0.0: must be "
                        "> 0 s; com_height=-1.0: must be in [0.1, 3] m (limits.com_height)")


class NeverSolve(mpcpush.get_planner("analytic").__class__):
    """A planner that fails the test if asked to solve (refusals must come before any work)."""

    def trajectory(self, problem: object) -> object:
        raise AssertionError("solved an invalid scenario")


HOSTILE = [
    ("foot", None, "foot", "expected an object"),
    ("footsteps.1.x", 1e300, "footsteps[1].x", "limits.position"),
    ("initial.com", [1e300, 0.0], "initial.com[0]", "limits.position"),
    ("initial.com", [10**310, 0.0], "initial.com[0]", "out of the range of a float"),
    ("com_height", 1e6, "com_height", "limits.com_height"),
    ("gravity", 1e-9, "gravity", "limits.gravity"),
    ("dt", 10.0, "dt", "limits.dt"),
    ("dt", 1e-7, "dt", "limits.dt"),
    ("timing.double_support", 1e-7, "timing.double_support", "shorter than 4 dt = 0.02 s"),
    ("timing.final_stop", 1e6, "timing.final_stop", "the plan would last 1e+06 s"),
    ("feet.left", [0.0, 5.0], "feet.right", "limits.reach"),
    ("initial.com_vel", [100.0, 0.0], "initial.com_vel[0]", "limits.speed"),
    ("footsteps", [{"side": "right", "x": 0.1 * k, "y": -0.1} for k in range(201)], "footsteps",
     "at most 200 items"),
]


@pytest.mark.parametrize(("path", "value", "field", "reason"), HOSTILE)
def test_hostile_field_refused_before_any_solve(three_steps: dict, path: str, value: object,
                                                field: str, reason: str) -> None:
    """Each hostile value of issue 16 is a ScenarioError naming its field and the limit, raised
    before the planner is asked to solve."""
    with pytest.raises(ScenarioError) as info:
        mpcpush.plan(broken(three_steps, path, value), NeverSolve())
    assert info.value.field == field and reason in str(info.value)


@pytest.mark.parametrize("source", [None, 42, 4.2, b"three_steps", ["three_steps"]])
def test_non_scenario_source(source: object) -> None:
    """`plan(None)`, `plan(42)`...: a ScenarioError naming the scenario argument."""
    with pytest.raises(ScenarioError, match=r"^scenario=.*: expected a file path, a bundled "):
        mpcpush.plan(source)


@pytest.mark.parametrize(("planner", "options", "field"), [
    (None, {}, "planner"),
    (3, {}, "planner"),
    ("preview", {"horizon": "1.6"}, "preview.horizon"),
    ("lmpc", {"points_per_period": 2.5}, "lmpc.points_per_period"),
    ("lmpc", {"solver": 5}, "lmpc.solver"),
    ("preview", {"horizon": 1e6}, "preview.horizon"),
    ("preview", {"zmp_weight": 1e300}, "preview.zmp_weight"),
    ("lmpc", {"period": 0.001, "horizon": 0.05}, "lmpc.period"),
    ("lmpc", {"period": 5e-324}, "lmpc.period"),  # horizon / period overflowed (found by the fuzz)
    ("lmpc", {"period": 0.005, "horizon": 1.0}, "lmpc.horizon"),  # 200 periods > 100
])
def test_bad_planner_or_options(planner: object, options: dict, field: str) -> None:
    """A planner that is not a name or a Planner, options of the wrong type or beyond the
    limits: a ScenarioError naming `planner.option`."""
    with pytest.raises(ScenarioError) as info:
        mpcpush.plan("three_steps", planner, **options)  # type: ignore[arg-type]
    assert info.value.field == field


def test_options_with_an_instance_refused() -> None:
    """Options beside a Planner instance (which would ignore them) are refused."""
    with pytest.raises(ScenarioError, match=r"^options="):
        mpcpush.plan("three_steps", mpcpush.get_planner("analytic"), horizon=1.0)


@pytest.mark.parametrize(("content", "reason"), [
    (b'{"com_height": 0.8, "\xff": 1}', "not UTF-8 text (byte 0xff at offset 21)"),
    (b"[" * 1000, "nested deeper than 32 levels"),
    (b"[" * 40 + b"]" * 40, "nested deeper than 32 levels"),
    (b'{"com_height": 1' + b"0" * 5000 + b"}", "invalid JSON"),
    (b"", "invalid JSON: Expecting value at line 1 column 1"),
])
def test_bad_file(tmp_path: Path, content: bytes, reason: str) -> None:
    """Files that are not a scenario's JSON: a ScenarioError naming the file and why."""
    path = tmp_path / "s.json"
    path.write_bytes(content)
    with pytest.raises(ScenarioError, match=f"^scenario='{path}': ") as info:
        mpcpush.load_scenario(path)
    assert reason in str(info.value)


def test_directory_is_not_a_scenario(tmp_path: Path) -> None:
    """A directory given as the scenario file is refused as such."""
    with pytest.raises(ScenarioError, match="is a directory"):
        mpcpush.load_scenario(tmp_path)


def test_example_name_accepted() -> None:
    """`mpcpush.plan("three_steps")` plans the bundled example of that name."""
    assert mpcpush.plan("three_steps").t[-1] == pytest.approx(5.7)


def test_unknown_name_lists_examples() -> None:
    """A name that is neither a file nor an example lists the bundled examples."""
    with pytest.raises(ScenarioError, match=r"no such file, nor a bundled example \(known: "
                                            r"disturbed, replan_shorter, three_steps"):
        mpcpush.load_scenario("three_stpes")


def test_scenario_size_is_known_before_planning(replan_shorter: dict) -> None:
    """`Scenario.size()`: the plan's duration and samples, and the samples planned over the
    replan (the first 8.1 s plan, then 8.1 - 3.5 s again), from the timing alone."""
    size = mpcpush.Scenario.from_dict(replan_shorter).size()
    p = mpcpush.plan(replan_shorter)
    assert size.duration == pytest.approx(p.t[-1]) and size.samples >= len(p.t)
    assert size.planned == pytest.approx(8.1 / 0.005 + (8.1 - 3.5) / 0.005, abs=2)
