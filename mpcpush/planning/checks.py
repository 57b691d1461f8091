"""Checks of a plan before it is returned: a plan that fails one is an error, not a result.

:func:`check_plan` runs, in this order, on the sampled :class:`~mpcpush.planning.interface.Plan` and
its trajectory:

- ``finite``: every array finite;
- ``conditioning``: (closed-form pieces, eq 7) the rounding error that the sum of the
  homogeneous and particular terms can carry, ``eps * sum |terms|``, within tolerance: an
  ill-posed timing (a section far shorter than ``1 / omega``) sums huge terms that cancel;
- ``magnitude``: COG and ZMP within the box of the inputs (initial states, reference ZMP)
  enlarged by ``MAGNITUDE_FACTOR`` times its size (a blow-up, not a walk, beyond);
- ``lipm``: the LIPM identity, eq (6) ``zmp = x_G - x_G_ddot / omega^2``, between the returned
  ZMP and the COG, and (closed-form pieces) the ZMP spline the planner solved for;
- ``continuity``: COG, COG velocity, ZMP and (where the planner imposes it) ZMP velocity
  continuous at every knot and connection, and equal to each problem's initial state at its
  start (the COG velocity jumps by the kick at a disturbance);
- ``terminal``: the final state meets the last problem's terminal condition (exactly for the
  closed form, within ``TRACKING_TERMINAL_M`` for the receding-horizon planners, which hold
  the reference after ``tf`` and reach it only asymptotically).

A failed check raises ``SolverError(planner, "check NAME failed: ...")``. They cost a few
evaluations per knot and one pass over the samples: they run in ``plan()``, never in the
real-time ``Planner.trajectory``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from mpcpush.errors import SolverError
from mpcpush.lipm.model import dcm, zmp_from_cog
from mpcpush.lipm.trajectory import ClosedFormCOG, ConnectedTrajectory, Trajectory
from mpcpush.planning.interface import Plan, PlanningProblem

EPS = float(np.finfo(float).eps)
TOL_M = 1e-6
"""Absolute tolerance of the identity, continuity and conditioning checks [m] (1 um), plus
``TOL_REL`` times the size of the plan's box."""
TOL_REL = 1e-9
"""Relative part of the tolerances (rounding at positions far from the origin)."""
TRACKING_TERMINAL_M = 1e-2
"""Terminal tolerance of the receding-horizon planners [m] (compare's 1 cm rest bound)."""
MAGNITUDE_FACTOR = 100.0
"""How far beyond the inputs' box a plan may go, in multiples of the box's size [-]."""


def _fail(plan: Plan, name: str, detail: str, data: Any = None) -> SolverError:
    return SolverError(plan.planner, f"check {name} failed: {detail}", data)


def _pieces(traj: Trajectory) -> list[Trajectory]:
    return list(traj.pieces) if isinstance(traj, ConnectedTrajectory) else [traj]


def check_plan(plan: Plan, problems: Sequence[PlanningProblem],
               kicks: Sequence[tuple[float, Any]] = ()) -> None:
    """Run every check on ``plan``, solved from ``problems`` (the first plan, then one per
    replan or disturbance, in time order); ``kicks`` are the ``(t, com_vel_delta)`` of the
    disturbances. Raises SolverError naming the first failed check."""
    w = plan.omega
    box_lo, box_hi, size = _input_box(problems, w)
    tol = TOL_M + TOL_REL * (size + float(np.max(np.abs([box_lo, box_hi]))))
    pieces = _pieces(plan.trajectory)
    starts = [p.t0 for p in pieces]
    _check_finite(plan)
    _check_conditioning(plan, pieces, tol)  # the cause first, then its symptoms
    _check_magnitude(plan, box_lo, box_hi, size)
    _check_lipm(plan, pieces, starts, tol)
    _check_continuity(plan, pieces, problems, kicks, tol)
    _check_terminal(plan, pieces[-1], problems[-1], tol)


def _input_box(problems: Sequence[PlanningProblem], w: float) -> tuple[Any, Any, float]:
    """Lower and upper corners of the inputs' points and the box's size [m], which includes
    the distance ``|v| / omega`` the initial velocities carry the COG."""
    pts = []
    reach = 0.0
    for pr in problems:
        s = pr.initial
        pts += [s.com, s.zmp]
        ref = pr.zmp_reference
        pts.append(ref(ref.knots))
        reach = max(reach, float(np.max(np.abs(s.com_vel))) / w,
                    float(np.max(np.abs(s.zmp_vel))) / w)
    allp = np.vstack([np.reshape(p, (-1, 2)) for p in pts])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    return lo, hi, float(np.max(hi - lo)) + reach + 1.0


