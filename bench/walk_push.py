"""Pushing while walking: the continuous gait against the paper's stop-and-push gait.

Every row is one :func:`mpcpush.jobs.push.run_push` (``mpcpush push``), analytic planner unless
named, friction 0.3:

1. objects of 0-20 kg for 20 s in both gaits: fall, mean walking speed (the soles' travel over
   the run), the measured ZMP's smallest margin inside the loaded soles, the planned real ZMP's
   smallest margin inside the planned support, sole slip, COG tracking, the hand force while on
   one foot, the replan's wall time in the loop (median / max) and the real-time factor;
2. a hold of 2 s (8-10 s, up to f_xd: the object stops) and a release while walking (a 40 N
   resistance from 6 to 10 s that drops to zero), in the continuous gait with the analytic
   planner and its capture-point step adjustment, with ``herdt`` (the MPC places the steps)
   and in the stop-and-push gait: fall, margins, the steps adapted and the step lengths;
3. the largest pelvis impulse survived (``PelvisPush``, 0.1 s, forward and backward, found by
   bisection on the force) at two moments of each gait: walking and pushing in single and in
   double support (continuous), pushing and mid-step (stop-and-push).

Figures: the speed against the object's mass of both gaits and the hold/release run of the
continuous gait with its adapted steps (``--images``, default ``docs/img``). Run
``python bench/walk_push.py [--quick] [--out DIR] [--images DIR]``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from common import BENCH_DIR, Column, header, machine, parser, pyplot, report, table, write_json

from mpcpush.jobs.push import PushOptions, PushResult, run_push
from mpcpush.sim.perturbations import ObjectHold, PelvisPush

NAME = "walk_push"
GAITS = ("stop-and-push", "continuous")
MASSES = (0.0, 5.0, 10.0, 15.0, 20.0)
DURATION = 20.0
IMPULSE_DURATION = 0.1  # [s]
SETTLE = 3.0  # [s] simulated after a pelvis push: no fall by then is a survived push
IMAGES = BENCH_DIR.parent / "docs" / "img"


def row_of(label: str, options: PushOptions, result: PushResult, wall: float) -> dict[str, Any]:
    """The table's columns of one run (and its summary)."""
    s = result.summary
    replan = np.asarray(s["replan_times_us"], dtype=float)
    steps = s["step_lengths_measured_m"]
    return {
        "case": label, "gait": options.gait, "planner": options.planner, "mass": options.mass,
        "fell": f"**yes, {s['fell_at']:.1f} s**" if s["fell"] else "no",
        "speed": s["mean_walking_speed"], "object_moved": s["object_displacement"],
        "steps": len(steps), "longest": max(steps) if steps else 0.0,
        "margin_mm": 1e3 * s["zmp_margin_measured_min_m"],
        "planned_mm": 1e3 * s["zmp_margin_planned_min_m"],
        "slip_mm": 1e3 * s["sole_slip_max_m"], "error_mm": 1e3 * s["com_tracking_error_max"],
        "force_one_foot": s["hand_force_single_support_max_n"],
        "adapted": len(s.get("adapted_steps", [])),
        "replan": f"{np.median(replan):.0f} / {replan.max():.0f}" if replan.size else "–",
        "replan_median_us": float(np.median(replan)) if replan.size else None,
        "replans": int(replan.size), "rtf": s["real_time_factor"], "wall_s": wall, "summary": s,
    }


def run(label: str, options: PushOptions) -> tuple[dict[str, Any], PushResult]:
    t = time.perf_counter()
    result = run_push(options)
    row = row_of(label, options, result, time.perf_counter() - t)
    print(f"  {label} [{options.gait}, {options.planner}]: {row['fell']}, "
          f"{row['speed']:.3f} m/s", flush=True)
    return row, result


MASS_COLUMNS = [
    Column("gait", "gait"), Column("mass", "object [kg]", "{:g}"), Column("fell", "fell"),
    Column("speed", "walking speed [m/s]", "{:.3f}"), Column("object_moved", "object moved [m]", "{:.2f}"),
    Column("steps", "steps"), Column("margin_mm", "ZMP margin measured [mm]", "{:.1f}"),
    Column("planned_mm", "planned [mm]", "{:.1f}"), Column("slip_mm", "sole slip [mm]", "{:.1f}"),
    Column("error_mm", "COG error [mm]", "{:.1f}"),
    Column("force_one_foot", "force on one foot [N]", "{:.0f}"),
    Column("replan", "replan [µs]"), Column("rtf", "RTF", "{:.1f}"),
]
HOLD_COLUMNS = [
    Column("case", "case"), Column("gait", "gait"), Column("planner", "planner"), Column("fell", "fell"),
    Column("speed", "walking speed [m/s]", "{:.3f}"),
    Column("margin_mm", "ZMP margin measured [mm]", "{:.1f}"),
    Column("planned_mm", "planned [mm]", "{:.1f}"), Column("adapted", "steps adapted"),
    Column("step_list", "steps [m]"), Column("replan", "replan [µs]"),
]
IMPULSE_COLUMNS = [
    Column("gait", "gait"), Column("moment", "moment"), Column("direction", "push"),
    Column("t", "at [s]", "{:.2f}"), Column("force", "largest force [N]", "{:.0f}"),
    Column("impulse", "impulse [N s]", "{:.1f}"), Column("runs", "runs"),
]


