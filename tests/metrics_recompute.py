"""Every figure of a run's ``summary.json`` recomputed from its ``log.npz`` by this file's own
code, from the definitions of ``docs/metrics.md`` (not importing ``mpcpush.jobs.metrics`` or
``mpcpush.loop.contacts``): row loops, support hulls from ``scipy.spatial.ConvexHull``.

:func:`recompute` returns the figures by summary key, :func:`damping_run` the damping eq (4)
solved on the log gives; :func:`disagreement` compares one with
the summary's value (0 when they agree exactly); ``python tests/metrics_recompute.py DIR...``
prints the worst disagreement of each figure over output directories. Not recomputed: the
run's inputs (``options``, ``robot``, ``versions``, the constants such as ``tracking_bound_m``),
the plans' own figures (``push_amounts``, ``max_replan_jump``, ``planned_distance``,
``adapted_steps``, ``landings``: ``docs/metrics.md``) and the clocks (``wall_time``,
``real_time_factor``, ``replan_times_us``, ``plan_solve_s``).
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull

LOADED_N = 20.0  # a sole is loaded from this normal force on
CONTACT_N = 1.0  # a sole belongs to the measured ZMP's support above this
SETTLE_S = 0.01  # contact states count from this time on
MIN_SWING_S = 0.1  # a touchdown follows at least this long unloaded
MATCH_S = 0.4  # a touchdown is beside the nearest planned footstep of its foot within this
PLANTED_M = 1e-6  # a sole target this close to its start height is planned support
CHATTER_S = 0.05  # the palm force's chatter: RMS about its centred moving mean over this
G = 9.81  # [m/s^2]
TOLERANCE = {"m": 1e-3, "n": 1.0, "s": 1e-3, "rad": 1e-3, "-": 1e-3}
"""Agreement asked of a figure by unit: 1 mm, 1 N, 1 ms, 1 mrad, 1e-3 (a ratio), or 1e-3 of its value."""
UNITS = {
    "com_tracking_error_max": "m", "final_com_error": "m", "object_displacement": "m",
    "walking_distance": "m", "mean_walking_speed": "m", "max_tilt_deg": "rad",
    "zmp_margin_measured_min_m": "m", "zmp_margin_planned_min_m": "m",
    "zmp_margin_planned_measured_force_min_m": "m", "sole_slip_max_m": "m",
    "landing_error_max_m": "m", "hand_force_single_support_max_n": "n",
    "wrist_force_single_support_max_n": "n", "object_motion_single_support_max_m": "m",
    "hand_force_tracking_rms_n": "n", "hand_force_peak_n": "n", "hand_force_peak_t_s": "s",
    "distance": "m", "com_tracking_error_rms": "m", "com_tracking_error_relative_max": "m",
    "sim_time": "s", "fell_at": "s", "friction_force": "n", "replan_times": "s",
    "tracking_ok": "bool", "fell": "bool", "outcome": "bool",
    "hand_force_chatter_rms_n": "n", "hand_force_steady_mean_n": "n", "hand_force_chatter_ratio": "-"}
"""The figures recomputed, by unit (``footsteps``, the step lengths and ``replan_times``:
element-wise; ``bool``: booleans and words, equal)."""
DAMPING_KEY = "effective_options.setup.impedance.damping"
"""The damping the arms ran with, fitted to eq (4) from the log (:func:`damping_run`)."""
MIN_HAND_SPEED = 5e-3  # [m/s]: eq (4) rows whose hand target moves at least this fit the damping


def load(directory: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """``summary.json`` and ``log.npz`` of an output directory."""
    summary = json.loads((directory / "summary.json").read_text())
    with np.load(directory / "log.npz") as npz:
        return summary, {k: npz[k] for k in npz.files}


def intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` of each run of true rows, by a loop over the rows."""
    out, start = [], None
    for i, v in enumerate(mask.tolist()):
        if v and start is None:
            start = i
        elif not v and start is not None:
            out.append((start, i))
            start = None
    if start is not None:
        out.append((start, len(mask)))
    return out


