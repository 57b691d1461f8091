"""The COG reference of a controller from any planner's :class:`~mpcpush.planning.interface.Plan`.

It reads the plan's evaluable trajectory once, on the control grid, and interpolates between
grid points (exact on them), so a control step costs a lookup whatever the planner. After the
plan ends the COG is held at its final position with zero velocity.
"""

from __future__ import annotations

import math

import numpy as np

from mpcpush.errors import ControlError
from mpcpush.lipm.trajectory import Trajectory
from mpcpush.planning.interface import Plan


class PlanReference:
    """``com_ref(t) -> (com_xy [m], com_vel_xy [m/s])`` of a plan (a ``ComReference``)."""

    def __init__(self, plan: Plan | Trajectory, dt: float) -> None:
        """Args:
            plan: any planner's plan, or its evaluable trajectory (what a replanning controller
                holds); times are on its clock (a scenario's plan starts at 0, like the
                simulation).
            dt: control period of the simulation [s] (the grid of the samples).
        """
        if not (math.isfinite(dt) and dt > 0.0):
            raise ControlError(f"PlanReference: dt={dt!r} s must be > 0")
        traj = plan.trajectory if isinstance(plan, Plan) else plan
        self.t0, self.tf, self.dt = float(traj.t0), float(traj.tf), float(dt)
        n = math.ceil((self.tf - self.t0) / dt - 1e-9)
        t = np.minimum(self.t0 + dt * np.arange(n + 1), self.tf)
        s = traj.evaluate(t)
        self.com = np.asarray(s.com, dtype=float)
        self.com_vel = np.asarray(s.com_vel, dtype=float)
        self.zmp = np.asarray(s.zmp(traj.omega), dtype=float)
        self._last = len(t) - 1
        # the samples as float rows: interpolating two of them in floats is the array
        # arithmetic without numpy's per-call cost (same operations, same bits)
        self._rows = (self.com.tolist(), self.com_vel.tolist(), self.zmp.tolist())

    @property
    def duration(self) -> float:
        """Length of the plan [s]."""
        return self.tf - self.t0

    def _index(self, t: float) -> tuple[int, float]:
        x = (t - self.t0) / self.dt
        if x >= self._last:
            return self._last, 0.0
        i = max(math.floor(x), 0)
        return i, min(max(x - i, 0.0), 1.0)

    @staticmethod
    def _blend(rows: list[list[float]], i: int, a: float) -> np.ndarray:
        if a == 0.0:
            return np.array(rows[i])
        return np.array([(1.0 - a) * u + a * v for u, v in zip(rows[i], rows[i + 1], strict=True)])

    def planned_zmp(self, t: float) -> np.ndarray:
        """The plan's ZMP (eq 6) at ``t`` [m]."""
        i, a = self._index(t)
        return self._blend(self._rows[2], i, a)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Planned COM (x, y) [m] and velocity [m/s] at time ``t`` [s]."""
        i, a = self._index(t)
        com, com_vel, _ = self._rows
        if i == self._last and t > self.tf:
            return np.array(com[i]), np.zeros(2)
        return self._blend(com, i, a), self._blend(com_vel, i, a)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Planned COM [m], its velocity [m/s] and the plan's ZMP [m] at ``t`` [s] (one lookup;
        :meth:`_blend` written out for the two axes)."""
        i, a = self._index(t)
        com, com_vel, zmp = self._rows
        if i == self._last and t > self.tf:
            return np.array(com[i]), np.zeros(2), np.array(zmp[i])
        if a == 0.0:
            return np.array(com[i]), np.array(com_vel[i]), np.array(zmp[i])
        b, j = 1.0 - a, i + 1
        (c0, c1), (d0, d1) = com[i], com[j]
        (v0, v1), (w0, w1) = com_vel[i], com_vel[j]
        (z0, z1), (y0, y1) = zmp[i], zmp[j]
        return (np.array((b * c0 + a * d0, b * c1 + a * d1)), np.array((b * v0 + a * w0, b * v1 + a * w1)),
                np.array((b * z0 + a * y0, b * z1 + a * y1)))
