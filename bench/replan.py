"""How long does one analytic replan take, against every dense alternative, as the horizon grows?

A replan (Harada et al. 2004, Section V) is: the connection of eq (17) from the current state
and the new ZMP spline with the timing's factorisation cached, and the evaluable COG
trajectory. It is timed for walks of 1 to 300 steps, replanned mid swing of the first step
after a COG velocity kick, side by side (interleaved) on the same problems:

- ``planner_api``: ``AnalyticPlanner.trajectory(problem)``, a new problem object per call, the
  build cached (reference preparation, build key and cache lookup included);
- ``connect``: its core, :func:`~mpcpush.solvers.analytic.connect` (the timing's solution map
  when it has at most ``MAP_SECTIONS`` sections, else banded); ``banded`` and ``mapped``: the
  two paths forced;
- the dense alternatives, with the same right-hand side and trajectory code: ``dense_solve``
  (``numpy.linalg.solve`` on the dense Z), ``dense_inv`` (the paper's ``inv(Z) @ w`` per
  call) and ``dense_inv_cached`` (``inv(Z)`` once per timing, each replan one mat-vec).

Then the parts of the banded path and of the planner API, what a new timing costs, and the
agreement of the paths. ``--before REV`` also times the analytic planner of git revision REV
(its planner API and connect, loaded as a package of its own) in the same rounds: the
before/after ratio of one run.

Run ``python bench/replan.py [--quick] [--steps N ...] [--before REV] [--out DIR]``.
"""

from __future__ import annotations

import importlib
import itertools
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from common import (
    BENCH_DIR,
    Column,
    Stats,
    evict_caches,
    header,
    parser,
    pyplot,
    save_figure,
    table,
    time_interleaved,
    walk_scenario,
)
from common import machine as machine_report
from common import write_json as write_results
from loop_replan import COLUMNS as LOOP_COLUMNS
from loop_replan import in_loop, table_rows
from scipy.linalg import lapack

from mpcpush.lipm.spline import FloatArray, PiecewisePolynomial
from mpcpush.lipm.trajectory import state_at
from mpcpush.planning.interface import PlanningProblem
from mpcpush.planning.scenario_plan import initial_state, problem_at
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import load_scenario
from mpcpush.solvers import available_planners
from mpcpush.solvers.analytic import (
    MAP_SECTIONS,
    AnalyticPlanner,
    connect,
    connect_banded,
    connect_mapped,
    trajectory_from_solution,
)
from mpcpush.solvers.connection import (
    ConnectionSystem,
    build_connection,
    right_hand_side,
    solution_map,
    solve_banded,
)

NAME = "replan"
HORIZONS = (1, 3, 10, 30, 100, 300)
PAPER_US = 300.0  # Harada et al. 2004: 0.3 ms to invert Z (3 steps, 2.2 GHz Xeon)
REPLAN_T = 1.1  # [s] mid swing of the first step (0.8 s transfer, 0.6 s single support)
KICK = (0.05, 0.02)  # [m/s] COG velocity change before the replan
TARGET_US, TARGET_SPEEDUP, TARGET_GROWTH = 10.0, 3.0, 15.0
DENSE_MAX = 408  # larger Z: the per-call dense solve and inverse are not timed (> 0.1 s a call)
MAP_MAX = 100  # more sections: the solution map is not timed (its matrix > 1 MB evicts the caches)
DENSE = ("dense_solve", "dense_inv", "dense_inv_cached")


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


def load_revision(rev: str) -> ModuleType:
    """The analytic planner of git revision ``rev`` (``solvers/analytic.py`` and, from the
    revision that split it off, ``solvers/connection.py``) as a package of its own."""
    root = Path(tempfile.mkdtemp())
    package = f"analytic_{rev.replace('~', '_').replace('^', '_')}"
    (root / package).mkdir()
    (root / package / "__init__.py").write_text("")
    for name in ("analytic", "connection"):
        shown = subprocess.run(["git", "show", f"{rev}:solvers/{name}.py"], cwd=BENCH_DIR.parent,
                               capture_output=True, text=True)
        if shown.returncode == 0:
            (root / package / f"{name}.py").write_text(shown.stdout)
    sys.path.insert(0, str(root))
    try:
        return importlib.import_module(f"{package}.analytic")
    finally:
        sys.path.remove(str(root))


