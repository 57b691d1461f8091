"""Plan a scenario and compare planners against the analytic plan (``mpcpush compare`` in Python).

``python examples/planning/plan_and_compare.py [SCENARIO] [PLANNER,...]``: a bundled example name
or a scenario JSON file (default ``three_steps``), the planners (default ``preview,lmpc``).
"""

import sys

import mpcpush
from mpcpush.api import checks, compare, format_checks, format_table

scenario = sys.argv[1] if len(sys.argv) > 1 else "three_steps"
planners = sys.argv[2].split(",") if len(sys.argv) > 2 else ["preview", "lmpc"]

plan = mpcpush.plan(scenario, "analytic")  # the COG plan, sampled every dt, checked
print(f"analytic: {len(plan.t)} samples over {plan.t[-1]:.2f} s; final COG {plan.com[-1].round(4)} m; "
      f"min ZMP margin {1e3 * plan.zmp_margin.min():.1f} mm")
state = plan.at(1.5)  # the planned LIPM state at any time
print(f"at t = 1.5 s: COG {state.com.round(4)} m, velocity {state.com_vel.round(4)} m/s")

rows = compare(scenario, ["analytic", *planners])  # every planner on the same scenario
print(format_table(rows))
results = checks(rows)  # the cross-validation: agreement with analytic, rest at the end
print(format_checks(results))
sys.exit(0 if all(c.passed for c in results) else 1)
