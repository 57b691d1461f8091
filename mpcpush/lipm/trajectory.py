"""COG trajectories every planner returns: evaluable at any time, both axes.

- :class:`ClosedFormCOG` the analytic solution (eq 7) per section.
- :class:`JerkTrajectory` the piecewise-constant-jerk output of preview control and MPC.
- :class:`ConnectedTrajectory` pieces joined at replan times (the connection of Section V).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from mpcpush.lipm.model import LIPMState, particular_to_zmp, zmp_from_cog
from mpcpush.lipm.spline import FloatArray, PiecewisePolynomial, Side


@dataclass(frozen=True)
class COGSamples:
    """COG derivatives at times ``t``: each array (N, 2) [m, m/s, m/s^2, m/s^3]."""

    t: FloatArray
    com: FloatArray
    com_vel: FloatArray
    com_acc: FloatArray
    com_jerk: FloatArray

    def zmp(self, w: float) -> FloatArray:
        """Eq (6): the ZMP of the pendulum [m]."""
        return zmp_from_cog(self.com, self.com_acc, w)

    def zmp_vel(self, w: float) -> FloatArray:
        """The time derivative of eq (6): the ZMP velocity [m/s]."""
        return zmp_from_cog(self.com_vel, self.com_jerk, w)


class Trajectory(Protocol):
    """What a planner returns: a COG trajectory on ``[t0, tf]`` for the LIPM of rate ``omega``."""

    @property
    def omega(self) -> float:
        """LIPM rate [1/s]."""

    @property
    def t0(self) -> float:
        """Start time [s]."""

    @property
    def tf(self) -> float:
        """End time [s]."""

    @property
    def knots(self) -> FloatArray:
        """Section boundaries [s]."""

    def evaluate(self, t: ArrayLike) -> COGSamples:
        """COG position, velocity and acceleration at times ``t`` [s]."""


def state_at(traj: Trajectory, t: float) -> LIPMState:
    """The LIPM state (COG, ZMP and their velocities) of ``traj`` at time ``t``."""
    s = traj.evaluate(np.array([t]))
    w = traj.omega
    return LIPMState(float(t), s.com[0], s.com_vel[0], s.zmp(w)[0], s.zmp_vel(w)[0])


@dataclass(frozen=True)
class ClosedFormCOG:
    """Eq (7) per section, in the exponential basis of the homogeneous part.

    On section ``j`` with local time ``tau = t - t_{j-1}`` and duration ``T_j``::

        x(tau) = P_j exp(omega (tau - T_j)) + Q_j exp(-omega tau) + sum_i A_i tau^i

    which is the paper's ``V cosh + W sinh`` with ``V = P e^{-omega T} + Q`` and
    ``W = P e^{-omega T} - Q``; both exponentials are <= 1 on the section, so long sections
    do not lose precision (the connection matrix keeps entries bounded by 1 and omega).

    Attributes:
        knots: (m + 1,) [s]. P, Q: (m, 2) [m].
        particular: the COG polynomial ``sum_i A_i tau^i`` per section (eqs 8-9).
    """

    omega: float
    knots: FloatArray
    P: FloatArray
    Q: FloatArray
    particular: PiecewisePolynomial

    @cached_property
    def zmp_plan(self) -> PiecewisePolynomial:
        """The planned ZMP spline (eq 5) that this COG realises through eq (6): eq (8) applied
        to the particular polynomial of each section (the homogeneous part has no ZMP)."""
        M = particular_to_zmp(self.particular.degree, self.omega)
        return PiecewisePolynomial(self.knots, np.matmul(M, self.particular.coeffs))

    @property
    def t0(self) -> float:
        """Start of the first section [s]."""
        return float(self.knots[0])

    @property
    def tf(self) -> float:
        """End of the last section [s]."""
        return float(self.knots[-1])

    @property
    def V(self) -> FloatArray:
        """The paper's cosh coefficients ``V^{(j)}`` (eq 7)."""
        return self.P * np.exp(-self.omega * np.diff(self.knots))[:, None] + self.Q

    @property
    def W(self) -> FloatArray:
        """The paper's sinh coefficients ``W^{(j)}`` (eq 7)."""
        return self.P * np.exp(-self.omega * np.diff(self.knots))[:, None] - self.Q

    @cached_property
    def _lists(self) -> tuple[list[float], list[list[float]], list[list[float]]]:
        return self.knots.tolist(), self.P.tolist(), self.Q.tolist()

    def evaluate(self, t: ArrayLike, side: Side = "right") -> COGSamples:
        """COG derivatives at ``t``; ``side="left"`` takes left limits at inner knots.

        A scalar ``t`` takes a float path (:meth:`PiecewisePolynomial.at`) with the same
        operations, hence the same bits, as the array path.
        """
        if isinstance(t, float):  # also numpy's float64
            return self._evaluate_one(float(t), side)
        if np.ndim(t) == 0:
            return self._evaluate_one(float(np.asarray(t)), side)
        t = np.atleast_1d(np.asarray(t, dtype=float))
        w = self.omega
        idx = self.particular.section_index(t, side)
        tau = t - self.knots[idx]
        T = self.knots[idx + 1] - self.knots[idx]
        eu = np.exp(w * (tau - T))[:, None] * self.P[idx]
        es = np.exp(-w * tau)[:, None] * self.Q[idx]
        derivs = [self.particular(t, d, side) for d in range(4)]
        return COGSamples(
            t,
            eu + es + derivs[0],
            w * (eu - es) + derivs[1],
            w**2 * (eu + es) + derivs[2],
            w**3 * (eu - es) + derivs[3],
        )

    def _evaluate_one(self, t: float, side: Side) -> COGSamples:
        """:meth:`evaluate` at one time, in floats (numpy's exp: the same bits as the array path)."""
        knots, P, Q = self._lists
        idx = self.particular.index_at(t, side)
        tau = t - knots[idx]
        T = knots[idx + 1] - knots[idx]
        w = self.omega
        e_u, e_s = np.exp(np.array([w * (tau - T), -w * tau])).tolist()
        eu = [e_u * p for p in P[idx]]
        es = [e_s * q for q in Q[idx]]
        d = self.particular.derivatives_at(t, 3, side)
        w2, w3 = w**2, w**3
        plus = [a + b for a, b in zip(eu, es, strict=True)]
        minus = [a - b for a, b in zip(eu, es, strict=True)]
        return COGSamples(
            np.array([t]),
            np.array([[p + c for p, c in zip(plus, d[0], strict=True)]]),
            np.array([[w * m + c for m, c in zip(minus, d[1], strict=True)]]),
            np.array([[w2 * p + c for p, c in zip(plus, d[2], strict=True)]]),
            np.array([[w3 * m + c for m, c in zip(minus, d[3], strict=True)]]),
        )


