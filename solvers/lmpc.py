"""Linear MPC of the ZMP with support-polygon constraints (Wieber 2006).

Every ``period`` ``T`` (default 0.1 s) a QP over ``N`` jerks (default 16, 1.6 s) of the
cart-table model is solved from the current COG state and its first jerk is applied for
``T``; both axes are one QP with two diagonal blocks. Per axis, with the condensed
predictions of :mod:`.condensed` (``z = Zx x0 + Zu U``, ``xi = Dx x0 + Du U``)::

    min_U  gamma/2 sum_{i=1..N} (z_i - zref_i)^2 + alpha/2 sum_i u_i^2 + beta/2 (xi_N - zref_N)^2
    s.t.   lo_p <= z(t_p) <= hi_p   at every constraint point t_p

``xi = c + c'/omega`` is the divergent component: its terminal term makes the COG come to rest
over the held final reference (capturability). A known hand force (eq 1), constant or a
profile over time, shifts the ZMP at every tracking and constraint point by its value there.

ZMP constraints between MPC samples: the executed (first) period is constrained at every
output sample ``dt`` (the ZMP is a cubic in time there), the predicted periods at
``points_per_period`` evenly spaced points, so the ZMP of the plan at every output sample
is inside the polygon to solver tolerance. The constraint at a point is an axis-aligned box
inside the support polygon: the polygon's bounding box scaled about the reference ZMP until
its corners are inside (at a knot, the intersection of both sections' boxes). It is exact for
a foot sole and for feet side by side, and inner (conservative) for diagonal double support;
with fixed normals the constraint matrix never changes, so ``H`` and ``G`` are built once per
``(omega, dt, T, N)`` and each step only changes ``q``, ``l``, ``u`` (osqp: update + warm start).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.lipm.spline import FloatArray, Side
from mpcpush.lipm.trajectory import JerkTrajectory
from mpcpush.planning.interface import PlanningProblem
from mpcpush.planning.planner import Planner

from .condensed import (
    Prediction,
    cart_table,
    cart_table_prediction,
    control_grid,
    initial_cart_state,
    jerk_trajectory,
    reference,
    zmp_shift,
)
from .preview import check_weight
from .qp import FixedQP, check_solver


@dataclass(frozen=True)
class MPCOptions:
    """Options of ``lmpc`` (and ``nmpc``).

    Attributes:
        period: MPC sampling and re-solve period ``T`` [s], a multiple of the scenario's dt.
        horizon: prediction horizon [s]; ``N = round(horizon / period)`` periods.
        zmp_weight: ``gamma`` on the ZMP tracking error [1/m^2].
        jerk_weight: ``alpha`` on the jerk [s^6/m^2].
        terminal_weight: ``beta`` on the DCM at the horizon end minus the reference [1/m^2].
        points_per_period: ZMP constraint points in each predicted period (>= 1).
    """

    period: float = 0.1
    horizon: float = 1.6
    zmp_weight: float = 1.0
    jerk_weight: float = 1e-6
    terminal_weight: float = 10.0
    points_per_period: int = 2

    def __post_init__(self) -> None:
        check_weight("period", self.period, strict=True)
        check_weight("horizon", self.horizon, strict=True)
        check_weight("zmp_weight", self.zmp_weight, strict=True)
        check_weight("jerk_weight", self.jerk_weight, strict=True)
        check_weight("terminal_weight", self.terminal_weight, strict=False)
        if isinstance(self.points_per_period, bool) or not isinstance(self.points_per_period, int) \
                or self.points_per_period < 1:
            raise ScenarioError("points_per_period", self.points_per_period, "expected an integer >= 1")
        if self.horizon < self.period - 1e-12:
            raise ScenarioError("horizon", self.horizon, f"must be >= period ({self.period} s)")

    @property
    def periods(self) -> int:
        """Periods in the horizon."""
        return max(1, round(self.horizon / self.period))

    def substeps(self, dt: float) -> int:
        """Output samples per period; ScenarioError unless ``period`` is a multiple of ``dt``."""
        m = round(self.period / dt)
        if m < 1 or abs(m * dt - self.period) > 1e-9:
            raise ScenarioError("period", self.period, f"must be a multiple of the scenario dt ({dt} s)")
        return m


@dataclass(frozen=True)
class MPCLayout:
    """Where the MPC samples the ZMP: tracking at period ends, constraints at ``points``."""

    omega: float
    dt: float
    period: float
    N: int
    track: Prediction  # the N period ends
    constrained: Prediction  # the constraint points (times relative to the step start)


def mpc_layout(omega: float, dt: float, options: MPCOptions) -> MPCLayout:
    """Tracking and constraint points of one MPC step (see the module docstring)."""
    T, N, M = options.period, options.periods, options.substeps(dt)
    pts = [(0, dt * i) for i in range(1, M + 1)]
    p = options.points_per_period
    pts += [(k, T * j / p) for k in range(1, N) for j in range(1, p + 1)]
    track = cart_table_prediction(omega, T, N, [(k, T) for k in range(N)])
    return MPCLayout(omega, dt, T, N, track, cart_table_prediction(omega, T, N, pts))


def inner_boxes(problem: PlanningProblem, t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``lo, hi`` (P, 2): an axis-aligned box inside the support polygon at each time ``t``.

    The polygon's bounding box is scaled about the reference ZMP (the polygon's centroid if
    the reference is outside it) until every corner is inside; after tf the last polygon and
    the final reference hold. At a knot both sections' boxes are intersected.
    """
    if problem.supports is None:
        raise ScenarioError("supports", None, "this planner needs a support polygon per section")
    tc = np.clip(t, problem.t0, problem.tf)
    c_all = reference(problem, tc)
    lo = np.full((len(t), 2), -np.inf)
    hi = np.full((len(t), 2), np.inf)
    sides: tuple[Side, ...] = ("left", "right")
    for side in sides:
        idx = problem.zmp_reference.section_index(tc, side=side)
        for j in np.unique(idx):
            sel = idx == j
            poly = problem.supports[j]
            c = c_all[sel]
            inside = poly.margin(c) > 0
            c = np.where(inside[:, None], c, poly.centroid)
            bmin, bmax = poly.vertices.min(axis=0), poly.vertices.max(axis=0)
            corners = np.array([[bmin[0], bmin[1]], [bmax[0], bmin[1]], [bmax[0], bmax[1]],
                                [bmin[0], bmax[1]]])
            d = corners[None] - c[:, None]  # (P, 4, 2)
            slack = poly.b[None] - c @ poly.A.T  # (P, E)
            reach = np.einsum("pvk,ek->pve", d, poly.A)  # (P, 4, E)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(reach > 1e-15, slack[:, None] / reach, np.inf)
            s = np.clip(ratio.min(axis=(1, 2)), 0.0, 1.0)[:, None]
            lo[sel] = np.maximum(lo[sel], c + s * (bmin - c))
            hi[sel] = np.minimum(hi[sel], c + s * (bmax - c))
    return lo, hi