def _check_finite(plan: Plan) -> None:
    for name, arr in plan.arrays().items():
        bad = ~np.isfinite(arr)
        if bad.any():
            raise _fail(plan, "finite", f"{name} has {int(bad.sum())} non-finite values")


def _check_magnitude(plan: Plan, lo: Any, hi: Any, size: float) -> None:
    margin = MAGNITUDE_FACTOR * size
    for name in ("com", "zmp"):
        arr = getattr(plan, name)
        out = np.maximum(lo - margin - arr, arr - hi - margin).max(axis=1)
        if (out > 0).any():
            k = int(np.argmax(out))
            raise _fail(plan, "magnitude", f"{name} reaches {np.round(arr[k], 3).tolist()} m at "
                        f"t = {plan.t[k]:.3f} s, beyond {MAGNITUDE_FACTOR:g} x the {size:.3g} m of "
                        "the inputs")


def _check_lipm(plan: Plan, pieces: list[Trajectory], starts: list[float], tol: float) -> None:
    """Eq (6) on the returned arrays, and against the planned ZMP spline of closed-form pieces."""
    w = plan.omega
    err = np.abs(zmp_from_cog(plan.com, plan.com_acc, w) - plan.zmp).max()
    if err > tol:
        raise _fail(plan, "lipm", f"|zmp - (com - com_acc / omega^2)| = {err:.3g} m > {tol:.3g} m")
    which = np.searchsorted(starts, plan.t, side="right") - 1
    for k, p in enumerate(pieces):
        if isinstance(p, ClosedFormCOG):
            sel = which == k
            if sel.any():
                err = np.abs(p.zmp_plan(plan.t[sel]) - plan.zmp[sel]).max()
                if err > tol:
                    raise _fail(plan, "lipm", f"the COG's ZMP (eq 6) is {err:.3g} m from the "
                                f"planned ZMP spline (> {tol:.3g} m)")


def _check_conditioning(plan: Plan, pieces: list[Trajectory], tol: float) -> None:
    """Eq (7) sums ``P e^.. + Q e^.. + sum A_i tau^i`` (exponentials <= 1): its rounding error
    is at most ``eps`` times the sum of the terms' sizes, for the COG and for ``acc / omega^2``
    (hence the ZMP of eq 6)."""
    for p in pieces:
        if not isinstance(p, ClosedFormCOG):
            continue
        T = np.diff(p.knots)
        A = p.particular.coeffs  # (m, D + 1, 2)
        i = np.arange(A.shape[1])
        pos = np.abs(A) * (T[:, None] ** i)[:, :, None]
        acc = np.abs(A[:, 2:]) * (i[2:] * (i[2:] - 1) * T[:, None] ** (i[2:] - 2))[:, :, None]
        homog = np.abs(p.P) + np.abs(p.Q)
        terms = 2 * homog + pos.sum(axis=1) + acc.sum(axis=1) / p.omega**2
        err = EPS * terms
        if err.max() > tol:
            j = int(np.argmax(err.max(axis=1)))
            raise _fail(plan, "conditioning", f"eq (7) sums terms of {terms[j].max():.3g} m on the "
                        f"{T[j]:.3g} s section at t = {p.knots[j]:.3f} s: rounding error up to "
                        f"{err[j].max():.3g} m > {tol:.3g} m (a section far shorter than "
                        f"1/omega = {1 / p.omega:.3g} s)")


def _limits(p: Trajectory, t: float, side: Literal['left', 'right']) -> Any:
    """COG samples of piece ``p`` at ``t``, the left or right limit for closed-form pieces."""
    if isinstance(p, ClosedFormCOG):
        return p.evaluate(np.array([t]), side=side)
    return p.evaluate(np.array([t]))


def _state(s: Any, w: float) -> dict[str, Any]:
    return {"COG": s.com[0], "COG velocity": s.com_vel[0], "ZMP": s.zmp(w)[0],
            "ZMP velocity": s.zmp_vel(w)[0]}


def _compare(plan: Plan, where: str, a: dict[str, Any], b: dict[str, Any], names: Sequence[str],
             tol: float, w: float, kick: Any = None) -> None:
    for name in names:
        scale = tol * (w if "velocity" in name else 1.0)
        jump = np.asarray(b[name]) - np.asarray(a[name])
        if kick is not None and name == "COG velocity":
            jump = jump - kick
        err = float(np.abs(jump).max())
        if err > scale:
            raise _fail(plan, "continuity", f"{name} jumps by {err:.3g} at {where} (> {scale:.3g})")


