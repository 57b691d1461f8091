"""What does one planning call cost with every registered planner and QP solver?

Every available planner (``mpcpush.available_planners()``) plans the same scenarios (the
bundled examples and a generated 10-step walk, both starting with 1 s of standing) from their
initial state. Build (matrices,
factorisations, gains, the casadi program: :meth:`Planner.build`) and solve (one planning call
over the whole horizon: :meth:`Planner.solve`) are timed apart. A receding-horizon planner
solves one problem per control tick: its time per tick is the solve time over the ticks, and
for the QP planners every QP solve is also timed on its own (p50/p99). ``lmpc`` and
``preview-qp`` run with every installed QP solver; ``preview-qp`` is validated with quadprog
only (its constructor refuses the others), so the others are forced here, timed over at most
``--tick-limit`` ticks, and marked ``unvalidated``. Ratios are against the analytic planner on
the same scenario.

Then the lmpc QP itself (:func:`qp_comparison`): the QPs ``lmpc[quadprog]`` solves on a walk
with COG kicks are recorded and re-solved in the same order by every way of calling a solver,
interleaved QP by QP: daqp called directly (a ``daqp.Model``, two-sided bounds) against daqp
through qpsolvers (stacked one-sided rows), osqp called directly (warm-started from the shifted
previous solution, as lmpc does) against the previous way (the ``osqp.OSQP`` wrapper, warm
start from the previous solution, termination checked every 25 iterations), and quadprog. Each
is checked against quadprog's minimiser, and lmpc's plan with each solver against quadprog's.

Run ``python bench/planners.py [--quick] [--out DIR]``.
"""

from __future__ import annotations

import copy
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from common import (
    CallLimit,
    CallTimer,
    Column,
    Stats,
    example,
    header,
    parser,
    pyplot,
    repetitions,
    save_figure,
    table,
    time_interleaved,
    walk_scenario,
)
from common import machine as machine_report
from common import write_json as write_results

import mpcpush
from mpcpush.planning.interface import PlanningProblem
from mpcpush.planning.planner import Planner
from mpcpush.planning.scenario_plan import initial_state, problem_at
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import Scenario, load_scenario
from mpcpush.solvers import get_planner
from mpcpush.solvers.lmpc import shifted
from mpcpush.solvers.qp import INFINITY, SETTINGS, FixedQP, available_qp_solvers

NAME = "planners"
BUNDLED = ("three_steps", "replan_shorter", "disturbed")
GENERATED = (10,)
TARGET_QP_US = {"daqp": 12.0, "osqp": 60.0}  # issue 14: per QP (daqp) and per warm solve (osqp)
COG_TOLERANCE = {"daqp": 1e-9, "quadprog": 1e-9, "osqp": 1e-6}  # tests/test_backends.py


@dataclass(frozen=True)
class Variant:
    """A planner configuration: registry name, constructor options, forced QP solver."""

    planner: str
    options: dict[str, Any] = field(default_factory=dict)
    force_solver: str | None = None  # set after construction (bypasses preview-qp's check)

    @property
    def label(self) -> str:
        solver = self.force_solver or self.options.get("solver")
        return f"{self.planner}[{solver}]" if solver else self.planner

    def make(self) -> Planner:
        pl = get_planner(self.planner, **self.options)
        if self.force_solver is not None:
            pl.solver = self.force_solver
        return pl


def variants(quick: bool) -> list[Variant]:
    """Every available planner; the QP planners once per installed QP solver.

    ``quick``: the first QP solver only, and preview-qp with a 0.4 s preview (80-variable QPs
    instead of 320) so that a smoke run takes seconds.
    """
    qps = available_qp_solvers()
    out: list[Variant] = []
    for name in mpcpush.available_planners():
        if name == "lmpc":
            out += [Variant(name, {"solver": s}) for s in (qps[:1] if quick else qps)]
        elif name == "preview-qp":
            opts = {"horizon": 0.4} if quick else {}
            out += [Variant(name, {**opts, "solver": "quadprog"}, None if s == "quadprog" else s)
                    for s in (["quadprog"] if quick else qps)]
        else:
            out.append(Variant(name))
    return out