def rectangle(centre: np.ndarray, length: float, width: float, yaw: float = 0.0) -> np.ndarray:
    """The corners of a ``length`` x ``width`` sole at ``centre`` turned by ``yaw`` [rad]."""
    hl, hw = 0.5 * length, 0.5 * width
    c, s = math.cos(yaw), math.sin(yaw)
    local = [(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)]
    return np.array([[float(centre[0]) + c * u - s * v, float(centre[1]) + s * u + c * v]
                     for u, v in local])


def hull_margin(p: np.ndarray, soles: list[tuple[np.ndarray, float]], length: float,
                width: float) -> float:
    """min over the facets of the soles' hull of the distance of ``p`` inside (negative out);
    ``soles``: (centre, yaw) pairs."""
    corners = np.concatenate([rectangle(c, length, width, h) for c, h in soles])
    eq = ConvexHull(corners).equations  # n . x + b <= 0 inside, |n| = 1
    return float(np.min(-(eq[:, :2] @ p + eq[:, 2])))


def margins(points: np.ndarray, left: np.ndarray, right: np.ndarray, left_on: np.ndarray,
            right_on: np.ndarray, length: float, width: float,
            yaws: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Per row, the hull margin of ``points`` in the soles that are on (turned by ``yaws``
    [rad] per row, axis-aligned without)."""
    out = np.full(len(points), np.nan)
    turn = yaws if yaws is not None else (np.zeros(len(points)), np.zeros(len(points)))
    for i in range(len(points)):
        sides = ((left, left_on, turn[0]), (right, right_on, turn[1]))
        soles = [(s[i, :2], float(h[i])) for s, on, h in sides if on[i]]
        if soles and np.all(np.isfinite(points[i])):
            out[i] = hull_margin(points[i], soles, length, width)
    return out


def heading(quat: np.ndarray) -> float:
    """Yaw of a unit quaternion (w, x, y, z) from its rotation matrix [rad]."""
    w, x, y, z = (float(v) for v in quat)
    r00 = 1.0 - 2.0 * (y * y + z * z)
    r10 = 2.0 * (x * y + w * z)
    return math.atan2(r10, r00)


def touchdowns(a: Mapping[str, np.ndarray]) -> list[dict[str, Any]]:
    """The measured touchdowns beside their planned footsteps."""
    t = a["t"]
    dt = float(t[1] - t[0])
    found = []
    for code, side in enumerate(("left", "right")):
        on = a[f"{side}_sole_force"][:, 2] >= LOADED_N
        off = intervals(~on)
        for start, _ in intervals(on):
            swing = [b - c for c, b in off if b == start]
            if start == 0 or t[start] < SETTLE_S or not swing or swing[0] * dt < MIN_SWING_S - 1e-9:
                continue
            found.append((start, code, side))
    steps = []
    plan = a["footsteps_planned"]
    for start, code, side in sorted(found):
        other = "right" if side == "left" else "left"
        mine, theirs = a[f"{side}_sole_pose"][start], a[f"{other}_sole_pose"][start]
        yaws = [heading(mine[3:]), heading(theirs[3:])]
        mean = math.atan2(math.sin(yaws[0]) + math.sin(yaws[1]), math.cos(yaws[0]) + math.cos(yaws[1]))
        length = (mine[0] - theirs[0]) * math.cos(mean) + (mine[1] - theirs[1]) * math.sin(mean)
        step: dict[str, Any] = {"t": float(t[start]), "foot": side, "x": float(mine[0]),
                                "y": float(mine[1]), "yaw": yaws[0], "step_length_m": float(length),
                                "planned": None, "landing_error_m": None}
        same = [row for row in plan if int(row[1]) == code and abs(row[0] - t[start]) <= MATCH_S]
        if same:
            best = min(same, key=lambda row: abs(row[0] - t[start]))
            step["planned"] = {"t": float(best[0]), "x": float(best[2]), "y": float(best[3]),
                               "yaw": float(best[4])}
            step["landing_error_m"] = math.hypot(mine[0] - best[2], mine[1] - best[3])
        steps.append(step)
    return steps


def recompute(summary: Mapping[str, Any], a: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """Every figure of ``summary`` recomputed from the arrays ``a`` of its ``log.npz`` (the
    summary gives only inputs: the sole size, the eq (1) parameters as run, the run's period)."""
    length, width = summary["robot"]["sole"]
    t = a["t"]
    out: dict[str, Any] = {}
    error = np.hypot(*(a["com"][:, :2] - a["com_ref"]).T)
    out["com_tracking_error_max"] = float(error.max())
    out["final_com_error"] = float(error[-1])
    out["max_tilt_deg"] = math.degrees(float(a["base_tilt"].max()))
    settled = t >= SETTLE_S
    contact = [(a[f"{s}_force_z"] > CONTACT_N) & settled for s in ("left", "right")]
    yaws = tuple(np.array([heading(q) for q in a[f"{s}_sole_pose"][:, 3:]]) for s in ("left", "right"))
    zmp_margin = margins(a["zmp"], a["left_foot"], a["right_foot"], *contact, length, width, yaws)
    out["zmp_margin_measured_min_m"] = float(np.nanmin(zmp_margin))
    planted = [a[k][:, 2] <= a[k][0, 2] + PLANTED_M for k in ("left_target", "right_target")]
    plan = a["zmp_expected"] if "zmp_expected" in a else a["zmp_plan"]
    out["zmp_margin_planned_min_m"] = float(np.nanmin(
        margins(plan, a["left_target"], a["right_target"], *planted, length, width)))
    slip = 0.0
    for side in ("left", "right"):
        xy = a[f"{side}_sole_pose"][:, :2]
        for start, stop in intervals(a[f"{side}_sole_force"][:, 2] >= LOADED_N):
            for i in range(start, stop):
                slip = max(slip, math.hypot(*(xy[i] - xy[start])))
    out["sole_slip_max_m"] = slip
    bound = summary["tracking_bound_m"] if "tracking_bound_m" in summary else None
    if bound is not None:
        out["tracking_ok"] = bool(out["com_tracking_error_max"] <= bound and error[-1] <= bound)
    steps = touchdowns(a)
    out["footsteps"] = steps
    out["step_lengths_measured_m"] = [s["step_length_m"] for s in steps]
    errors = [s["landing_error_m"] for s in steps if s["landing_error_m"] is not None]
    out["landing_error_max_m"] = max(errors) if errors else None
    if "options" in summary and "scenario" in summary["options"]:  # a walk
        out["distance"] = float(np.hypot(*(a["com"][-1, :2] - a["com"][0, :2])))
        out["com_tracking_error_rms"] = float(np.sqrt(np.mean(error**2)))
        relative = a["com"][:, :2] - a["com_ref"] - a["support_drift"]
        out["com_tracking_error_relative_max"] = float(np.hypot(*relative.T).max())
        out["sim_time"] = len(t) * float(t[1] - t[0])  # one row per control period
        return out
    period = summary["control_period"]
    rows = round(summary["options"]["duration"] / period)  # the rows a run to the end logs
    ended = len(t) < rows  # the loop stops at a fall (or a divergence)
    diverged = summary.get("diverged_at") is not None
    out["fell"] = bool(ended and not diverged)
    out["fell_at"] = float(t[-1]) if out["fell"] else None
    out["outcome"] = "diverged" if diverged else "fell" if out["fell"] else "ok"
    out["sim_time"] = len(t) * period if not diverged else float(t[-1]) + period
    out["replan_times"] = [float(x) for x in a["replan_t"]]
    opts = summary["options"]
    out["friction_force"] = opts["friction"] * opts["mass"] * G  # Coulomb: mu m g (0 kg: none)
    feet_x = 0.5 * (a["left_foot"][:, 0] + a["right_foot"][:, 0])
    out["walking_distance"] = float(feet_x[-1] - feet_x[0])
    out["mean_walking_speed"] = out["walking_distance"] / (len(t) * summary["control_period"])
    out["object_displacement"] = float(a["object_pos"][-1, 0] - a["object_pos"][0, 0]) \
        if "object_pos" in a else 0.0
    single = settled & ((a["left_sole_force"][:, 2] < LOADED_N) | (a["right_sole_force"][:, 2] < LOADED_N))
    palms = a["left_palm_force"] + a["right_palm_force"]
    palm = np.sqrt((palms**2).sum(axis=1))
    wrist = np.sqrt((a["hand_force"] ** 2).sum(axis=1))
    out["hand_force_single_support_max_n"] = float(palm[single].max()) if single.any() else 0.0
    out["wrist_force_single_support_max_n"] = float(wrist[single].max()) if single.any() else 0.0
    if "object_pose" in a:
        moved = 0.0
        for start, stop in intervals(single):
            d = a["object_pose"][start:stop, :2] - a["object_pose"][start, :2]
            moved = max(moved, float(np.sqrt((d**2).sum(axis=1)).max()))
        out["object_motion_single_support_max_m"] = moved
    else:
        out["object_motion_single_support_max_m"] = None
    pushing = a["pushing"] > 0.5
    diff = palms[pushing, 0] - a["desired_force"][pushing]
    out["hand_force_tracking_rms_n"] = float(np.sqrt(np.mean(diff**2))) if diff.size else None
    k = int(np.argmax(palm))
    out["hand_force_peak_n"] = float(palm[k])
    out["hand_force_peak_t_s"] = float(t[k]) if palm[k] > 0 else None
    out.update(chatter(a, palms[:, 0]))
    setup = summary["effective_options"]["setup"]
    lean = setup["hand_height"] / (setup["robot_mass"] * G)  # eq (1): -z_H f / (M g)
    shifted = a["zmp_plan"] - lean * palms[:, :2]
    out["zmp_margin_planned_measured_force_min_m"] = float(np.nanmin(
        margins(shifted, a["left_target"], a["right_target"], *planted, length, width)))
    return out


def chatter(a: Mapping[str, np.ndarray], force: np.ndarray) -> dict[str, float | None]:
    """The palm force's chatter (``docs/metrics.md``) by a row loop: rows of a steady push
    (pushing, full desired force, hand target moved since the row before), each with the mean
    of the rows within half the window on either side, all of them steady."""
    t, target, desired = a["t"], a["hand_target_x"], a["desired_force"]
    half = round(CHATTER_S / (t[1] - t[0])) // 2
    top = desired.max()
    steady = [k > 0 and a["pushing"][k] > 0.5 and desired[k] > 0 and desired[k] >= top - 1e-9
              and target[k] != target[k - 1] for k in range(len(t))]
    kept, dev = [], []
    for k in range(half, len(t) - half):
        if all(steady[k - half:k + half + 1]):
            kept.append(force[k])
            dev.append(force[k] - float(np.mean(force[k - half:k + half + 1])))
    if not kept:
        return {"hand_force_chatter_rms_n": None, "hand_force_steady_mean_n": None,
                "hand_force_chatter_ratio": None}
    mean, rms = float(np.mean(kept)), float(np.sqrt(np.mean(np.square(dev))))
    return {"hand_force_chatter_rms_n": rms, "hand_force_steady_mean_n": mean,
            "hand_force_chatter_ratio": rms / mean if mean > 0 else None}


def damping_run(summary: Mapping[str, Any], a: Mapping[str, np.ndarray]) -> float | None:
    """The arms' damping ``c`` [N s/m] solved from eq (4) on each logged row,
    ``x_k = dt^2 / m (f_xd - f_x - c (x_{k-1} - x_{k-2}) / dt) + 2 x_{k-1} - x_{k-2}``, with the
    wrist force ``hand_force`` and the impedance mass of ``effective_options``: the median over
    the rows of three pushing steps in a row whose hand target moves at least
    :data:`MIN_HAND_SPEED` (``None`` for a run without such rows, and in position mode, whose
    hands follow a blend, not eq 4)."""
    if "pushing" not in a or summary.get("mode") == "position":
        return None
    dt, m = summary["control_period"], summary["effective_options"]["setup"]["impedance"]["mass"]
    x, f, fd = a["hand_target_x"], a["hand_force"][:, 0], a["desired_force"]
    on = (a["pushing"][2:] > 0.5) & (a["pushing"][1:-1] > 0.5) & (a["pushing"][:-2] > 0.5)
    velocity = (x[1:-1] - x[:-2]) / dt
    use = on & (np.abs(velocity) >= MIN_HAND_SPEED)
    if not use.any():
        return None
    c = (fd[2:] - f[2:] - m * (x[2:] - 2 * x[1:-1] + x[:-2]) / dt**2)[use] / velocity[use]
    return float(np.median(c))


def reported(summary: Mapping[str, Any], key: str) -> Any:
    """The summary's value of ``key`` (a dotted path into nested tables)."""
    value: Any = summary
    for part in key.split("."):
        value = value[part]
    return value


def disagreement(key: str, mine: Any, reported: Any) -> float:
    """How far ``reported`` is from ``mine`` in units of the figure's tolerance (<= 1: agree);
    inf when one is missing and the other is not."""
    if key == "footsteps":
        if len(mine) != len(reported):
            return math.inf
        worst = 0.0
        for m, r in zip(mine, reported, strict=True):
            if m["foot"] != r["foot"] or (m["planned"] is None) != (r["planned"] is None):
                return math.inf
            pairs = [(m[k], r[k], TOLERANCE[u]) for k, u in
                     (("t", "s"), ("x", "m"), ("y", "m"), ("yaw", "rad"), ("step_length_m", "m"))]
            if m["planned"] is not None:
                pairs += [(m["planned"][k], r["planned"][k], TOLERANCE["m"]) for k in ("t", "x", "y")]
                pairs.append((m["landing_error_m"], r["landing_error_m"], TOLERANCE["m"]))
            worst = max([worst, *(abs(x - y) / max(tol, 1e-3 * abs(y)) for x, y, tol in pairs)])
        return worst
    if UNITS.get(key) == "bool":
        return 0.0 if mine == reported else math.inf
    if key == DAMPING_KEY:
        return abs(mine - reported) / (1e-3 * abs(reported))
    if key in ("step_lengths_measured_m", "replan_times"):
        unit = TOLERANCE[UNITS.get(key, "m")]
        if len(mine) != len(reported):
            return math.inf
        return max((abs(x - y) / max(unit, 1e-3 * abs(y)) for x, y in zip(mine, reported, strict=True)),
                   default=0.0)
    if mine is None or reported is None:
        return 0.0 if mine is None and reported is None else math.inf
    tol = TOLERANCE[UNITS[key]]
    if key == "max_tilt_deg":
        tol = math.degrees(tol)
    return abs(mine - reported) / max(tol, 1e-3 * abs(reported))


def abs_disagreement(key: str, mine: Any, reported: Any) -> float:
    """The absolute difference of a scalar figure (0 for lists and missing values)."""
    if isinstance(mine, (int, float)) and isinstance(reported, (int, float)) \
            and not isinstance(mine, bool):
        return abs(mine - reported)
    return 0.0


def main(directories: list[str]) -> None:
    worst: dict[str, tuple[float, float, str]] = {}
    for d in directories:
        summary, arrays = load(Path(d))
        figures = recompute(summary, arrays)
        damping = damping_run(summary, arrays)
        if damping is not None:
            figures[DAMPING_KEY] = damping
        for key, value in figures.items():
            ratio = disagreement(key, value, reported(summary, key))
            diff = abs_disagreement(key, value, reported(summary, key))
            if key not in worst or ratio > worst[key][0]:
                worst[key] = (ratio, diff, d)
    for key, (ratio, diff, d) in sorted(worst.items()):
        print(f"{key:45s} worst {ratio:.3g} of the tolerance (|diff| {diff:.3g}) in {d}")


if __name__ == "__main__":
    main(sys.argv[1:])
