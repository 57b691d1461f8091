"""The tables of README and docs/pushing.md from a push sweep's ``results.csv``.

Run the bundled sweep (``mpcpush sweep push_map --out DIR``: mass 0-40 kg x friction 0.2-0.8 x
{analytic, lmpc} x {force, position}, 12 s pushes), then ``python bench/sweep_tables.py
DIR/results.csv``. It prints, per planner and mode, the outcome map (P pushed with the mean
walking speed [mm/s], S stuck, F fell at [s]) and, per run of force mode, the paper's rules
computed by the push job from each run's log (docs/metrics.md): the largest palm force in
measured single support, the object's motion in single support, the planned ZMP margins (with
the desired and with the measured hand force) and the measured one, the sole slip, the landing
error, the COG tracking error; then the worst of each over the whole map.
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path
from typing import Any

RULES = (("hand_force_single_support_max_n", "palm force in single support [N]", 1.0, "max"),
         ("object_motion_single_support_max_m", "object in single support [mm]", 1e3, "max"),
         ("zmp_margin_planned_min_m", "planned ZMP margin [mm]", 1e3, "min"),
         ("zmp_margin_planned_measured_force_min_m", "planned ZMP, measured force [mm]", 1e3, "min"),
         ("zmp_margin_measured_min_m", "measured ZMP margin [mm]", 1e3, "min"),
         ("sole_slip_max_m", "sole slip [mm]", 1e3, "max"),
         ("landing_error_max_m", "landing error [mm]", 1e3, "max"),
         ("com_tracking_error_max", "COG error [mm]", 1e3, "max"))
"""Summary figure, column title, scale to the title's unit, and which extreme is the worst."""


def number(value: Any) -> float:
    """A cell of results.csv as a float, NaN where the summary had none (an empty cell)."""
    return math.nan if value in ("", None) else float(value)


def cell(row: dict[str, Any]) -> str:
    if row["outcome"] in ("fell", "diverged"):
        return f"**F {float(row['fell_at'] or row['diverged_at']):.1f}**"
    speed = 1e3 * float(row["mean_walking_speed"])
    return f"{'P' if row['push_result'] == 'pushed' else 'S'} {abs(speed):.0f}"


def maps(rows: list[dict[str, Any]]) -> str:
    masses = sorted({float(r["mass"]) for r in rows})
    frictions = sorted({float(r["friction"]) for r in rows}, reverse=True)
    out = []
    for planner in sorted({r["planner"] for r in rows}):
        for mode in sorted({r["mode"] for r in rows}):
            out.append(f"\n{planner}, {mode} mode:\n")
            out.append("| μ \\ mass [kg] | " + " | ".join(f"{m:g}" for m in masses) + " |")
            out.append("|---|" + "---:|" * len(masses))
            for f in frictions:
                cells = [cell(r) for m in masses for r in rows if r["planner"] == planner
                         and r["mode"] == mode and float(r["mass"]) == m
                         and abs(float(r["friction"]) - f) < 1e-9]
                out.append(f"| {f:g} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def rules(rows: list[dict[str, Any]], planner: str, mode: str = "force") -> str:
    sel = sorted((r for r in rows if r["planner"] == planner and r["mode"] == mode),
                 key=lambda r: (float(r["mass"]), float(r["friction"])))
    head = ("| mass [kg] | μ | outcome | walking [mm/s] | "
            + " | ".join(t for _, t, _, _ in RULES) + " |")
    out = [f"\n{planner}, {mode} mode, the paper's rules per run:\n", head,
           "|" + "---|" * (4 + len(RULES))]
    for r in sel:
        speed = abs(1e3 * float(r["mean_walking_speed"]))
        values = " | ".join("–" if math.isnan(v := scale * number(r[k])) else f"{v:.1f}"
                            for k, _, scale, _ in RULES)
        out.append(f"| {float(r['mass']):g} | {float(r['friction']):g} | {r['outcome']} | "
                   f"{speed:.0f} | {values} |")
    ok = [r for r in sel if r["outcome"] == "ok"]
    worst = []
    for k, title, scale, extreme in RULES:
        values = [v for r in ok if not math.isnan(v := scale * number(r[k]))]
        if values:
            worst.append(f"{title} {max(values) if extreme == 'max' else min(values):.1f}")
    out.append(f"\nworst over {len(ok)} runs without a fall: " + ", ".join(worst))
    return "\n".join(out)


def main(argv: list[str]) -> None:
    path = Path(argv[0]) if argv else Path("results.csv")
    rows = list(csv.DictReader(path.open()))
    print(maps(rows))
    for planner in sorted({r["planner"] for r in rows}):
        print(rules(rows, planner))


if __name__ == "__main__":
    main(sys.argv[1:])
