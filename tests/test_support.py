"""Support polygons: the vectorised double-support margin equals the hull's."""

from __future__ import annotations

import numpy as np

from mpcpush.lipm.support import double_support_margin, double_support_polygon


def test_double_support_margin_equals_hull_margin() -> None:
    """Random soles (diagonal, side by side, coincident) and ZMPs inside and outside: the
    Minkowski-sum formula gives the convex hull's halfspace margin to 1e-12 m."""
    rng = np.random.default_rng(0)
    n, length, width = 600, 0.22, 0.12
    left = rng.normal(0.0, 0.1, (n, 2))
    right = left + rng.normal([0.0, -0.18], [0.1, 0.02], (n, 2))
    right[:100] = left[:100] + np.array([0.0, -0.18])  # side by side: segment along y
    right[100:150] = left[100:150]  # one sole on the other: no segment normal
    zmp = 0.5 * (left + right) + rng.normal(0.0, 0.12, (n, 2))
    hull = np.array([double_support_polygon(left[i], right[i], length, width).margin(zmp[i])
                     for i in range(n)])
    fast = double_support_margin(left, right, zmp, length, width)
    assert (hull > 0).any() and (hull < 0).any()
    np.testing.assert_allclose(fast, hull, atol=1e-12)