def scenarios(quick: bool) -> dict[str, Scenario]:
    """The bundled examples and the generated walks, by name."""
    if quick:
        return {"three_steps": load_scenario(example("three_steps"))}
    out = {name: load_scenario(example(name)) for name in BUNDLED}
    out.update({f"walk_{n}": load_scenario(walk_scenario(n, initial_stop=1.0)) for n in GENERATED})
    return out


def tick_timer(planner: str, built: Any, limit: int | None) -> CallTimer | None:
    """Wrap the QP of a built QP planner so that every QP solve is timed (``None`` otherwise)."""
    qp = built[1] if planner == "lmpc" else getattr(built, "qp", None)
    if qp is None:
        return None
    timer = CallTimer(qp.solve, limit)
    qp.solve = timer
    return timer


def ticks_of(planner: Planner, problem: PlanningProblem) -> int:
    """Control ticks (problems solved) in one planning call: 1 for the analytic connection."""
    period = getattr(getattr(planner, "options", None), "period", None)
    if planner.name == "analytic":
        return 1
    step = period if period is not None else problem.dt
    return int(np.ceil((problem.tf - problem.t0) / step - 1e-9))


def deviation(traj: Any, base: Any, problem: PlanningProblem) -> float:
    """Max |COG - analytic COG| over the plan's samples [m]."""
    t = np.arange(problem.t0, problem.tf, problem.dt)
    return float(np.abs(traj.evaluate(t).com - base.evaluate(t).com).max())


def run_case(v: Variant, problem: PlanningProblem, base: Any, budget_s: float,
             tick_limit: int | None) -> dict[str, Any]:
    """Build and solve timings, ticks, per-QP stats and deviation of one variant on one scenario."""
    row: dict[str, Any] = {"planner": v.label, "status": "ok", "validated": v.force_solver is None}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _run_case(row, v, problem, base, budget_s, tick_limit)
    row["warnings"] = sorted({str(w.message)[:120] for w in caught})
    return row


