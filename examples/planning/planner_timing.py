"""How long does a planning call take? Build (once per timing) and solve (every replan), per planner.

A replan is one more ``trajectory(problem)`` call from the measured state: the build is cached
by :meth:`Planner.build_key`, so only the solve is paid again. ``python planner_timing.py
[PLANNER,...] [REPEATS]`` (default: analytic, preview, lmpc; 20 repeats; medians in ms).
"""

import statistics
import sys
import time

import mpcpush
from mpcpush.api import FootstepTimeline, LIPMState

names = sys.argv[1].split(",") if len(sys.argv) > 1 else ["analytic", "preview", "lmpc"]
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 20
sc = mpcpush.load_scenario("three_steps")
timeline = FootstepTimeline.from_scenario(sc)
start = mpcpush.problem_at(sc, timeline, LIPMState.make(0.0, sc.initial_com, sc.initial_com_vel,
                                                        sc.initial_zmp, sc.initial_zmp_vel))
print(f"{'planner':<12} {'build ms':>9} {'solve ms':>9} {'replan ms':>10}")
for name in names:
    planner = mpcpush.get_planner(name)
    t = time.perf_counter()
    built = planner.build(start)
    build = time.perf_counter() - t
    solves = []
    for _ in range(repeats):
        t = time.perf_counter()
        planner.solve(start, built)
        solves.append(time.perf_counter() - t)
    mid = planner.trajectory(start).evaluate(1.1)  # replan mid swing from the planned state
    kicked = LIPMState.make(1.1, mid.com[0], mid.com_vel[0] + (0.05, 0.02), mid.zmp(sc.omega)[0],
                            mid.zmp_vel(sc.omega)[0])
    replan = mpcpush.problem_at(sc, timeline, kicked)
    planner.trajectory(replan)  # the first call at the new timing builds
    replans = []
    for _ in range(repeats):
        t = time.perf_counter()
        planner.trajectory(replan)
        replans.append(time.perf_counter() - t)
    print(f"{name:<12} {1e3 * build:>9.2f} {1e3 * statistics.median(solves):>9.2f} "
          f"{1e3 * statistics.median(replans):>10.2f}")
