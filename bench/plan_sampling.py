"""What does sampling a plan onto the control grid cost a replan, sampled at once or by blocks?

``PlanReference`` of revision ``--before`` (default 39e4dca: the whole grid evaluated when the
reference is made) against this tree's (a block of ``BLOCK`` points when a step first needs
it), on the plans the default push's controller makes (its first plan and every replanned
piece, collected from one push of ``--duration`` s). Per piece, interleaved, medians: *made +
first sample* (what the replan's control step pays), and *every step* (the reference made and
sampled at every grid point up to the next replan, as the loop does). Then the same push is
run with each class in the controller, in the same process, and every array of the two logs
is compared (equal bit for bit, NaNs included, or the script says where they differ).

Run ``python bench/plan_sampling.py [--before REV] [--duration 20] [--quick] [--out DIR]``.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from common import BENCH_DIR, Column, header, machine, parser, report, table, time_interleaved, write_json

import mpcpush.control.pushing as pushing
from mpcpush.control.plan_reference import PlanReference
from mpcpush.jobs.push import PushOptions, run_push

NAME = "plan_sampling"


def old_class(rev: str) -> Any:
    """``PlanReference`` of revision ``rev`` (its module file, loaded under another name)."""
    text = subprocess.run(
        ["git", "show", f"{rev}:mpcpush/control/plan_reference.py"],
        cwd=BENCH_DIR.parent,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    path = Path(tempfile.mkdtemp(prefix="plan_reference_")) / "plan_reference_before.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location("plan_reference_before", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.PlanReference


def push_with(cls: Any, duration: float) -> tuple[dict[str, np.ndarray], list[tuple[Any, float]]]:
    """The default push with ``cls`` as the controller's plan reference: its log and every
    (piece, time of the next replan or the end) the controller sampled."""
    pieces: list[tuple[Any, float]] = []

    class Recorded(cls):  # type: ignore[misc, valid-type]
        def __init__(self, plan: Any, dt: float) -> None:
            super().__init__(plan, dt)
            pieces.append((plan, float("nan")))

    saved = pushing.PlanReference
    pushing.PlanReference = Recorded
    try:
        result = run_push(PushOptions(duration=duration))
    finally:
        pushing.PlanReference = saved
    ends = [*[float(t) for t in result.arrays["replan_t"]][1:], duration]
    return dict(result.arrays.items()), [(p, e) for (p, _), e in zip(pieces, ends, strict=False)]


def logs_equal(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> list[str]:
    """Names of the arrays that differ (dtype, shape or any bit)."""
    names = sorted(set(a) | set(b))
    return [
        n
        for n in names
        if n not in a
        or n not in b
        or a[n].dtype != b[n].dtype
        or a[n].shape != b[n].shape
        or a[n].tobytes() != b[n].tobytes()
    ]


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--before", default="39e4dca", help="revision of the whole-grid PlanReference")
    p.add_argument("--duration", type=float, default=20.0, help="simulated push [s] (default 20)")
    args = p.parse_args(argv)
    if args.quick:
        args.duration = 6.0
    info = machine()
    header("The plan on the control grid: at once or by blocks", info)
    before = old_class(args.before)
    log_before, pieces = push_with(before, args.duration)
    log_after, _ = push_with(PlanReference, args.duration)
    differ = logs_equal(log_before, log_after)
    rows = []
    budget = 0.5 if args.quick else 3.0
    dt = 0.002
    for k, (piece, end) in enumerate(pieces):
        steps = [piece.t0 + dt * i for i in range(int((min(end, piece.tf) - piece.t0) / dt))]

        def first(cls: Any = None, piece: Any = piece) -> None:
            cls(piece, dt).sample(piece.t0)

        def every(cls: Any = None, piece: Any = piece, steps: list[float] = steps) -> None:
            ref = cls(piece, dt)
            for t in steps:
                ref.sample(t)

        candidates = {
            "first_before": lambda: first(before),
            "first_after": lambda: first(PlanReference),
            "every_before": lambda: every(before),
            "every_after": lambda: every(PlanReference),
        }
        res = time_interleaved(candidates, budget_s=budget)
        rows.append(
            {
                "piece": k,
                "t0": piece.t0,
                "grid": round((piece.tf - piece.t0) / dt) + 1,
                "steps": len(steps),
                **{f"{n}_us": res[n].median_us for n in res},
                "first_ratio": res["first_before"].median_us / res["first_after"].median_us,
                "every_ratio": res["every_before"].median_us / res["every_after"].median_us,
            }
        )
    columns = [
        Column("piece", "piece"),
        Column("t0", "from s", "{:.2f}"),
        Column("grid", "grid points"),
        Column("steps", "steps sampled"),
        Column("first_before_us", "made + first: before µs", "{:.0f}"),
        Column("first_after_us", "blocks µs", "{:.0f}"),
        Column("first_ratio", "×", "{:.1f}"),
        Column("every_before_us", "every step: before µs", "{:.0f}"),
        Column("every_after_us", "blocks µs", "{:.0f}"),
        Column("every_ratio", "×", "{:.2f}"),
    ]
    print(table(rows, columns))
    print(
        f"\nthe {args.duration:g} s push's logs with either class: "
        + ("equal, every array bit for bit" if not differ else f"DIFFER in {differ}")
    )
    payload = write_json(args.out, NAME, args, {"rows": rows, "logs_differ": differ}, info)
    report(args.out / f"{NAME}.json")
    return payload


if __name__ == "__main__":
    main(sys.argv[1:])
