"""Preview control posed as a receding-horizon QP (validation twin of :mod:`.preview`).

At every control period the ``preview`` cost on the augmented incremental system
(``X = [e, dx]``, input ``du``, Kajita 2003) is minimised over the ``N_L`` periods of the
preview window, the reference being held after the window, through qpsolvers::

    min_dU  sum_{i=1}^{N_L-1} X_i' Q X_i + X_{N_L}' Pt X_{N_L} + R sum_i du_i^2
    X = Phi X_0 + Gamma dU - Gamma_r r        (condensed, :func:`~.condensed.lift`)

With the DARE solution ``Pt`` as terminal cost the tail of the infinite-horizon cost is exact,
so the first ``du`` of this QP equals the preview law: both planners agree to solver
accuracy (1e-6 m in the tests). ``H`` and the maps from ``(X_0, r)`` to the gradient are
built once per ``(omega, dt, N_L)``; each period solves one QP per axis with a new ``q``.
It is ``N_L`` variables per QP, so it is much slower than ``preview``: use it to check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.lipm.spline import FloatArray
from mpcpush.lipm.trajectory import JerkTrajectory
from mpcpush.planning.interface import PlanningProblem
from mpcpush.planning.planner import Planner

from .condensed import lift
from .preview import AugmentedSystem, PreviewOptions, augmented_system, run_incremental
from .qp import FixedQP, check_solver

ACCURATE_SOLVERS: tuple[str, ...] = ("quadprog",)
"""Solvers that reach 1e-6 m on this QP: its Hessian has cond ~ 4e8 (dt = 20 ms) to 7e9
(5 ms) with Kajita's R = 1e-6. Measured: daqp returns wrong minimisers on some gradients,
osqp and proxqp do not converge, qpsolvers hands clarabel's unconstrained QPs to lsqr."""


@dataclass(frozen=True)
class PreviewQP:
    """The condensed preview QP for one ``(omega, dt, N_L)``: ``q = Fx X_0 + Fr r_window``."""

    system: AugmentedSystem
    H: FloatArray  # (N_L, N_L)
    Fx: FloatArray  # (N_L, 4)
    Fr: FloatArray  # (N_L, N_L)
    qp: FixedQP


def build_preview_qp(omega: float, dt: float, options: PreviewOptions, solver: str) -> PreviewQP:
    """Condense the augmented system over the window and weight it (terminal cost = DARE)."""
    s = augmented_system(omega, dt, options)
    n = options.periods(dt)
    Phi, Gamma = lift(s.At, s.Bt, n)
    _, Gamma_r = lift(s.At, -s.It, n)
    Phi = Phi.reshape(4 * n, 4)
    Gamma = Gamma.reshape(4 * n, n)
    Gamma_r = Gamma_r.reshape(4 * n, n)
    W = np.empty_like(Gamma)  # Qbar @ Gamma, Qbar = diag(Q, ..., Q, Pt)
    for i in range(n):
        Qi = s.P if i == n - 1 else s.Q
        W[4 * i : 4 * i + 4] = Qi @ Gamma[4 * i : 4 * i + 4]
    H = 2.0 * (Gamma.T @ W + s.R * np.eye(n))
    H = 0.5 * (H + H.T)
    return PreviewQP(s, H, 2.0 * W.T @ Phi, 2.0 * W.T @ Gamma_r, FixedQP(H, None, solver))


class PreviewQPPlanner(Planner):
    """Kajita's preview cost as a receding-horizon QP through qpsolvers (no constraints)."""

    name = "preview-qp"
    description = "preview cost as a receding-horizon QP (qpsolvers), equals preview"

    def __init__(self, solver: str | None = None, **options: float) -> None:
        super().__init__()
        self.options = PreviewOptions(**options)
        self.solver = check_solver("solver", solver or ACCURATE_SOLVERS[0])
        if self.solver not in ACCURATE_SOLVERS:
            raise ScenarioError("solver", solver, f"preview-qp's unconstrained QP is ill-conditioned "
                                f"(cond(H) ~ 1e8-1e10); use one of {list(ACCURATE_SOLVERS)} "
                                "(lmpc takes every QP solver)")

    def build_key(self, problem: PlanningProblem) -> tuple:
        """The timing and options the preview QP depends on."""
        return (problem.omega, problem.dt, self.options.periods(problem.dt))

    def build(self, problem: PlanningProblem) -> PreviewQP:
        """The preview QP of the problem's timing."""
        return build_preview_qp(problem.omega, problem.dt, self.options, self.solver)

    def solve(self, problem: PlanningProblem, built: PreviewQP) -> JerkTrajectory:
        """The COG jerk of the receding-horizon preview QP."""
        def law(k: int, X: FloatArray, window: FloatArray) -> FloatArray:
            q = built.Fx @ X + built.Fr @ window  # (N_L, 2): one gradient per axis
            return np.array([built.qp.solve(q[:, 0])[0], built.qp.solve(q[:, 1])[0]])

        return run_incremental(problem, built.system, len(built.H), law)
