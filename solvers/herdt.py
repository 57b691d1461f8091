"""Linear MPC with automatic footstep placement (Herdt et al. 2010), with eq (1)'s hand force.

Herdt, Diedam, Wieber, Dimitrov, Mombaur and Diehl, "Online walking motion generation with
automatic footstep placement" (Advanced Robotics 24, 2010): the positions of the next footsteps
are decision variables of the linear MPC of :mod:`.lmpc`, next to the jerks, limited by the
legs' kinematics. Here they enter through the footholds of the problem
(:class:`~mpcpush.scenario.footholds.Footholds`): the ZMP reference is affine in them,
``zref(t) = offset(t) + weights(t) @ F``, so for every MPC step, per axis, with
``v = [U; F_free]``::

    min  gamma/2 |Zx x0 + Zu U + s - r - B F|^2 + alpha/2 |U|^2
         + beta/2 (Dx x0 + Du U + s_N - r_N - B_N F)^2 + w_F/2 |F - F_nominal|^2
    s.t. the real ZMP (with eq 1's shift s) in the support at every constraint point: the sole
         box around ``zref(F)`` where free footholds carry it (single support on a moving
         foot, double support between them), :func:`~.lmpc.inner_boxes` elsewhere;
         each free foothold within ``[back, forward] x [min_width, max_width]`` of the one it
         is stepped from (the lateral range mirrored for a right foot)

with ``r`` the reference of the footholds already landed and ``B`` the weights of the free ones
(condensed predictions ``Zx, Zu, Dx, Du`` of :mod:`.condensed`, the lmpc layout and weights).
The footstep weight ``w_F`` pins the footholds to the nominal ones as it grows (then the
planner is ``lmpc`` with sole-box constraints on the moving feet); smaller, the MPC moves
them to keep the ZMP in its support after a push. A foothold is frozen where the MPC put it
when it lands; the returned trajectory carries the chosen positions
(:attr:`FootstepTrajectory.landings`). Without footholds (a scenario plan, the stop-and-push
gait) this is ``lmpc``. Each step's QP changes with the window, so it is set up per step
(:class:`~.qp.FixedQP`, daqp called directly).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.lipm.spline import FloatArray
from mpcpush.lipm.trajectory import JerkTrajectory
from mpcpush.planning.interface import PlanningProblem
from mpcpush.scenario.footholds import Footholds

from .lmpc import LinearMPCPlanner, MPCMatrices, MPCOptions, StepVectors, receding_horizon
from .qp import FixedQP


@dataclass(frozen=True)
class FootstepLimits:
    """Footstep cost and kinematic limits of ``herdt``.

    Attributes:
        footstep_weight: ``w_F`` on the distance of each free foothold to its nominal
            position [1/m^2] (large: footsteps pinned).
        forward, back: the longest step ahead of, and behind, the stance foot [m].
        min_width, max_width: the lateral distance range from the stance foot [m].
    """

    footstep_weight: float = 1.0
    forward: float = 0.28
    back: float = 0.1
    min_width: float = 0.15
    max_width: float = 0.3

    def __post_init__(self) -> None:
        for name in ("footstep_weight", "forward", "back", "min_width", "max_width"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0.0):
                raise ScenarioError(name, v, "must be >= 0")
        if self.footstep_weight <= 0.0:
            raise ScenarioError("footstep_weight", self.footstep_weight, "must be > 0 1/m^2")
        if self.min_width > self.max_width:
            raise ScenarioError("min_width", self.min_width, f"must be <= max_width ({self.max_width} m)")


@dataclass(frozen=True)
class FootstepTrajectory(JerkTrajectory):
    """A jerk trajectory whose footsteps the MPC placed.

    Attributes:
        landings: (n, 2) where each foothold free at the plan's start lands [m], in landing
            order.
    """

    landings: FloatArray


class FootstepMPCPlanner(LinearMPCPlanner):
    """Linear MPC with the next footsteps as decision variables (Herdt et al. 2010)."""

    name = "herdt"
    description = "linear MPC with automatic footstep placement (Herdt 2010), eq (1) shift"
    uses_footholds = True
    """Controllers give it the footholds of their ZMP reference and land where it puts them."""

    def __init__(self, solver: str | None = None, footstep_weight: float = 1.0,
                 forward: float = 0.28, back: float = 0.1, min_width: float = 0.15,
                 max_width: float = 0.3, **options: Any) -> None:
        super().__init__(solver, **options)
        self.limits = FootstepLimits(footstep_weight, forward, back, min_width, max_width)

    def solve(self, problem: PlanningProblem, built: tuple[MPCMatrices, FixedQP]) -> JerkTrajectory:
        """The COG jerk and the free footholds of the receding-horizon QP."""
        fh = problem.footholds
        if fh is None or not fh.free(problem.t0).size:
            return super().solve(problem, built)
        m, _ = built
        steps = FootstepSteps(problem, fh, m, self.options, self.limits, self.solver)
        traj = receding_horizon(problem, m, steps)
        free0 = fh.free(problem.t0)
        return FootstepTrajectory(traj.omega, traj.t_grid, traj.state, traj.jerk,
                                  steps.F[free0].copy())


def sole_half_size(problem: PlanningProblem) -> FloatArray:
    """Half the sole's extent (x, y) [m]: of the smallest support polygon (a single support)."""
    if problem.supports is None:
        raise ScenarioError("supports", None, "herdt needs a support polygon per section")
    ext = np.array([p.vertices.max(axis=0) - p.vertices.min(axis=0) for p in problem.supports])
    return 0.5 * ext[np.argmin(ext.prod(axis=1))]


