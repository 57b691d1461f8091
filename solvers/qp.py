"""Dense QPs with a fixed Hessian and constraint matrix, re-solved with new vectors.

``minimize 1/2 x' P x + q' x  subject to  lower <= G x <= upper``: :class:`FixedQP` takes ``P``
and ``G`` once (built with the planner) and each :meth:`FixedQP.solve` only changes ``q``,
``lower`` and ``upper``. Two solvers are called directly, set up once, in their own two-sided
form:

- ``daqp``: a ``daqp.Model`` (H factored once), vectors updated, solved from an empty active
  set every time (so a solution does not depend on the previous solves).
- ``osqp``: an ``osqp.OSQP`` set up once, vectors updated, warm-started from the previous
  solution or from the caller's guess (``initial``: lmpc passes the previous jerks shifted by
  one period).

Every other solver goes through qpsolvers (``G x <= h`` stacked as ``[G; -G] x <= [u; -l]``),
and so do daqp and osqp with ``direct=False``: how the tests cross-check the direct calls. A
failed solve raises :class:`~mpcpush.errors.SolverError` naming the solver and the check that
failed, carrying the QP (a :class:`qpsolvers.Problem`).
"""

from __future__ import annotations

import importlib.util
from ctypes import c_int
from math import isfinite
from typing import Any

import daqp
import numpy as np
import osqp
import qpsolvers
import scipy.sparse as sp

from mpcpush.errors import ScenarioError, SolverError
from mpcpush.lipm.spline import FloatArray

SUPPORTED: tuple[str, ...] = ("daqp", "quadprog", "osqp", "proxqp", "clarabel")
"""QP solvers the MPC backends accept, fastest first (measured on the lmpc QP; README)."""

INSTALL: dict[str, str] = {
    "osqp": "pip install osqp", "daqp": "pip install daqp", "proxqp": "pip install proxsuite",
    "clarabel": "pip install clarabel", "quadprog": "pip install quadprog",
}

SETTINGS: dict[str, dict[str, Any]] = {
    # eps 1e-8 on the residuals, checked every 5 iterations (default 25: the solve then runs
    # to the next multiple of 25, 50 iterations where 15 suffice when warm-started)
    "osqp": {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iter": 20000, "polishing": False,
             "check_termination": 5, "verbose": False},
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0},
    "clarabel": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    "daqp": {},
    "quadprog": {},
}
"""Accuracy settings per solver (the planners must agree to 1e-6 m; see the tests)."""

INFINITY = 1e20

SPARSE: tuple[str, ...] = ("clarabel",)
"""Solvers that take CSC matrices (given so, qpsolvers does not convert them at every solve)."""

DAQP_EXIT: dict[int, str] = {
    -1: "infeasible", -2: "cycling", -3: "unbounded", -4: "iteration limit",
    -5: "Hessian not positive definite", -6: "inconsistent initial working set",
    -7: "time limit",
}
"""daqp's failure exit flags (1: optimal, 2: optimal with soft constraints relaxed)."""


def available_qp_solvers() -> list[str]:
    """The supported QP solvers installed here, fastest first."""
    return [s for s in SUPPORTED if s in qpsolvers.available_solvers
            and (s != "osqp" or importlib.util.find_spec("osqp") is not None)]


def check_solver(option: str, solver: str | None) -> str:
    """``solver`` validated (``None``: the fastest available), or a ScenarioError naming it."""
    if solver is None:
        avail = available_qp_solvers()
        if not avail:
            raise ScenarioError(option, None, f"no QP solver installed; install one of: "
                                f"{', '.join(INSTALL[s] for s in SUPPORTED)}")
        return avail[0]
    if solver not in SUPPORTED:
        raise ScenarioError(option, solver, f"unknown QP solver; known: {', '.join(SUPPORTED)}")
    if solver not in available_qp_solvers():
        raise ScenarioError(option, solver, f"QP solver not installed ({INSTALL[solver]})")
    return solver