def mass_rows(quick: bool) -> list[dict[str, Any]]:
    masses, duration = ((5.0,), 6.0) if quick else (MASSES, DURATION)
    return [run(f"{m:g} kg", PushOptions(mass=m, duration=duration, gait=g))[0]
            for g in GAITS for m in masses]


def hold_rows(quick: bool) -> tuple[list[dict[str, Any]], PushResult | None]:
    """The hold and release cases; also the continuous analytic hold run (for the figure)."""
    cases = [("hold 2 s (8-10 s)", ObjectHold(8.0, 10.0, 70.0), 16.0),
             ("release while walking (40 N, 6-10 s)", ObjectHold(6.0, 10.0, 40.0), 16.0)]
    if quick:
        cases = [("hold 1 s (3-4 s)", ObjectHold(3.0, 4.0, 70.0), 5.0)]
    variants = [("continuous", "analytic"), ("continuous", "herdt"), ("stop-and-push", "analytic")]
    rows, figure = [], None
    for label, hold, duration in cases:
        for gait, planner in variants[:1] if quick else variants:
            row, result = run(label, PushOptions(duration=duration, gait=gait, planner=planner,
                                                 hold=hold))
            row["step_list"] = ", ".join(f"{x:.2f}" for x in row["summary"]["step_lengths_measured_m"])
            rows.append(row)
            if figure is None and gait == "continuous" and planner == "analytic":
                figure = result
    return rows, figure


def moments(gait: str, quick: bool) -> dict[str, float]:
    """The instants of the pelvis pushes [s], from a run without one: the first single support
    after 8 s (+0.3 s: mid-swing), and the continuous gait's first touchdown after 8 s
    (+0.05 s) or the stop-and-push gait's first full-force push after 8 s (+0.5 s)."""
    after = 3.0 if quick else 8.0
    a = run_push(PushOptions(duration=after + 4.0, gait=gait)).arrays
    t, phase = a["t"], a["phase"]
    late = t >= after
    single = t[np.flatnonzero(late & (phase == 2) & (np.roll(phase, 1) != 2))[0]] + 0.3
    if gait == "continuous":
        other = t[np.flatnonzero(late & (phase == 1) & (np.roll(phase, 1) == 2))[0]] + 0.05
        return {"single support": float(single), "double support": float(other)}
    pushing = t[np.flatnonzero(late & (phase == 3) & (a["desired_force"] >= 69.9))[0]] + 0.5
    return {"mid-step": float(single), "pushing": float(pushing)}


def survives(gait: str, t: float, fx: float) -> bool:
    options = PushOptions(duration=t + SETTLE, gait=gait,
                          push_robot=PelvisPush(t, IMPULSE_DURATION, fx, 0.0))
    return not run_push(options).summary["fell"]


def largest_force(gait: str, t: float, sign: float, iterations: int, hi: float = 600.0) -> tuple[float, int]:
    """Bisection on the pelvis force [N] survived at ``t`` (``sign`` +1 forward, -1 backward);
    returns the largest survived and the number of runs."""
    runs = 1
    while survives(gait, t, sign * hi):
        lo, hi = hi, 2.0 * hi
        runs += 1
        if hi > 5000.0:
            return lo, runs
    lo = 0.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        runs += 1
        if survives(gait, t, sign * mid):
            lo = mid
        else:
            hi = mid
    return lo, runs


def impulse_rows(quick: bool) -> list[dict[str, Any]]:
    rows = []
    iterations = 2 if quick else 7
    for gait in GAITS:
        for moment, t in moments(gait, quick).items():
            for direction, sign in (("forward", 1.0), ("backward", -1.0)):
                force, runs = largest_force(gait, t, sign, iterations)
                rows.append({"gait": gait, "moment": moment, "direction": direction, "t": t,
                             "force": force, "impulse": force * IMPULSE_DURATION, "runs": runs})
                print(f"  pelvis push, {gait}, {moment}, {direction}: {force:.0f} N", flush=True)
                if quick:
                    return rows
    return rows


