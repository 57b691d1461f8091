"""The pushing job's two gaits: the paper's stop-and-push (default, unchanged) and the
continuous one (push while walking), short MuJoCo runs and the command line. That the
stop-and-push gait's log kept its bits is tests/test_robot_jobs.py's reference check."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from mpcpush.cli import main
from mpcpush.control.continuous import ContinuousGait
from mpcpush.errors import ScenarioError
from mpcpush.jobs.push import PushOptions, run_push
from mpcpush.models.source import package_root

needs_erd = pytest.mark.skipif(package_root("example-robot-data") is None,
                               reason='needs pip install ".[robots]"')

ZMP_TOLERANCE = 5e-4
"""[m]: the measured ZMP's tolerance of tests/test_push.py (a sole under 1 N left out of the
polygon, or a contact point on a sole's edge)."""


@pytest.fixture(scope="module")
def walking():
    """The continuous gait, 5 kg, 6 s: the push begins at 1 s, walking at 1.5 s."""
    return run_push(PushOptions(duration=6.0, gait="continuous"))


def test_continuous_gait_walks_while_pushing(walking) -> None:
    """No fall; at least three measured steps; the palms push (> 20 N of contact force) while a
    sole is unloaded (< 20 N), where the paper's gait does not touch the object."""
    s, a = walking.summary, walking.arrays
    assert not s["fell"] and s["gait"] == "continuous"
    assert len(s["step_lengths_measured_m"]) >= 3
    one = (a["left_sole_force"][:, 2] < 20.0) | (a["right_sole_force"][:, 2] < 20.0)
    assert np.linalg.norm(a["left_palm_force"] + a["right_palm_force"], axis=1)[one].max() > 20.0


def test_continuous_gait_keeps_the_zmp_in_the_support(walking) -> None:
    """Measured ZMP inside the loaded soles (tolerance of tests/test_push.py), from the log."""
    margin = walking.arrays["zmp_margin"]
    assert np.nanmin(margin) > -ZMP_TOLERANCE


def test_continuous_gait_logs_the_force_it_plans_for(walking) -> None:
    """While walking the plan leans for a force between 0 and the release-safe 48 N, and the
    desired force never exceeds f_xd."""
    a = walking.arrays
    walk = a["phase"] == 2
    assert walk.any()
    assert 0.0 <= a["force_expected"][walk].min() and a["force_expected"].max() <= 48.0
    assert a["desired_force"].max() <= 70.0 + 1e-9


@pytest.mark.parametrize(("options", "field"), [({"gait": "hop"}, "gait"),
                                                ({"gait": "continuous", "mode": "position"}, "mode")])
def test_bad_gait_options_are_refused(options: dict, field: str) -> None:
    """An unknown gait, or the continuous gait in position mode, is a ScenarioError naming it."""
    with pytest.raises(ScenarioError) as info:
        PushOptions(**options)
    assert info.value.field == field


def test_cli_gait_error_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """``mpcpush push --gait hop`` exits 2 with one line naming gait='hop', before any output."""
    code = main(["push", "--gait", "hop", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "gait='hop'" in err[0]
    assert not (tmp_path / "out").exists()


def test_builtin_continuous_gait_is_the_default_one() -> None:
    """On the built-in robot the gait scaled to it is ContinuousGait()'s, its legs' reach
    (0.279 m, 1 mm under the default 0.28) aside."""
    options = PushOptions(gait="continuous").resolved()
    gait = options.continuous
    assert gait == replace(ContinuousGait(), max_reach=gait.max_reach)
    assert gait.max_reach == pytest.approx(0.28, abs=2e-3)


@needs_erd
def test_continuous_gait_scales_to_the_robot() -> None:
    """G1's gait: its 0.12 m push cap, its 0.9 s steps with 0.3 s double support, its soles'
    gap (0.075 m width + 3 cm) and its legs' reach."""
    options = PushOptions(robot="g1", gait="continuous").resolved()
    gait, body = options.continuous, options.body
    assert gait.max_step == pytest.approx(0.12)
    assert (gait.steps.double_support, gait.steps.single_support) == pytest.approx((0.3, 0.6))
    assert gait.min_gap == pytest.approx(0.105)
    assert gait.max_reach == pytest.approx(body.legs.max_step_length(body.com_height))


def test_a_given_continuous_gait_is_used_as_it_is() -> None:
    """continuous=ContinuousGait(...) is not rescaled."""
    mine = ContinuousGait(damping=400.0)
    assert PushOptions(gait="continuous", continuous=mine).resolved().continuous is mine
