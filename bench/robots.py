"""Each robot's walk and push with its profile's defaults: the table of README's "Robots".

For every known robot installed here (``builtin``, and ``g1``, ``talos`` with
``pip install ".[robots]"``): the generated walk of 6 steps (``mpcpush walk --robot NAME``) and
the 20 s push (``mpcpush push --robot NAME``), each with the robot's own step length, COM
height, object and pushing numbers. Printed per run: step length and COM height used, object
mass and displacement, steps taken, the largest COG tracking error, the smallest measured ZMP
margin in the loaded soles, the fall, and the real-time factor (simulated over wall time, one
run at a time; it moves with the machine's load, named in the JSON).

Run ``python bench/robots.py [--quick] [--out DIR]`` (``--quick``: the built-in robot only,
one step and a 2 s push).
"""

from __future__ import annotations

from typing import Any

from common import Column, header, machine, parser, report, table, write_json

from mpcpush.jobs.push import PushOptions, run_push
from mpcpush.jobs.walk import WalkOptions, walk
from mpcpush.models.robots import known_robots

NAME = "robots"


def fell(s: dict[str, Any]) -> str:
    """The table's fall cell of a summary dict."""
    if s["fell"]:
        return f"**yes, {s['fell_at']:.1f} s**"
    return "**diverged**" if s["outcome"] == "diverged" else "no"


def walk_row(robot: str, steps: int) -> dict[str, Any]:
    """One generated walk of ``robot`` reduced to the table's columns."""
    result = walk(None, WalkOptions(steps=steps, robot=robot, progress=False, plots=False))
    s = result.summary.to_dict()
    return {"robot": robot, "job": f"walk, {steps} step{'s' if steps > 1 else ''}",
            "step_length": s["options"]["step_length"], "com_height": result.scenario.com_height,
            "object": "–",
            "steps": len(result.timeline.footsteps), "error_mm": 1e3 * s["com_tracking_error_max"],
            "margin_mm": 1e3 * s["zmp_margin_measured_min_m"], "fell": fell(s),
            "tracking": "yes" if s["tracking_ok"] else "**no**", "rtf": s["real_time_factor"],
            "summary": s}


def push_row(robot: str, duration: float) -> dict[str, Any]:
    """One push of ``robot`` (its own object) reduced to the table's columns."""
    s = run_push(PushOptions(duration=duration, robot=robot)).summary
    steps = s["step_lengths_measured_m"]
    return {"robot": robot, "job": f"push, {duration:g} s",
            "step_length": ", ".join(f"{x:.3f}" for x in steps) if steps else "none",
            "com_height": s["robot"]["com_height"],
            "object": f"{s['object_mass']:g} kg, moved {s['object_displacement']:.3f} m",
            "steps": len(steps), "error_mm": 1e3 * s["com_tracking_error_max"],
            "margin_mm": 1e3 * s["zmp_margin_measured_min_m"],
            "fell": fell(s), "tracking": "yes" if s["tracking_ok"] else "**no**",
            "rtf": s["real_time_factor"], "summary": s}


COLUMNS = [
    Column("robot", "robot"), Column("job", "job"), Column("step_length", "step length [m]", "{:.3f}"),
    Column("com_height", "COM height [m]", "{:.3f}"), Column("object", "object"),
    Column("steps", "footsteps"), Column("error_mm", "COG error max [mm]", "{:.1f}"),
    Column("margin_mm", "ZMP margin min [mm]", "{:.1f}"), Column("fell", "fell"),
    Column("tracking", "COG within 40 mm"), Column("rtf", "RTF", "{:.1f}"),
]


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = parser(__doc__.splitlines()[0]).parse_args(argv)
    info = machine()
    header("Robots (mpcpush walk/push --robot NAME)", info)
    robots = ["builtin"] if args.quick else [r.name for r in known_robots() if r.available]
    rows = []
    for robot in robots:
        rows.append(walk_row(robot, 1 if args.quick else 6))
        rows.append(push_row(robot, 2.0 if args.quick else 20.0))
        print(f"  {robot}: done", flush=True)
    print(table(rows, COLUMNS))
    payload = write_json(args.out, NAME, args, {"rows": rows}, info)
    report(args.out / f"{NAME}.json")
    return payload


if __name__ == "__main__":
    main()
