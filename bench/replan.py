"""How long does one analytic replan take, against the paper's dense inverse, as the horizon grows?

A replan (Harada et al. 2004, Section V) is: the right-hand side of eq (17) from the current
state and the new ZMP spline, the solve with the factorisation cached for this timing, and the
evaluable COG trajectory. It is timed for walks of 1, 3, 10, 30 and 100 steps, replanned mid
swing of the first step after a COG velocity kick, side by side (interleaved) with two dense
references on the same problems: ``numpy.linalg.solve`` on the dense Z, and the paper's
``numpy.linalg.inv(Z) @ w``. The banded time is broken into right-hand side / solve /
trajectory, and dense and banded solutions are checked to agree.

Run ``python bench/replan.py [--quick] [--out DIR]``.
"""

from __future__ import annotations

import itertools
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from common import Column, Stats, header, parser, pyplot, save_figure, table, time_interleaved, walk_scenario
from common import machine as machine_report
from common import write_json as write_results
from mpcpush.solvers.analytic import AnalyticPlanner, connect_banded, trajectory_from_solution
from mpcpush.solvers.connection import ConnectionSystem, build_connection, dgbtrs, right_hand_side
from scipy.linalg import lapack

from mpcpush.gait import FootstepTimeline
from mpcpush.planner import PlanningProblem
from mpcpush.planning import initial_state, problem_at
from mpcpush.scenario import load_scenario
from mpcpush.spline import FloatArray, PiecewisePolynomial
from mpcpush.trajectory import state_at

NAME = "replan"
HORIZONS = (1, 3, 10, 30, 100)
PAPER_US = 300.0  # Harada et al. 2004: 0.3 ms to invert Z (3 steps, 2.2 GHz Xeon)
REPLAN_T = 1.1  # [s] mid swing of the first step (0.8 s transfer, 0.6 s single support)
KICK = (0.05, 0.02)  # [m/s] COG velocity change before the replan
TARGET_US, TARGET_SPEEDUP, TARGET_GROWTH = 10.0, 3.0, 15.0


@dataclass(frozen=True)
class ReplanCase:
    """One replan problem: the planner's view of it and the dense Z of the same system."""

    steps: int
    problem: PlanningProblem
    ref: PiecewisePolynomial
    state: FloatArray  # (4, 2) COG, COG velocity, ZMP, ZMP velocity at the replan time
    Z: ConnectionSystem
    dense: FloatArray


def replan_case(steps: int) -> ReplanCase:
    """A walk of ``steps`` steps replanned at REPLAN_T from its own plan, kicked by KICK."""
    sc = load_scenario(walk_scenario(steps))
    timeline = FootstepTimeline.from_scenario(sc)
    planner = AnalyticPlanner()
    first = planner.trajectory(problem_at(sc, timeline, initial_state(sc)))
    problem = problem_at(sc, timeline, state_at(first, REPLAN_T).kicked(KICK))
    s = problem.initial
    Z = planner.built_for(problem)
    return ReplanCase(steps, problem, planner.reference(problem),
                      np.array((s.com, s.com_vel, s.zmp, s.zmp_vel)), Z, Z.dense())


def groups(c: ReplanCase) -> dict[str, dict[str, Callable[[], Any]]]:
    """The timed calls, in groups timed interleaved apart (a dense inverse of a large Z evicts
    the caches, so the parts of the banded replan are not timed in its wake).

    ``replan``: the banded replan, the dense references on the same problems, the planner API.
    ``profile``: the banded replan and its three parts. ``algebra``: the solves alone.
    ``new_timing``: what a replan with a new timing adds: the whole build of Z, its banded LU,
    the dense inverse.
    """
    Z, ref, state, Zd = c.Z, c.ref, c.state, c.dense
    b, G = right_hand_side(Z, ref.coeffs, state)
    y, _ = dgbtrs(Z.lu, Z.kl, Z.ku, b, Z.piv)
    G_work = G.copy()  # trajectory_from_solution consumes G; its values do not change the time
    rows, cols, vals = Z.triplets
    ab = np.zeros((2 * Z.kl + Z.ku + 1, Z.size))
    ab[Z.kl + Z.ku + rows - cols, cols] = vals
    T, p = ref.durations, c.problem

    def dense(solve: Callable[[FloatArray], FloatArray]) -> Callable[[], Any]:
        def run() -> Any:
            b, G = right_hand_side(Z, ref.coeffs, state)
            return trajectory_from_solution(Z, ref.knots, solve(b), G)
        return run

    planner = AnalyticPlanner()
    planner.built_for(c.problem)
    problems = itertools.cycle([replace(c.problem), replace(c.problem)])  # new problem each call
    banded = lambda: connect_banded(Z, ref, state)  # noqa: E731
    return {
        "replan": {
            "banded": banded,
            "dense_solve": dense(lambda b: np.linalg.solve(Zd, b)),
            "dense_inv": dense(lambda b: np.linalg.inv(Zd) @ b),
            "planner_api": lambda: planner.trajectory(next(problems)),
        },
        "profile": {
            "banded_profiled": banded,
            "rhs": lambda: right_hand_side(Z, ref.coeffs, state),
            "solve": lambda: dgbtrs(Z.lu, Z.kl, Z.ku, b, Z.piv),
            "trajectory": lambda: trajectory_from_solution(Z, ref.knots, y, G_work),
        },
        "algebra": {
            "solve_banded": lambda: dgbtrs(Z.lu, Z.kl, Z.ku, b, Z.piv),
            "solve_dense": lambda: np.linalg.solve(Zd, b),
            "solve_dense_inv": lambda: np.linalg.inv(Zd) @ b,
        },
        "new_timing": {
            "build_banded": lambda: build_connection(T, p.omega, p.zmp_velocity_conditions, p.terminal,
                                                     ref.degree),
            "factor_banded": lambda: lapack.dgbtrf(ab, Z.kl, Z.ku),
            "factor_dense_inv": lambda: np.linalg.inv(Zd),
        },
    }