def dense_path(c: ReplanCase, solve: Callable[[FloatArray], FloatArray]) -> Callable[[], Any]:
    """A replan with the same right-hand side and trajectory code and a dense ``solve``."""
    Z, ref, state = c.Z, c.ref, c.state

    def run() -> Any:
        b, G = right_hand_side(Z, ref.coeffs, state)
        return trajectory_from_solution(Z, ref.knots, solve(b), G)
    return run


def groups(c: ReplanCase, before: ModuleType | None) -> dict[str, dict[str, Callable[[], Any]]]:
    """The timed calls, in groups timed interleaved apart (a dense inverse of a large Z evicts
    the caches, so the parts are not timed in its wake).

    ``replan``: the planner API, its core, both paths (and the ``before`` revision).
    ``dense``: the core and the banded path against the dense alternatives, each call from
    cold caches (:func:`~common.evict_caches` before it: the order of the calls would decide
    otherwise who runs in the wake of a dense inverse). ``profile``: the banded path and its
    three parts, the planner API and its parts. ``new_timing``: what a new timing adds.
    """
    Z, ref, state, Zd, p = c.Z, c.ref, c.state, c.dense, c.problem
    s = p.initial
    rows = (s.com, s.com_vel, s.zmp, s.zmp_vel)
    b, G = right_hand_side(Z, ref.coeffs, state)
    y = solve_banded(Z, b)
    mapped = Z.sections <= MAP_MAX
    W = solution_map(Z) if mapped else None
    Zinv = np.linalg.inv(Zd)
    planner = AnalyticPlanner()
    planner.trajectory(p)
    planner.trajectory(p)  # the second connection of the timing: the map, when it applies
    problems = itertools.cycle([replace(p), replace(p)])  # a new problem each call
    replan: dict[str, Callable[[], Any]] = {
        "planner_api": lambda: planner.trajectory(next(problems)),
        "connect": lambda: connect(Z, ref, rows),
        "banded": lambda: connect_banded(Z, ref, rows),
    }
    if W is not None:
        replan["mapped"] = lambda: connect_mapped(Z, W, ref, rows)
    dense: dict[str, Callable[[], Any]] = {
        "connect_d": lambda: connect(Z, ref, rows),
        "banded_d": lambda: connect_banded(Z, ref, rows),
    }
    if Z.size <= DENSE_MAX:
        dense["dense_solve"] = dense_path(c, lambda b: np.linalg.solve(Zd, b))
        dense["dense_inv"] = dense_path(c, lambda b: np.linalg.inv(Zd) @ b)
    dense["dense_inv_cached"] = dense_path(c, lambda b: Zinv @ b)
    if before is not None:
        old = before.AnalyticPlanner()
        old.trajectory(p)
        Z_old = old.built_for(p)
        old_problems = itertools.cycle([replace(p), replace(p)])
        replan["before_api"] = lambda: old.trajectory(next(old_problems))
        replan["before_connect"] = lambda: before.connect(Z_old, ref, state)
    G_work = G.copy()  # trajectory_from_solution completes G in place; the time is the same
    args = (ref.durations, p.omega, p.zmp_velocity_conditions, p.terminal, ref.degree)
    ab = np.zeros((2 * Z.kl + Z.ku + 1, Z.size))
    r, col, v = Z.triplets
    ab[Z.kl + Z.ku + r - col, col] = v
    new_timing: dict[str, Callable[[], Any]] = {
        "build_banded": lambda: build_connection(*args),
        "factor_banded": lambda: lapack.dgbtrf(ab, Z.kl, Z.ku),
    }
    if mapped:
        new_timing["build_map"] = lambda: solution_map(Z)
    if Z.size <= DENSE_MAX:
        new_timing["factor_dense_inv"] = lambda: np.linalg.inv(Zd)
    return {
        "replan": replan,
        "dense": dense,
        "profile": {
            "banded_profiled": lambda: connect_banded(Z, ref, rows),
            "rhs": lambda: right_hand_side(Z, ref.coeffs, state),
            "solve": lambda: solve_banded(Z, b),
            "trajectory": lambda: trajectory_from_solution(Z, ref.knots, y, G_work),
            "api_profiled": lambda: planner.trajectory(next(problems)),
            "api_key": lambda: planner.build_key(next(problems)),
            "api_built_for": lambda: planner.built_for(next(problems)),
            "connect_profiled": lambda: connect(Z, ref, rows),
        },
        "new_timing": new_timing,
    }


