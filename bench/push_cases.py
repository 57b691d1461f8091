"""The pushing job's outcomes, case by case: the table of README's "Pushing in MuJoCo".

Each case is one :func:`mpcpush.jobs.push.run_push` (the main job, ``mpcpush push``) with the
options of the row: object mass, friction, mode, hold or disturbance, planner, duration.
Printed per case (docs/metrics.md): fall, object displacement, the measured step lengths, mean
walking speed, the paper's rules (largest palm force and object motion in measured single
support, planned ZMP margins with the desired and with the measured hand force, measured ZMP
margin, sole slip, landing error), max tilt, COG tracking, the planner's replan times (median /
max) and the real-time factor. Light and heavy objects, the too-heavy one, a person holding the object from
12 to 20 s (the paper's experiment window) and a constant force instead, the position-control
baseline against force control on a 40 kg object, and every registered planner on the 5 kg
object. Cases run side by side in a process pool (``--workers``).

Run ``python bench/push_cases.py [--quick] [--workers N] [--out DIR]``.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from common import Column, header, machine, parser, report, table, write_json

from mpcpush import solvers
from mpcpush.jobs.push import PushOptions, parse_disturbance, parse_hold, run_push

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
        Case("10 kg, held 12-20 s (up to 70 N), 26 s",
             {"mass": 10.0, "duration": 26.0, "hold": parse_hold("12:20", 70.0)}),
        Case("10 kg, constant 30 N toward the robot 12-20 s, 24 s",
             {"mass": 10.0, "duration": 24.0, "disturbance": parse_disturbance("12:20:30")}),
        Case("40 kg, mu 0.5, position mode, 12 s",
             {"mass": 40.0, "friction": 0.5, "mode": "position", "duration": 12.0}),
        Case("40 kg, mu 0.5, force mode, 12 s", {"mass": 40.0, "friction": 0.5, "duration": 12.0}),
        Case("5 kg, position mode, 21 s", {"mode": "position", "duration": 21.0}),
        Case("no object, 21 s", {"mass": 0.0, "duration": 21.0}),
    ]
    rows += [Case(f"5 kg, {name}, 10.1 s", {"planner": name, "duration": 10.1})
             for name in solvers.available_planners() if name != "analytic"]
    return rows


def run_case(case: Case) -> dict[str, Any]:
    """Run one case and reduce its summary to the table's columns."""
    s = run_push(PushOptions(**case.options)).summary
    replan = np.asarray(s["replan_times_us"], dtype=float)
    steps = s["step_lengths_measured_m"]
    moved = s["object_motion_single_support_max_m"]
    return {
        "case": case.label,
        "fell": f"**yes, {s['fell_at']:.1f} s**" if s["fell"] else "no",
        "object_moved": s["object_displacement"],
        "steps": ", ".join(f"{x:.3f}" for x in steps) if steps else "none",
        "speed": s["mean_walking_speed"],
        "margin_mm": 1e3 * s["zmp_margin_measured_min_m"],
        "planned_mm": 1e3 * s["zmp_margin_planned_min_m"],
        "planned_force_mm": 1e3 * s["zmp_margin_planned_measured_force_min_m"],
        "hand_one_foot": s["hand_force_single_support_max_n"],
        "object_stepping_mm": None if moved is None else 1e3 * moved,
        "slip_mm": 1e3 * s["sole_slip_max_m"],
        "landing_mm": None if s["landing_error_max_m"] is None else 1e3 * s["landing_error_max_m"],
        "tracking": f"{1e3 * s['com_tracking_error_max']:.0f} ({'ok' if s['tracking_ok'] else 'NOT ok'})",
        "tilt": s["max_tilt_deg"],
        "replan": (f"{np.median(replan):.0f} / {replan.max():.0f}" if replan.size else "–"),
        "rtf": s["real_time_factor"],
        "summary": s,
    }


COLUMNS = [
    Column("case", "case"), Column("fell", "fell"), Column("object_moved", "object moved [m]", "{:.3f}"),
    Column("steps", "measured steps [m]"), Column("speed", "walking speed [m/s]", "{:.3f}"),
    Column("hand_one_foot", "palm force in single support [N]", "{:.1f}"),
    Column("object_stepping_mm", "object in single support [mm]", "{:.1f}"),
    Column("planned_mm", "planned ZMP margin [mm]", "{:.1f}"),
    Column("planned_force_mm", "planned ZMP margin, measured force [mm]", "{:.1f}"),
    Column("margin_mm", "measured ZMP margin [mm]", "{:.1f}"),
    Column("slip_mm", "sole slip [mm]", "{:.1f}"), Column("landing_mm", "landing error [mm]", "{:.1f}"),
    Column("tracking", "COG error [mm]"),
    Column("tilt", "max tilt [deg]", "{:.1f}"),
    Column("replan", "replan [µs]"), Column("rtf", "RTF", "{:.1f}"),
]


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel runs")
    args = p.parse_args(argv)
    info = machine()
    header("Pushing cases (mpcpush push)", info)
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_case, cases(args.quick)))
    print(table(rows, COLUMNS))
    payload = write_json(args.out, NAME, args, {"cases": rows}, info)
    report(args.out / f"{NAME}.json")
    return payload


if __name__ == "__main__":
    main()