@dataclass(frozen=True)
class MPCMatrices:
    """The fixed QP of one layout and weights, both axes: variables ``[U_x; U_y]``."""

    layout: MPCLayout
    H: FloatArray  # (2N, 2N)
    G: FloatArray  # (2P, 2N)
    qx: FloatArray  # (N, 3): gradient per axis = qx @ x0 + qr @ zref
    qr: FloatArray  # (N, N + 1): tracking refs at period ends, then the terminal DCM ref
    Cx: FloatArray  # (P, 3): constrained ZMP = Cx x0 + G_axis U


def mpc_matrices(layout: MPCLayout, options: MPCOptions) -> MPCMatrices:
    """``H``, ``G`` and the gradient maps of the Wieber 2006 QP (module docstring)."""
    g, a, b = options.zmp_weight, options.jerk_weight, options.terminal_weight
    Zx, Zu = layout.track.zmp
    Dx, Du = layout.track.dcm
    Dx, Du = Dx[-1], Du[-1]
    N = layout.N
    h = g * Zu.T @ Zu + a * np.eye(N) + b * np.outer(Du, Du)
    qx = g * Zu.T @ Zx + b * np.outer(Du, Dx)
    qr = np.hstack([-g * Zu.T, -b * Du[:, None]])
    Cx, Cu = layout.constrained.zmp
    Z = np.zeros_like(Cu)
    return MPCMatrices(layout, np.block([[h, np.zeros((N, N))], [np.zeros((N, N)), h]]),
                       np.block([[Cu, Z], [Z, Cu]]), qx, qr, Cx)