def agreement(c: ReplanCase) -> dict[str, float]:
    """Max differences between banded and dense unknowns, and between the two COG trajectories."""
    Z, ref, state = c.Z, c.ref, c.state
    b, _ = right_hand_side(Z, ref.coeffs, state)
    y, _ = dgbtrs(Z.lu, Z.kl, Z.ku, b, Z.piv)
    banded = connect_banded(Z, ref, state)
    b2, G2 = right_hand_side(Z, ref.coeffs, state)
    dense = trajectory_from_solution(Z, ref.knots, np.linalg.solve(c.dense, b2), G2)
    t = np.linspace(ref.t0, ref.tf, 400)
    eb, ed = banded.evaluate(t), dense.evaluate(t)
    scale = float(np.abs(y).max())
    return {
        "unknowns_solve": float(np.abs(np.linalg.solve(c.dense, b) - y).max()),
        "unknowns_inv": float(np.abs(np.linalg.inv(c.dense) @ b - y).max()),
        "unknowns_scale": scale,
        "com": float(np.abs(eb.com - ed.com).max()),
        "zmp": float(np.abs(eb.zmp(banded.omega) - ed.zmp(dense.omega)).max()),
    }


def measure(steps: int, budget_s: float) -> dict[str, Any]:
    """Everything measured for one horizon."""
    c = replan_case(steps)
    times: dict[str, Stats] = {}
    for name, fns in groups(c).items():
        times.update(time_interleaved(fns, budget_s=budget_s / (1 if name == "replan" else 2), lo=20))
    med = {k: v.median_us for k, v in times.items()}
    return {
        "steps": steps, "sections": c.Z.sections, "size": c.Z.size, "kl": c.Z.kl, "ku": c.Z.ku,
        "rcond": c.Z.rcond, "times": times, "agreement": agreement(c),
        "speedup_vs_dense_solve": med["dense_solve"] / med["banded"],
        "speedup_vs_dense_inv": med["dense_inv"] / med["banded"],
        "paper_over_banded": PAPER_US / med["banded"],
        "solve_speedup_vs_dense_solve": med["solve_dense"] / med["solve_banded"],
        "solve_speedup_vs_dense_inv": med["solve_dense_inv"] / med["solve_banded"],
        "factor_speedup_vs_dense_inv": med["factor_dense_inv"] / med["factor_banded"],
    }


