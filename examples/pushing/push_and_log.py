"""Push a box and read the run's log: numpy always, pandas if it is installed (optional).

``python examples/pushing/push_and_log.py [SECONDS] [OUT_DIR]``: the paper's stop-and-push with
the built-in robot and a 5 kg box for SECONDS (default 12) of simulated time; the outputs of
``mpcpush push`` (summary.json, log.npz, the figures) go to OUT_DIR (default: a temporary one).
"""

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from mpcpush.api import PushOptions, run_push, write_outputs

seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 12.0
out = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(tempfile.mkdtemp(prefix="mpcpush-push-"))

result = run_push(PushOptions(mass=5.0, duration=seconds))
write_outputs(result, out)
summary = json.loads((out / "summary.json").read_text())
print(f"{summary['outcome']}: object moved {summary['object_displacement']:.3f} m, "
      f"{len(summary['replan_times'])} replans, measured steps {summary['step_lengths_measured_m']}")

log = np.load(out / "log.npz")  # one row per control step
t, force, pushing = log["t"], log["hand_force"], log["pushing"] > 0  # force: both hands [N]
print(f"{len(t)} rows over {t[-1]:.2f} s; pushing {pushing.mean():.0%} of the time with a mean "
      f"hand force of {force[pushing, 0].mean():.1f} N (desired {summary['desired_force']:g} N)")
try:
    import pandas as pd
except ImportError:
    print("pandas is not installed (optional: pip install pandas) - the log above is read with numpy")
else:
    columns = {f"{k}_{'xyz'[i]}": log[k][:, i] for k in ("com", "zmp", "object_pos") for i in range(2)}
    frame = pd.DataFrame({"t": t, **columns, "force_x": force[:, 0]}).set_index("t")
    print(frame.iloc[:: max(1, len(frame) // 5)].round(4))