@dataclass(frozen=True)
class StepVectors:
    """The state-free parts of every MPC step's vectors, computed once per solve.

    Step ``k`` from the COG state ``x`` (3, 2): ``q = q0[k] + vec(qx x)``,
    ``l = lo[k] - vec(Cx x)``, ``u = hi[k] - vec(Cx x)`` (``vec`` stacks the axes).
    """

    m: MPCMatrices
    grid: FloatArray  # (n + 1,) step times [s]
    q0: FloatArray  # (n, 2N)
    lo: FloatArray  # (n, 2P)
    hi: FloatArray  # (n, 2P)
    refs: FloatArray  # (n, N + 1, 2): reference ZMP at the period ends, then the terminal one [m]
    boxes: FloatArray  # (n, P, 2, 2): inner box [lo, hi] of the total ZMP at each point [m]
    shifts: FloatArray  # (n, N + 1, 2): eq (1)'s shift at the period ends, then the terminal [m]
    box_shifts: FloatArray  # (n, P, 2): eq (1)'s shift at each constraint point [m]

    def at(self, k: int, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``q, l, u`` of step ``k`` from the state ``x``."""
        free = (self.m.Cx @ x).T.reshape(-1)
        return self.q0[k] + (self.m.qx @ x).T.reshape(-1), self.lo[k] - free, self.hi[k] - free


def step_vectors(problem: PlanningProblem, m: MPCMatrices) -> StepVectors:
    """References (held after tf, minus the eq (1) shift at each point) and boxes of every
    step at once."""
    lay = m.layout
    grid = control_grid(problem, lay.period)
    n = len(grid) - 1
    track = grid[:-1, None] + lay.track.times[None]  # (n, N)
    zr = reference(problem, track)  # (n, N, 2)
    refs = np.concatenate([zr, zr[:, -1:]], axis=1)
    sr = zmp_shift(problem, track)
    shifts = np.concatenate([sr, sr[:, -1:]], axis=1)
    q0 = np.einsum("ij,njd->ndi", m.qr, refs - shifts).reshape(n, -1)
    times = grid[:-1, None] + lay.constrained.times[None]  # (n, P)
    lo, hi = inner_boxes(problem, times.reshape(-1))
    boxes = np.stack([lo, hi], axis=-1).reshape(n, -1, 2, 2)
    box_shifts = zmp_shift(problem, times)  # (n, P, 2)
    flat = (boxes - box_shifts[..., None]).transpose(0, 3, 2, 1).reshape(n, 2, -1)  # (n, lo|hi, 2P)
    return StepVectors(m, grid, q0, flat[:, 0], flat[:, 1], refs, boxes, shifts, box_shifts)


def receding_horizon(problem: PlanningProblem, m: MPCMatrices,
                     step_solve: Callable[[int, StepVectors, FloatArray], FloatArray]) -> JerkTrajectory:
    """Run the MPC from the initial state to tf; ``step_solve(k, vectors, x)`` gives ``U`` (2N,)."""
    vec = step_vectors(problem, m)
    A, B = cart_table(m.layout.period)
    x = initial_cart_state(problem)
    jerk = np.empty((len(vec.grid) - 1, 2))
    for k in range(len(jerk)):
        U = step_solve(k, vec, x)
        jerk[k] = U[[0, m.layout.N]]
        x = A @ x + np.outer(B, jerk[k])
    return jerk_trajectory(problem, vec.grid, jerk)


class LinearMPCPlanner(Planner):
    """Wieber 2006 linear MPC: jerk-controlled LIPM, ZMP in the support polygon, QP per period."""

    name = "lmpc"
    description = "linear MPC (Wieber 2006), ZMP constraints, qpsolvers or osqp direct"

    def __init__(self, solver: str | None = None, **options: Any) -> None:
        super().__init__()
        self.options = MPCOptions(**options)
        self.solver = check_solver("solver", solver)

    def build_key(self, problem: PlanningProblem) -> tuple:
        """The timing and options the MPC matrices depend on."""
        return (problem.omega, problem.dt)

    def build(self, problem: PlanningProblem) -> tuple[MPCMatrices, FixedQP]:
        """The MPC matrices and the QP of the problem's timing."""
        m = mpc_matrices(mpc_layout(problem.omega, problem.dt, self.options), self.options)
        return m, FixedQP(m.H, m.G, self.solver)

    def solve(self, problem: PlanningProblem, built: tuple[MPCMatrices, FixedQP]) -> JerkTrajectory:
        """The COG jerk of the receding-horizon QP, period after period."""
        m, qp = built
        if qp.solver != "osqp":
            return receding_horizon(problem, m, lambda k, vec, x: qp.solve(*vec.at(k, x)))
        previous: list[FloatArray] = []

        def warm(k: int, vec: StepVectors, x: FloatArray) -> FloatArray:
            guess = shifted(previous[0], m.layout.N) if previous else None
            previous[:] = [qp.solve(*vec.at(k, x), initial=guess)]
            return previous[0]

        return receding_horizon(problem, m, warm)


def shifted(U: FloatArray, N: int) -> FloatArray:
    """The jerks ``U = [U_x; U_y]`` (2N,) of the last step one period on, the last one held:
    the warm start of the next step's QP (its first period is the last step's second)."""
    out = np.empty_like(U)
    prev, nxt = U.reshape(2, N), out.reshape(2, N)
    nxt[:, :-1] = prev[:, 1:]
    nxt[:, -1] = prev[:, -1]
    return out