def targets(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The targets of issue 6, where the horizons needed were measured."""
    by = {r["steps"]: r for r in rows}
    out: dict[str, Any] = {}
    if 3 in by:
        t3 = by[3]["times"]["banded"].median_us
        out.update(median_3_steps_us=t3, median_3_steps_ok=t3 <= TARGET_US,
                   speedup_3_steps_vs_dense_inv=by[3]["speedup_vs_dense_inv"],
                   speedup_3_steps_vs_dense_solve=by[3]["speedup_vs_dense_solve"],
                   speedup_3_steps_ok=by[3]["speedup_vs_dense_inv"] >= TARGET_SPEEDUP)
    if 10 in by and 100 in by:
        g = by[100]["times"]["banded"].median_us / by[10]["times"]["banded"].median_us
        out.update(growth_100_over_10=g, growth_ok=g <= TARGET_GROWTH)
    return out


def flat(r: dict[str, Any]) -> dict[str, Any]:
    """A table row of one horizon."""
    t = r["times"]
    row = {k: r[k] for k in ("steps", "sections", "size", "speedup_vs_dense_solve", "speedup_vs_dense_inv",
                             "solve_speedup_vs_dense_inv", "factor_speedup_vs_dense_inv")}
    for k, v in t.items():
        row[k] = v.median_us
        row[f"{k}_p99"] = v.p99_us
    row["diff"] = max(r["agreement"]["unknowns_solve"], r["agreement"]["unknowns_inv"])
    row["com_diff"] = r["agreement"]["com"]
    return row


COLUMNS = [
    Column("steps", "steps"), Column("sections", "m"), Column("size", "size of Z"),
    Column("banded", "banded µs", "{:.1f}"), Column("banded_p99", "p99", "{:.1f}"),
    Column("dense_solve", "dense solve µs", "{:.1f}"), Column("dense_inv", "dense inv µs", "{:.1f}"),
    Column("dense_inv_p99", "p99", "{:.1f}"), Column("speedup_vs_dense_solve", "× solve", "{:.1f}"),
    Column("speedup_vs_dense_inv", "× inv", "{:.1f}"), Column("planner_api", "planner API µs", "{:.1f}"),
    Column("diff", "max |dense - banded|", "{:.1e}"),
]
PROFILE = [
    Column("steps", "steps"), Column("rhs", "rhs µs", "{:.1f}"), Column("solve", "dgbtrs µs", "{:.1f}"),
    Column("trajectory", "trajectory µs", "{:.1f}"), Column("banded_profiled", "replan µs", "{:.1f}"),
    Column("solve_dense", "dense solve µs", "{:.1f}"), Column("solve_dense_inv", "inv @ w µs", "{:.1f}"),
    Column("solve_speedup_vs_dense_inv", "dgbtrs × inv", "{:.1f}"),
    Column("build_banded", "build Z µs", "{:.0f}"), Column("factor_banded", "dgbtrf µs", "{:.1f}"),
    Column("factor_dense_inv", "inv(Z) µs", "{:.1f}"),
]


def plot(rows: Sequence[dict[str, Any]], out: Any) -> Any:
    """Median replan time vs horizon (log-log) with p99, the paper's 0.3 ms, and the profile."""
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    steps = [r["steps"] for r in rows]
    for key, label, style in [("banded", "banded (cached dgbtrf, dgbtrs)", "o-"),
                              ("dense_solve", "dense numpy.linalg.solve", "s-"),
                              ("dense_inv", "dense numpy.linalg.inv (paper)", "^-"),
                              ("planner_api", "planner.trajectory (API)", "x:")]:
        ax.plot(steps, [r["times"][key].median_us for r in rows], style, label=label)
    ax.plot(steps, [r["times"]["banded"].p99_us for r in rows], "o--", color="C0", alpha=0.5,
            label="banded p99")
    ax.axhline(PAPER_US, color="k", ls="--", lw=1)
    ax.text(steps[0], PAPER_US * 1.15, "paper: 0.3 ms (3 steps, 2004)", fontsize=8)
    ax.axhline(TARGET_US, color="g", ls=":", lw=1)
    ax.text(steps[0], TARGET_US * 1.15, "target 10 µs", fontsize=8, color="g")
    ax.set(xscale="log", yscale="log", xlabel="horizon [steps]", ylabel="time per replan [µs]",
           title="replan: median (and p99)")
    ax.legend(fontsize=7)
    for key in ("rhs", "solve", "trajectory", "banded_profiled"):
        ax2.plot(steps, [r["times"][key].median_us for r in rows], "o-", label=key)
    ax2.set(xscale="log", yscale="log", xlabel="horizon [steps]", ylabel="median [µs]",
            title="banded replan profile")
    ax2.legend(fontsize=7)
    return save_figure(fig, out, NAME)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, nargs="+", default=None, help=f"horizons (default {HORIZONS})")
    args = p.parse_args(argv)
    horizons = args.steps or ((3, 10) if args.quick else HORIZONS)
    info = machine_report()
    header("Analytic replan vs dense inverse", info)
    budget = 0.05 if args.quick else 1.0
    rows = [measure(n, budget) for n in horizons]
    res = {"horizons": rows, "targets": targets(rows), "paper_us": PAPER_US,
           "replan_time_s": REPLAN_T, "kick_m_s": KICK}
    flats = [flat(r) for r in rows]
    print(table(flats, COLUMNS), "\n")
    print(table(flats, PROFILE), "\n")
    for r in rows:
        a = r["agreement"]
        print(f"{r['steps']:>3} steps: max |y_dense - y_banded| = {a['unknowns_solve']:.1e} (solve), "
              f"{a['unknowns_inv']:.1e} (inv) of |y| <= {a['unknowns_scale']:.2g}; "
              f"COG {a['com']:.1e} m, ZMP {a['zmp']:.1e} m")
    for k, v in res["targets"].items():
        print(f"{k}: {v:.3g}" if isinstance(v, float) else f"{k}: {v}")
    payload = write_results(args.out, NAME, args, res, info)
    if len(rows) > 1:
        plot(rows, args.out)
    return payload


if __name__ == "__main__":
    main(sys.argv[1:])