@dataclass(frozen=True)
class JerkTrajectory:
    """A COG driven by piecewise-constant jerk on a uniform grid (cart-table model).

    Attributes:
        t_grid: (N + 1,) sample times [s], uniform step ``dt``.
        state: (N + 1, 3, 2) COG position, velocity, acceleration at the grid times.
        jerk: (N, 2) jerk applied on each interval [m/s^3].
    """

    omega: float
    t_grid: FloatArray
    state: FloatArray
    jerk: FloatArray

    @property
    def t0(self) -> float:
        """Start of the first period [s]."""
        return float(self.t_grid[0])

    @property
    def tf(self) -> float:
        """End of the last period [s]."""
        return float(self.t_grid[-1])

    @property
    def knots(self) -> FloatArray:
        """Start and end [s] (a jerk trajectory has no sections of its own)."""
        return self.t_grid[[0, -1]]

    def evaluate(self, t: ArrayLike) -> COGSamples:
        """COG position, velocity and acceleration at times ``t`` [s], the jerk piecewise constant."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        n = len(self.jerk)
        idx = np.clip(np.searchsorted(self.t_grid, t, side="right") - 1, 0, n - 1)
        s = (t - self.t_grid[idx])[:, None]
        x, v, a = self.state[idx, 0], self.state[idx, 1], self.state[idx, 2]
        j = self.jerk[idx]
        return COGSamples(
            t,
            x + v * s + a * s**2 / 2 + j * s**3 / 6,
            v + a * s + j * s**2 / 2,
            a + j * s,
            j.copy(),
        )


@dataclass(frozen=True)
class ConnectedTrajectory:
    """Trajectories joined in time: piece ``k`` is used from ``starts[k]`` on (Section V)."""

    pieces: Sequence[Trajectory]

    @property
    def omega(self) -> float:
        """LIPM rate of the pieces [1/s]."""
        return self.pieces[0].omega

    @property
    def t0(self) -> float:
        """Start of the first piece [s]."""
        return self.pieces[0].t0

    @property
    def tf(self) -> float:
        """End of the last piece [s]."""
        return self.pieces[-1].tf

    @property
    def starts(self) -> FloatArray:
        """Start time of each piece [s]."""
        return np.array([p.t0 for p in self.pieces])

    @property
    def knots(self) -> FloatArray:
        """The knots of every piece within the time it is in force, and the replan times [s]."""
        out: list[FloatArray] = []
        for k, p in enumerate(self.pieces):
            end = self.pieces[k + 1].t0 if k + 1 < len(self.pieces) else np.inf
            kn = p.knots
            out.append(kn[(kn >= p.t0) & (kn < end)])
        out.append(np.array([self.tf]))
        return np.unique(np.concatenate(out))

    def evaluate(self, t: ArrayLike) -> COGSamples:
        """COG position, velocity and acceleration at times ``t`` [s], each from the piece in force."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        idx = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.pieces) - 1)
        parts = [self.pieces[k].evaluate(t[idx == k]) for k in range(len(self.pieces))]
        fields = {}
        for name in ("com", "com_vel", "com_acc", "com_jerk"):
            out = np.empty((len(t), 2))
            for k, part in enumerate(parts):
                out[idx == k] = getattr(part, name)
            fields[name] = out
        return COGSamples(t, **fields)
