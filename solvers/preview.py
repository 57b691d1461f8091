"""Preview control of the ZMP on the cart-table model (Kajita et al. 2003).

The COG of each axis is driven by a jerk ``u`` held for the control period ``dt``
(:func:`~mpcpush.solvers.condensed.cart_table`). Integral action comes from the incremental
form of Katayama et al. 1985 used by Kajita: the state is augmented to
``X_k = [e_k, x_k - x_{k-1}]`` with ``e_k = zmp_k - zmp_ref(k)`` and the input is
``du_k = u_k - u_{k-1}``::

    X_{k+1} = At X_k + Bt du_k - It r_{k+1},   r_{k+1} = zmp_ref(k+1) - zmp_ref(k)
    At = [[1, C A], [0, A]],  Bt = [C B; B],  It = [1; 0; 0; 0]
    J  = sum_k  Qe e_k^2 + dx_k' Qx dx_k + R du_k^2

With ``Pt`` the solution of the discrete algebraic Riccati equation (DARE) and
``S = R + Bt' Pt Bt``, the optimal law when the reference is known ``N_L`` periods ahead and
held after them is::

    du_k = -K X_k - sum_{j=1..N_L} Gd(j) r_{k+j},   K = S^-1 Bt' Pt At,
    Gd(j) = -S^-1 Bt' (At - Bt K)'^(j-1) Pt It

(``Gd(1) = -G_I`` of Kajita's summed form). The gains depend only on ``(omega, dt, N_L)`` and
the weights: they are the build, and every plan is one pass of this linear law over the
reference, both axes at once. The reference beyond ``tf`` is held at its final value.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy.linalg import solve_discrete_are

from mpcpush.errors import ScenarioError, SolverError
from mpcpush.lipm.spline import FloatArray
from mpcpush.lipm.trajectory import JerkTrajectory
from mpcpush.planning.interface import PlanningProblem
from mpcpush.planning.planner import Planner

from .condensed import (
    cart_table,
    control_grid,
    initial_cart_state,
    initial_jerk,
    jerk_trajectory,
    reference,
    zmp_row,
    zmp_shift,
)


def check_weight(name: str, value: float, strict: bool) -> float:
    """A finite weight, > 0 if ``strict`` else >= 0, or a ScenarioError naming it."""
    v = float(value)
    if not np.isfinite(v) or v < 0 or (strict and v == 0):
        raise ScenarioError(name, value, f"must be finite and {'>' if strict else '>='} 0")
    return v


@dataclass(frozen=True)
class PreviewOptions:
    """Options of the ``preview`` and ``preview-qp`` planners.

    Attributes:
        horizon: preview window [s]; ``N_L = round(horizon / dt)`` periods.
        zmp_weight: ``Qe`` on the ZMP error [1/m^2].
        state_weight: ``Qx`` on each COG state increment ``dx`` (same for position, velocity,
            acceleration) [1/m^2, s^2/m^2, s^4/m^2].
        jerk_weight: ``R`` on the jerk increment [s^6/m^2] (Kajita 2003: 1e-6 with Qe = 1).
    """

    horizon: float = 1.6
    zmp_weight: float = 1.0
    state_weight: float = 0.0
    jerk_weight: float = 1e-6

    def __post_init__(self) -> None:
        check_weight("horizon", self.horizon, strict=True)
        check_weight("zmp_weight", self.zmp_weight, strict=True)
        check_weight("state_weight", self.state_weight, strict=False)
        check_weight("jerk_weight", self.jerk_weight, strict=True)

    def periods(self, dt: float) -> int:
        """``N_L`` for the control period ``dt`` (at least 1)."""
        return max(1, round(self.horizon / dt))


@dataclass(frozen=True)
class AugmentedSystem:
    """The incremental cart-table system of Katayama/Kajita for one ``(omega, dt)``.

    Attributes:
        A, B, C: cart-table matrices (3, 3), (3,), (3,). At (4, 4), Bt (4,), It (4,).
        Q (4, 4), R: stage weights. P (4, 4): DARE solution. K (4,): state gain.
    """

    omega: float
    dt: float
    A: FloatArray
    B: FloatArray
    C: FloatArray
    At: FloatArray
    Bt: FloatArray
    It: FloatArray
    Q: FloatArray
    R: float
    P: FloatArray
    K: FloatArray


def augmented_system(omega: float, dt: float, options: PreviewOptions) -> AugmentedSystem:
    """Build the augmented system and solve its DARE (raises SolverError if it fails)."""
    A, B = cart_table(dt)
    C = zmp_row(omega)
    At = np.zeros((4, 4))
    At[0, 0] = 1.0
    At[0, 1:] = C @ A
    At[1:, 1:] = A
    Bt = np.concatenate([[C @ B], B])
    It = np.array([1.0, 0.0, 0.0, 0.0])
    Q = np.diag([options.zmp_weight] + 3 * [options.state_weight])
    R = options.jerk_weight
    try:
        P = solve_discrete_are(At, Bt[:, None], Q, np.array([[R]]))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SolverError("preview", f"DARE failed: {exc}", {"A": At, "B": Bt, "Q": Q, "R": R}) from None
    K = (Bt @ P @ At) / (R + Bt @ P @ Bt)
    return AugmentedSystem(omega, dt, A, B, C, At, Bt, It, Q, R, P, K)


@dataclass(frozen=True)
class PreviewGains:
    """The preview law for one ``(omega, dt, N_L)``: ``du = -K X - sum_j Gd[j-1] r_{k+j}``."""

    system: AugmentedSystem
    Gd: FloatArray  # (N_L,)

    @property
    def horizon_periods(self) -> int:
        """Periods of preview."""
        return len(self.Gd)


def preview_gains(omega: float, dt: float, options: PreviewOptions) -> PreviewGains:
    """Riccati state gain and the preview gains ``Gd(1..N_L)``."""
    s = augmented_system(omega, dt, options)
    n = options.periods(dt)
    Ac_T = (s.At - np.outer(s.Bt, s.K)).T
    S = s.R + s.Bt @ s.P @ s.Bt
    Gd = np.empty(n)
    v = s.P @ s.It
    for j in range(n):
        Gd[j] = -(s.Bt @ v) / S
        v = Ac_T @ v
    return PreviewGains(s, Gd)


# A law maps (k, X_k (4, 2), r_{k+1..k+N_L} (N_L, 2)) to du_k (2,).
Law = Callable[[int, FloatArray, FloatArray], FloatArray]


def run_incremental(problem: PlanningProblem, system: AugmentedSystem, horizon_periods: int,
                    law: Law) -> JerkTrajectory:
    """Apply an incremental law every ``dt`` from the initial state to tf, both axes.

    The state before ``t0`` is the initial one run back one period under the jerk of the
    initial ZMP velocity, so a plan from rest starts with ``dx = 0``. The hand force of
    eq (1), if any, shifts the ZMP: ``e = C x + shift - zmp_ref``.
    """
    dt = problem.dt
    grid = control_grid(problem, dt)
    n = len(grid) - 1
    nl = horizon_periods
    t_ref = problem.t0 + dt * np.arange(n + nl + 1, dtype=float)
    p = reference(problem, t_ref) - zmp_shift(problem, t_ref)  # (n + nl + 1, 2)
    r = np.diff(p, axis=0)  # r[k] = r_{k+1}
    windows = sliding_window_view(r, nl, axis=0)  # (n + 1, 2, nl): window k = r_{k+1..k+nl}
    A, B, C = system.A, system.B, system.C
    x = initial_cart_state(problem)
    u = initial_jerk(problem)
    x_prev = np.linalg.solve(A, x - np.outer(B, u))
    X = np.vstack([C @ x - p[0], x - x_prev])
    jerk = np.empty((n, 2))
    for k in range(n):
        u = u + law(k, X, windows[k].T)
        jerk[k] = u
        x_new = A @ x + np.outer(B, u)
        X[0] = C @ x_new - p[k + 1]
        X[1:] = x_new - x
        x = x_new
    if not np.all(np.isfinite(jerk)):
        raise SolverError("preview", "the closed loop diverged (non-finite jerk)", {"jerk": jerk})
    return jerk_trajectory(problem, grid, jerk)


class PreviewPlanner(Planner):
    """ZMP preview control with integral action (Kajita 2003), DARE gains, both axes."""

    name = "preview"
    description = "preview control (Kajita 2003): DARE gains, jerk input, integral action"

    def __init__(self, **options: float) -> None:
        super().__init__()
        self.options = PreviewOptions(**options)

    def build_key(self, problem: PlanningProblem) -> tuple:
        """The period and options the preview gains depend on."""
        return (problem.omega, problem.dt, self.options.periods(problem.dt))

    def build(self, problem: PlanningProblem) -> PreviewGains:
        """The preview gains (DARE) of the problem's period."""
        return preview_gains(problem.omega, problem.dt, self.options)

    def solve(self, problem: PlanningProblem, built: PreviewGains) -> JerkTrajectory:
        """The COG jerk of preview control along the reference."""
        K, Gd = built.system.K, built.Gd
        return run_incremental(problem, built.system, built.horizon_periods,
                               lambda k, X, window: -K @ X - Gd @ window)
