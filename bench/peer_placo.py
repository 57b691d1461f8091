"""How does the analytic planner compare with placo's walk pattern generator on the same footsteps?

placo (Rhoban) plans the COM of a walk with its ``WalkPatternGenerator``: one QP over the
jerk of a LIPM sampled per support (``single_support_timesteps`` per single support) with the
ZMP constrained in each support polygon. ``plan`` builds and solves it from the supports of a
footstep list, ``replan`` from the state of an old trajectory at ``t_replan``. The analytic
planner (Harada et al. 2004) plans the same footsteps (10, 20, 40 steps, right foot first,
0.17 m strides): a *plan* is a build of Z (banded LU) and one connection, a *replan* mid swing
of the first step is one connection with Z cached for that timing (through the planner API,
and the bare :func:`connect`: from the second connection of a timing on, its solution map;
and :func:`connect_banded`), or a build and a (banded) connection when the timing is new.
Both are timed in the same run; the ratio is placo / analytic.

Timing differences, both planners following the same footsteps: placo's start and end double
supports have one duration (0.78 s: 13 LIPM steps of 0.06 s), the analytic walk has a 0.8 s
first transfer and a 0.2 s final transfer then a 1.5 s stop.

Run ``python bench/peer_placo.py [--quick] [--out DIR]``.
"""

from __future__ import annotations

import itertools
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import placo
from common import Column, header, parser, pyplot, save_figure, table, time_interleaved, walk_scenario
from common import machine as machine_report
from common import write_json as write_results

from mpcpush.lipm.trajectory import state_at
from mpcpush.planning.interface import PlanningProblem
from mpcpush.planning.scenario_plan import initial_state, problem_at
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import Scenario, load_scenario
from mpcpush.solvers.analytic import AnalyticPlanner, connect, connect_banded
from mpcpush.wholebody.robot import load_robot

NAME = "peer_placo"
STEPS = (10, 20, 40)
REPLAN_T = 1.1  # [s] mid swing of the first step in both planners
TARGET_RATIO = 1000.0  # analytic at least this much faster than placo at 10 steps


def placo_parameters(sc: Scenario) -> placo.HumanoidParameters:
    """placo's walk parameters on the scenario's timing, pendulum and feet."""
    p = placo.HumanoidParameters()
    tm = sc.timing
    p.single_support_duration = tm.single_support
    p.single_support_timesteps = 10
    p.double_support_ratio = tm.double_support / tm.single_support
    p.startend_double_support_ratio = tm.first_double_support / tm.single_support
    p.walk_com_height = sc.com_height
    p.feet_spacing = sc.left_foot[1] - sc.right_foot[1]
    p.foot_length, p.foot_width = sc.foot_length, sc.foot_width
    return p


def placo_footstep(p: placo.HumanoidParameters, side: str, x: float, y: float) -> placo.Footstep:
    f = placo.Footstep(p.foot_width, p.foot_length)
    f.side = getattr(placo.HumanoidRobot_Side, side)
    frame = np.eye(4)
    frame[:2, 3] = (x, y)
    f.frame = frame
    return f


@dataclass
class PlacoWalk:
    """placo's pattern generator with the supports of the scenario's footsteps (plan and replan)."""

    wpg: placo.WalkPatternGenerator
    parameters: placo.HumanoidParameters  # the generator keeps a C++ reference: keep it alive
    plan_supports: Any
    replan_supports: Any
    com0: np.ndarray
    trajectory: Any = None

    @classmethod
    def of(cls, sc: Scenario, robot: placo.HumanoidRobot) -> PlacoWalk:
        p = placo_parameters(sc)
        first = sc.footsteps[0].side
        stance = "left" if first == "right" else "right"
        feet = {"left": sc.left_foot, "right": sc.right_foot}
        landings = [placo_footstep(p, s.side, s.x, s.y) for s in sc.footsteps]
        # plan: [swing foot, stance foot, landings...] from a start double support
        plan_steps = [placo_footstep(p, first, *feet[first]), placo_footstep(p, stance, *feet[stance])]
        supports = placo.FootstepsPlanner.make_supports(plan_steps + landings, 0.0, True,
                                                        p.has_double_support(), True)
        wpg = placo.WalkPatternGenerator(robot, p)
        com0 = np.array([*sc.initial_com, sc.com_height])
        walk = cls(wpg, p, supports, None, com0)
        walk.trajectory = walk.plan()
        # replan: from the current single support (on the stance foot) with the same landings
        current = walk.trajectory.get_support(REPLAN_T)
        rs = placo.FootstepsPlanner.make_supports([placo_footstep(p, stance, *feet[stance]), *landings],
                                                  current.t_start, False, p.has_double_support(), True)
        rs[0].elapsed_ratio = (REPLAN_T - current.t_start) / p.single_support_duration
        rs[0].time_ratio = 1.0
        walk.replan_supports = rs
        return walk

    def plan(self) -> Any:
        return self.wpg.plan(self.plan_supports, self.com0, 0.0)

    def replan(self) -> Any:
        return self.wpg.replan(self.replan_supports, self.trajectory, REPLAN_T)


