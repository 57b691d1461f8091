"""The replan as the pushing loop calls it, beside the micro-benchmark (``replan.py``'s table).

The default push (:func:`mpcpush.jobs.push.push_loop`, in process) runs with the parts of the
controller's replan wrapped (:class:`~mpcpush.control.pushing.PushingController`'s
``_new_cycle``: the cycle, its phase timeline and its planning problem built from the measured
state, the planner's ``trajectory``, the plan's reference on the control grid and the feet's
schedule). Each part's wall time is what the loop pays, right after MuJoCo and the IK ran.
Then every replan of the run is timed again out of the loop, warm and interleaved, from the
arguments the loop passed: the problem's construction, the planner on the loop's problem
(its timing cached, as in the loop's later replans; and a fresh planner: a new timing), for the
analytic planner its core ``connect`` on that problem, and the micro-benchmark: the same planner
on ``replan.py``'s 3-step replan (``replan_case(3)``).

Used by ``python bench/replan.py [--loop-planners NAME ...]``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np
from common import Column, time_interleaved

import mpcpush.control.pushing as pushing
from mpcpush.jobs.push import PushOptions, push_loop
from mpcpush.solvers import get_planner
from mpcpush.solvers.analytic import AnalyticPlanner, connect

PARTS = ("pushing_cycle", "plan_timeline", "cycle_problem", "PlanReference", "TimelineFeet")
"""The module-level calls of ``PushingController._new_cycle`` besides the planner, in order."""


@contextmanager
def captured() -> Iterator[list[dict[str, Any]]]:
    """During the block, one record per ``_new_cycle`` call: each part's wall time [ns] (and
    ``trajectory``, ``total``) and the arguments of the construction calls (``args``)."""
    records: list[dict[str, Any]] = []
    saved = {name: getattr(pushing, name) for name in PARTS}
    new_cycle = pushing.PushingController._new_cycle
    clock = time.perf_counter_ns

    def wrap(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            t = clock()
            out = fn(*args, **kwargs)
            records[-1][name] = clock() - t
            records[-1]["args"][name] = (args, kwargs)
            return out
        return timed

    def timed_cycle(self: Any, state: Any, step: float) -> float:
        records.append({"args": {}, "t": float(state.t)})
        t = clock()
        solve = new_cycle(self, state, step)
        records[-1]["total"] = clock() - t
        records[-1]["trajectory"] = 1e9 * solve
        records[-1]["problem"] = records[-1]["args"]["cycle_problem"]
        return solve

    for name, fn in saved.items():
        setattr(pushing, name, wrap(name, fn))
    pushing.PushingController._new_cycle = timed_cycle  # type: ignore[method-assign]
    try:
        yield records
    finally:
        for name, fn in saved.items():
            setattr(pushing, name, fn)
        pushing.PushingController._new_cycle = new_cycle  # type: ignore[method-assign]


def construction(args: dict[str, Any]) -> Callable[[], Any]:
    """The problem's construction of one replan from the loop's arguments (cycle, timeline,
    problem), returning the problem."""
    (cycle_args, cycle_kw), (tl_args, _), (pb_args, pb_kw) = (
        args["pushing_cycle"], args["plan_timeline"], args["cycle_problem"])
    state = tl_args[1]

    def build() -> Any:
        cycle = pushing.pushing_cycle(*cycle_args, **cycle_kw)
        timeline = pushing.plan_timeline(cycle, state)
        return pushing.cycle_problem(cycle, *pb_args[1:-1], timeline, **pb_kw)

    return build


def in_loop(planner: str, duration: float, budget_s: float, micro: Any) -> dict[str, Any]:
    """The push of ``duration`` [s] with ``planner``: per replan, the loop's part times and the
    warm re-runs (module docstring); ``micro`` is ``replan.py``'s 3-step replan case."""
    options = PushOptions(duration=duration, planner=planner).resolved()
    with captured() as records:
        loop, controller = push_loop(options)
        loop.run(controller, options.duration)
    replans = records[1:]  # records[0]: the first plan, before the loop
    rows = []
    micro_planner = get_planner(planner)  # the micro-benchmark's timing cached and mapped
    micro_planner.trajectory(micro.problem)
    micro_planner.trajectory(micro.problem)
    m = micro.problem.initial
    micro_rows = (m.com, m.com_vel, m.zmp, m.zmp_vel)
    for r in replans:
        build = construction(r["args"])
        problem = build()
        cached = get_planner(planner)
        cached.trajectory(problem)
        cached.trajectory(problem)  # the timing's second connection: its map, when it applies
        fns: dict[str, Callable[[], Any]] = {
            "construction": build, "trajectory_cached": lambda p=problem, c=cached: c.trajectory(p),
            "trajectory_new_timing": lambda p=problem: get_planner(planner).trajectory(p),
            "micro_api": lambda: micro_planner.trajectory(micro.problem)}
        if isinstance(cached, AnalyticPlanner):
            Z, ref, s = cached.built_for(problem), cached.reference(problem), problem.initial
            rows_in = (s.com, s.com_vel, s.zmp, s.zmp_vel)
            fns["connect"] = lambda Z=Z, ref=ref, rows=rows_in: connect(Z, ref, rows)
            fns["micro_connect"] = lambda: connect(micro.Z, micro.ref, micro_rows)
        warm = time_interleaved(fns, budget_s, lo=3, hi=2000)
        loop_us = {k: r.get(k, 0.0) / 1e3 for k in (*PARTS, "trajectory", "total")}
        loop_us["problem"] = sum(loop_us[k] for k in PARTS[:3])
        rows.append({"planner": planner, "t": r["t"], "loop": loop_us,
                     "warm": {k: v.median_us for k, v in warm.items()}})
    return {"planner": planner, "duration_s": duration, "replans": rows, **summary(rows)}