def speed_figure(rows: list[dict[str, Any]], path: Path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(4.6, 2.9))
    for gait, style in zip(GAITS, ("s--", "o-"), strict=True):
        pts = sorted((r["mass"], r["speed"]) for r in rows if r["gait"] == gait)
        ax.plot(*zip(*pts, strict=True), style, label=f"{gait} gait")
    ax.axhline(0.15, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("object mass [kg] (friction 0.3)")
    ax.set_ylabel("mean walking speed [m/s]")
    ax.legend(frameon=False)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def hold_figure(result: PushResult, path: Path) -> None:
    """The hold/release run of the continuous gait: x of the object, the palms, the COG and the
    landings against time; each step's length (adapted ones with the length they had before
    the adjustment) and the DCM error the adjustment reads; the hand force (50 ms mean), the
    force the plan leans for and the limited desired force. The hold is shaded."""
    plt = pyplot()
    a, s = result.arrays, result.summary
    t = a["t"]
    fig, (ax, sx, fx) = plt.subplots(3, 1, figsize=(6.0, 5.6), sharex=True,
                                     gridspec_kw={"height_ratios": [2.0, 1.3, 1.2]})
    hold = s["options"]["hold"]
    for axis in (ax, sx, fx):
        axis.axvspan(hold["t0"], hold["t1"], color="C3", alpha=0.12, lw=0)
        axis.grid(alpha=0.3)
    options = PushOptions.from_dict(s["options"])
    face = a["object_pos"][:, 0] - a["object_pos"][0, 0] + options.near_face
    ax.plot(t, face, color="0.3", lw=1.0, label="object's near face")
    palms = a["hand_target_x"] + options.body.profile.palm_reach
    ax.plot(t, palms, color="C4", lw=1.0, label="palms (eq 4 target)")
    ax.plot(t, a["com"][:, 0], color="C0", lw=1.0, label="COG measured")
    land = np.array([[x[0], x[2][0]] for x in s["landings"]])
    ax.plot(land[:, 0], land[:, 1], "k^", ms=4, label="landings")
    ax.set_ylabel("x [m]")
    ax.legend(loc="upper left", fontsize=7, frameon=False)
    ax.set_title(f"hold {hold['t0']:g}-{hold['t1']:g} s (up to {hold['max_force']:g} N), "
                 f"{s['object_mass']:g} kg, continuous gait", fontsize=9)
    steps = [f for f in s["footsteps"] if f["planned"] is not None]
    sx.plot([f["t"] for f in steps], [f["step_length_m"] for f in steps], "k^-", ms=4, lw=0.8,
            label="step length measured at touchdown")
    feet = {f["planned"]["t"]: f["x"] - f["step_length_m"] for f in steps}  # the other foot's x
    for ad in s["adapted_steps"]:
        other = min(feet.items(), key=lambda kv: abs(kv[0] - ad["touchdown"]))[1] if feet else None
        if other is None:
            continue
        sx.plot([ad["touchdown"]] * 2, [ad["nominal"][0] - other, ad["landing"][0] - other],
                color="C3", lw=1.5)
        sx.plot(ad["touchdown"], ad["nominal"][0] - other, "o", mfc="none", mec="C3", ms=5)
    sx.plot([], [], "o-", color="C3", mfc="none", ms=5, label="adapted: before → after")
    sx.set_ylabel("step [m]")
    dx = sx.twinx()
    dx.plot(t, 1e3 * a["dcm_error"][:, 0], color="C2", lw=0.7, alpha=0.8)
    dx.set_ylabel("DCM error x [mm]", color="C2", fontsize=8)
    sx.legend(loc="lower left", fontsize=7, frameon=False)
    n = max(1, round(0.05 / (t[1] - t[0])))
    mean = np.convolve(a["hand_force"][:, 0], np.ones(n) / n, mode="same")
    fx.plot(t, mean, color="C0", lw=0.6, label="hand force f_x (50 ms mean)")
    fx.plot(t, a["force_expected"], color="k", lw=1.0, label="force the plan leans for")
    fx.plot(t, a["desired_force"], color="C1", lw=0.8, ls="--", label="desired force (limited)")
    fx.set_xlabel("t [s]")
    fx.set_ylabel("[N]")
    fx.legend(loc="upper left", fontsize=7, frameon=False, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--images", type=Path, default=IMAGES, help=f"figure directory (default {IMAGES})")
    args = p.parse_args(argv)
    info = machine()
    header("Pushing while walking (mpcpush push --gait continuous)", info)
    masses = mass_rows(args.quick)
    print(table(masses, MASS_COLUMNS) + "\n", flush=True)
    holds, hold_run = hold_rows(args.quick)
    print(table(holds, HOLD_COLUMNS) + "\n", flush=True)
    impulses = impulse_rows(args.quick)
    print(table(impulses, IMPULSE_COLUMNS), flush=True)
    images = args.out if args.quick else args.images
    images.mkdir(parents=True, exist_ok=True)
    speed_figure(masses, images / "walk_push_speed.png")
    if hold_run is not None:
        hold_figure(hold_run, images / "walk_push_hold.png")
    payload = write_json(args.out, NAME, args, {"masses": masses, "holds": holds,
                                                "impulses": impulses}, info)
    report(args.out / f"{NAME}.json")
    return payload


if __name__ == "__main__":
    main()
