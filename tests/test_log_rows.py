"""One log row per control step, every channel over the whole run, at every control rate.

The push and the walk run at ``control_every`` 1, 2 and 4 (500, 250, 125 Hz); each log must
have one row per control step from t = 0 to the end of the run, in every channel, with the
control period between rows. (A log merged by row index from two rates once stopped at a
quarter of the run.)
"""

from __future__ import annotations

import numpy as np
import pytest

from mpcpush.jobs.push import PushOptions, run_push
from mpcpush.jobs.walk import WalkOptions, walk
from mpcpush.loop.closed_loop import LoopOptions

DT = 0.002
"""MuJoCo step of the built-in scene [s]."""
PUSH_S = 2.0
"""Simulated push [s]: the palms reach the box (1 s) and the first push starts."""


def check_rows(arrays: dict[str, np.ndarray], duration: float, every: int) -> None:
    period = DT * every
    t = arrays["t"]
    steps = round(duration / period)
    assert len(t) == steps
    np.testing.assert_allclose(np.diff(t), period, atol=1e-9)
    assert t[0] == 0.0 and t[-1] == pytest.approx(duration - period, abs=1e-9)
    for name, values in arrays.items():
        if values.ndim and len(values) and name not in ("replan_t",):
            assert len(values) == steps, name
    for name in ("com", "com_ref", "q_target", "left_foot", "base_tilt", "floor_force"):
        assert np.isfinite(arrays[name]).all(), name


@pytest.mark.parametrize("every", [1, 2, 4])
def test_push_log_covers_the_run(every: int) -> None:
    """The push log has a row per control step over the whole run in every channel."""
    result = run_push(PushOptions(duration=PUSH_S, loop=LoopOptions(control_every=every)))
    assert result.summary["outcome"] == "ok"
    check_rows(result.arrays, PUSH_S, every)
    assert np.isfinite(result.arrays["object_pos"]).all()
    assert np.isfinite(result.arrays["hand_force"]).all()


@pytest.mark.parametrize("every", [1, 2, 4])
def test_walk_log_covers_the_run(every: int) -> None:
    """The walk log (one step) has a row per control step over the whole run in every channel."""
    result = walk(None, WalkOptions(steps=1, progress=False, plots=False,
                                    loop=LoopOptions(control_every=every)))
    assert result.log.outcome == "ok"
    duration = result.timeline.tf + WalkOptions().settle
    check_rows(result.log.arrays(), duration, every)
