"""Condensed LIPM predictions: states and ZMP as affine functions of a jerk sequence.

The cart-table model (Kajita 2003) drives the COG ``x = (c, c', c'')`` of each axis with a
piecewise-constant jerk ``u``; over a period ``s``::

    x(t + s) = A(s) x(t) + B(s) u,    A(s) = [[1, s, s^2/2], [0, 1, s], [0, 0, 1]],
    B(s) = [s^3/6, s^2/2, s],         zmp = C x,  C = [1, 0, -1/omega^2]   (eq 6)

Stacking ``N`` periods gives the condensed (lifted) form of Wieber 2006,
``X = Phi x0 + Gamma U``. This module is the one place where those matrices are made:
:func:`lift` for any linear system (the augmented preview system of ``preview-qp``) and
:func:`cart_table_prediction` for the COG and ZMP at arbitrary points of a jerk grid
(``lmpc``, ``nmpc``). Both axes share the same matrices.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mpcpush.lipm.spline import FloatArray
from mpcpush.lipm.trajectory import JerkTrajectory
from mpcpush.planning.interface import PlanningProblem


def cart_table(s: float) -> tuple[FloatArray, FloatArray]:
    """``A(s)`` (3, 3) and ``B(s)`` (3,) of the jerk-driven cart-table over a period ``s`` [s]."""
    A = np.array([[1.0, s, s * s / 2], [0.0, 1.0, s], [0.0, 0.0, 1.0]])
    B = np.array([s**3 / 6, s * s / 2, s])
    return A, B


def zmp_row(omega: float) -> FloatArray:
    """``C`` (3,) with ``zmp = C x`` (eq 6)."""
    return np.array([1.0, 0.0, -1.0 / omega**2])


def lift(A: FloatArray, B: FloatArray, N: int) -> tuple[FloatArray, FloatArray]:
    """``Phi`` (N, n, n) and ``Gamma`` (N, n, N, m) with ``x_i = Phi[i-1] x_0 + Gamma[i-1] . u``.

    ``x_{i+1} = A x_i + B u_i``, for ``i = 1..N``; ``Gamma[i-1, :, j] = A^(i-1-j) B`` for
    ``j < i`` and 0 otherwise (causality).
    """
    B = B.reshape(A.shape[0], -1)
    n, m = B.shape
    Phi = np.empty((N, n, n))
    Gamma = np.zeros((N, n, N, m))
    powers = [np.eye(n)]
    for _ in range(N):
        powers.append(A @ powers[-1])
    for i in range(1, N + 1):
        Phi[i - 1] = powers[i]
        for j in range(i):
            Gamma[i - 1, :, j] = powers[i - 1 - j] @ B
    return Phi, Gamma


@dataclass(frozen=True)
class Prediction:
    """COG state at ``P`` points of a jerk grid, affine in the initial state and the jerks.

    ``state[p] = Sx[p] @ x0 + Su[p] @ U`` with ``x0`` (3,) per axis and ``U`` (N,) the jerk
    of each period; ``zmp``, ``dcm`` are the same rows combined (eq 6 and ``c + c'/omega``).

    Attributes:
        times: (P,) point times relative to the grid start [s].
        Sx: (P, 3, 3). Su: (P, 3, N).
    """

    omega: float
    period: float
    times: FloatArray
    Sx: FloatArray
    Su: FloatArray

    def _combine(self, row: FloatArray) -> tuple[FloatArray, FloatArray]:
        return row @ self.Sx, np.einsum("k,pkn->pn", row, self.Su)

    @property
    def zmp(self) -> tuple[FloatArray, FloatArray]:
        """``(Zx (P, 3), Zu (P, N))`` with ``zmp = Zx x0 + Zu U`` [m]."""
        return self._combine(zmp_row(self.omega))

    @property
    def dcm(self) -> tuple[FloatArray, FloatArray]:
        """``(Dx, Du)`` for the divergent component ``c + c'/omega`` [m]."""
        return self._combine(np.array([1.0, 1.0 / self.omega, 0.0]))


def cart_table_prediction(omega: float, period: float, N: int,
                          points: Sequence[tuple[int, float]]) -> Prediction:
    """The COG at ``points`` ``(k, s)``: time ``s`` into period ``k`` (0 <= s <= period).

    ``x(k T + s) = A(s) x_k + B(s) u_k`` with ``x_k`` from :func:`lift`.
    """
    A, B = cart_table(period)
    Phi, Gamma = lift(A, B, N)
    Phi = np.concatenate([np.eye(3)[None], Phi])
    Gamma = np.concatenate([np.zeros((1, 3, N, 1)), Gamma])[..., 0]
    P = len(points)
    Sx = np.empty((P, 3, 3))
    Su = np.empty((P, 3, N))
    times = np.empty(P)
    for p, (k, s) in enumerate(points):
        As, Bs = cart_table(s)
        Sx[p] = As @ Phi[k]
        Su[p] = As @ Gamma[k]
        Su[p, :, k] += Bs
        times[p] = k * period + s
    return Prediction(omega, period, times, Sx, Su)


def integrate(x0: FloatArray, jerk: FloatArray, steps: FloatArray) -> FloatArray:
    """States (M + 1, 3, d) from ``x0`` (3, d) under ``jerk`` (M, d) held for ``steps`` (M,) [s]."""
    out = np.empty((len(jerk) + 1, *x0.shape))
    out[0] = x0
    for i, (u, s) in enumerate(zip(jerk, steps, strict=True)):
        A, B = cart_table(float(s))
        out[i + 1] = A @ out[i] + np.outer(B, u)
    return out


# --- what every receding-horizon backend needs from a PlanningProblem --------------------


def initial_cart_state(problem: PlanningProblem) -> FloatArray:
    """``x0`` (3, 2): COG position, velocity and acceleration ``omega^2 (c - zmp)`` (eq 6)."""
    s = problem.initial
    return np.stack([s.com, s.com_vel, problem.omega**2 * (s.com - s.zmp)])


def initial_jerk(problem: PlanningProblem) -> FloatArray:
    """The jerk (2,) implied by the initial ZMP velocity: ``omega^2 (c' - zmp')``."""
    s = problem.initial
    return problem.omega**2 * (s.com_vel - s.zmp_vel)


def zmp_shift(problem: PlanningProblem, t: FloatArray) -> FloatArray:
    """Eq (1): the ZMP shift (..., 2) of the hand force expected at absolute times ``t`` (a
    profile held at its end values after tf), zero without a force [m]."""
    t = np.asarray(t, dtype=float)
    if problem.hand_force is None:
        return np.zeros((*t.shape, 2))
    if problem.hand_force.profile is None:
        return np.broadcast_to(problem.hand_force.zmp_shift(problem.gravity), (*t.shape, 2))
    return problem.hand_force.zmp_shift(problem.gravity, np.clip(t, problem.t0, problem.tf))


def reference(problem: PlanningProblem, t: FloatArray) -> FloatArray:
    """The reference ZMP (..., 2) at absolute times ``t``, held at its final value after tf."""
    return problem.zmp_reference(np.clip(t, problem.t0, problem.tf))


def control_grid(problem: PlanningProblem, period: float) -> FloatArray:
    """Control instants ``t0 + k period`` up to tf, then tf (a last, shorter period if needed)."""
    n = int(np.ceil((problem.tf - problem.t0) / period - 1e-9))
    t = problem.t0 + period * np.arange(n + 1, dtype=float)
    t[-1] = problem.tf
    return t


def jerk_trajectory(problem: PlanningProblem, t_grid: FloatArray, jerk: FloatArray) -> JerkTrajectory:
    """The COG of ``jerk`` (M, 2) applied on ``t_grid`` (M + 1,) from the initial state."""
    state = integrate(initial_cart_state(problem), jerk, np.diff(t_grid))
    return JerkTrajectory(problem.omega, t_grid, state, jerk)
