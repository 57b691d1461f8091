"""How long does the pushing-pose NLP take per cycle (``mpcpush.control.pushing_pose``), and what
pose does it choose?

For the built-in robot and a 40 kg object 0.36 m ahead (``lean_into``), two models: ``loop``
(the hand height and side-by-side feet the stop-and-push gait applies: only the lean is free)
and ``free`` (hand height 0.7-1.1 m and a stagger of 0-0.3 m chosen too). Per model: the first
(cold) solve, then the per-cycle sequence the leaning controller runs (``capacity()`` then
``solve(f)``, warm-started from the last solution) over forces from 60 to 240 N and back, timed
one call each (:class:`~common.Stats`, µs); and the pose at 130, 155, 188 N and at the capacity
(force, lean, ZMP, hand height, stagger, ZMP margin, peak torque ratio, binding limit).
Target: <= 50 ms per cycle.

Run ``python bench/pushing_pose.py [--quick] [--out DIR]``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from common import Column, Stats, header, machine, parser, report, table, write_json

from mpcpush.control.pushing_pose import PushingPose
from mpcpush.jobs.heavy import lean_into, pose_model
from mpcpush.jobs.push import PushOptions

NAME = "pushing_pose"
MODELS = {"loop": (None, (0.0, 0.0)), "free": ((0.7, 1.1), (0.0, 0.3))}
"""name -> (hand height bounds [m] or None: the push's, stagger bounds [m])."""


def _pose_row(model: str, what: str, p: Any) -> dict[str, Any]:
    return {
        "model": model,
        "what": what,
        "force": p.force,
        "lean": p.lean,
        "zmp": p.zmp,
        "hand_z": p.hand_z,
        "stagger": p.stagger,
        "margin_mm": 1e3 * p.margin,
        "torque": p.torque_ratio,
        "binding": p.binding,
        "ok": p.ok,
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    args = p.parse_args(argv)
    info = machine()
    header("The pushing-pose NLP per cycle (casadi + IPOPT)", info)
    options = lean_into(PushOptions(mass=40.0), 130.0)
    n = 10 if args.quick else 40
    forces = np.r_[np.linspace(60, 240, n), np.linspace(240, 60, n)]
    timings, poses = [], []
    for name, (hand_z, stagger) in MODELS.items():
        wall = time.perf_counter()
        nlp = PushingPose(pose_model(options, hand_z, stagger))
        build = time.perf_counter() - wall
        wall = time.perf_counter()
        nlp.capacity()
        cold = time.perf_counter() - wall
        samples = []
        for f in forces:
            t = time.perf_counter_ns()
            best = nlp.capacity()
            nlp.solve(min(float(f), best.force))
            samples.append(time.perf_counter_ns() - t)
        s = Stats.of(samples)
        timings.append(
            {
                "model": name,
                "build_ms": 1e3 * build,
                "cold_ms": 1e3 * cold,
                "median_ms": s.median_us / 1e3,
                "p99_ms": s.p99_us / 1e3,
                "max_ms": max(samples) / 1e6,
                "n": s.n,
            }
        )
        poses += [_pose_row(name, f"{f:g} N", nlp.solve(f)) for f in (130.0, 155.0, 188.0)]
        poses.append(_pose_row(name, "capacity", nlp.capacity()))
    print(
        table(
            timings,
            [
                Column("model", "model"),
                Column("build_ms", "build [ms]", "{:.0f}"),
                Column("cold_ms", "first capacity [ms]", "{:.1f}"),
                Column("median_ms", "per cycle, median [ms]", "{:.1f}"),
                Column("p99_ms", "p99 [ms]", "{:.1f}"),
                Column("max_ms", "max [ms]", "{:.1f}"),
                Column("n", "cycles"),
            ],
        )
    )
    print()
    print(
        table(
            poses,
            [
                Column("model", "model"),
                Column("what", "force"),
                Column("force", "f [N]", "{:.0f}"),
                Column("lean", "COG lean [m]", "{:.3f}"),
                Column("zmp", "ZMP [m]", "{:.3f}"),
                Column("hand_z", "hand z [m]", "{:.3f}"),
                Column("stagger", "stagger [m]", "{:.3f}"),
                Column("margin_mm", "ZMP margin [mm]", "{:.1f}"),
                Column("torque", "peak torque / limit", "{:.2f}"),
                Column("binding", "binding"),
                Column("ok", "solved"),
            ],
        )
    )
    payload = write_json(args.out, NAME, args, {"timings": timings, "poses": poses}, info)
    report(args.out / f"{NAME}.json")
    return payload


if __name__ == "__main__":
    main()
