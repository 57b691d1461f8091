"""LogArrays joins the contact recorder's channels to the log's without reading them."""

from __future__ import annotations

import numpy as np
import pytest

from mpcpush.loop.log import ChannelError, Channels


def channels(names: dict[str, tuple[int, ...]], rows: int, scale: float) -> Channels:
    """``rows`` rows of each channel, value ``scale * row`` (chunks of 4 rows: on disk)."""
    c = Channels(names, capacity=4)
    for k in range(rows):
        c.add(*(np.full(shape, scale * k) for shape in names.values()))
    return c


def test_update_with_another_log_keeps_its_channels_and_values() -> None:
    """After ``update`` with another LogArrays every channel of both reads back its rows (exact:
    the same floats written and read) and the other's added arrays come along."""
    log = channels({"t": (), "com": (3,)}, 10, 1.0).arrays()
    other = channels({"left_sole_force": (3,)}, 10, 2.0).arrays()
    other["footsteps_planned"] = np.ones((2, 3))
    log.update(other)
    assert list(log) == ["t", "com", "left_sole_force", "footsteps_planned"]
    np.testing.assert_array_equal(log["left_sole_force"], np.repeat(2.0 * np.arange(10)[:, None], 3, 1))
    np.testing.assert_array_equal(log["t"], np.arange(10.0))
    assert log.shape("left_sole_force") == (10, 3)
    assert np.concatenate(list(log.chunks("left_sole_force"))).shape == (10, 3)
    assert log.with_extra({"x": np.zeros(1)})["left_sole_force"].shape == (10, 3)


def test_update_refuses_a_channel_in_both_logs() -> None:
    """A channel name in both logs is an error, not a silent replacement."""
    log = channels({"t": ()}, 3, 1.0).arrays()
    with pytest.raises(ChannelError, match="'t'"):
        log.update(channels({"t": ()}, 3, 2.0).arrays())
