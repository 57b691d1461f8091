"""The built-in robot's short push and walk, digested: ``builtin_reference.json``.

``python tests/data/builtin_reference.py COMMIT`` writes, for a 6 s push (the default options:
one pushing phase, its replan and a step) and a generated walk of 2 steps, the SHA-256 of every
logged array (the log and the video log, bit for bit) and the summary without its wall-clock
numbers, its options and its versions; ``builtin_reference.npz`` holds the arrays of
:data:`NEAR` themselves. ``tests/test_robot_jobs.py`` runs the same two jobs with
``robot="builtin"`` and compares.

History: first written at commit e899dd4, before the jobs read the robot from a profile
(``PYTHONPATH`` set to an export of that commit); the profile-driven jobs gave every array bit
for bit but the logged expected ZMP (one ulp, see :data:`NEAR`). Rewritten at the merge of the
closed-loop speed work (after 51e4ff0), which made the measured ZMP the centre of pressure on
the floor plane read from MuJoCo's contact sensors and added those sensors to the scene: only
``scene_sha256``, ``zmp``, ``zmp_margin`` (and the summary's ``min_zmp_margin``, by 45 µm in the
push, 22 µm in the walk) differed from e899dd4's; every state, command and force array kept
its bits. The push summary gained ``"gait": "stop-and-push"`` with the continuous gait (the
log's arrays unchanged). Rewritten for issue 22 (figures measured from the physics): the logs
gained the contact solver's channels (``{left,right}_sole_force``, ``{left,right}_sole_pose``,
``{left,right}_palm_force``, ``object_pose``) and ``footsteps_planned``, ``phase_schedule``;
the summaries' misleading keys were replaced (``docs/metrics.md``). Every array logged before
kept its bits (checked against the former reference with its builds).
"""

from __future__ import annotations

import hashlib
import json
import platform
import sys
from pathlib import Path
from typing import Any

import numpy as np

PUSH_DURATION = 6.0  # [s]
WALK_STEPS = 2
WALL = {"wall_time", "real_time_factor", "replan_times_us", "plan_solve_s", "options", "versions",
        "robot"}
"""Summary keys left out: measured on the wall clock, or the record of the inputs."""
PACKAGES = ("numpy", "scipy", "mujoco", "placo", "pin")
"""The builds the bits depend on."""
NEAR = ("zmp_expected",)
"""Push log channels kept as arrays, compared within a tolerance rather than by digest (at
e899dd4 the logged expected ZMP moved by an ulp: eq (1)'s robot mass became the whole-body
model's sum, 57.99999999999999 kg, instead of the description's 58.00000000000001 kg)."""
PATH = Path(__file__).with_suffix(".json")


def digest(array: np.ndarray) -> str:
    """SHA-256 of an array's dtype, shape and bytes."""
    a = np.ascontiguousarray(array)
    return hashlib.sha256(f"{a.dtype.str}{a.shape}".encode() + a.tobytes()).hexdigest()


def digests(arrays: dict[str, np.ndarray]) -> dict[str, str]:
    return {name: digest(np.asarray(value)) for name, value in sorted(arrays.items())}


def kept(summary: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps({k: v for k, v in summary.items() if k not in WALL}))


def builds() -> dict[str, str]:
    """The machine and the versions of :data:`PACKAGES`."""
    from importlib import metadata

    return {"machine": platform.machine(), **{p: metadata.version(p) for p in PACKAGES}}


def push_run(**robot: str) -> tuple[dict[str, str], dict[str, Any], dict[str, np.ndarray]]:
    """Digests of the log (and video log), the kept summary and the :data:`NEAR` arrays of the
    short default push."""
    from mpcpush.jobs.push import PushOptions, run_push

    result = run_push(PushOptions(duration=PUSH_DURATION, **robot))
    arrays = {**result.arrays, **result.video_log}
    return digests(arrays), kept(result.summary), {k: arrays[k] for k in NEAR}


def walk_run(**robot: str) -> tuple[dict[str, str], dict[str, Any]]:
    """Digests of the log (and video log) and the kept summary of the short generated walk."""
    from mpcpush.jobs.walk import WalkOptions, walk

    result = walk(None, WalkOptions(steps=WALK_STEPS, progress=False, plots=False, **robot))
    arrays = {**result.log.arrays(), **result.contacts, **result.video_log,
              "zmp_margin": result.zmp_margin,
              "plan_com": result.plan.com, "plan_zmp": result.plan.zmp}
    return digests(arrays), kept(result.summary.to_dict())


def main() -> None:
    commit = sys.argv[1] if len(sys.argv) > 1 else "unknown"
    push_arrays, push_summary, near = push_run()
    walk_arrays, walk_summary = walk_run()
    PATH.write_text(json.dumps({"commit": commit, "builds": builds(),
                                "push": {"arrays": push_arrays, "summary": push_summary},
                                "walk": {"arrays": walk_arrays, "summary": walk_summary}},
                               indent=1) + "\n")
    np.savez_compressed(PATH.with_suffix(".npz"), **near)
    print(f"wrote {PATH} and {PATH.with_suffix('.npz')}")


if __name__ == "__main__":
    main()
