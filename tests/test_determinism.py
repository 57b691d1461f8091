"""A run is a function of its options: two runs of the same push give the same log, bit for bit.

Run in two separate processes through the CLI (fresh interpreters, fresh MuJoCo and placo), so
nothing carried in memory (caches, warm starts, random state) can make them agree by accident.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.kernels  # stored data / same-process equality: also run under other kernels


REPEAT_RTOL = 1e-12
"""Two runs on one machine: every float array within this of its scale (measured: equal bit
for bit here; the tolerance leaves room for a BLAS that reduces in another order per run)."""


def push(out: Path) -> None:
    subprocess.run([sys.executable, "-m", "mpcpush", "push", "--duration", "1.6", "--quiet",
                    "--out", str(out)], check=True, capture_output=True, text=True)


def test_two_push_runs_write_the_same_log(tmp_path: Path) -> None:
    """Every array of log.npz is equal (NaN where NaN) between two runs of the same options."""
    first, second = tmp_path / "a", tmp_path / "b"
    push(first)
    push(second)
    a, b = np.load(first / "log.npz"), np.load(second / "log.npz")
    assert sorted(a.files) == sorted(b.files)
    for name in a.files:
        if a[name].dtype.kind in "fc":  # within REPEAT_RTOL of the array's scale, NaN where NaN
            scale = float(np.nanmax(np.abs(a[name]))) if np.isfinite(a[name]).any() else 0.0
            np.testing.assert_allclose(b[name], a[name], rtol=0, atol=REPEAT_RTOL * max(scale, 1.0),
                                       equal_nan=True, err_msg=name)
        else:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (first, second))
    wall = {"wall_time", "real_time_factor", "replan_times_us"}
    assert {k: v for k, v in sa.items() if k not in wall} == {k: v for k, v in sb.items() if k not in wall}