def agreement(c: ReplanCase) -> dict[str, float]:
    """Max differences between banded and dense unknowns, and between COG trajectories
    (banded against dense solve, and the solution map against banded)."""
    Z, ref, state = c.Z, c.ref, c.state
    b, _ = right_hand_side(Z, ref.coeffs, state)
    y = solve_banded(Z, b)
    banded = connect_banded(Z, ref, state)
    b2, G2 = right_hand_side(Z, ref.coeffs, state)
    dense = trajectory_from_solution(Z, ref.knots, np.linalg.solve(c.dense, b2), G2)
    t = np.linspace(ref.t0, ref.tf, 400)
    eb, ed = banded.evaluate(t), dense.evaluate(t)
    out = {
        "unknowns_solve": float(np.abs(np.linalg.solve(c.dense, b) - y).max()),
        "unknowns_inv": float(np.abs(np.linalg.inv(c.dense) @ b - y).max()),
        "unknowns_scale": float(np.abs(y).max()),
        "com": float(np.abs(eb.com - ed.com).max()),
        "zmp": float(np.abs(eb.zmp(banded.omega) - ed.zmp(dense.omega)).max()),
    }
    if Z.sections <= MAP_MAX:
        em = connect_mapped(Z, solution_map(Z), ref, state).evaluate(t)
        out["com_map"] = float(np.abs(em.com - eb.com).max())
    return out


def measure(steps: int, budget_s: float, before: ModuleType | None) -> dict[str, Any]:
    """Everything measured for one horizon."""
    c = replan_case(steps)
    times: dict[str, Stats] = {}
    for name, fns in groups(c, before).items():
        cold = name == "dense"
        times.update(time_interleaved(fns, budget_s=budget_s / (1 if name in ("replan", "dense") else 2),
                                      lo=60 if cold else 20, between=evict_caches if cold else None))
    med = {k: v.median_us for k, v in times.items()}
    best = min((k for k in DENSE if k in med), key=lambda k: med[k])
    row: dict[str, Any] = {
        "steps": steps, "sections": c.Z.sections, "size": c.Z.size, "kl": c.Z.kl, "ku": c.Z.ku,
        "rcond": c.Z.rcond, "times": times, "agreement": agreement(c),
        "connect_path": "mapped" if c.Z.sections <= MAP_SECTIONS else "banded",
        "best_dense": best,
        "speedup_connect_vs_best_dense": med[best] / med["connect_d"],
        "speedup_banded_vs_best_dense": med[best] / med["banded_d"],
        "paper_over_connect": PAPER_US / med["connect"],
        "solve_us": med["solve"],
        "api_overhead_us": med["api_profiled"] - med["connect_profiled"],
    }
    for k in DENSE:
        if k in med:
            row[f"speedup_connect_vs_{k}"] = med[k] / med["connect_d"]
    if "before_api" in med:
        row["api_before_over_after"] = med["before_api"] / med["planner_api"]
        row["connect_before_over_after"] = med["before_connect"] / med["connect"]
    return row


