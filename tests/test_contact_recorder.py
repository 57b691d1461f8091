"""The contact recorder's fast path (foot contact sensors, rows written in place, the palm
contacts found by their geom pair) records the bits of its loop over every contact.

Both recorders are hooks of the same run, so they read the same ``MjData`` after every control
step: the fast path is compared live with the path it replaces, channel by channel, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from mpcpush.jobs.push import PushOptions, push_loop
from mpcpush.jobs.walk import WalkOptions, prepare, walk_loop
from mpcpush.loop.contacts import LOADED, ContactRecorder
from mpcpush.planning.scenario_plan import plan

pytestmark = pytest.mark.kernels  # same-process equality: also run under other kernels

PUSH_S = 1.2
"""[s] of the default push: the palms reach the object at about 0.5 s, then push it."""


def both(scene, capacity: int) -> tuple[ContactRecorder, ContactRecorder]:
    fast, loop = ContactRecorder(scene, capacity), ContactRecorder(scene, capacity, fast=False)
    assert fast.fast and not loop.fast  # the built-in scenes have the foot contact sensors
    return fast, loop


def assert_same(fast: ContactRecorder, loop: ContactRecorder) -> dict[str, np.ndarray]:
    a, b = fast.arrays(), loop.arrays()
    assert a.keys() == b.keys()
    for name in b:
        assert np.array_equal(a[name], b[name]), name  # bit for bit (NaN-free channels)
        assert np.all(np.signbit(a[name]) == np.signbit(b[name])), name  # -0.0 as -0.0
    return b


def test_push_records_the_loops_bits() -> None:
    """The default push with the object: soles loaded, palms in contact, the object moving."""
    options = PushOptions(duration=PUSH_S).resolved()
    closed, controller = push_loop(options)
    # capacity 16: the rows go to the spool in chunks of 16 during the run (Channels.append)
    fast, loop = both(closed.plant.scene, 16)
    log = closed.run(controller, options.duration, [fast, loop])
    b = assert_same(fast, loop)
    assert len(b["left_sole_force"]) == len(log) == round(PUSH_S / log.dt)
    assert (b["left_sole_force"][:, 2] >= LOADED).mean() > 0.9  # double support: both loaded
    touching = np.linalg.norm(b["left_palm_force"], axis=1) > 0.0
    assert 0.2 < touching.mean() < 0.8  # the palms reached the object, the test covers both cases
    assert np.ptp(b["object_pose"][:, 0]) > 1e-4  # the object moved [m]


def test_walk_without_object_records_the_loops_bits() -> None:
    """A one-step walk: single support (an unloaded sole), no object (the palms' forces zero)."""
    options = WalkOptions(steps=1, settle=0.0, progress=False, plots=False).resolved()
    scenario, robot = prepare(None, options)
    closed, controller, _ = walk_loop(scenario, robot, options, plan(scenario, options.planner))
    fast, loop = both(closed.plant.scene, 4096)
    closed.run(controller, controller.duration, [fast, loop])
    b = assert_same(fast, loop)
    assert "object_pose" not in b and not np.any(b["left_palm_force"])
    assert np.any(b["right_sole_force"][:, 2] < LOADED) or np.any(b["left_sole_force"][:, 2] < LOADED)
