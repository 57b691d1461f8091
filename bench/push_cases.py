"""The pushing job's outcomes, case by case: the table of README's "Pushing in MuJoCo".

Each case is one :func:`mpcpush.jobs.push.run_push` (the main job, ``mpcpush push``) with the
options of the row: object mass, mode, disturbance, planner, duration. Printed per case: fall,
object displacement, step lengths, mean walking speed, min measured ZMP margin, max tilt, the
planner's replan times (median / max) and the real-time factor. Light and heavy objects,
the too-heavy one, the paper's disturbance (the object held back from 12 to 20 s), the
position-control baseline against force control on a 60 kg object, and every registered
planner on the 5 kg object.

Run ``python bench/push_cases.py [--quick] [--out DIR]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from common import Column, header, machine, parser, report, table, write_json

from mpcpush import solvers
from mpcpush.jobs.push import PushOptions, parse_disturbance, run_push

NAME = "push_cases"


@dataclass(frozen=True)
class Case:
    """One row: a label and the :class:`~mpcpush.jobs.push.PushOptions` fields it sets."""

    label: str
    options: dict[str, Any] = field(default_factory=dict)


def cases(quick: bool) -> list[Case]:
    """The README table's cases (``quick``: two short ones)."""
    if quick:
        return [Case("5 kg, 6 s", {"duration": 6.0}), Case("30 kg, 6 s", {"mass": 30.0, "duration": 6.0})]
    rows = [
        Case("5 kg, 21 s", {"duration": 21.0}),
        Case("15 kg, 21 s", {"mass": 15.0, "duration": 21.0}),
        Case("30 kg, 21 s", {"mass": 30.0, "duration": 21.0}),
        Case("10 kg, held back 30 N 12-20 s, 24 s",
             {"mass": 10.0, "duration": 24.0, "disturbance": parse_disturbance("12:20:30")}),
        Case("60 kg, position mode, 8 s", {"mass": 60.0, "mode": "position", "duration": 8.0}),
        Case("60 kg, force mode, 8 s", {"mass": 60.0, "duration": 8.0}),
        Case("5 kg, position mode, 21 s", {"mode": "position", "duration": 21.0}),
    ]
    rows += [Case(f"5 kg, {name}, 9.7 s", {"planner": name, "duration": 9.7})
             for name in solvers.available_planners() if name != "analytic"]
    return rows


def run_case(case: Case) -> dict[str, Any]:
    """Run one case and reduce its summary to the table's columns."""
    s = run_push(PushOptions(**case.options)).summary
    replan = np.asarray(s["replan_times_us"], dtype=float)
    steps = s["step_lengths"]
    return {
        "case": case.label,
        "fell": f"**yes, {s['fell_at']:.1f} s**" if s["fell"] else "no",
        "object_moved": s["object_displacement"],
        "steps": ", ".join(f"{x:.3f}" for x in steps) if steps else "none",
        "speed": s["mean_walking_speed"],
        "margin_mm": 1e3 * s["min_zmp_margin"],
        "tilt": s["max_tilt_deg"],
        "replan": (f"{np.median(replan):.0f} / {replan.max():.0f}" if replan.size else "–"),
        "rtf": s["real_time_factor"],
        "summary": s,
    }


COLUMNS = [
    Column("case", "case"), Column("fell", "fell"), Column("object_moved", "object moved [m]", "{:.3f}"),
    Column("steps", "steps [m]"), Column("speed", "walking speed [m/s]", "{:.3f}"),
    Column("margin_mm", "margin [mm]", "{:.1f}"), Column("tilt", "max tilt [deg]", "{:.1f}"),
    Column("replan", "replan [µs]"), Column("rtf", "RTF", "{:.1f}"),
]


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = parser(__doc__.splitlines()[0]).parse_args(argv)
    info = machine()
    header("Pushing cases (mpcpush push)", info)
    rows = []
    for case in cases(args.quick):
        rows.append(run_case(case))
        print(f"  {case.label}: done", flush=True)
    print(table(rows, COLUMNS))
    payload = write_json(args.out, NAME, args, {"cases": rows}, info)
    report(args.out / f"{NAME}.json")
    return payload


if __name__ == "__main__":
    main()
