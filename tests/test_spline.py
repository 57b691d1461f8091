"""Piecewise polynomials (eq 5): evaluation, derivatives, restriction, concatenation."""

from __future__ import annotations

import numpy as np
import pytest

from mpcpush.errors import ScenarioError
from mpcpush.lipm.spline import PiecewisePolynomial, hermite_cubic, taylor_shift

RNG = np.random.default_rng(0)


def random_spline(m: int = 4, n: int = 4) -> PiecewisePolynomial:
    knots = np.concatenate([[0.0], np.cumsum(RNG.uniform(0.2, 1.0, m))])
    return PiecewisePolynomial(knots, RNG.normal(size=(m, n + 1, 2)))


def test_derivative_matches_finite_difference() -> None:
    """Analytic first derivative agrees with a central difference to 1e-7."""
    s = random_spline()
    t = np.linspace(0.05, s.tf - 0.05, 50)
    t = t[np.min(np.abs(t[:, None] - s.knots[None]), axis=1) > 1e-3]
    h = 1e-6
    fd = (s(t + h) - s(t - h)) / (2 * h)
    assert np.max(np.abs(s(t, 1) - fd)) < 1e-7


def test_derivative_spline_equals_derivative_evaluation() -> None:
    """`derivative()` and `__call__(derivative=k)` agree to 1e-12 for k = 1, 2."""
    s = random_spline()
    t = np.linspace(0, s.tf, 40)
    for k in (1, 2):
        assert np.max(np.abs(s.derivative(k)(t) - s(t, k))) < 1e-12


def test_taylor_shift_reproduces_polynomial() -> None:
    """p(tau + h) from shifted coefficients equals p at tau + h to 1e-12."""
    c = RNG.normal(size=(5, 2))
    h = 0.37
    shifted = taylor_shift(c, h)
    tau = np.linspace(0, 1, 7)
    p = lambda cc, x: sum(cc[i] * x[:, None] ** i for i in range(5))  # noqa: E731
    assert np.max(np.abs(p(shifted, tau) - p(c, tau + h))) < 1e-12


def test_restrict_keeps_values() -> None:
    """A spline restricted from mid-section equals the original after that time (1e-12)."""
    s = random_spline()
    t0 = 0.5 * (s.knots[1] + s.knots[2])
    r = s.restrict(t0)
    t = np.linspace(t0, s.tf, 60)
    assert r.t0 == t0
    assert np.max(np.abs(r(t) - s(t))) < 1e-12


def test_concatenate_switches_at_start_of_second() -> None:
    """`a.concatenate(b)` is a before b.t0 and b after it."""
    a, b = random_spline(), random_spline()
    b = b.restrict(0.5 * (b.knots[1] + b.knots[2]))
    c = a.concatenate(b)
    t1 = np.linspace(0, b.t0 - 1e-6, 20)
    t2 = np.linspace(b.t0, min(a.tf, b.tf), 20)
    assert np.max(np.abs(c(t1) - a(t1))) < 1e-12
    assert np.max(np.abs(c(t2) - b(t2))) < 1e-12


def test_hermite_cubic_end_conditions() -> None:
    """The double-support cubic joins its end points with zero end velocities."""
    c = hermite_cubic([0.0, 0.1], [0.2, -0.1], 0.3)
    s = PiecewisePolynomial(np.array([0.0, 0.3]), c[None])
    np.testing.assert_allclose(s([0.0, 0.3]), [[0.0, 0.1], [0.2, -0.1]], atol=1e-14)
    np.testing.assert_allclose(s([0.0, 0.3], 1), 0.0, atol=1e-13)


@pytest.mark.parametrize("knots", [[0.0, 1.0, 1.0], [0.0, 2.0, 1.0], [0.0, np.nan], [0.0]])
def test_bad_knots_raise(knots: list[float]) -> None:
    """Unordered, repeated, non-finite or too few knots raise a ScenarioError on `knots`."""
    with pytest.raises(ScenarioError, match="knots"):
        PiecewisePolynomial(np.array(knots), np.zeros((max(len(knots) - 1, 1), 2, 2)))
