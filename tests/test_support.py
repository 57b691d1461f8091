"""Support polygons: the vectorised margins (axis-aligned and turned soles) equal the hull's."""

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


def turned_hull_margin(centres: list[np.ndarray], yaws: list[float], p: np.ndarray, length: float,
                       width: float) -> float:
    """The hull margin of ``p`` in soles turned by ``yaws``, built from their rotated corners."""
    from mpcpush.lipm.support import SupportPolygon

    local = 0.5 * np.array([[length, width], [-length, width], [-length, -width], [length, -width]])
    corners = [local @ np.array([[np.cos(h), np.sin(h)], [-np.sin(h), np.cos(h)]]) + c
               for c, h in zip(centres, yaws, strict=True)]
    return float(SupportPolygon.from_points(np.vstack(corners)).margin(p))


def test_turned_soles_margin_equals_hull_margin() -> None:
    """Soles turned by random yaws (up to 90 deg, each its own), in single and double support,
    one on the other, ZMPs inside and outside: the vectorised margin equals the margin of the
    convex hull of the turned corners to 1e-12 m, and NaN where no sole is on."""
    from mpcpush.lipm.support import soles_margin

    rng = np.random.default_rng(1)
    n, length, width = 800, 0.22, 0.12
    left = rng.normal(0.0, 0.1, (n, 2))
    right = left + rng.normal([0.0, -0.18], [0.1, 0.05], (n, 2))
    right[:50] = left[:50]  # coincident soles
    yl = rng.uniform(-1.6, 1.6, n)
    yr = yl + rng.uniform(-0.8, 0.8, n)
    on_l, on_r = rng.random(n) < 0.8, rng.random(n) < 0.8
    zmp = 0.5 * (left + right) + rng.normal(0.0, 0.12, (n, 2))
    fast = soles_margin(zmp, (left, right), (yl, yr), (on_l, on_r), length, width)
    for i in range(n):
        soles = [(c[i], h[i]) for c, h, on in ((left, yl, on_l), (right, yr, on_r)) if on[i]]
        if not soles:
            assert np.isnan(fast[i])
            continue
        ref = turned_hull_margin([c for c, _ in soles], [h for _, h in soles], zmp[i], length, width)
        assert abs(fast[i] - ref) < 1e-12, (i, fast[i], ref)
    assert (fast > 0).any() and (fast < 0).any() and np.isnan(fast).any()


def test_unturned_soles_margin_is_the_axis_aligned_one() -> None:
    """With zero yaws the turned-sole margin is the axis-aligned double-support margin."""
    from mpcpush.lipm.support import soles_margin

    rng = np.random.default_rng(2)
    n = 300
    left = rng.normal(0.0, 0.1, (n, 2))
    right = left + rng.normal([0.0, -0.18], [0.1, 0.02], (n, 2))
    zmp = 0.5 * (left + right) + rng.normal(0.0, 0.1, (n, 2))
    zero, on = np.zeros(n), np.ones(n, dtype=bool)
    np.testing.assert_allclose(soles_margin(zmp, (left, right), (zero, zero), (on, on), 0.22, 0.12),
                               double_support_margin(left, right, zmp, 0.22, 0.12), atol=1e-12)