class FootstepSteps:
    """One QP per MPC step (the module docstring), the footholds updated as they are chosen."""

    def __init__(self, problem: PlanningProblem, footholds: Footholds, m: MPCMatrices,
                 options: MPCOptions, limits: FootstepLimits, solver: str) -> None:
        self.fh, self.m, self.options, self.limits, self.solver = footholds, m, options, limits, solver
        self.F = footholds.positions.copy()  # nominal, then as chosen
        self.half = sole_half_size(problem)
        self.candidates = footholds.free(problem.t0)

    def __call__(self, k: int, vec: StepVectors, x: FloatArray) -> FloatArray:
        lay, fh, lim, o = self.m.layout, self.fh, self.limits, self.options
        t = vec.grid[k]
        free = self.candidates[fh.landings[self.candidates] > t + 1e-12]
        N, nf = lay.N, len(free)
        fixed = np.setdiff1d(np.arange(fh.count), free)
        o_t, w_t = fh.at(t + lay.track.times)
        o_c, w_c = fh.at(t + lay.constrained.times)
        r_t = o_t + w_t[:, fixed] @ self.F[fixed]  # (N, 2): the reference of the landed footholds
        r_c = o_c + w_c[:, fixed] @ self.F[fixed]
        B, Bc = w_t[:, free], w_c[:, free]
        # constraint points on a foot the MPC places (free now, or landed where it chose):
        # the sole box around the reference; the others: lmpc's inner box of the support
        moving = np.abs(w_c[:, self.candidates]).max(axis=1) > 1e-12
        s_t, s_c = vec.shifts[k, :N], vec.box_shifts[k]
        Zx, Zu = lay.track.zmp
        Dx, Du = (d[-1] for d in lay.track.dcm)
        Cx, Cu = lay.constrained.zmp
        g, b, wf = o.zmp_weight, o.terminal_weight, lim.footstep_weight  # alpha: in m.H
        kin = _kinematic_rows(fh, free)
        n, P, K = N + nf, len(Cu), len(kin)
        H = np.zeros((2 * n, 2 * n))
        q = np.zeros(2 * n)
        G = np.zeros((2 * (P + K), 2 * n))
        lo = np.empty(2 * (P + K))
        hi = np.empty(2 * (P + K))
        hUF = -g * Zu.T @ B - b * np.outer(Du, B[-1])
        hFF = g * B.T @ B + b * np.outer(B[-1], B[-1]) + wf * np.eye(nf)
        block = np.block([[self.m.H[:N, :N], hUF], [hUF.T, hFF]])
        for d in range(2):
            c0, r0 = d * n, d * (P + K)
            H[c0:c0 + n, c0:c0 + n] = block
            c = Zx @ x[:, d] + s_t[:, d] - r_t[:, d]
            cN = Dx @ x[:, d] + s_t[-1, d] - r_t[-1, d]
            q[c0:c0 + N] = g * Zu.T @ c + b * Du * cN
            q[c0 + N:c0 + n] = -g * B.T @ c - b * B[-1] * cN - wf * self.F[free, d]
            base = Cx @ x[:, d] + s_c[:, d]
            G[r0:r0 + P, c0:c0 + N] = Cu
            G[r0:r0 + P, c0 + N:c0 + n] = -np.where(moving[:, None], Bc, 0.0)
            lo[r0:r0 + P] = np.where(moving, r_c[:, d] - self.half[d], vec.boxes[k, :, d, 0]) - base
            hi[r0:r0 + P] = np.where(moving, r_c[:, d] + self.half[d], vec.boxes[k, :, d, 1]) - base
            if K:
                stance = kin[:, nf].astype(int)
                offset = np.where(stance >= 0, self.F[np.maximum(stance, 0), d], 0.0)
                bounds = _kinematic_bounds(fh, free, lim, d)
                G[r0 + P:r0 + P + K, c0 + N:c0 + n] = kin[:, :nf]
                lo[r0 + P:r0 + P + K] = bounds[:, 0] + offset
                hi[r0 + P:r0 + P + K] = bounds[:, 1] + offset
        v = FixedQP(H, G, self.solver).solve(q, lo, hi)
        self.F[free, 0], self.F[free, 1] = v[N:n], v[n + N:]
        return np.concatenate([v[:N], v[n:n + N]])


def _kinematic_rows(fh: Footholds, free: np.ndarray) -> FloatArray:
    """Rows ``[A | stance]`` (len(free), len(free) + 1): ``A @ F_free`` minus the landed
    foothold ``stance`` (-1 when the stance foot is a free one, then in ``A``) is each free
    foothold's offset from the foot it is stepped from."""
    nf = len(free)
    rows = [np.zeros(nf + 1)][:0]
    index = {int(j): i for i, j in enumerate(free)}
    for i, j in enumerate(free):
        row = np.zeros(nf + 1)
        row[i] = 1.0
        p = fh.previous[int(j)]
        if p in index:
            row[index[p]] = -1.0
            row[nf] = -1
        else:
            row[nf] = p
        rows.append(row)
    return np.array(rows).reshape(nf, nf + 1)


def _kinematic_bounds(fh: Footholds, free: np.ndarray, lim: FootstepLimits, axis: int) -> FloatArray:
    """``(len(free), 2)`` bounds of each free foothold's offset from its stance foot."""
    out = np.empty((len(free), 2))
    for i, j in enumerate(free):
        if axis == 0:
            out[i] = (-lim.back, lim.forward)
        elif fh.sides[int(j)] == "left":
            out[i] = (lim.min_width, lim.max_width)
        else:
            out[i] = (-lim.max_width, -lim.min_width)
    return out
