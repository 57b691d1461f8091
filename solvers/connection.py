"""Eq (17) for one timing: the connection matrix Z, factored in band storage, its
right-hand side, the banded solve and the solution map.

Harada et al. 2004, Section V (used by :mod:`.analytic`). The reference ZMP is a spline
(eq 5); on every section the COG is the polynomial particular solution (eqs 8-9) plus a
homogeneous part (eq 7). The first section's ZMP is re-solved (degree 2, or degree 4 with the
ZMP velocity conditions of the paper's simulation) so that the new trajectory connects to the
current state with continuous COG position and velocity and ZMP position (and velocity). The
unknowns and the rows of eq (17), in the order used here::

    y = [A_0..A_n1 (first section's COG polynomial), P_1, Q_1, ..., P_m, Q_m, (b)]

    row  COG position at t0            eq (10)
    row  COG velocity at t0            eq (16)
    row  ZMP position at t0            eq (14)
    row  ZMP velocity at t0            (zmp_velocity_conditions)
    row  ZMP position at t1            eq (15)
    row  ZMP velocity at t1            (zmp_velocity_conditions)
    rows COG position, velocity continuity at t_1..t_{m-1}   eqs (11), (12)
    rows terminal: "position" x(tf) = final ZMP (eq 13); "dcm" x + x'/omega = final ZMP;
         "rest" x(tf) = final ZMP and x'(tf) = 0, with ``b`` the amplitude of a ZMP bump
         ``16 tau^2 (T - tau)^2 / T^4`` added to the final section (zero value and slope at
         both of its ends): the extra freedom is placed at the end of the plan, where the COG
         comes to rest, not at its start.

The homogeneous part uses ``P e^{omega(tau - T)} + Q e^{-omega tau}`` instead of
``V cosh + W sinh`` (same space, see :class:`~mpcpush.lipm.trajectory.ClosedFormCOG`), so every
matrix entry is bounded by 1 and omega. Z depends only on the section durations, omega and the
variant: it is LU-factored once in LAPACK band storage (``dgbtrf``) and every right-hand side
is one banded back-substitution (``dgbtrs``) for both axes at once: O(m).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from math import isfinite
from typing import Any

import numpy as np
from scipy.linalg import lapack

from mpcpush.errors import SolverError
from mpcpush.lipm.model import particular_to_zmp, zmp_to_particular
from mpcpush.lipm.spline import FloatArray

dgbtrs = lapack.dgbtrs
RCOND_MIN = 1e-14  # below this reciprocal condition number the connection is refused
StateRows = FloatArray | Sequence[FloatArray]
"""The state at t0 as four rows of one value per column (axis): COG position, COG velocity,
ZMP position, ZMP velocity; an array (4, columns) or four arrays (columns,)."""


def bump(duration: float) -> FloatArray:
    """ZMP coefficients of ``16 tau^2 (T - tau)^2 / T^4`` (peak 1 at mid-section), degree 4."""
    T = duration
    return np.array([0.0, 0.0, 16.0 / T**2, -32.0 / T**3, 16.0 / T**4])


@dataclass(frozen=True)
class ConnectionSystem:
    """Z of eq (17) for one timing, factored in band storage, and what a replan reuses.

    Attributes:
        durations: (m,) section durations [s]. omega: [1/s].
        first_degree: degree of the re-solved first-section ZMP (2 or 4).
        degree: degree ``D`` of the output polynomials. ref_degree: of the reference spline.
        terminal: terminal condition.
        kl, ku: band widths. lu, piv: ``dgbtrf`` factors. rcond: 1-norm reciprocal condition.
        triplets: rows, columns, values of Z's nonzeros.
        N: (D+1, D+1) ZMP -> COG particular coefficients (eqs 8-9).
        powers, dpowers: (m, D+1) ``T_j^i`` and ``i T_j^(i-1)``.
        section_ops: per section, reference coefficients -> COG particular coefficients,
            their end value and slope, terminal rows (:func:`section_operators`).
        bump_particular: (D+1,) COG particular coefficients of the ZMP bump (``rest``).
        completion: (2, D+1, size): the first section's COG polynomial (the first unknowns)
            and the bump's share of the last one, from the solution ``y`` of eq (17).
        memo: what :func:`~.analytic.connect` derives on demand: whether the timing was
            connected before (``"used"``), its :func:`solution_map` (``"map"``).
    """

    durations: FloatArray
    omega: float
    first_degree: int
    degree: int
    ref_degree: int
    terminal: str
    kl: int
    ku: int
    lu: FloatArray
    piv: np.ndarray
    rcond: float
    triplets: tuple[np.ndarray, np.ndarray, FloatArray]
    N: FloatArray
    powers: FloatArray
    dpowers: FloatArray
    section_ops: FloatArray
    bump_particular: FloatArray
    completion: FloatArray
    memo: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def size(self) -> int:
        """Number of unknowns."""
        return self.lu.shape[1]

    @property
    def sections(self) -> int:
        """Number of sections."""
        return len(self.durations)

    @property
    def homogeneous_rows(self) -> tuple[slice, slice]:
        """Where ``P_j`` and ``Q_j`` are in the unknowns ``y`` of eq (17)."""
        n1, end = self.first_degree + 1, self.first_degree + 1 + 2 * self.sections
        return slice(n1, end, 2), slice(n1 + 1, end, 2)

    def dense(self) -> FloatArray:
        """Z as a dense matrix (for inspection and the dense reference benchmark)."""
        Z = np.zeros((self.size, self.size))
        rows, cols, vals = self.triplets
        Z[rows, cols] = vals
        return Z


def section_operators(N: FloatArray, powers: FloatArray, dpowers: FloatArray, omega: float,
                      terminal: str, ref_degree: int) -> FloatArray:
    """Per section, one linear map from the reference ZMP coefficients ``a_j`` to everything
    the connection needs: the COG particular coefficients ``A_j`` (eqs 8-9), the particular
    polynomial's value and slope at the section end, and the terminal rows (used on the last
    section only): ``zf - x_p(T)`` and ``-x_p'(T)`` (rest), or the eq (13) / DCM residual.
    Shape ``(m, D + 1 + 2 + rows, ref_degree + 1)``. The first section's map is zero: its COG
    polynomial is unknown (solved for) and its end value and slope are in Z.
    """
    pN, dN = powers @ N, dpowers @ N
    if terminal == "position":
        term = [powers - pN]
    elif terminal == "dcm":
        term = [powers - pN - dN / omega]
    else:
        term = [powers - pN, -dN]
    m, D1 = len(powers), len(N)
    ops = np.empty((m, D1 + 2 + len(term), D1))
    ops[:, :D1] = N
    ops[:, D1] = pN
    ops[:, D1 + 1] = dN
    for k, t in enumerate(term):
        ops[:, D1 + 2 + k] = t
    ops = np.ascontiguousarray(ops[:, :, : ref_degree + 1])
    ops[0] = 0.0
    return ops


def connection_entries(T: FloatArray, w: float, n1: int, terminal: str, M1: FloatArray,
                       powers: FloatArray, dpowers: FloatArray, bp: FloatArray, E: FloatArray
                       ) -> tuple[np.ndarray, np.ndarray, FloatArray]:
    """The nonzeros of Z (eq 17) as ``rows, cols, vals`` (one entry per row and column).

    ``E = exp(-omega T)``, ``M1`` maps the first section's COG coefficients to its ZMP (eq 8),
    ``bp`` is the particular COG of the ZMP bump (``rest``). Exact zeros are left out.
    """
    m = len(T)
    cb = n1 + 1 + 2 * m  # column of the bump amplitude
    head: list[dict[int, float]] = [
        {0: 1.0, n1 + 1: E[0], n1 + 2: 1.0},  # (10)
        {1: 1.0, n1 + 1: w * E[0], n1 + 2: -w},  # (16)
        {k: M1[0, k] for k in range(n1 + 1)},  # (14)
    ]
    if n1 == 4:
        head.append({k: M1[1, k] for k in range(n1 + 1)})
    head.append(dict(enumerate(powers[0, : n1 + 1] @ M1)))  # (15): ZMP at t1 from the A^(1)
    if n1 == 4:
        head.append(dict(enumerate(dpowers[0, : n1 + 1] @ M1)))
    h, last = len(head), n1 + 1 + 2 * (m - 1)
    tail = h + 2 * (m - 1)  # first terminal row
    if terminal == "position":  # (13)
        term = [{last: 1.0, last + 1: E[-1]}]
    elif terminal == "dcm":
        term = [{last: 2.0}]
    elif terminal == "rest":
        term = [{last: 1.0, last + 1: E[-1], cb: powers[-1] @ bp},
                {last: w, last + 1: -w * E[-1], cb: dpowers[-1] @ bp}]
    else:
        raise ValueError(f"unknown terminal condition {terminal!r}")
    small = [(r, c, v) for r, d in [*enumerate(head), *enumerate(term, tail)] for c, v in d.items()]
    # (11), (12) at the inner knot t_{j+1}: P_j, Q_j of section j and P_{j+1}, Q_{j+1} of the next
    k = m - 1
    knot = np.empty((2, k, 4))  # position row, velocity row; columns P_j, Q_j, P_{j+1}, Q_{j+1}
    knot[0, :, 0], knot[0, :, 1], knot[0, :, 2], knot[0, :, 3] = 1.0, E[:-1], -E[1:], -1.0
    knot[1, :, 0], knot[1, :, 1], knot[1, :, 2], knot[1, :, 3] = w, -w * E[:-1], -w * E[1:], w
    knot_rows = h + 2 * np.arange(k)[:, None] + np.zeros(4, dtype=int)
    knot_cols = n1 + 1 + 2 * np.arange(k)[:, None] + np.arange(4)
    small += [(h, c, powers[0, c]) for c in range(n1 + 1)]  # the first section's end value
    small += [(h + 1, c, dpowers[0, c]) for c in range(1, n1 + 1)]  # and slope (knot t_1)
    if terminal == "rest":  # the bump moves the final section's start: last inner knot
        small += [(tail - 2, cb, -bp[0]), (tail - 1, cb, -bp[1])]
    r, c, v = zip(*small, strict=True)
    rows = np.concatenate([knot_rows.ravel(), knot_rows.ravel() + 1, r])
    cols = np.concatenate([knot_cols.ravel(), knot_cols.ravel(), c])
    vals = np.concatenate([knot[0].ravel(), knot[1].ravel(), v])
    keep = np.flatnonzero(vals)
    return rows[keep], cols[keep], vals[keep]


def build_connection(durations: FloatArray, omega: float, zmp_velocity_conditions: bool,
                     terminal: str, ref_degree: int = 3) -> ConnectionSystem:
    """Assemble and factor Z (eq 17) for ``durations`` (m >= 2 sections)."""
    T = np.asarray(durations, dtype=float)
    m, w = len(T), float(omega)
    if m < 2:
        raise ValueError("the connection needs at least two sections")
    n1 = 4 if zmp_velocity_conditions else 2
    rest = terminal == "rest"
    D = max(ref_degree, n1, 4 if rest else 0)
    E = np.exp(-w * T)
    M1 = particular_to_zmp(n1, w)
    N = zmp_to_particular(D, w)
    i = np.arange(D + 1)
    powers = T[:, None] ** i
    dpowers = np.zeros_like(powers)
    dpowers[:, 1:] = i[1:] * T[:, None] ** (i[1:] - 1)
    bz = np.zeros(D + 1)
    if rest:
        bz[:5] = bump(T[-1])
    bp = N @ bz

    rows, cols, vals = connection_entries(T, w, n1, terminal, M1, powers, dpowers, bp, E)
    n = int(rows.max()) + 1
    kl, ku = int(np.max(rows - cols)), int(np.max(cols - rows))
    ab = np.zeros((2 * kl + ku + 1, n))
    ab[kl + ku + rows - cols, cols] = vals  # one entry per (row, column)
    anorm = float(np.max(np.abs(ab[kl:]).sum(axis=0)))
    lu, piv, info = lapack.dgbtrf(ab, kl, ku)
    if info != 0:
        raise SolverError("analytic", f"Z (eq 17) is singular (dgbtrf info={info})",
                          {"durations": T, "omega": w})
    rcond, info = lapack.dgbcon(kl, ku, lu, piv, anorm)
    if info != 0 or rcond < RCOND_MIN:
        raise SolverError("analytic", f"Z (eq 17) is ill-conditioned (rcond={rcond:.2e}) for "
                          f"section durations {T.min():.3g}..{T.max():.3g} s", {"durations": T, "omega": w})
    completion = np.zeros((2, D + 1, n))
    completion[0, : n1 + 1, : n1 + 1] = np.eye(n1 + 1)  # the first unknowns are A^(1)
    if rest:
        completion[1, :, n - 1] = bp  # the last unknown is the bump amplitude
    return ConnectionSystem(T, w, n1, D, ref_degree, terminal, kl, ku, lu, piv, float(rcond),
                            (rows, cols, vals), N, powers, dpowers,
                            section_operators(N, powers, dpowers, w, terminal, ref_degree), bp,
                            completion)


def right_hand_side(Z: ConnectionSystem, coeffs: FloatArray, state: StateRows
                    ) -> tuple[FloatArray, FloatArray]:
    """``w`` of eq (17) (rows x columns) and the section products ``G``, for the reference
    coefficients ``coeffs`` (m, ref_degree + 1, columns).

    ``state`` (:data:`StateRows`) is at t0. The columns are the axes x and y; any number works (the
    :func:`solution_map` passes unit inputs). ``G = section_ops @ a`` (see
    :func:`section_operators`), all sections in one product.
    """
    a = coeffs
    ops = Z.section_ops
    if a.shape[1] != ops.shape[2]:  # a reference of another degree than the build's
        ops = zmp_ops_for_degree(Z, a.shape[1] - 1)
    G = ops @ a
    cols = a.shape[2]
    b = np.empty((Z.size, cols))  # C order: the knot rows are written 2 x 2 at a time
    D1 = Z.degree + 1  # rows of G before the section end value and slope
    if Z.first_degree == 4:
        b[:4] = state
        b[4:6] = a[1, :2]  # ZMP position and velocity at t1 (15)
        h = 6
    else:
        b[:3] = state[:3]
        b[3] = a[1, 0]  # (15)
        h = 4
    k = h + 2 * len(a) - 2
    # rows (11), (12) per inner knot: A_0, A_1 of the next section minus the end value and
    # slope of the previous particular polynomial (zero for the first: it is in Z)
    np.subtract(G[1:, :2], G[:-1, D1 : D1 + 2], out=b[h:k].reshape(-1, 2, cols))
    b[k:] = G[-1, D1 + 2 :]  # terminal rows
    return b, G


def zmp_ops_for_degree(Z: ConnectionSystem, degree: int) -> FloatArray:
    """Section operators for a reference of ``degree`` (<= the output degree)."""
    if degree > Z.degree:
        raise ValueError(f"reference degree {degree} > connection degree {Z.degree}")
    return section_operators(Z.N, Z.powers, Z.dpowers, Z.omega, Z.terminal, degree)


def solve_banded(Z: ConnectionSystem, b: FloatArray) -> FloatArray:
    """``y = Z^-1 b`` by ``dgbtrs`` with the cached factors (``y`` in Fortran order)."""
    y, info = dgbtrs(Z.lu, Z.kl, Z.ku, b, Z.piv)
    if info != 0 or not isfinite(y.sum()):
        raise SolverError("analytic", f"back-substitution failed (info={info}, non-finite "
                          "state or reference?)", {"rhs": b})
    return y


def complete_sections(Z: ConnectionSystem, y: FloatArray, G: FloatArray) -> FloatArray:
    """The COG particular coefficients of every section (m, D + 1, columns), in place in
    ``G``: the first section's are the first unknowns, the bump adds to the last section's."""
    ends = G[:: len(G) - 1, : Z.degree + 1]  # first and last section (m >= 2)
    np.add(ends, Z.completion @ y, out=ends)
    return G[:, : Z.degree + 1]


def solution_map(Z: ConnectionSystem) -> FloatArray:
    """The connection of :func:`~.analytic.connect_banded` as one matrix: for a fixed timing it
    is linear in the state and the reference coefficients.

    ``[particular; P; Q] = map @ [state; a]``, with ``a`` the reference coefficients
    (``m (ref_degree + 1)`` rows): the banded path run once on the unit inputs (one column
    each), so the map holds the same formulas; shape ``(m (D + 3), 4 + m (ref_degree + 1))``.
    """
    m, R = Z.sections, Z.ref_degree + 1
    unit = np.eye(4 + m * R)
    b, G = right_hand_side(Z, unit[4:].reshape(m, R, -1), unit[:4])
    y = solve_banded(Z, b)
    P, Q = Z.homogeneous_rows
    particular = complete_sections(Z, y, G)
    return np.concatenate([particular.reshape(m * (Z.degree + 1), -1), y[P], y[Q]])
