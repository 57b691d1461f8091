"""Walk the humanoid in MuJoCo on a planner's COG plan (``mpcpush walk`` in Python).

``python examples/walking/walk.py [STEPS] [PLANNER] [OUT_DIR]``: a generated straight walk of
STEPS steps (default 4) on PLANNER's plan (default analytic); with OUT_DIR, summary.json, log.npz
and walk.png are written there.
"""

import sys

from mpcpush.api import WalkOptions, walk

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 4
planner = sys.argv[2] if len(sys.argv) > 2 else "analytic"
out = sys.argv[3] if len(sys.argv) > 3 else None

result = walk(None, WalkOptions(planner=planner, steps=steps, progress=False), out)
s = result.summary
print(f"{planner}: walked {s.distance:.3f} m of {s.planned_distance:.3f} m planned in {s.sim_time:.1f} s; "
      f"fell: {s.fell}")
print(f"COG error max {1e3 * s.com_tracking_error_max:.1f} mm, min ZMP margin "
      f"{1e3 * s.zmp_margin_measured_min_m:.1f} mm, real-time factor {s.real_time_factor:.2f}")
log = result.log  # one row per control step: log["t"], log["com"], log["zmp"], log["left_foot"], ...
print(f"{len(log['t'])} log rows; channels: {', '.join(sorted(log.arrays())[:8])}, ...")
for kind, path in result.files.items():
    print(f"wrote {kind}: {path}")
sys.exit(1 if s.fell else 0)
