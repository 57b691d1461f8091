"""The analytic COG planner: closed-form LIPM sections connected to the current state.

Harada et al. 2004, eqs 5-17. A replan (Section V) solves eq (17) for the new reference and
state (:mod:`.connection`: Z assembled and factored once per timing) and returns the
closed-form COG of every section (:class:`~mpcpush.lipm.trajectory.ClosedFormCOG`). A hand force
(eq 1, constant or a profile per section) enters the ZMP spline itself: the pendulum follows the
virtual ZMP, the reference minus the force's shift, so the COG stays in closed form and the
connection conditions (eqs 10-17) hold for the pendulum's ZMP
(:meth:`~mpcpush.planning.interface.PlanningProblem.virtual_zmp_reference`).

For a fixed timing the whole connection is linear in the state and the reference
coefficients. The first connection of a timing is banded (:func:`connect_banded`: O(m), a
dozen numpy and LAPACK calls whose fixed overhead dominates short plans). When a timing of at
most :data:`MAP_SECTIONS` sections is connected again (a push cycle replanned with the same
durations), its linear map is computed once (:func:`~.connection.solution_map`) and each
replan is one matrix product (:func:`connect_mapped`): for short plans that O(m^2) product
beats the banded path (``bench/replan.py``).
"""

from __future__ import annotations

from math import isfinite

import numpy as np

from mpcpush.errors import ScenarioError, SolverError
from mpcpush.lipm.spline import FloatArray, PiecewisePolynomial, taylor_shift
from mpcpush.lipm.trajectory import ClosedFormCOG
from mpcpush.planning.interface import PlanningProblem
from mpcpush.planning.planner import Planner, durations_key

from .connection import (
    ConnectionSystem,
    StateRows,
    build_connection,
    complete_sections,
    right_hand_side,
    solution_map,
    solve_banded,
)

MAP_SECTIONS = 48
"""Timings of at most this many sections (23 steps) are connected by their precomputed
:func:`solution_map` from their second connection on; longer ones, where its O(m^2) product
costs more than the banded solve, always by the banded path. Crossover measured in
``bench/replan.py``."""


def prepare_reference(ref: PiecewisePolynomial, min_first_section: float) -> PiecewisePolynomial:
    """The reference as the connection uses it: at least two sections, the first not too short.

    A first section shorter than ``min_first_section`` [s] (a replan just before a knot) is
    merged into the next one, since the re-solved first section absorbs the whole state error
    and a short one makes that correction large. A single section is cut in two.
    """
    if ref.sections >= 2 and ref.knots[1] - ref.knots[0] < min_first_section:
        keep = np.ones(ref.sections + 1, dtype=bool)
        keep[1] = False
        ref = PiecewisePolynomial(ref.knots[keep], np.delete(ref.coeffs, 0, axis=0))
    if ref.sections >= 2:
        return ref
    half = 0.5 * (ref.t0 + ref.tf)
    second = taylor_shift(ref.coeffs[0], half - ref.t0)
    return PiecewisePolynomial(np.array([ref.t0, half, ref.tf]), np.stack([ref.coeffs[0], second]))


class AnalyticPlanner(Planner):
    """Closed-form LIPM COG connected to the current state (Harada et al. 2004, eqs 5-17).

    Args:
        min_first_section: a re-solved first section shorter than this [s] is merged with the
            next section (default 0.05 s; 0 disables merging).
        map_sections: timings of at most this many sections are connected by their solution
            map from their second connection on (default :data:`MAP_SECTIONS`; 0: always
            banded, the results bit for bit those of the banded solve).
    """

    name = "analytic"
    description = "closed-form COG (eqs 5-17), banded connection solve or its precomputed map"

    def __init__(self, min_first_section: float = 0.05, map_sections: int = MAP_SECTIONS) -> None:
        super().__init__()
        if not (np.isfinite(min_first_section) and min_first_section >= 0.0):
            raise ScenarioError("min_first_section", min_first_section, "must be >= 0 s")
        if isinstance(map_sections, bool) or not isinstance(map_sections, int) or map_sections < 0:
            raise ScenarioError("map_sections", map_sections, "expected an integer >= 0")
        self.min_first_section = float(min_first_section)
        self.map_sections = map_sections
        self._last: tuple[PlanningProblem, PiecewisePolynomial, tuple] | None = None

    def _prepared(self, problem: PlanningProblem) -> tuple[PiecewisePolynomial, tuple]:
        """The reference the connection uses (:func:`prepare_reference`) and the build key,
        kept for the last problem: ``build_key`` and ``solve`` of one planning call share them."""
        last = self._last
        if last is not None and last[0] is problem:
            return last[1], last[2]
        ref = problem.virtual_zmp_reference()  # the reference itself without a hand force
        knots = ref.knots
        if len(knots) < 3 or knots[1] - knots[0] < self.min_first_section:  # else: used as is
            ref = prepare_reference(ref, self.min_first_section)
        key = (durations_key(ref.knots), problem.omega, problem.zmp_velocity_conditions,
               problem.terminal, ref.degree)
        self._last = (problem, ref, key)
        return ref, key

    def reference(self, problem: PlanningProblem) -> PiecewisePolynomial:
        """The ZMP spline the connection follows: the virtual ZMP reference (eq 1's shift of
        ``problem.hand_force`` taken out, section by section), prepared (:func:`prepare_reference`)."""
        return self._prepared(problem)[0]

    def build_key(self, problem: PlanningProblem) -> tuple:
        """The section durations and the options the connection matrix depends on."""
        return self._prepared(problem)[1]

    def build(self, problem: PlanningProblem) -> ConnectionSystem:
        """The connection matrix of eq (17) for the reference's sections, factored."""
        ref = self.reference(problem)
        return build_connection(ref.durations, problem.omega, problem.zmp_velocity_conditions,
                                problem.terminal, ref.degree)

    def solve(self, problem: PlanningProblem, built: ConnectionSystem) -> ClosedFormCOG:
        """The closed-form COG of every section from the problem's state and reference (eq 17)."""
        s = problem.initial
        return connect(built, self.reference(problem), (s.com, s.com_vel, s.zmp, s.zmp_vel),
                       self.map_sections)


