"""A quiet palm contact (issue 23, item 7): the palm force's chatter during a steady push, its RMS
about its 50 ms mean, is at most 10 % of that mean in the default push, measured from the log
by this file's own code (``tests/metrics_recompute.py``, ``docs/metrics.md``); the figure's
definition checked on a made-up log whose chatter is known."""

from __future__ import annotations

import math

import numpy as np
import pytest
from metrics_recompute import chatter

from mpcpush.jobs.metrics import palm_force_chatter, steady_push


def _made_up(n: int = 1000, dt: float = 0.002, amplitude: float = 3.0) -> dict[str, np.ndarray]:
    """A 2 s log: a steady push from row 100 to 900 (the hand target moves), its palm force
    15 N plus a 100 Hz sine of ``amplitude`` (RMS amplitude / sqrt 2); outside it, 0 N and the
    hand target held (at a limit)."""
    t = np.arange(n) * dt
    on = (np.arange(n) >= 100) & (np.arange(n) < 900)
    target = np.where(on, 0.1 * t, 0.0)
    target[900:] = target[899]
    force = np.where(on, 15.0 + amplitude * np.sin(2 * math.pi * 100.0 * t), 0.0)
    palm = np.zeros((n, 3))
    palm[:, 0] = 0.5 * force
    return {"t": t, "hand_target_x": target, "desired_force": np.where(on, 70.0, 0.0),
            "pushing": on.astype(float), "left_palm_force": palm, "right_palm_force": palm.copy()}


def test_chatter_of_a_known_signal():
    """A 100 Hz sine of 3 N on 15 N: the 50 ms mean (5 periods) is 15 N, the RMS about it
    3 / sqrt 2 = 2.12 N, the ratio 0.141; a held hand target is not a steady push."""
    log = _made_up()
    steady = steady_push(log)
    assert steady.sum() == 800 and not steady[900:].any()
    mean, rms = palm_force_chatter(log)
    assert mean == pytest.approx(15.0, abs=0.05)
    assert rms == pytest.approx(3.0 / math.sqrt(2.0), rel=0.02)
    mine = chatter(log, (log["left_palm_force"] + log["right_palm_force"])[:, 0])
    assert mine["hand_force_chatter_rms_n"] == pytest.approx(rms, abs=1e-9)
    assert mine["hand_force_steady_mean_n"] == pytest.approx(mean, abs=1e-9)
    quiet = _made_up(amplitude=0.0)
    assert palm_force_chatter(quiet)[1] == pytest.approx(0.0, abs=1e-9)
    held = _made_up()
    held["hand_target_x"][:] = 0.0
    assert palm_force_chatter(held) is None


def test_the_default_push_is_quiet(light):
    """The session's 5 kg push: chatter at most 10 % of the steady force (5.5 % measured over
    the first push; 55 % with MuJoCo's default contact), over at least 1 s of steady pushing,
    the steady force near mu m g (14.7 N: the box slides at a steady speed)."""
    a = light.arrays
    figures = chatter(a, (a["left_palm_force"] + a["right_palm_force"])[:, 0])
    t = a["t"]
    steady_rows = sum(1 for k in range(1, len(t)) if a["pushing"][k] > 0.5
                      and a["desired_force"][k] >= a["desired_force"].max() - 1e-9
                      and a["hand_target_x"][k] != a["hand_target_x"][k - 1])
    assert steady_rows * (t[1] - t[0]) > 1.0
    assert figures["hand_force_steady_mean_n"] == pytest.approx(0.3 * 5.0 * 9.81, abs=2.0)
    assert figures["hand_force_chatter_ratio"] <= 0.10
