"""The pushing job's two gaits: the paper's stop-and-push (default, unchanged) and the
continuous one (push while walking), short MuJoCo runs and the command line."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from mpcpush.cli import main
from mpcpush.errors import ScenarioError
from mpcpush.jobs.provenance import versions
from mpcpush.jobs.push import PushOptions, run_push

REFERENCE = json.loads((Path(__file__).parent / "data" / "default_push_log.json").read_text())
ZMP_TOLERANCE = 5e-4
"""[m]: the measured ZMP's tolerance of tests/test_push.py (a sole under 1 N left out of the
polygon, or a contact point on a sole's edge)."""


def digest(arrays: dict[str, np.ndarray]) -> dict[str, str]:
    return {k: hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest()
            for k, v in sorted(arrays.items())}


def test_default_push_log_is_bitwise_unchanged() -> None:
    """The default push (stop-and-push gait) writes the log of the code before the continuous
    gait (commit e899dd4), every array bit for bit, with the same numpy, scipy, MuJoCo, placo
    and pinocchio."""
    mine = {k: versions().get(k) for k in REFERENCE["versions"]}
    mine["python"], mine["platform"] = versions()["python"], versions()["platform"]
    if mine != REFERENCE["versions"]:
        pytest.skip(f"reference log made with {REFERENCE['versions']}, here {mine}")
    result = run_push(PushOptions(duration=REFERENCE["duration"]))
    got = digest(result.arrays)
    assert sorted(got) == sorted(REFERENCE["sha256"])
    changed = [k for k, v in got.items() if v != REFERENCE["sha256"][k]]
    assert changed == []


@pytest.fixture(scope="module")
def walking():
    """The continuous gait, 5 kg, 6 s: the push begins at 1 s, walking at 1.5 s."""
    return run_push(PushOptions(duration=6.0, gait="continuous"))


def test_continuous_gait_walks_while_pushing(walking) -> None:
    """No fall; at least three steps; the hands push (> 20 N) while one sole carries < 1 N,
    where the paper's gait pushes with at most 10 N."""
    s, a = walking.summary, walking.arrays
    assert not s["fell"] and s["gait"] == "continuous"
    assert len(s["step_lengths"]) >= 3
    one = (a["left_force_z"] < 1.0) | (a["right_force_z"] < 1.0)
    assert np.abs(a["hand_force"][one, 0]).max() > 20.0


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
