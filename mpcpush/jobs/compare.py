"""Compare planners on one scenario against the analytic plan (Harada et al. 2004).

:func:`compare` plans the scenario with each planner and returns one :class:`ComparisonRow`
per planner; :func:`format_table` prints them; :func:`plot_overlay` draws COG and ZMP of all
plans over time (a matplotlib ``Figure``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from mpcpush.output.figures.plan import plans_figure
from mpcpush.planning.interface import Plan
from mpcpush.planning.options import check_planner_names
from mpcpush.planning.scenario_plan import event_timelines, plan, planner_for
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import Scenario, load_scenario

AGREEMENT_M = 5e-3
"""Bound on |COG - analytic COG| outside the first and last ``EDGE_S`` [m] (issue's tolerance)."""
EDGE_S = 0.5
"""Start and end excluded from the agreement check: preview needs its window there [s]."""
REST_M = 1e-2
"""Bound on the final COG's distance to the final support centre [m]."""
MARGIN_TOL_M = 1e-6
"""ZMP margin tolerance of the planners with support-polygon constraints [m]."""
CONSTRAINED = ("lmpc", "nmpc")


@dataclass(frozen=True)
class ComparisonRow:
    """One planner against the analytic plan (same samples).

    Attributes:
        planner: registry name.
        com_max, com_rms: (2,) max and RMS |COG - analytic COG| per axis [m].
        com_max_inner: (2,) max |COG - analytic COG| outside the first and last ``EDGE_S`` [m].
        zmp_tracking_max: max |ZMP - reference ZMP| over both axes [m].
        zmp_margin_min: min signed distance of the ZMP to the support polygon [m].
        final_offset: distance of the final COG to the final support centre [m].
        solve_ms_per_call: planner solve time per planning call [ms].
        build_ms: total build time [ms]. wall_ms: the whole ``plan`` call [ms].
    """

    planner: str
    com_max: tuple[float, float]
    com_rms: tuple[float, float]
    com_max_inner: tuple[float, float]
    zmp_tracking_max: float
    zmp_margin_min: float
    final_offset: float
    solve_ms_per_call: float
    build_ms: float
    wall_ms: float
    plan: Plan | None = field(default=None, repr=False, compare=False)


@dataclass(frozen=True)
class Check:
    """One pass/fail check of the cross-validation: ``value`` against ``bound`` [m]."""

    planner: str
    name: str
    value: float
    bound: float
    passed: bool


def compare(scenario: str | Path | Mapping[str, Any] | Scenario,
            planners: Sequence[str] = ("analytic", "preview", "lmpc"),
            options: Mapping[str, Mapping[str, Any]] | None = None,
            progress: Callable[[str, float | None], None] | None = None) -> list[ComparisonRow]:
    """Plan ``scenario`` with every planner (``options[name]`` to its constructor).

    The analytic plan is the baseline of the differences; each row keeps its plan
    (:attr:`ComparisonRow.plan`). ``progress(name, None)`` is called before each planner plans
    and ``progress(name, seconds)`` after it (the receding-horizon planners take seconds).
    """
    sc = load_scenario(scenario)
    planners = check_planner_names(planners)
    options = options or {}
    for name in planners:
        planner_for(name, options.get(name, {}))  # bad options fail before any planning
    replanned = [tl for _, kind, _, tl in event_timelines(sc) if kind == "replan"]
    final = (replanned[-1] if replanned else FootstepTimeline.from_scenario(sc)).final_zmp
    def timed(name: str) -> tuple[Plan, float]:
        if progress is not None:
            progress(name, None)
        t = time.perf_counter()
        result = plan(sc, name, **options.get(name, {}))
        wall = time.perf_counter() - t
        if progress is not None:
            progress(name, wall)
        return result, wall

    base, base_wall = timed("analytic")
    rows = []
    for name in planners:
        p, wall = (base, base_wall) if name == "analytic" else timed(name)
        rows.append(replace(row(name, p, base, wall, final), plan=p))
    return rows


def row(name: str, p: Plan, base: Plan, wall_s: float, final_zmp: np.ndarray) -> ComparisonRow:
    """The comparison of plan ``p`` with the baseline ``base`` (same sample times)."""
    n = min(len(p.t), len(base.t))
    d = np.abs(p.com[:n] - base.com[:n])
    inner = (p.t[:n] > p.t[0] + EDGE_S) & (p.t[:n] < p.t[n - 1] - EDGE_S)
    di = d[inner] if inner.any() else d
    calls = max(p.timings.get("calls", 1.0), 1.0)
    margin = float(np.min(p.zmp_margin)) if p.zmp_margin is not None else float("nan")
    return ComparisonRow(
        name,
        (float(d[:, 0].max()), float(d[:, 1].max())),
        (float(np.sqrt(np.mean(d[:, 0] ** 2))), float(np.sqrt(np.mean(d[:, 1] ** 2)))),
        (float(di[:, 0].max()), float(di[:, 1].max())),
        float(np.abs(p.zmp - p.zmp_ref).max()),
        margin,
        float(np.linalg.norm(p.com[-1] - final_zmp)),
        1e3 * p.timings.get("solve_s", 0.0) / calls,
        1e3 * p.timings.get("build_s", 0.0),
        1e3 * wall_s,
    )


def checks(rows: Sequence[ComparisonRow], closed_loop: bool = False) -> list[Check]:
    """The issue's cross-validation checks on ``rows``.

    Every planner: the COG ends within ``REST_M`` of the final support centre. Planners with
    ZMP constraints: margin >= -``MARGIN_TOL_M``. Without disturbances (``closed_loop`` False;
    with them the closed loops legitimately differ): every planner within ``AGREEMENT_M`` of
    the analytic COG outside the first and last ``EDGE_S``.
    """
    out = []
    for r in rows:
        out.append(Check(r.planner, "final COG to support centre <=", r.final_offset, REST_M,
                         r.final_offset <= REST_M))
        if r.planner in CONSTRAINED:
            out.append(Check(r.planner, "min ZMP margin >=", r.zmp_margin_min, -MARGIN_TOL_M,
                             r.zmp_margin_min >= -MARGIN_TOL_M))
        if not closed_loop and r.planner != "analytic":
            v = max(r.com_max_inner)
            out.append(Check(r.planner, "inner |COG - analytic| <=", v, AGREEMENT_M, v <= AGREEMENT_M))
    return out


def format_table(rows: Sequence[ComparisonRow]) -> str:
    """A fixed-width text table of ``rows`` (lengths in mm, times in ms)."""
    head = (f"{'planner':<11} {'dCOG max x':>10} {'y':>7} {'rms x':>7} {'y':>7} {'inner x':>7} "
            f"{'y':>7} {'ZMP err':>8} {'margin':>7} {'solve/call':>10} {'build':>7}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r.planner:<11} {1e3 * r.com_max[0]:>10.3f} {1e3 * r.com_max[1]:>7.3f} "
            f"{1e3 * r.com_rms[0]:>7.3f} {1e3 * r.com_rms[1]:>7.3f} {1e3 * r.com_max_inner[0]:>7.3f} "
            f"{1e3 * r.com_max_inner[1]:>7.3f} {1e3 * r.zmp_tracking_max:>8.2f} "
            f"{1e3 * r.zmp_margin_min:>7.1f} {r.solve_ms_per_call:>10.2f} {r.build_ms:>7.2f}")
    lines.append(f"lengths in mm (COG differences to analytic; inner: without the first and last "
                 f"{EDGE_S} s), times in ms")
    return "\n".join(lines)


def format_checks(results: Sequence[Check]) -> str:
    """One line per check: PASS/FAIL, planner, check and bound, measured value (mm)."""
    return "\n".join(f"{'PASS' if c.passed else 'FAIL'}  {c.planner:<11} {c.name:<32} "
                     f"{1e3 * c.bound:>8g} mm: {1e3 * c.value:9.4f} mm" for c in results)


def plot_overlay(rows: Sequence[ComparisonRow]) -> Figure:
    """COG and ZMP of each compared planner over time, both axes (the rows' plans)."""
    return plans_figure({r.planner: r.plan for r in rows if r.plan is not None})