def _run_case(row: dict[str, Any], v: Variant, problem: PlanningProblem, base: Any, budget_s: float,
              tick_limit: int | None) -> None:
    try:
        pl = v.make()
        build = time_interleaved({"build": lambda: pl.build(problem)}, budget_s=budget_s, lo=1, hi=200)
        built = pl.build(problem)
        qps_per_tick = 2 if v.planner == "preview-qp" else 1  # one QP per axis
        capped = v.force_solver is not None
        timer = tick_timer(v.planner, built, tick_limit * qps_per_tick if capped and tick_limit else None)
        row.update(build=build["build"], ticks=ticks_of(pl, problem))
        if capped:
            t = time.perf_counter_ns()
            try:
                pl.solve(problem, built)
            except CallLimit:
                pass
            done = max(len(timer.samples) // qps_per_tick, 1)
            row["tick_us"] = (time.perf_counter_ns() - t) / 1e3 / done
            row.update(ticks_timed=done, solve_ms_est=row["tick_us"] * row["ticks"] / 1e3)
            row["status"] = "unvalidated (solver forced)"
        else:
            t = time.perf_counter_ns()
            traj = pl.solve(problem, built)  # the warm-up, and the only sample of a slow planner
            first = time.perf_counter_ns() - t
            n = repetitions(first, budget_s, 0, 20000)
            if n == 0:
                solve = Stats.of([first])
            else:
                if timer is not None:
                    timer.samples.clear()
                solve = time_interleaved({"solve": lambda: pl.solve(problem, built)}, repeat=n)["solve"]
            row.update(solve=solve, tick_us=solve.median_us / row["ticks"], ticks_timed=row["ticks"],
                       solve_ms_est=solve.median_us / 1e3, deviation_m=deviation(traj, base, problem))
        if timer is not None:
            row["qp"] = timer.stats()
    except Exception as exc:  # a failed backend is a result, not a crash of the benchmark
        row["status"] = f"error: {type(exc).__name__}: {str(exc)[:120]}"


def measure(quick: bool, tick_limit: int) -> list[dict[str, Any]]:
    """All variants on all scenarios; ratios against the analytic planner per scenario."""
    budget = 0.05 if quick else 0.5
    out = []
    for sc_name, sc in scenarios(quick).items():
        problem = problem_at(sc, FootstepTimeline.from_scenario(sc), initial_state(sc))
        base = get_planner("analytic").trajectory(problem)
        rows = []
        for v in variants(quick):
            row = run_case(v, problem, base, budget, tick_limit)
            row["scenario"] = sc_name
            rows.append(row)
            print(f"  {sc_name:>15} {row['planner']:>22}: {row['status']}", file=sys.stderr, flush=True)
        ref = next(r for r in rows if r["planner"] == "analytic")
        for r in rows:
            if "build" in r:
                r["build_ratio"] = r["build"].median_us / ref["build"].median_us
            if "solve_ms_est" in r:
                r["solve_ratio"] = r["solve_ms_est"] / ref["solve_ms_est"]
                r["tick_ratio"] = r["tick_us"] / ref["solve"].median_us
        out += rows
    return out


def kicked_walk() -> dict[str, Any]:
    """Two steps and two 0.1 m/s COG kicks (tests/test_backends.py): lmpc's ZMP constraints
    become active."""
    sc = copy.deepcopy(example("three_steps"))
    sc["dt"] = 0.01
    sc["footsteps"] = [{"side": "right", "x": 0.15, "y": -0.1}, {"side": "left", "x": 0.3, "y": 0.1}]
    sc["timing"]["final_stop"] = 2.0
    sc["disturbances"] = [{"t": 2.2, "com_vel_delta": [0.1, 0.1]}, {"t": 4.0, "com_vel_delta": [0.1, -0.1]}]
    return sc


def recorded_qps(sc: dict[str, Any]) -> tuple[FixedQP, list[tuple[Any, Any, Any]]]:
    """The lmpc QP of ``sc`` and the vectors ``(q, lower, upper)`` of every QP that
    ``lmpc[quadprog]`` solves planning it (events included), in order."""
    pl = get_planner("lmpc", solver="quadprog")
    scenario = load_scenario(sc)
    _, qp = pl.built_for(problem_at(scenario, FootstepTimeline.from_scenario(scenario),
                                    initial_state(scenario)))
    seen: list[tuple[Any, Any, Any]] = []
    solve = qp.solve

    def record(q: Any, lower: Any = None, upper: Any = None, initial: Any = None) -> Any:
        seen.append((q.copy(), lower.copy(), upper.copy()))
        return solve(q, lower, upper)

    qp.solve = record
    mpcpush.plan(sc, pl)
    return qp, seen


def qp_callers(qp: FixedQP, N: int) -> dict[str, Callable[[Any, Any, Any], Any]]:
    """Every way of solving the recorded QPs: ``(q, lower, upper) -> x``, each with its own
    solver instance (and warm-start history)."""
    P, G = qp.P, qp.G
    out: dict[str, Callable[[Any, Any, Any], Any]] = {}
    avail = available_qp_solvers()
    if "daqp" in avail:
        direct = FixedQP(P, G, "daqp")
        out["daqp_direct"] = lambda q, lo, hi: direct.solve(q, lo, hi)
        via = FixedQP(P, G, "daqp", direct=False)  # qpsolvers: one-sided rows [G; -G]
        out["daqp_qpsolvers"] = lambda q, lo, hi: via.solve(q, lo, hi)
    if "osqp" in avail:
        import osqp
        import scipy.sparse as sp

        fast = FixedQP(P, G, "osqp")
        previous: list[Any] = []

        def osqp_direct(q: Any, lo: Any, hi: Any) -> Any:
            x = fast.solve(q, lo, hi, initial=shifted(previous[0], N) if previous else None)
            previous[:] = [x]
            return x

        out["osqp_direct"] = osqp_direct
        old = osqp.OSQP()
        settings = {k: v for k, v in SETTINGS["osqp"].items() if k != "check_termination"}
        old.setup(sp.triu(sp.csc_matrix(P), format="csc"), np.zeros(len(P)), sp.csc_matrix(G),
                  -INFINITY * np.ones(len(G)), INFINITY * np.ones(len(G)), **settings)

        def osqp_before(q: Any, lo: Any, hi: Any) -> Any:
            old.update(q=q, l=np.maximum(lo, -INFINITY), u=np.minimum(hi, INFINITY))
            res = old.solve(raise_error=False)
            return res.x if res.info.status == "solved" else np.full(len(P), np.nan)

        out["osqp_before"] = osqp_before
    if "quadprog" in avail:
        ref = FixedQP(P, G, "quadprog")
        out["quadprog"] = lambda q, lo, hi: ref.solve(q, lo, hi)
    return out


def qp_comparison(quick: bool) -> dict[str, Any]:
    """Per-QP times (interleaved QP by QP), minimiser error against quadprog, and the lmpc
    COG with each direct solver against lmpc[quadprog]."""
    sc = kicked_walk()
    qp, seen = recorded_qps(sc)
    if quick:
        seen = seen[:20]
    N = len(qp.P) // 2
    callers = qp_callers(qp, N)
    rounds = 1 if quick else 3
    samples: dict[str, list[int]] = {k: [] for k in callers}
    xs: dict[str, list[Any]] = {k: [] for k in callers}
    clock = time.perf_counter_ns
    for r in range(rounds):
        for q, lo, hi in seen:
            for name, call in callers.items():
                t = clock()
                x = call(q, lo, hi)
                samples[name].append(clock() - t)
                if r == 0:
                    xs[name].append(x)
    out: dict[str, Any] = {"qps": len(seen), "variables": len(qp.P), "constraints": len(qp.G),
                           "rounds": rounds, "solvers": {}}
    base = np.array(xs["quadprog"]) if "quadprog" in xs else None
    for name in callers:
        row: dict[str, Any] = {"qp": Stats.of(samples[name])}
        if base is not None:
            row["x_error"] = float(np.abs(np.array(xs[name]) - base).max())
        out["solvers"][name] = row
    ref = mpcpush.plan(sc, "lmpc", solver="quadprog")
    for solver in ("daqp", "osqp"):
        if solver in available_qp_solvers():
            plan = mpcpush.plan(sc, "lmpc", solver=solver)
            out["solvers"][f"{solver}_direct"]["cog_error_m"] = float(np.abs(plan.com - ref.com).max())
            out["solvers"][f"{solver}_direct"]["zmp_margin_min_m"] = float(plan.zmp_margin.min())
    med = {k: v["qp"].median_us for k, v in out["solvers"].items()}
    tg: dict[str, Any] = {}
    for solver, limit in TARGET_QP_US.items():
        key = f"{solver}_direct"
        if key in med:
            err = out["solvers"][key].get("cog_error_m", np.inf)
            tg[f"{key}_us"] = med[key]
            tg[f"{key}_ok"] = med[key] <= limit and err < COG_TOLERANCE[solver]
    if "daqp_direct" in med:
        tg["daqp_qpsolvers_over_direct"] = med["daqp_qpsolvers"] / med["daqp_direct"]
    if "osqp_direct" in med:
        tg["osqp_before_over_direct"] = med["osqp_before"] / med["osqp_direct"]
    out["targets"] = tg
    return out


QP_COLUMNS = [
    Column("solver", "QP call"), Column("median", "p50 µs", "{:.1f}"), Column("p99", "p99 µs", "{:.1f}"),
    Column("x_error", "max |x - quadprog|", "{:.1e}"),
    Column("cog_error_m", "lmpc |Δcog| vs quadprog m", "{:.1e}"),
]


def flat(r: dict[str, Any]) -> dict[str, Any]:
    row = dict(r)
    for key in ("build", "solve", "qp"):
        s = r.get(key)
        if isinstance(s, Stats):
            row[f"{key}_med"], row[f"{key}_p99"] = s.median_us, s.p99_us
    row["build_ms"] = row.get("build_med", float("nan")) / 1e3
    row["dev_mm"] = 1e3 * r["deviation_m"] if "deviation_m" in r else None
    row["status"] = r["status"].split(":")[0] if r["status"].startswith("error") else r["status"]
    return row


COLUMNS = [
    Column("scenario", "scenario"), Column("planner", "planner"), Column("build_ms", "build ms", "{:.3g}"),
    Column("solve_ms_est", "solve ms", "{:.3g}"), Column("ticks", "ticks"),
    Column("tick_us", "µs/tick", "{:.3g}"), Column("qp_med", "QP p50 µs", "{:.3g}"),
    Column("qp_p99", "QP p99 µs", "{:.3g}"), Column("build_ratio", "build ×", "{:.3g}"),
    Column("solve_ratio", "solve ×", "{:.3g}"), Column("tick_ratio", "tick/analytic", "{:.3g}"),
    Column("dev_mm", "|Δcog| mm", "{:.2g}"), Column("status", "status"),
]


def plot(rows: Sequence[dict[str, Any]], out: Any) -> Any:
    """Build and solve time per planner (log scale), one group of bars per scenario."""
    plt = pyplot()
    names = list(dict.fromkeys(r["planner"] for r in rows))
    scs = list(dict.fromkeys(r["scenario"] for r in rows))
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
    width = 0.8 / len(scs)
    for ax, key, title in [(axes[0], "build_ms", "build (setup) [ms]"),
                           (axes[1], "solve_ms_est", "one planning call [ms]")]:
        for k, sc in enumerate(scs):
            vals = [next((flat(r).get(key) for r in rows if r["planner"] == n and r["scenario"] == sc), None)
                    for n in names]
            vals = [v if v is not None and np.isfinite(v) else np.nan for v in vals]
            ax.barh(np.arange(len(names)) + k * width, vals, height=width, label=sc)
        ax.set(xscale="log", title=title)
        ax.set_yticks(np.arange(len(names)) + 0.4 - width / 2, names, fontsize=8)
    axes[1].legend(fontsize=7)
    return save_figure(fig, out, NAME)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--tick-limit", type=int, default=None,
                   help="ticks timed for forced (unvalidated) solvers (default 200, quick 10)")
    args = p.parse_args(argv)
    tick_limit = args.tick_limit or (10 if args.quick else 200)
    info = machine_report()
    header("Planners: build and solve per planning call", info)
    rows = measure(args.quick, tick_limit)
    print(table([flat(r) for r in rows], COLUMNS), "\n")
    for r in rows:
        if r["status"].startswith("error"):
            print(f"{r['scenario']} {r['planner']}: {r['status']}")
    qps = qp_comparison(args.quick)
    print(f"\nlmpc QP ({qps['variables']} variables, {qps['constraints']} two-sided constraints), "
          f"{qps['qps']} QPs x {qps['rounds']} rounds, interleaved:\n")
    print(table([{"solver": k, "median": v["qp"].median_us, "p99": v["qp"].p99_us,
                  **{f: v.get(f) for f in ("x_error", "cog_error_m")}}
                 for k, v in qps["solvers"].items()], QP_COLUMNS), "\n")
    for k, v in qps["targets"].items():
        print(f"{k}: {v:.3g}" if isinstance(v, float) else f"{k}: {v}")
    payload = write_results(args.out, NAME, args, {"rows": rows, "tick_limit": tick_limit, "qp": qps},
                            info)
    plot(rows, args.out)
    return payload


if __name__ == "__main__":
    main(sys.argv[1:])
