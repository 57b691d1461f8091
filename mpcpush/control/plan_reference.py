"""The COG reference of a controller from any planner's :class:`~mpcpush.planning.interface.Plan`.

It reads the plan's evaluable trajectory on the control grid and interpolates between grid
points (exact on them), so a control step costs a lookup whatever the planner. The grid is
sampled a block of :data:`BLOCK` points at a time, when a step first needs one: a replan no
longer evaluates the whole new plan at once (2.2 ms of the default push's 4.5 ms analytic
replan, bench/README.md section 6), and the part of a plan that the next replan replaces is
never evaluated. The trajectory's evaluation is elementwise, so a block holds the bits the
whole grid's evaluation gives (``tests/test_fast_paths.py``). After the plan ends the COG
is held at its final position with zero velocity.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from mpcpush.errors import ControlError
from mpcpush.lipm.trajectory import Trajectory
from mpcpush.planning.interface import Plan

BLOCK = 500
"""Grid points sampled at a time (1 s at 500 Hz): a call of the trajectory's evaluation costs
~320 µs plus ~0.65 µs a point (bench/plan_sampling.py), so a replan pays ~0.65 ms instead of
~2 ms for a 5 s plan, and the steps ~0.3 ms more per second of plan used."""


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
        self._traj = traj
        self._last = math.ceil((self.tf - self.t0) / dt - 1e-9)
        # the block in use: its first grid point and its samples as float rows (COG, velocity,
        # ZMP); interpolating two of them in floats is the array arithmetic without numpy's
        # per-call cost (same operations, same bits)
        self._cur: tuple[int, list[list[float]], list[list[float]], list[list[float]]] = (-BLOCK, [], [], [])

    def _samples(self, k0: int, k1: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """COG, velocity and ZMP at grid points ``k0`` to ``k1 - 1`` (the last one at ``tf``)."""
        t = np.minimum(self.t0 + self.dt * np.arange(k0, k1), self.tf)
        s = self._traj.evaluate(t)
        return (np.asarray(s.com, dtype=float), np.asarray(s.com_vel, dtype=float),
                np.asarray(s.zmp(self._traj.omega), dtype=float))

    def _block(self, i: int) -> tuple[int, list[list[float]], list[list[float]], list[list[float]]]:
        """Make the block of grid point ``i`` the one in use: points ``b BLOCK`` to
        ``(b + 1) BLOCK`` (one more than the block, the next one's first: ``i + 1`` is always in
        it); sampled now, the steps go forward in time."""
        k0 = (i // BLOCK) * BLOCK
        com, vel, zmp = self._samples(k0, min(k0 + BLOCK + 1, self._last + 1))
        self._cur = (k0, com.tolist(), vel.tolist(), zmp.tolist())
        return self._cur

    def _rows(self, i: int) -> tuple[int, list[list[float]], list[list[float]], list[list[float]]]:
        """Grid point ``i``'s index in the block in use, and the block's rows."""
        k0, com, vel, zmp = self._cur
        j = i - k0
        if not 0 <= j < BLOCK:
            k0, com, vel, zmp = self._block(i)
            j = i - k0
        return j, com, vel, zmp

    @cached_property
    def _whole(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._samples(0, self._last + 1)

    @property
    def com(self) -> np.ndarray:
        """The planned COG (x, y) on the whole grid [m] (``(n + 1, 2)``, sampled on first use)."""
        return self._whole[0]

    @property
    def com_vel(self) -> np.ndarray:
        """The planned COG velocity on the whole grid [m/s]."""
        return self._whole[1]

    @property
    def zmp(self) -> np.ndarray:
        """The plan's ZMP (eq 6) on the whole grid [m]."""
        return self._whole[2]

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
        j, _, _, zmp = self._rows(i)
        return self._blend(zmp, j, a)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Planned COM (x, y) [m] and velocity [m/s] at time ``t`` [s]."""
        i, a = self._index(t)
        j, com, com_vel, _ = self._rows(i)
        if i == self._last and t > self.tf:
            return np.array(com[j]), np.zeros(2)
        return self._blend(com, j, a), self._blend(com_vel, j, a)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Planned COM [m], its velocity [m/s] and the plan's ZMP [m] at ``t`` [s] (one lookup;
        :meth:`_blend` written out for the two axes)."""
        i, a = self._index(t)
        k0, com, com_vel, zmp = self._cur
        j = i - k0
        if not 0 <= j < BLOCK:
            j, com, com_vel, zmp = self._rows(i)
        if i == self._last and t > self.tf:
            return np.array(com[j]), np.zeros(2), np.array(zmp[j])
        if a == 0.0:
            return np.array(com[j]), np.array(com_vel[j]), np.array(zmp[j])
        b, n = 1.0 - a, j + 1
        (c0, c1), (d0, d1) = com[j], com[n]
        (v0, v1), (w0, w1) = com_vel[j], com_vel[n]
        (z0, z1), (y0, y1) = zmp[j], zmp[n]
        return (np.array((b * c0 + a * d0, b * c1 + a * d1)), np.array((b * v0 + a * w0, b * v1 + a * w1)),
                np.array((b * z0 + a * y0, b * z1 + a * y1)))