def targets(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The targets of issue 14, where the horizons needed were measured."""
    by = {r["steps"]: r for r in rows}
    out: dict[str, Any] = {}
    if 3 in by:
        t3 = by[3]["times"]["planner_api"].median_us
        out.update(api_3_steps_us=t3, api_3_steps_ok=t3 <= TARGET_US,
                   connect_3_steps_us=by[3]["times"]["connect"].median_us)
    long = [r for r in rows if r["steps"] >= 10]
    if long:
        out["speedup_vs_best_dense"] = {r["steps"]: round(r["speedup_connect_vs_best_dense"], 2)
                                        for r in long}
        out["speedup_vs_best_dense_ok"] = all(r["speedup_connect_vs_best_dense"] >= TARGET_SPEEDUP
                                              for r in long)
        met = [r["steps"] for r in long if r["speedup_connect_vs_best_dense"] >= TARGET_SPEEDUP]
        out["speedup_met_from_steps"] = min(met) if met else None
    if 10 in by and 100 in by:
        g = by[100]["times"]["connect"].median_us / by[10]["times"]["connect"].median_us
        gb = by[100]["times"]["banded"].median_us / by[10]["times"]["banded"].median_us
        out.update(growth_100_over_10=g, growth_banded_100_over_10=gb, growth_ok=g <= TARGET_GROWTH)
    return out


def flat(r: dict[str, Any]) -> dict[str, Any]:
    """A table row of one horizon."""
    row = {k: v for k, v in r.items() if k not in ("times", "agreement")}
    for k, v in r["times"].items():
        row[k] = v.median_us
        row[f"{k}_p99"] = v.p99_us
    a = r["agreement"]
    row["diff"] = max(a["unknowns_solve"], a["unknowns_inv"])
    row["com_diff"] = a["com"]
    row["com_map"] = a.get("com_map")
    return row


COLUMNS = [
    Column("steps", "steps"), Column("sections", "m"), Column("size", "size of Z"),
    Column("planner_api", "planner API µs", "{:.1f}"), Column("connect", "connect µs", "{:.1f}"),
    Column("connect_p99", "p99", "{:.1f}"), Column("connect_path", "path"),
    Column("banded", "banded µs", "{:.1f}"), Column("mapped", "mapped µs", "{:.1f}"),
    Column("before_api", "API before µs", "{:.1f}"),
    Column("api_before_over_after", "API before/after", "{:.2f}"),
    Column("connect_before_over_after", "connect before/after", "{:.2f}"),
]
DENSE_COLUMNS = [
    Column("steps", "steps"), Column("size", "size of Z"), Column("connect_d", "connect µs", "{:.1f}"),
    Column("banded_d", "banded µs", "{:.1f}"), Column("dense_solve", "dense solve µs", "{:.1f}"),
    Column("dense_inv", "dense inv µs", "{:.1f}"), Column("dense_inv_cached", "inv cached µs", "{:.1f}"),
    Column("best_dense", "best dense"),
    Column("speedup_connect_vs_best_dense", "connect × best dense", "{:.2f}"),
    Column("speedup_banded_vs_best_dense", "banded × best dense", "{:.2f}"),
]
PROFILE = [
    Column("steps", "steps"), Column("rhs", "rhs µs", "{:.1f}"), Column("solve_us", "dgbtrs µs", "{:.1f}"),
    Column("trajectory", "trajectory µs", "{:.1f}"), Column("banded_profiled", "banded µs", "{:.1f}"),
    Column("api_key", "API: key µs", "{:.1f}"), Column("api_built_for", "key + cache µs", "{:.1f}"),
    Column("connect_profiled", "connect µs", "{:.1f}"), Column("api_profiled", "API µs", "{:.1f}"),
    Column("build_banded", "build Z µs", "{:.0f}"), Column("factor_banded", "dgbtrf µs", "{:.1f}"),
    Column("build_map", "build map µs", "{:.0f}"), Column("factor_dense_inv", "inv(Z) µs", "{:.0f}"),
]
AGREE = [
    Column("steps", "steps"), Column("diff", "max |y dense - y banded|", "{:.1e}"),
    Column("com_diff", "COG dense - banded m", "{:.1e}"), Column("com_map", "COG map - banded m", "{:.1e}"),
]


def plot(rows: Sequence[dict[str, Any]], out: Any) -> Any:
    """Median replan time vs horizon (log-log), the paper's 0.3 ms, and the profile."""
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    steps = [r["steps"] for r in rows]
    for key, label, style in [("connect_d", "connect (planner core)", "o-"),
                              ("banded_d", "banded (dgbtrf cached, dgbtrs)", "o--"),
                              ("mapped", "solution map (one product)", "d:"),
                              ("dense_solve", "dense numpy.linalg.solve", "s-"),
                              ("dense_inv", "dense inv per call (paper)", "^-"),
                              ("dense_inv_cached", "dense inv cached, mat-vec", "v-"),
                              ("api_profiled", "planner.trajectory (API)", "x:")]:
        pts = [(r["steps"], r["times"][key].median_us) for r in rows if key in r["times"]]
        if pts:
            ax.plot(*zip(*pts, strict=True), style, label=label)
    ax.axhline(PAPER_US, color="k", ls="--", lw=1)
    ax.text(steps[0], PAPER_US * 1.15, "paper: 0.3 ms (3 steps, 2004)", fontsize=8)
    ax.axhline(TARGET_US, color="g", ls=":", lw=1)
    ax.text(steps[0], TARGET_US * 1.15, "target 10 µs", fontsize=8, color="g")
    ax.set(xscale="log", yscale="log", xlabel="horizon [steps]", ylabel="time per replan [µs]",
           title="replan: median")
    ax.legend(fontsize=7)
    for key in ("rhs", "solve", "trajectory", "banded_profiled", "api_profiled"):
        ax2.plot(steps, [r["times"][key].median_us for r in rows], "o-", label=key)
    ax2.set(xscale="log", yscale="log", xlabel="horizon [steps]", ylabel="median [µs]",
            title="banded path and planner API")
    ax2.legend(fontsize=7)
    return save_figure(fig, out, NAME)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, nargs="+", default=None, help=f"horizons (default {HORIZONS})")
    p.add_argument("--before", default=None, help="git revision whose analytic module is timed too")
    p.add_argument("--loop-planners", nargs="*", default=None,
                   help="planners whose replans are timed in the default push (loop_replan.py; "
                   "default every available one, quick: analytic; none: skip)")
    p.add_argument("--loop-duration", type=float, default=None,
                   help="simulated seconds of those pushes (default 20, quick 4: the first replan at 3.7 s)")
    args = p.parse_args(argv)
    horizons = args.steps or ((3, 10) if args.quick else HORIZONS)
    before = load_revision(args.before) if args.before else None
    info = machine_report()
    header("Analytic replan vs dense alternatives", info)
    budget = 0.05 if args.quick else 1.0
    rows = [measure(n, budget, before) for n in horizons]
    res = {"horizons": rows, "targets": targets(rows), "paper_us": PAPER_US, "map_sections": MAP_SECTIONS,
           "replan_time_s": REPLAN_T, "kick_m_s": KICK, "before": args.before}
    flats = [flat(r) for r in rows]
    print(table(flats, COLUMNS), "\n")
    print(table(flats, DENSE_COLUMNS), "\n")
    print(table(flats, PROFILE), "\n")
    print(table(flats, AGREE), "\n")
    for k, v in res["targets"].items():
        print(f"{k}: {v:.3g}" if isinstance(v, float) else f"{k}: {v}")
    names = args.loop_planners if args.loop_planners is not None else (
        ["analytic"] if args.quick else available_planners())
    micro = replan_case(3)
    loop = [in_loop(name, args.loop_duration or (4.0 if args.quick else 20.0), budget, micro)
            for name in names]
    res["in_loop"] = loop
    if loop:
        print(f"\nreplans in the default push (in the loop) and warm (the same problems), against "
              f"the 3-step micro-benchmark:\n{table(table_rows(loop), LOOP_COLUMNS)}\n")
    payload = write_results(args.out, NAME, args, res, info)
    if len(rows) > 1:
        plot(rows, args.out)
    return payload


if __name__ == "__main__":
    main(sys.argv[1:])