def _check_continuity(plan: Plan, pieces: list[Trajectory], problems: Sequence[PlanningProblem],
                      kicks: Sequence[tuple[float, Any]], tol: float) -> None:
    w = plan.omega
    for k, (p, pr) in enumerate(zip(pieces, problems, strict=False)):
        closed = isinstance(p, ClosedFormCOG)
        zvc = closed and pr.zmp_velocity_conditions
        start = _state(_limits(p, p.t0, "right"), w)
        s = pr.initial
        given = {"COG": s.com, "COG velocity": s.com_vel, "ZMP": s.zmp, "ZMP velocity": s.zmp_vel}
        names = ["COG", "COG velocity", "ZMP"] + (["ZMP velocity"] if zvc else [])
        _compare(plan, f"the start t = {p.t0:.4f} s (initial state)", given, start, names, tol, w)
        if k > 0:  # the connection: the previous piece's end at this piece's start
            before = _state(_limits(pieces[k - 1], p.t0, "left"), w)
            kick = next((np.asarray(dv) for t, dv in kicks if abs(t - p.t0) < 1e-12), None)
            prev_zvc = isinstance(pieces[k - 1], ClosedFormCOG) and zvc
            _compare(plan, f"the connection t = {p.t0:.4f} s", before, start,
                     ["COG", "COG velocity", "ZMP"] + (["ZMP velocity"] if prev_zvc else []),
                     tol, w, kick)
        if not isinstance(p, ClosedFormCOG):
            continue  # a jerk grid: COG, velocity and acceleration continuous by construction
        end = pieces[k + 1].t0 if k + 1 < len(pieces) else np.inf
        inner = p.knots[1:-1]
        j = np.flatnonzero(inner < end)
        if len(j) == 0:
            continue
        t = inner[j]  # every inner knot in force, evaluated at once from both sides
        L, R = p.evaluate(t, side="left"), p.evaluate(t, side="right")
        jumps = {"COG": R.com - L.com, "COG velocity": R.com_vel - L.com_vel,
                 "ZMP": R.zmp(w) - L.zmp(w), "ZMP velocity": R.zmp_vel(w) - L.zmp_vel(w)}
        # the ZMP follows the reference: checked where the reference is continuous; its
        # velocity also where the planner imposes it (everywhere with the velocity conditions,
        # else after the re-solved first section's end t_1)
        ref = pr.virtual_zmp_reference()
        ref_jump = np.abs(ref(t, side="right") - ref(t, side="left")).max(axis=1)
        ref_vjump = np.abs(ref(t, 1, side="right") - ref(t, 1, side="left")).max(axis=1)
        checked = {"COG": np.ones(len(t), bool), "COG velocity": np.ones(len(t), bool),
                   "ZMP": ref_jump <= tol, "ZMP velocity": (ref_vjump <= tol * w) & (zvc | (j > 0))}
        for name, jump in jumps.items():
            bound = tol * (w if "velocity" in name else 1.0)
            err = np.where(checked[name], np.abs(jump).max(axis=1), 0.0)
            if err.max() > bound:
                i = int(np.argmax(err))
                raise _fail(plan, "continuity", f"{name} jumps by {err[i]:.3g} at the knot "
                            f"t = {t[i]:.4f} s (> {bound:.3g})")


def _check_terminal(plan: Plan, last: Trajectory, problem: PlanningProblem, tol: float) -> None:
    """The final COG state against the terminal condition of the last problem."""
    w = plan.omega
    target = problem.virtual_final_zmp  # the pendulum's: eq (1)'s shift of a hand force out
    exact = isinstance(last, ClosedFormCOG)
    bound = tol if exact else TRACKING_TERMINAL_M
    x, v = plan.com[-1], plan.com_vel[-1]
    if problem.terminal == "position":
        residuals = {"|x(tf) - final ZMP|": x - target}
    elif problem.terminal == "dcm":
        residuals = {"|dcm(tf) - final ZMP|": dcm(x, v, w) - target}
    else:
        residuals = {"|x(tf) - final ZMP|": x - target, "|x'(tf)| / omega": v / w}
    for name, r in residuals.items():
        err = float(np.abs(r).max())
        if err > bound:
            kind = "" if exact else " (a receding-horizon plan: lengthen final_stop or the horizon)"
            raise _fail(plan, "terminal", f"{problem.terminal} terminal condition: {name} = "
                        f"{err:.3g} m > {bound:.3g} m{kind}")


__all__ = ["MAGNITUDE_FACTOR", "TOL_M", "TRACKING_TERMINAL_M", "check_plan"]