class FixedQP:
    """A QP whose ``P`` (n, n) and ``G`` (m, n) are fixed; ``G`` may be ``None`` (no constraints).

    ``direct=False`` solves through qpsolvers even with daqp or osqp (cross-checks).
    """

    def __init__(self, P: FloatArray, G: FloatArray | None, solver: str, direct: bool = True) -> None:
        self.P = np.asarray(P, dtype=float)
        self.G = None if G is None or len(G) == 0 else np.asarray(G, dtype=float)
        self.solver = solver
        self.n = self.P.shape[0]
        m = 0 if self.G is None else self.G.shape[0]
        self._unbounded = (np.full(m, -INFINITY), np.full(m, INFINITY))
        G_ = self.G if self.G is not None else np.zeros((0, self.n))
        self._daqp: Any = None
        self._osqp: Any = None
        self._osqp_raw: Any = None
        if direct and solver == "daqp" and self.G is not None:
            self._sense = np.zeros(m, dtype=c_int)  # every row an inequality, inactive
            self._daqp = daqp.Model()
            self._daqp.setup(self.P, np.zeros(self.n), G_, self._unbounded[1], self._unbounded[0],
                             self._sense)
        elif direct and solver == "osqp":
            self._osqp = osqp.OSQP()
            self._osqp.setup(sp.triu(sp.csc_matrix(self.P), format="csc"), np.zeros(self.n),
                             sp.csc_matrix(G_), *self._unbounded, **SETTINGS["osqp"])
            # the compiled solver behind the wrapper: its update and solve are the wrapper's
            # without a per-call lookup of OSQP_INFTY and the namespace of every info field
            # it builds (28 us of a 45 us warm solve, bench/planners.py); bounds are clipped
            # to +-INFINITY here, as the wrapper would clip them to its larger infinity
            self._osqp_raw = getattr(self._osqp, "_solver", None)
        self._GG = None if self.G is None else np.vstack([self.G, -self.G])
        self._P: Any = self.P
        if solver in SPARSE:
            self._P = sp.csc_matrix(self.P)
            self._GG = None if self._GG is None else sp.csc_matrix(self._GG)

    def problem(self, q: FloatArray, lower: FloatArray | None = None,
                upper: FloatArray | None = None) -> qpsolvers.Problem:
        """The qpsolvers form of the QP with vectors ``q, lower, upper`` (what a SolverError
        carries); missing bounds are unbounded."""
        if self._GG is None:
            return qpsolvers.Problem(self._P, q)
        lo = self._unbounded[0] if lower is None else np.maximum(lower, -INFINITY)
        hi = self._unbounded[1] if upper is None else np.minimum(upper, INFINITY)
        return qpsolvers.Problem(self._P, q, self._GG, np.concatenate([hi, -lo]))

    def solve(self, q: FloatArray, lower: FloatArray | None = None, upper: FloatArray | None = None,
              initial: FloatArray | None = None) -> FloatArray:
        """The minimiser ``x`` (n,); raises SolverError if infeasible or not solved.

        ``initial`` is a guess of ``x`` (osqp is warm-started from it; the other solvers
        ignore it). Missing bounds are unbounded.
        """
        lo = self._unbounded[0] if lower is None else lower
        hi = self._unbounded[1] if upper is None else upper
        model = self._daqp
        if model is not None:  # daqp takes infinite bounds and rejects empty ones itself
            if model.update(None, q, None, hi, lo, self._sense) >= 0:  # f, bounds, no active set
                x, _, exitflag, _ = model.solve()
                if exitflag >= 1 and isfinite(x.sum()):
                    return x  # the real-time path: one update, one solve, one check
            x, reason = self._solve_daqp(q, lo, hi)
        else:
            lo, hi = np.maximum(lo, -INFINITY), np.minimum(hi, INFINITY)
            if self.G is not None and (lo > hi).any():
                x, reason = None, self._empty_bounds(lo, hi)
            elif self._osqp is not None:
                x, reason = self._solve_osqp(q, lo, hi, initial)
            else:
                x, reason = self._solve_qpsolvers(q, lo, hi)
        if x is None:
            raise SolverError(self.solver, reason, self.problem(q, lo, hi))
        if not isfinite(x.sum()):
            raise SolverError(self.solver, "non-finite solution", self.problem(q, lo, hi))
        return x

    @staticmethod
    def _empty_bounds(lo: FloatArray, hi: FloatArray) -> str:
        k = int(np.argmax(lo - hi))
        return f"empty bounds at constraint row {k}: {lo[k]:.6g} > {hi[k]:.6g}"

    def _solve_daqp(self, q: FloatArray, lo: FloatArray, hi: FloatArray
                    ) -> tuple[FloatArray | None, str]:
        """daqp's solve again, its failure named (or the non-finite solution returned)."""
        model = self._daqp
        if model.update(f=q, bupper=hi, blower=lo, sense=self._sense) < 0:
            if (lo > hi).any():
                return None, self._empty_bounds(lo, hi)
            return None, "bounds rejected (infinite lower or upper bound of a row)"
        x, _, exitflag, _ = model.solve()
        if exitflag < 1:
            return None, f"exitflag {exitflag} ({DAQP_EXIT.get(exitflag, 'failed')})"
        return x, ""

    def _solve_osqp(self, q: FloatArray, lo: FloatArray, hi: FloatArray,
                    initial: FloatArray | None) -> tuple[FloatArray | None, str]:
        raw = self._osqp_raw
        if raw is None:  # another osqp version: the public wrapper, same computation
            self._osqp.update(q=q, l=lo, u=hi)
            if initial is not None:
                self._osqp.warm_start(x=initial)
            res = self._osqp.solve(raise_error=False)
            status, x = res.info.status, res.x
        else:
            raw.update_data_vec(q=q, l=lo, u=hi)
            if initial is not None:
                raw.warm_start(initial, None)
            raw.solve()
            status, x = raw.info.status, raw.solution.x
        if status != "solved":
            return None, f"status {status!r}"
        return x, ""

    def _solve_qpsolvers(self, q: FloatArray, lo: FloatArray, hi: FloatArray
                         ) -> tuple[FloatArray | None, str]:
        prob = self.problem(q, lo, hi)
        try:
            sol = qpsolvers.solve_problem(prob, solver=self.solver, **SETTINGS[self.solver])
        except Exception as exc:  # solvers raise their own types (quadprog ValueError, ...)
            return None, f"{type(exc).__name__}: {exc}"
        if not sol.found:
            return None, "no solution found (infeasible or failed)"
        return sol.x, ""