@dataclass(frozen=True)
class AnalyticWalk:
    """The analytic planner's problems of the same walk: the plan and the replan at REPLAN_T."""

    plan_problem: PlanningProblem
    replan_problem: PlanningProblem

    @classmethod
    def of(cls, sc: Scenario) -> AnalyticWalk:
        timeline = FootstepTimeline.from_scenario(sc)
        first = problem_at(sc, timeline, initial_state(sc))
        traj = AnalyticPlanner().trajectory(first)
        return cls(first, problem_at(sc, timeline, state_at(traj, REPLAN_T)))

    def candidates(self) -> dict[str, Callable[[], Any]]:
        """Plan (new planner: build + solve), replan with Z cached, replan with a new timing."""
        cached = AnalyticPlanner()
        cached.trajectory(self.replan_problem)
        problems = itertools.cycle([replace(self.replan_problem), replace(self.replan_problem)])
        Z, ref, s = cached.built_for(self.replan_problem), cached.reference(self.replan_problem), \
            self.replan_problem.initial
        state = np.array((s.com, s.com_vel, s.zmp, s.zmp_vel))
        return {
            "analytic_plan": lambda: AnalyticPlanner().trajectory(self.plan_problem),
            "analytic_replan_cached": lambda: cached.trajectory(next(problems)),
            "analytic_connect": lambda: connect(Z, ref, state),
            "analytic_banded": lambda: connect_banded(Z, ref, state),
            "analytic_replan_new_timing": lambda: AnalyticPlanner().trajectory(self.replan_problem),
        }


def cog_difference(walk: PlacoWalk, an: AnalyticWalk, sc: Scenario) -> float:
    """Max |placo COM - analytic COM| [m] up to the last landing (the stops differ)."""
    t_end = FootstepTimeline.from_scenario(sc).landing_times[-1]
    t = np.arange(0.0, t_end, 0.01)
    traj = AnalyticPlanner().trajectory(an.plan_problem)
    ours = traj.evaluate(t).com
    theirs = np.array([walk.trajectory.get_p_world_CoM(float(x))[:2] for x in t])
    return float(np.abs(ours - theirs).max())


def measure(steps: int, robot: placo.HumanoidRobot, budget_s: float) -> dict[str, Any]:
    """placo plan/replan and the analytic plan/replans of one footstep plan, in one run."""
    sc = load_scenario(walk_scenario(steps))
    walk, an = PlacoWalk.of(sc, robot), AnalyticWalk.of(sc)
    cands = an.candidates()
    slow = time_interleaved({"placo_plan": walk.plan, "placo_replan": walk.replan, **cands},
                            budget_s=budget_s, lo=3, hi=200)
    fast = time_interleaved(cands, budget_s=budget_s / 4, lo=20, hi=5000)
    times = {"placo_plan": slow["placo_plan"], "placo_replan": slow["placo_replan"], **fast}
    med = {k: v.median_us for k, v in times.items()}
    return {
        "steps": steps, "times": times, "cog_difference_m": cog_difference(walk, an, sc),
        "placo_replan_success": bool(walk.replan().replan_success),
        "ratio_plan": med["placo_plan"] / med["analytic_plan"],
        "ratio_replan_cached": med["placo_replan"] / med["analytic_replan_cached"],
        "ratio_replan_connect": med["placo_replan"] / med["analytic_connect"],
        "ratio_replan_banded": med["placo_replan"] / med["analytic_banded"],
        "ratio_replan_new_timing": med["placo_replan"] / med["analytic_replan_new_timing"],
    }


