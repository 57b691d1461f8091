"""How hard can the robot be pushed? The largest pelvis impulse survived, by moment and direction.

A horizontal force on the pelvis (:class:`~mpcpush.sim.perturbations.PelvisPush`, the CLI's
``--push-robot T:0.1:FX,FY``) for 0.1 s, at four moments:

- ``standing``: ``mpcpush walk`` during its first second of standing (t = 0.5 s);
- ``walking, mid-step``: ``mpcpush walk``, the middle of the second single support;
- ``push cycle, mid-step``: ``mpcpush push`` (5 kg), the middle of the first step after the
  first push (the hands off the object, one foot swinging);
- ``pushing``: ``mpcpush push`` (5 kg) at full force in the first pushing phase.

For each moment and direction (+x forward, -x, +y left, -y) the force is found by bisection to
12.5 N (an impulse resolution of 1.25 N s): the run goes on 2.5 s after the push and survives
if the fall detector does not fire. Runs go to a process pool (``--workers``, default the
cores). ``--quick`` checks one moment and direction with a coarse bisection.

Run ``python bench/pelvis_push.py [--quick] [--workers N] [--out DIR]``.
"""

from __future__ import annotations

import os
import sys
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

from common import Column, header, machine, parser, report, table, write_json

NAME = "pelvis_push"
DURATION = 0.1
"""Length of the push [s]."""
AFTER = 2.5
"""Simulated time after the push in which a fall counts [s]."""
DIRECTIONS = {"+x": (1.0, 0.0), "-x": (-1.0, 0.0), "+y": (0.0, 1.0), "-y": (0.0, -1.0)}


@dataclass(frozen=True)
class Moment:
    """When the push comes: the job (``walk`` or ``push``) and the time of the push [s]."""

    label: str
    job: str
    t: float


MOMENTS = (Moment("standing", "walk", 0.5), Moment("walking, mid-step", "walk", 2.65),
           Moment("push cycle, mid-step", "push", 4.4), Moment("pushing", "push", 2.5))
"""The walk stands 1 s, then each step is 0.3 s double and 0.7 s single support: the second
single support (the left foot swinging) is 2.3-3.0 s. The push's first pushing phase (after the
1 s approach) holds the full force from 2.0 to 3.4 s; its first step swings the right foot from
4.1 to 4.7 s (after the 0.4 s release)."""


def survives(moment: Moment, fx: float, fy: float) -> bool:
    """Whether the robot is still up 2.5 s after a 0.1 s pelvis push of (fx, fy) [N]."""
    from mpcpush.jobs.push import PushOptions, run_push
    from mpcpush.jobs.walk import WalkOptions, walk
    from mpcpush.sim.perturbations import PelvisPush

    push = PelvisPush(moment.t, DURATION, fx, fy)
    if moment.job == "walk":
        result = walk(None, WalkOptions(steps=6, push_robot=push, progress=False, plots=False))
        return not result.log.fell
    summary = run_push(PushOptions(duration=moment.t + AFTER, push_robot=push)).summary
    return not summary["fell"]


def bisect(moment: Moment, direction: str, pool: ProcessPoolExecutor, steps: int,
           high: float = 800.0) -> dict[str, Any]:
    """The largest force survived for ``moment`` and ``direction`` (bisection, ``steps`` halvings)."""
    ux, uy = DIRECTIONS[direction]
    low = 0.0
    while pool.submit(survives, moment, ux * high, uy * high).result():
        low, high = high, 2.0 * high
    for _ in range(steps):
        mid = 0.5 * (low + high)
        if pool.submit(survives, moment, ux * mid, uy * mid).result():
            low = mid
        else:
            high = mid
    return {"moment": moment.label, "direction": direction, "survived_N": low, "fell_N": high,
            "impulse_Ns": low * DURATION}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel runs")
    args = p.parse_args(argv)
    info = machine()
    header("Largest pelvis push survived (0.1 s, mpcpush walk / push)", info)
    jobs = [(MOMENTS[0], "+x")] if args.quick else [(m, d) for m in MOMENTS for d in DIRECTIONS]
    steps = 2 if args.quick else 6
    with ProcessPoolExecutor(args.workers) as pool, ThreadPoolExecutor(args.workers) as threads:
        # the bisections side by side (one thread each), every simulation in the process pool
        rows = list(threads.map(lambda job: bisect(job[0], job[1], pool, steps), jobs))
    columns = [Column("moment", "moment"), Column("direction", "direction"),
               Column("survived_N", "survived [N]", "{:.0f}"), Column("fell_N", "fell [N]", "{:.0f}"),
               Column("impulse_Ns", "impulse survived [N s]", "{:.1f}")]
    print(table(rows, columns))
    payload = write_json(args.out, NAME, args, {"rows": rows, "duration_s": DURATION}, info)
    report(args.out / f"{NAME}.json")
    return payload


if __name__ == "__main__":
    main(sys.argv[1:])
