"""MPC as a casadi ``Opti`` program, with the hand force of eq (1) as a parameter.

The same receding horizon, cost and constraint points as :mod:`.lmpc` (Wieber 2006), written
in multiple-shooting form: the COG states of each period are decision variables tied by the
cart-table dynamics (:func:`~.condensed.cart_table`), and the ZMP is eq (1)::

    zmp = c - c''/omega^2 + shift,   shift = -(z_H / (M g)) f_H   (Harada et al. 2004, eq 1)

with ``shift`` a parameter at every tracking and constraint point (zero without
``problem.hand_force``; the force expected there when it is a profile), so a measured force
can be fed to each solve without rebuilding. The program is built once per ``(omega, dt)``; each
step sets the parameters (state, references, boxes, shift) and warm-starts from the previous
solution. The solver is ipopt (shipped in the casadi wheel).
With the force known and horizontal the program is a QP, so ``nmpc`` reproduces ``lmpc``
(1e-4 m in the tests); the formulation is the place for nonlinear terms (COG height, hand
position) that a QP cannot carry.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from mpcpush.errors import ScenarioError, SolverError
from mpcpush.lipm.spline import FloatArray
from mpcpush.lipm.trajectory import JerkTrajectory
from mpcpush.planning.interface import PlanningProblem
from mpcpush.planning.planner import Planner

from .condensed import cart_table, zmp_row
from .lmpc import MPCLayout, MPCOptions, StepVectors, mpc_layout, mpc_matrices, receding_horizon

NLP_SOLVERS: dict[str, tuple[str, dict[str, Any]]] = {
    "ipopt": ("ipopt", {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                        "ipopt.tol": 1e-10, "ipopt.acceptable_tol": 1e-9}),
}
"""casadi solvers measured on this program: ipopt 9 ms per step; sqpmethod over qpOASES was
slower (16 ms) and prints a banner per build, so it is not offered."""


@dataclass
class OptiProgram:
    """The Opti program of one layout: decision variables, parameters and the solver."""

    opti: ca.Opti
    X: list[Any]  # per axis (3, N + 1) COG states at the period starts
    U: list[Any]  # per axis (N,) jerks
    x0: Any  # (3, 2)
    zref: Any  # (N + 1, 2): tracking references, then the terminal DCM reference
    lo: Any  # (P, 2)
    hi: Any  # (P, 2)
    shift: Any  # (N + 1, 2) eq (1) at the tracking points, then the terminal one
    box_shift: Any  # (P, 2) eq (1) at the constraint points
    warm: tuple[FloatArray, ...] | None = None


def build_program(lay: MPCLayout, options: MPCOptions, solver: str) -> OptiProgram:
    """Multiple-shooting form of the lmpc QP (module docstring)."""
    opti = ca.Opti()
    N, T, w = lay.N, lay.period, lay.omega
    A, B = cart_table(T)
    C = zmp_row(w)
    x0, zref = opti.parameter(3, 2), opti.parameter(N + 1, 2)
    P = len(lay.constrained.times)
    lo, hi = opti.parameter(P, 2), opti.parameter(P, 2)
    shift, box_shift = opti.parameter(N + 1, 2), opti.parameter(P, 2)
    pts = [(round((t - s) / T), s) for t, s in _split(lay.constrained.times, T)]
    cost = ca.MX(0)
    Xs, Us = [], []
    for d in range(2):
        X, U = opti.variable(3, N + 1), opti.variable(N)
        opti.subject_to(X[:, 0] == x0[:, d])
        for k in range(N):
            opti.subject_to(X[:, k + 1] == ca.mtimes(ca.DM(A), X[:, k]) + ca.DM(B) * U[k])
        z = [ca.dot(ca.DM(C), X[:, k + 1]) + shift[k, d] for k in range(N)]
        cost += options.zmp_weight / 2 * ca.sumsqr(ca.vertcat(*z) - zref[:N, d])
        cost += options.jerk_weight / 2 * ca.sumsqr(U)
        dcm = X[0, N] + X[1, N] / w  # at rest under the hand force the COG is at zref - shift
        cost += options.terminal_weight / 2 * (dcm + shift[N, d] - zref[N, d]) ** 2
        zc = []
        for p, (k, s) in enumerate(pts):
            As, Bs = cart_table(s)
            zc.append(ca.dot(ca.DM(C @ As), X[:, k]) + float(C @ Bs) * U[k] + box_shift[p, d])
        opti.subject_to(opti.bounded(lo[:, d], ca.vertcat(*zc), hi[:, d]))
        Xs.append(X)
        Us.append(U)
    opti.minimize(cost)
    plugin, opts = NLP_SOLVERS[solver]
    opti.solver(plugin, opts)
    return OptiProgram(opti, Xs, Us, x0, zref, lo, hi, shift, box_shift)


def _split(times: FloatArray, T: float) -> list[tuple[float, float]]:
    """Each constraint time as ``(t, s)`` with ``s`` in ``(0, T]`` into its period."""
    k = np.ceil(times / T - 1e-9) - 1
    return [(float(t), float(t - kk * T)) for t, kk in zip(times, k, strict=True)]


class NonlinearMPCPlanner(Planner):
    """The lmpc problem in casadi Opti (multiple shooting) with the eq (1) hand-force shift."""

    name = "nmpc"
    description = "casadi Opti MPC (ipopt), hand force of eq (1) as a parameter"

    def __init__(self, solver: str = "ipopt", **options: Any) -> None:
        super().__init__()
        self.options = MPCOptions(**options)
        if solver not in NLP_SOLVERS:
            raise ScenarioError("solver", solver, f"unknown nmpc solver; known: {', '.join(NLP_SOLVERS)}")
        self.solver = solver

    def build_key(self, problem: PlanningProblem) -> tuple:
        """The timing and options the NLP depends on."""
        return (problem.omega, problem.dt)

    def build(self, problem: PlanningProblem) -> tuple[Any, OptiProgram]:
        """The CasADi NLP of the problem's timing."""
        lay = mpc_layout(problem.omega, problem.dt, self.options)
        return mpc_matrices(lay, self.options), build_program(lay, self.options, self.solver)

    def solve(self, problem: PlanningProblem, built: tuple[Any, OptiProgram]) -> JerkTrajectory:
        """The COG jerk of the receding-horizon NLP, period after period."""
        m, prog = built
        opti = prog.opti

        def step(k: int, vec: StepVectors, x: FloatArray) -> FloatArray:
            values = {"x0": x, "zref": vec.refs[k], "lo": vec.boxes[k, :, :, 0],
                      "hi": vec.boxes[k, :, :, 1], "shift": vec.shifts[k],
                      "box_shift": vec.box_shifts[k]}
            for name, val in values.items():
                opti.set_value(getattr(prog, name), val)
            if prog.warm is not None:
                for var, val in zip(prog.X + prog.U, prog.warm, strict=True):
                    opti.set_initial(var, val)
            try:
                sol = opti.solve()
            except RuntimeError as exc:
                status = opti.stats().get("return_status", str(exc))
                raise SolverError(self.solver, f"t={vec.grid[k]:.3f} s: {status}", values) from None
            prog.warm = tuple(np.asarray(sol.value(v)) for v in prog.X + prog.U)
            return np.concatenate([np.atleast_1d(sol.value(u)) for u in prog.U])

        return receding_horizon(problem, m, step)