def summary(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Medians over the replans of a run: the loop's replan (problem + trajectory), its parts,
    the warm re-runs and the ratios."""
    if not rows:
        return {}

    def med(key: Callable[[dict[str, Any]], float]) -> float:
        return float(np.median([key(r) for r in rows]))

    out = {"loop_problem_us": med(lambda r: r["loop"]["problem"]),
           "loop_trajectory_us": med(lambda r: r["loop"]["trajectory"]),
           "loop_replan_us": med(lambda r: r["loop"]["problem"] + r["loop"]["trajectory"]),
           "loop_total_us": med(lambda r: r["loop"]["total"]),
           "loop_reference_us": med(lambda r: r["loop"]["PlanReference"] + r["loop"]["TimelineFeet"]),
           **{f"warm_{k}_us": med(lambda r, k=k: r["warm"][k]) for k in rows[0]["warm"]}}
    out["loop_over_micro_api"] = out["loop_replan_us"] / out["warm_micro_api_us"]
    if "warm_connect_us" in out:
        out["loop_over_connect"] = out["loop_replan_us"] / out["warm_connect_us"]
        out["loop_over_micro_connect"] = out["loop_replan_us"] / out["warm_micro_connect_us"]
    return out


COLUMNS = [
    Column("planner", "planner"), Column("replans", "replans"),
    Column("loop_total_us", "in loop: whole replan µs", "{:.0f}"),
    Column("loop_problem_us", "problem built µs", "{:.0f}"),
    Column("loop_trajectory_us", "planner µs", "{:.0f}"),
    Column("loop_reference_us", "grid reference and feet µs", "{:.0f}"),
    Column("warm_construction_us", "warm: problem µs", "{:.1f}"),
    Column("warm_trajectory_cached_us", "planner, cached timing µs", "{:.1f}"),
    Column("warm_trajectory_new_timing_us", "planner, new timing µs", "{:.1f}"),
    Column("warm_connect_us", "connect µs", "{:.1f}"),
    Column("warm_micro_api_us", "micro: 3-step API µs", "{:.1f}"),
    Column("warm_micro_connect_us", "micro: 3-step connect µs", "{:.1f}"),
    Column("loop_over_micro_api", "loop / micro API", "{:.1f}"),
    Column("loop_over_micro_connect", "loop / micro connect", "{:.1f}"),
]
"""The table of :func:`in_loop` results (one row per planner, medians over its replans)."""


def table_rows(results: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One flat row per planner for :data:`COLUMNS`."""
    return [{**{k: v for k, v in r.items() if k != "replans"}, "replans": len(r["replans"])}
            for r in results]