def _spline(knots: FloatArray, coeffs: FloatArray) -> PiecewisePolynomial:
    """A :class:`PiecewisePolynomial` from validated arrays, bypassing its checks (hot path)."""
    obj = object.__new__(PiecewisePolynomial)
    obj.__dict__.update(knots=knots, coeffs=coeffs)
    return obj


def _closed_form(omega: float, knots: FloatArray, P: FloatArray, Q: FloatArray,
                 particular: FloatArray) -> ClosedFormCOG:
    """A :class:`ClosedFormCOG` from validated parts, bypassing the dataclass ``__init__``."""
    obj = object.__new__(ClosedFormCOG)
    obj.__dict__.update(omega=omega, knots=knots, P=P, Q=Q, particular=_spline(knots, particular))
    return obj


def trajectory_from_solution(Z: ConnectionSystem, knots: FloatArray, y: FloatArray,
                             G: FloatArray) -> ClosedFormCOG:
    """The COG of eq (7) on every section from the unknowns ``y`` of eq (17) and the section
    products ``G`` of :func:`right_hand_side` (consumed: they become the particular spline)."""
    P, Q = Z.homogeneous_rows
    return _closed_form(Z.omega, knots, y[P], y[Q], complete_sections(Z, y, G))


def connect_banded(Z: ConnectionSystem, ref: PiecewisePolynomial, state: StateRows
                   ) -> ClosedFormCOG:
    """Solve eq (17) for both axes: the COG that follows ``ref`` from ``state`` at t0, O(m).

    ``state`` (:data:`StateRows`) at t0. One batched product for the right-hand side, one
    banded back-substitution with two columns (x and y), the first and last sections
    completed, the closed-form trajectory.
    """
    b, G = right_hand_side(Z, ref.coeffs, state)
    return trajectory_from_solution(Z, ref.knots, solve_banded(Z, b), G)


def connect_mapped(Z: ConnectionSystem, W: FloatArray, ref: PiecewisePolynomial,
                   state: StateRows) -> ClosedFormCOG:
    """:func:`connect_banded` by the :func:`solution_map` ``W`` of ``Z``: one product (equal
    to rounding: the sums run in another order)."""
    u = np.empty((W.shape[1], 2))
    u[:4] = state
    u[4:] = ref.coeffs.reshape(-1, 2)
    Y = W @ u
    if not isfinite(Y.sum()):
        raise SolverError("analytic", "non-finite connection (non-finite state?)", {"input": u})
    m, D1 = Z.sections, Z.degree + 1
    p = m * D1
    return _closed_form(Z.omega, ref.knots, Y[p : p + m], Y[p + m :], Y[:p].reshape(m, D1, 2))


def connect(Z: ConnectionSystem, ref: PiecewisePolynomial, state: StateRows,
            map_sections: int = MAP_SECTIONS) -> ClosedFormCOG:
    """The real-time core of a replan: the COG that follows ``ref`` from ``state`` at t0.

    The first connection of a timing is banded (:func:`connect_banded`: a new timing pays no
    more than its factorisation); from the second on, a timing of at most ``map_sections``
    sections is connected by its :func:`solution_map`, computed then.
    """
    memo = Z.memo
    if Z.sections <= map_sections and ref.coeffs.shape[1] == Z.ref_degree + 1:
        W = memo.get("map")
        if W is None and memo.get("used"):
            W = memo["map"] = solution_map(Z)
        if W is not None:
            return connect_mapped(Z, W, ref, state)
    memo["used"] = True
    return connect_banded(Z, ref, state)
