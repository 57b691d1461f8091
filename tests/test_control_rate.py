"""``--control-rate``: the controller, IK, feed-forward and stabilizer every k MuJoCo steps."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mpcpush.cli import main
from mpcpush.errors import ScenarioError
from mpcpush.jobs.walk import WalkOptions, walk
from mpcpush.loop.closed_loop import LoopOptions


@pytest.mark.parametrize(("rate", "every"), [(500, 1), (250, 2), (166.667, 3), (125, 4), (100, 5)])
def test_rate_maps_onto_control_every(rate: float, every: int) -> None:
    """A rate dividing the 500 Hz MuJoCo rate is that many MuJoCo steps per control step."""
    loop = LoopOptions.at_rate(rate)
    assert loop.control_every == every
    assert loop.control_rate == pytest.approx(rate, rel=1e-5)


@pytest.mark.parametrize("rate", [200.0, 1000.0, 50.0, 0.0, -250.0, float("nan"), float("inf")])
def test_rate_not_dividing_the_mujoco_rate_is_refused(rate: float) -> None:
    """Rates that are no whole number of 2 ms steps within limits.control_dt are refused."""
    with pytest.raises(ScenarioError, match="control_rate"):
        LoopOptions.at_rate(rate)


def test_cli_refuses_a_bad_rate_in_one_line_before_any_work(tmp_path: Path,
                                                            capsys: pytest.CaptureFixture) -> None:
    """`push --control-rate 200`: exit 2, one line naming control_rate=200.0, no output made."""
    out = tmp_path / "run"
    assert main(["push", "--control-rate", "200", "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("mpcpush: error: control_rate=200.0:") and "\n" not in err
    assert not out.exists()


def test_walk_at_250_hz_logs_a_row_every_4_ms() -> None:
    """At 250 Hz the log holds one row per 4 ms control step, the plant still steps at 2 ms."""
    result = walk(None, WalkOptions(steps=1, settle=0.0, progress=False, plots=False,
                                    loop=LoopOptions.at_rate(250)))
    t = result.log["t"]
    np.testing.assert_allclose(np.diff(t), 0.004, atol=1e-12)
    assert result.log.dt == pytest.approx(0.004)
    assert len(t) == round(result.summary.sim_time / 0.004)
    assert not result.log.fell


def test_cli_push_records_its_control_rate(tmp_path: Path) -> None:
    """`push --control-rate 125`: an 8 ms control period in summary.json and its options."""
    out = tmp_path / "run"
    assert main(["push", "--duration", "0.5", "--control-rate", "125", "--quiet",
                 "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["control_period"] == pytest.approx(0.008)
    assert summary["options"]["loop"]["control_every"] == 4
    assert np.diff(np.load(out / "log.npz")["t"]) == pytest.approx(0.008)
