"""The built-in robot's short push and walk as reference data: ``builtin_reference.npz`` and
``builtin_reference.json``.

``python tests/data/builtin_reference.py COMMIT`` runs a 6 s push (the default options: one
pushing phase, its replan and a step) and a generated walk of 2 steps, and stores every logged
array (the log as means over blocks of :data:`EVERY` control steps, the video log and, for the
walk, its plan) in the ``.npz`` (``push/NAME``, ``walk/NAME``), and in the ``.json`` the
summaries without their wall-clock numbers, options and versions, the commit and the builds
that made them.

``tests/test_robot_jobs.py`` runs the same two jobs with ``robot="builtin"`` and compares within
the tolerances of :data:`TOLERANCE` (per unit of the channel, from the log's ``CHANNELS``), on
any CPU and any build: the bits of a simulation depend on the CPU, numpy's and OpenBLAS's
kernels and MuJoCo's version, its physics to far less than these tolerances.

History: digests of every array (bit for bit) from e899dd4 to 659253b, a test that skipped on
other builds; arrays within tolerances since then. Rewritten for issue 22 (figures measured from
the physics): the logs gained the contact solver's channels (``{left,right}_sole_force``,
``{left,right}_sole_pose``, ``{left,right}_palm_force``, ``object_pose``), ``footsteps_planned``
and ``phase_schedule``, the summaries the measured figures of ``docs/metrics.md`` in place of
the misleading keys; every array stored before kept its values (bit for bit, against the
former code on the same machine and builds).
"""

from __future__ import annotations

import json
import platform
import re
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

PUSH_DURATION = 6.0  # [s]
WALK_STEPS = 2
EVERY = 50
"""Rows averaged into one stored row: 0.1 s of control steps. A contact force chatters from step
to step, and another CPU shifts an impact by a step: sample by sample the 6 s push then differs
by up to 69 N and 15 mm of measured ZMP, its 0.1 s means by 2.2 N and 1 mm."""
WALL = {"wall_time", "real_time_factor", "replan_times_us", "plan_solve_s", "options", "versions",
        "robot"}
"""Summary keys left out: measured on the wall clock, or the record of the inputs."""
PACKAGES = ("numpy", "scipy", "mujoco", "placo", "pin")
"""The builds the bits depend on (recorded, not required)."""
PATH = Path(__file__).with_suffix(".json")
ARRAYS = PATH.with_suffix(".npz")

TOLERANCE = {"m": 1e-2, "m/s": 1e-2, "N": 10.0, "rad": 3e-2, "quaternion": 3e-2, "s": 1e-9,
             "-": 0.1}
"""Absolute tolerance of a stored row against the reference, by the unit ``CHANNELS`` gives the
channel (the loosest of several: ``qpos_video`` is [m, quaternion, rad]), about 3x the worst
difference measured on an AMD EPYC against this reference (written with MuJoCo 4.2.0):

- numpy's AVX2/FMA3 and OpenBLAS's Sandybridge kernels instead of the native ones: the push's
  measured ZMP 1.0 mm, object 0.2 mm, qpos_video 1.9 mm, COG velocity 0.4 mm/s, floor force
  2.2 N, hand force 1.2 N, joint targets 1.2 mrad; the walk 1e-10 at most.
- MuJoCo 4.0.1: measured ZMP 5.0 mm, object 2.1 mm, qpos_video 9.8 mm, COG velocity 0.9 mm/s,
  floor force 2.5 N, hand force 2.1 N, joint targets 9.0 mrad; the walk 1e-10 at most.
- phases and cycles: equal in both."""
SUMMARY_RTOL = 1e-2
"""Relative tolerance of a summary number (and :data:`SUMMARY_ATOL` absolute): measured 3e-3
at worst (the object's displacement, MuJoCo 4.0.1), 3e-4 with the other kernels."""
SUMMARY_ATOL = 1e-3
PEAKS = ("hand_force_peak_n", "hand_force_single_support_max_n", "wrist_force_single_support_max_n")
"""Summary figures that are the largest sample of a contact force [N]: within ``TOLERANCE["N"]``
absolute, not :data:`SUMMARY_RTOL`. The palm force chatters at ~53 Hz (0-32 N peak to peak in
the default push), so which sample is the largest moves with the last bits: 36.3 N on the
reference build, 39.3 N under CI's second-CPU kernels."""
UNCOMPARED = ("hand_force_peak_t_s",)
"""Summary figures not compared: the time of that largest sample (1.648 s on the reference
build, 2.524 s under the second-CPU kernels: any row of the chatter); both must be numbers
within the run or both null."""


def tolerance(description: str) -> float:
    """The :data:`TOLERANCE` of a ``CHANNELS`` description's unit: its last ``[...]`` (the
    loosest of the units it lists; ``-`` without one)."""
    found = re.findall(r"\[([^\]]*)\]", description)
    units = [u.strip() for u in found[-1].split(",")] if found else ["-"]
    return max(TOLERANCE[u] for u in units)


def kept(summary: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps({k: v for k, v in summary.items() if k not in WALL}))


def builds() -> dict[str, str]:
    """The machine and the versions of :data:`PACKAGES`."""
    from importlib import metadata

    return {"machine": platform.machine(), **{p: metadata.version(p) for p in PACKAGES}}


def thinned(arrays: dict[str, Any]) -> dict[str, np.ndarray]:
    """Per-step arrays as means over blocks of :data:`EVERY` rows (NaN where a block has none);
    the video log and the other arrays whole."""
    n = len(arrays["t"])
    blocks = n // EVERY
    out = {}
    for name, value in sorted(arrays.items()):
        a = np.asarray(value)
        if a.ndim >= 1 and len(a) == n and a.dtype.kind == "f" and not name.endswith("_video"):
            rows = a[:blocks * EVERY].reshape(blocks, EVERY, *a.shape[1:])
            with warnings.catch_warnings():  # a block without a finite row (no contact): NaN
                warnings.simplefilter("ignore", RuntimeWarning)
                out[name] = np.nanmean(rows, axis=1)
        else:
            out[name] = a
    return out


def push_run(**robot: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The thinned log (and video log) and the kept summary of the short default push."""
    from mpcpush.jobs.push import PushOptions, run_push

    result = run_push(PushOptions(duration=PUSH_DURATION, **robot))
    return thinned({**result.arrays, **result.video_log}), kept(result.summary)


def walk_run(**robot: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The thinned log (and video log, plan) and the kept summary of the short generated walk."""
    from mpcpush.jobs.walk import WalkOptions, walk

    result = walk(None, WalkOptions(steps=WALK_STEPS, progress=False, plots=False, **robot))
    arrays = thinned({**result.log.arrays(), "zmp_margin": result.zmp_margin,
                      **result.contacts, **result.video_log})
    plan = {"plan_t": result.plan.t, "plan_com": result.plan.com, "plan_zmp": result.plan.zmp}
    return {**arrays, **plan}, kept(result.summary.to_dict())


def main() -> None:
    commit = sys.argv[1] if len(sys.argv) > 1 else "unknown"
    push_arrays, push_summary = push_run()
    walk_arrays, walk_summary = walk_run()
    PATH.write_text(json.dumps({"commit": commit, "builds": builds(), "every": EVERY,
                                "push": push_summary, "walk": walk_summary}, indent=1) + "\n")
    np.savez_compressed(ARRAYS, **{f"push/{k}": v for k, v in push_arrays.items()},
                        **{f"walk/{k}": v for k, v in walk_arrays.items()})
    print(f"wrote {PATH} and {ARRAYS}")


if __name__ == "__main__":
    main()
