"""Heavy pushes by leaning (``mpcpush.jobs.heavy.lean_into``): issue 24's cases on the built-in robot.

Each case is one :func:`mpcpush.jobs.push.run_push` at mu 0.3 of the given object with
:func:`~mpcpush.jobs.heavy.lean_into` and a desired force 1.1-1.2 mu m g (40 kg: 140 N, 48 kg:
155 N, the robot's own 58 kg: 188 N, 100 kg: 188 N, beyond the lean's capacity of 240 N less
its margins), then each with the adaptive force (``--force adaptive``), 30 s. The summary's
``lean`` record (the largest desired force and the mean measured force at it, too heavy or not
and the binding limit) is printed too. Printed per case, measured from the log (docs/metrics.md's definitions,
computed here from the arrays): fall, the object's x travel, the smallest margin of the measured
ZMP in the soles in contact, the largest palm force in measured single support and overall,
the largest joint torque over its limit (:class:`~mpcpush.loop.torques.PeakTorque`, from 0.1 s)
and the lean's capacity (:func:`~mpcpush.jobs.heavy.capacity`). Cases run side by side in a
process pool (``--workers``).

Run ``python bench/heavy_push.py [--quick] [--workers N] [--out DIR]``.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
from common import Column, header, machine, parser, report, table, write_json

from mpcpush.jobs.heavy import capacity, lean_into
from mpcpush.jobs.metrics import loaded_support_margin, single_support
from mpcpush.jobs.push import PushOptions, run_push
from mpcpush.loop.torques import PeakTorque

NAME = "heavy_push"
CASES: tuple[tuple[float, float | None], ...] = (
    (40.0, 140.0), (48.0, 155.0), (58.0, 188.0), (100.0, 188.0),
    (40.0, None), (48.0, None), (58.0, None), (100.0, None))
"""(object mass [kg], desired force [N] or ``None``: ``--force adaptive``) at mu 0.3."""


def run_case(case: tuple[float, float | None, float]) -> dict[str, Any]:
    """One push of ``(mass, force, duration)``; the figures from its log."""
    mass, force, duration = case
    options = lean_into(PushOptions(mass=mass, duration=duration), force)
    torque = PeakTorque(start=0.1)
    r = run_push(options, hooks=(torque,))
    ratio, joint = torque.ratio()
    lean = r.summary["lean"]
    a, sole = r.arrays, r.summary["robot"]["sole"]
    palm = np.linalg.norm(a["left_palm_force"] + a["right_palm_force"], axis=1)
    one = single_support(a)
    most, leaned = capacity(options)
    return {
        "case": f"{mass:g} kg, {'adaptive' if force is None else f'{force:g} N'} "
                f"(mu m g {0.3 * mass * 9.81:.0f} N), {duration:g} s",
        "force_used": f"{lean['desired_force_max_n']:.0f} N (felt {lean['hand_force_at_max_n']:.0f} N)",
        "verdict": f"too heavy ({lean['binding_limit']})" if lean["too_heavy"] else "moves",
        "fell": f"**yes, {r.summary['fell_at']:.1f} s**" if r.summary["fell"] else "no",
        "moved": float(a["object_pos"][-1, 0] - a["object_pos"][0, 0]),
        "margin_mm": 1e3 * float(np.nanmin(loaded_support_margin(a, *sole))),
        "palm_one_foot": float(palm[one].max()) if one.any() else 0.0,
        "palm_peak": float(palm.max()),
        "capacity": f"{most:.0f} N (lean for {leaned:.0f} N)",
        "steps": len(r.summary["step_lengths_measured_m"]) // 2,
        "torque": f"{ratio:.2f} ({joint})",
        "summary": r.summary,
    }


COLUMNS = [
    Column("case", "case"), Column("fell", "fell"), Column("moved", "object moved [m]", "{:.3f}"),
    Column("steps", "cycles with steps"), Column("margin_mm", "measured ZMP margin [mm]", "{:.1f}"),
    Column("palm_one_foot", "palm force in single support [N]", "{:.1f}"),
    Column("palm_peak", "palm force peak [N]", "{:.0f}"), Column("capacity", "capacity (ZMP)"),
    Column("torque", "peak torque / limit (joint)"),
    Column("force_used", "largest desired force (measured at it)"), Column("verdict", "summary.json"),
]


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel runs")
    args = p.parse_args(argv)
    info = machine()
    header("Heavy pushes by leaning (lean_into)", info)
    cases: list[tuple[float, float | None, float]] = [(40.0, 140.0, 6.0)] if args.quick else [
        (m, f, 30.0) for m, f in CASES]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_case, cases))
    print(table(rows, COLUMNS))
    payload = write_json(args.out, NAME, args, {"cases": rows}, info)
    report(args.out / f"{NAME}.json")
    return payload


if __name__ == "__main__":
    main()
