"""Piecewise polynomials in the paper's local power basis (eq 5).

Section ``j`` (0-based here) covers ``[knots[j], knots[j+1]]`` and holds
``p_j(t) = sum_i coeffs[j, i] * (t - knots[j])**i``. Coefficients have shape
``(sections, degree + 1, dim)``: one column per axis (x, y).
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from math import comb
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpcpush.errors import ScenarioError

FloatArray = NDArray[np.float64]
Side = Literal["left", "right"]
"""Which section holds an inner knot: the later (``"right"``) or the earlier (``"left"``)."""


def check_knots(knots: ArrayLike, field: str = "knots") -> FloatArray:
    """Return ``knots`` as a float array, or raise if not finite and strictly increasing."""
    k = np.asarray(knots, dtype=float)
    if k.ndim != 1 or k.size < 2:
        raise ScenarioError(field, k.tolist(), "need at least two knot times")
    if not np.all(np.isfinite(k)):
        raise ScenarioError(field, k.tolist(), "knot times must be finite")
    steps = np.diff(k)
    if np.any(steps <= 0.0):
        j = int(np.argmax(steps <= 0.0))
        raise ScenarioError(
            field, k.tolist(), f"knot times must increase strictly (t[{j}]={k[j]}, t[{j + 1}]={k[j + 1]})"
        )
    return k


@dataclass(frozen=True)
class PiecewisePolynomial:
    """A spline of polynomial sections, eq (5), for one or more axes.

    Attributes:
        knots: section boundaries ``t_0 < ... < t_m`` [s], shape ``(m + 1,)``.
        coeffs: local power-basis coefficients, shape ``(m, n + 1, dim)``, ``coeffs[j, i]`` is
            ``a_i^{(j+1)}`` of eq (5) [m / s^i].
    """

    knots: FloatArray
    coeffs: FloatArray

    def __post_init__(self) -> None:
        knots = check_knots(self.knots)
        coeffs = np.asarray(self.coeffs, dtype=float)
        if coeffs.ndim == 2:
            coeffs = coeffs[:, :, None]
        if coeffs.ndim != 3 or coeffs.shape[0] != knots.size - 1:
            raise ScenarioError(
                "coeffs", coeffs.shape, f"expected ({knots.size - 1}, degree + 1, dim)"
            )
        if not np.all(np.isfinite(coeffs)):
            raise ScenarioError("coeffs", "non-finite", "spline coefficients must be finite")
        object.__setattr__(self, "knots", knots)
        object.__setattr__(self, "coeffs", coeffs)

    @property
    def sections(self) -> int:
        """Number of sections ``m``."""
        return self.coeffs.shape[0]

    @property
    def degree(self) -> int:
        """Polynomial degree ``n``."""
        return self.coeffs.shape[1] - 1

    @property
    def dim(self) -> int:
        """Number of axes."""
        return self.coeffs.shape[2]

    @property
    def durations(self) -> FloatArray:
        """Section durations ``t_j - t_{j-1}`` [s]."""
        return np.diff(self.knots)

    @property
    def t0(self) -> float:
        """Start of the first section [s]."""
        return float(self.knots[0])

    @property
    def tf(self) -> float:
        """End of the last section [s]."""
        return float(self.knots[-1])

    def section_index(self, t: ArrayLike, side: Side = "right") -> NDArray[np.intp]:
        """Index of the section holding each time; at an inner knot the later section
        (``side="right"``) or the earlier one (``side="left"``, for left limits)."""
        t = np.asarray(t, dtype=float)
        idx = np.searchsorted(self.knots, t, side=side) - 1
        if side == "left":
            idx = np.where(t <= self.knots[0], 0, idx)
        return np.clip(idx, 0, self.sections - 1)

    def __call__(self, t: ArrayLike, derivative: int = 0, side: Side = "right") -> FloatArray:
        """Evaluate the spline (or its ``derivative``-th derivative): shape ``t.shape + (dim,)``.

        Times outside ``[t_0, t_m]`` extrapolate the first or last section; ``side="left"``
        gives left limits at inner knots.
        """
        t_arr = np.asarray(t, dtype=float)
        idx = self.section_index(t_arr, side)
        tau = t_arr - self.knots[idx]
        c = self.coeffs[idx]  # (..., n+1, dim)
        n = self.degree
        out = np.zeros((*t_arr.shape, self.dim))
        for i in range(n, derivative - 1, -1):  # Horner on the derivative's coefficients
            factor = 1.0
            for k in range(derivative):
                factor *= i - k
            out = out * tau[..., None] + factor * c[..., i, :]
        return out

    @cached_property
    def _lists(self) -> tuple[list[float], list[list[list[float]]]]:
        """Knots and coefficients as Python lists (the arrays are never modified in place)."""
        return self.knots.tolist(), self.coeffs.tolist()

    def index_at(self, t: float, side: Side = "right") -> int:
        """:meth:`section_index` of one time ``t`` [s], without numpy."""
        knots = self._lists[0]
        if side == "left":
            idx = 0 if t <= knots[0] else bisect_left(knots, t) - 1
        else:
            idx = bisect_right(knots, t) - 1
        return min(max(idx, 0), len(knots) - 2)

    def at(self, t: float, derivative: int = 0, side: Side = "right") -> list[float]:
        """The spline (or its ``derivative``-th derivative) at one time ``t`` [s], one float per
        axis: :meth:`__call__`'s Horner steps on floats, so the same bits at a fraction of the
        cost."""
        knots, coeffs = self._lists
        idx = self.index_at(t, side)
        return _horner(coeffs[idx], t - knots[idx], derivative)

    def derivatives_at(self, t: float, order: int, side: Side = "right") -> list[list[float]]:
        """:meth:`at` for the derivatives 0 to ``order`` at once (one section lookup)."""
        knots, coeffs = self._lists
        idx = self.index_at(t, side)
        c, tau = coeffs[idx], t - knots[idx]
        return [_horner(c, tau, d) for d in range(order + 1)]

    def derivative(self, order: int = 1) -> PiecewisePolynomial:
        """The derivative spline (same knots)."""
        c = self.coeffs
        for _ in range(order):
            if c.shape[1] == 1:
                c = np.zeros_like(c)
                continue
            powers = np.arange(1, c.shape[1], dtype=float)
            c = c[:, 1:, :] * powers[None, :, None]
        return PiecewisePolynomial(self.knots, c)

    def with_degree(self, degree: int) -> PiecewisePolynomial:
        """The same spline with coefficients zero-padded to ``degree`` (no truncation)."""
        if degree < self.degree:
            raise ValueError(f"cannot lower degree {self.degree} to {degree}")
        pad = np.zeros((self.sections, degree - self.degree, self.dim))
        return PiecewisePolynomial(self.knots, np.concatenate([self.coeffs, pad], axis=1))

    def restrict(self, t_start: float) -> PiecewisePolynomial:
        """The spline from ``t_start`` on: the section holding it is cut and re-based there."""
        if not (self.knots[0] <= t_start < self.knots[-1]):
            raise ScenarioError(
                "t", t_start, f"outside the spline [{self.knots[0]}, {self.knots[-1]})"
            )
        j = int(self.section_index(t_start))
        knots = np.concatenate([[t_start], self.knots[j + 1 :]])
        coeffs = self.coeffs[j:].copy()
        coeffs[0] = taylor_shift(coeffs[0], t_start - self.knots[j])
        if knots[1] - knots[0] <= 1e-12:  # t_start on a knot up to rounding
            knots, coeffs = knots[1:], coeffs[1:]
            knots[0] = t_start
        return PiecewisePolynomial(knots, coeffs)

    def concatenate(self, other: PiecewisePolynomial) -> PiecewisePolynomial:
        """This spline up to ``other.t0``, then ``other``."""
        if other.t0 <= self.t0:
            return other
        j = int(self.section_index(other.t0))
        keep = j + 1 if other.t0 > self.knots[j] + 1e-12 else j
        n = max(self.degree, other.degree)
        a, b = self.with_degree(n), other.with_degree(n)
        knots = np.concatenate([self.knots[:keep], other.knots])
        return PiecewisePolynomial(knots, np.concatenate([a.coeffs[:keep], b.coeffs]))


def _horner(c: list[list[float]], tau: float, derivative: int) -> list[float]:
    """The ``derivative`` of one section (coefficients ``c[power][axis]``) at ``tau``, the same
    float operations as :meth:`PiecewisePolynomial.__call__`."""
    out = [0.0] * len(c[0])
    for i in range(len(c) - 1, derivative - 1, -1):
        factor = 1.0
        for k in range(derivative):
            factor *= i - k
        out = [o * tau + factor * a for o, a in zip(out, c[i], strict=True)]
    return out


def taylor_shift(coeffs: FloatArray, shift: float) -> FloatArray:
    """Coefficients of ``p(tau + shift)`` from those of ``p(tau)`` (axis 0 is the power)."""
    n = coeffs.shape[0]
    out = np.zeros_like(coeffs)
    for i in range(n):
        for k in range(i, n):
            out[i] += comb(k, i) * shift ** (k - i) * coeffs[k]
    return out


def hermite_cubic(p0: ArrayLike, p1: ArrayLike, duration: float) -> FloatArray:
    """Cubic from ``p0`` to ``p1`` in ``duration`` with zero end velocities, shape ``(4, dim)``."""
    p0 = np.asarray(p0, dtype=float)
    d = np.asarray(p1, dtype=float) - p0
    zero = np.zeros_like(p0)
    return np.stack([p0, zero, 3.0 * d / duration**2, -2.0 * d / duration**3])


def from_sections(knots: ArrayLike, sections: Sequence[ArrayLike]) -> PiecewisePolynomial:
    """Build a spline from per-section coefficient arrays of possibly different degrees."""
    arrs = [np.atleast_2d(np.asarray(s, dtype=float)) for s in sections]
    n = max(a.shape[0] for a in arrs)
    dim = arrs[0].shape[1]
    coeffs = np.zeros((len(arrs), n, dim))
    for j, a in enumerate(arrs):
        coeffs[j, : a.shape[0]] = a
    return PiecewisePolynomial(np.asarray(knots, dtype=float), coeffs)
