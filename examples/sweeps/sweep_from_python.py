"""A sweep from Python, with a planner of one's own among the built-in ones.

The spec is the dict form of a sweep TOML file (``mpcpush sweep`` reads the same keys): short
walks over a planner axis, one of them ``small-mpc`` from ``examples/planning/own_planner.py``,
registered in this session; the sweep's worker processes register it again (it travels with
each run as ``own_planner:SmallMPC`` with its folder). ``python sweep_from_python.py [OUT_DIR]
[STEPS] [ENGINE]`` (default: a temporary directory, 2 steps, ``local``; ``ray`` needs the extra).
"""

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "planning"))  # own_planner.py

from own_planner import SmallMPC

import mpcpush
from mpcpush.api import load_sweep, make_engine, run_sweep


def main() -> int:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="mpcpush-sweep-"))
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    engine = make_engine(sys.argv[3] if len(sys.argv) > 3 else "local", workers=2)
    mpcpush.register_planner("small-mpc", SmallMPC)
    spec = load_sweep({"description": "own planner vs analytic", "job": "walk",
                       "base": {"steps": steps}, "axes": {"planner": ["analytic", "small-mpc"]}})
    report = run_sweep(spec, out, engine, progress=False)
    for row in report.rows:
        print(f"{row['planner']:<10} {row['outcome']:<8} walked {float(row['distance']):.3f} m, COG error "
              f"max {1e3 * float(row['com_tracking_error_max']):.1f} mm (run {row['run_id']})")
    print(f"results: {out / 'results.csv'}")
    return 0 if report.outcomes.get("ok", 0) == len(report.rows) else 1


if __name__ == "__main__":  # the worker processes import this file again: run only here
    sys.exit(main())