COLUMNS = [
    Column("steps", "steps"), Column("placo_plan", "placo plan ms", "{:.3g}"),
    Column("placo_replan", "placo replan ms", "{:.3g}"),
    Column("analytic_plan", "analytic plan ms", "{:.3g}"),
    Column("analytic_replan_cached", "analytic replan (cached) ms", "{:.3g}"),
    Column("analytic_replan_new_timing", "analytic replan (new timing) ms", "{:.3g}"),
    Column("analytic_connect", "analytic connect ms", "{:.3g}"),
    Column("analytic_banded", "analytic banded ms", "{:.3g}"),
    Column("ratio_plan", "plan ×", "{:.0f}"), Column("ratio_replan_cached", "replan × (cached)", "{:.0f}"),
    Column("ratio_replan_connect", "replan × (connect)", "{:.0f}"),
    Column("ratio_replan_banded", "replan × (banded)", "{:.0f}"),
    Column("ratio_replan_new_timing", "replan × (new timing)", "{:.0f}"),
    Column("cog_difference_m", "max |Δcog| m", "{:.2g}"),
]


def flat(r: dict[str, Any]) -> dict[str, Any]:
    row = {k: v for k, v in r.items() if k != "times"}
    row.update({k: v.median_us / 1e3 for k, v in r["times"].items()})
    return row


def plot(rows: Sequence[dict[str, Any]], out: Any) -> Any:
    """Median plan and replan times against the number of steps (log scale)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    steps = [r["steps"] for r in rows]
    for key, style in [("placo_plan", "s-"), ("placo_replan", "s--"), ("analytic_plan", "o-"),
                       ("analytic_replan_cached", "o--"), ("analytic_replan_new_timing", "o:"),
                       ("analytic_connect", "x-."), ("analytic_banded", "+-.")]:
        ax.plot(steps, [r["times"][key].median_us / 1e3 for r in rows], style, label=key)
    ax.set(xscale="log", yscale="log", xlabel="footsteps", ylabel="median time [ms]",
           title="placo WalkPatternGenerator vs analytic")
    ax.legend(fontsize=7)
    return save_figure(fig, out, NAME)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, nargs="+", default=None, help=f"footstep counts (default {STEPS})")
    args = p.parse_args(argv)
    steps = args.steps or ((10,) if args.quick else STEPS)
    info = machine_report()
    header("placo WalkPatternGenerator vs analytic planner", info)
    robot = load_robot()
    rows = [measure(n, robot, 0.3 if args.quick else 3.0) for n in steps]
    by = {r["steps"]: r for r in rows}
    targets: dict[str, Any] = {}
    if 10 in by:
        targets = {"ratio_10_steps_replan_cached": by[10]["ratio_replan_cached"],
                   "ratio_10_steps_replan_connect": by[10]["ratio_replan_connect"],
                   "ratio_10_steps_plan": by[10]["ratio_plan"],
                   "replan_cached_ok": by[10]["ratio_replan_cached"] >= TARGET_RATIO,
                   "replan_connect_ok": by[10]["ratio_replan_connect"] >= TARGET_RATIO,
                   "plan_ok": by[10]["ratio_plan"] >= TARGET_RATIO}
    print(table([flat(r) for r in rows], COLUMNS), "\n")
    for k, v in targets.items():
        print(f"{k}: {v:.3g}" if isinstance(v, float) else f"{k}: {v}")
    payload = write_results(args.out, NAME, args, {"rows": rows, "targets": targets,
                                                   "replan_time_s": REPLAN_T}, info)
    if len(rows) > 1:
        plot(rows, args.out)
    return payload


if __name__ == "__main__":
    main(sys.argv[1:])
