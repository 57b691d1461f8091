"""Figures of merit of a closed-loop run, each computed from its log once, here: fall, tilt,
COG tracking, ZMP margins (measured, planned, planned with the measured hand force), sole slip,
landings and measured steps, the object's motion and the hand force in single support, the
hand force's tracking and peak. ``docs/metrics.md`` gives each figure's formula, threshold and
channels; the contact states come from :mod:`mpcpush.loop.contacts`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from mpcpush.control.turning import yaw
from mpcpush.lipm.model import hand_force_zmp_shift
from mpcpush.lipm.support import double_support_margin, soles_margin
from mpcpush.loop.contacts import SETTLE, SIDES, loaded, runs, single_support, touchdowns
from mpcpush.loop.log import RunLog
from mpcpush.sim.measurement import LOADED as CONTACT

# CONTACT (1 N, :data:`mpcpush.sim.measurement.LOADED`): a sole carrying more than this is in
# contact and belongs to the support polygon of the measured ZMP; not
# :data:`~mpcpush.loop.contacts.LOADED` (20 N), the threshold of the single-support figures.
MATCH = 0.4
"""[s]: a touchdown is beside the planned footstep of its foot whose planned touchdown is the
nearest in time, if within this (the measured ones come 0.05-0.15 s after the planned ones);
farther from every one it is an unplanned step (a push made the robot step)."""
PLANTED = 1e-6
"""[m]: a sole target at most this above its height at the start is planted (planned support)."""
CHATTER_WINDOW = 0.05
"""[s]: the palm force's chatter is its RMS about its centred moving mean over this window."""


def support_margin(p: np.ndarray, left: np.ndarray, right: np.ndarray, left_on: np.ndarray,
                   right_on: np.ndarray, length: float, width: float) -> np.ndarray:
    """Signed distance of the points ``p`` (N, 2) inside the hull of the soles that are on
    (``left_on``, ``right_on``: per row), ``length`` x ``width`` rectangles centred at
    ``left``/``right`` (N, 2, axis-aligned) [m]: ``min_k (h_k - n_k . p)`` over the hull's edges
    (negative outside); NaN where no sole is on."""
    out = np.full(len(p), np.nan)
    half = np.array([0.5 * length, 0.5 * width])
    for pos, on, other in ((left, left_on, right_on), (right, right_on, left_on)):
        single = on & ~other
        out[single] = np.min(half - np.abs(p[single] - pos[single]), axis=1)
    both = left_on & right_on
    out[both] = double_support_margin(left[both], right[both], p[both], length, width)
    return out


def loaded_support_margin(arrays: RunLog | Mapping[str, np.ndarray], length: float, width: float,
                          loaded: float = CONTACT, settle: float = SETTLE) -> np.ndarray:
    """Signed distance of the measured ZMP to the hull of the soles in contact, per row [m]
    (:func:`~mpcpush.lipm.support.soles_margin`: the soles at the measured sole positions
    ``*_foot``, turned by the yaw of the measured sole frames ``*_sole_pose``, carrying more
    than ``loaded`` [N], the floor reaction the ZMP is computed from); NaN before ``settle``
    [s] and where no sole carries ``loaded``. A log without ``*_sole_pose`` (a closed loop run
    without :class:`~mpcpush.loop.contacts.ContactRecorder`) gives no yaw: its soles are taken
    axis-aligned."""
    t = arrays["t"]
    on = [(arrays[f"{s}_force_z"] > loaded) & (t >= settle) for s in SIDES]
    centres = [arrays[f"{s}_foot"][:, :2] for s in SIDES]
    yaws = [yaw(arrays[f"{s}_sole_pose"][:, 3:]) if f"{s}_sole_pose" in arrays
            else np.zeros(len(t)) for s in SIDES]
    return soles_margin(arrays["zmp"], centres, yaws, on, length, width)


def planned_support_margin(arrays: Mapping[str, np.ndarray], zmp: np.ndarray, length: float,
                           width: float) -> np.ndarray:
    """Signed distance of ``zmp`` (N, 2) inside the hull of the planted sole targets (the plan's
    support: a target at most :data:`PLANTED` above its start height), per row [m]."""
    left, right = arrays["left_target"], arrays["right_target"]
    return support_margin(zmp, left[:, :2], right[:, :2], left[:, 2] <= left[0, 2] + PLANTED,
                          right[:, 2] <= right[0, 2] + PLANTED, length, width)


def _nanmin(values: np.ndarray) -> float:
    return float(np.nanmin(values)) if np.any(np.isfinite(values)) else math.nan


def sole_slip(arrays: Mapping[str, np.ndarray]) -> float:
    """``sole_slip_max_m``: the largest horizontal distance of a sole from where it was at the
    start of its loaded interval, over every loaded interval of both soles [m]."""
    worst = 0.0
    for side in SIDES:
        pos = arrays[f"{side}_sole_pose"][:, :2]
        for a, b in runs(loaded(arrays, side)):
            worst = max(worst, float(np.linalg.norm(pos[a:b] - pos[a], axis=1).max()))
    return worst


def footsteps(arrays: Mapping[str, np.ndarray]) -> list[dict[str, Any]]:
    """``footsteps``: every measured touchdown (:func:`~mpcpush.loop.contacts.touchdowns`) with
    the sole pose there, its
    step length (the landed sole's position minus the other sole's, along the soles' mean
    heading), and beside it the planned footstep of that foot whose planned touchdown is the
    nearest in time, within ``MATCH`` (``footsteps_planned``), with the landing error
    (horizontal distance); ``planned`` is ``None`` for an unplanned step."""
    t = arrays["t"]
    planned = arrays.get("footsteps_planned", np.zeros((0, 5)))
    out = []
    for row, side in touchdowns(arrays):
        other = SIDES[1 - SIDES.index(side)]
        pose, other_pose = arrays[f"{side}_sole_pose"][row], arrays[f"{other}_sole_pose"][row]
        heading = yaw(np.stack([pose[3:], other_pose[3:]]))
        mean = math.atan2(float(np.sin(heading).sum()), float(np.cos(heading).sum()))
        ahead = np.array([math.cos(mean), math.sin(mean)])
        step: dict[str, Any] = {
            "t": float(t[row]), "foot": side, "x": float(pose[0]), "y": float(pose[1]),
            "yaw": float(heading[0]), "step_length_m": float((pose[:2] - other_pose[:2]) @ ahead),
            "planned": None, "landing_error_m": None}
        mine = planned[planned[:, 1] == SIDES.index(side)]
        nearest = int(np.argmin(np.abs(mine[:, 0] - t[row]))) if len(mine) else -1
        if nearest >= 0 and abs(mine[nearest, 0] - t[row]) <= MATCH:
            p = mine[nearest]
            step["planned"] = {"t": float(p[0]), "x": float(p[2]), "y": float(p[3]), "yaw": float(p[4])}
            step["landing_error_m"] = float(np.hypot(pose[0] - p[2], pose[1] - p[3]))
        out.append(step)
    return out


def stepping_figures(arrays: Mapping[str, np.ndarray], length: float, width: float) -> dict[str, Any]:
    """The figures of every run (walk and push): ZMP margins, sole slip, touchdowns and steps
    (keys and definitions in ``docs/metrics.md``)."""
    steps = footsteps(arrays)
    errors = [s["landing_error_m"] for s in steps if s["landing_error_m"] is not None]
    plan = arrays["zmp_expected"] if "zmp_expected" in arrays else arrays["zmp_plan"]
    return {
        "zmp_margin_measured_min_m": _nanmin(arrays["zmp_margin"]),
        "zmp_margin_planned_min_m": _nanmin(planned_support_margin(arrays, plan, length, width)),
        "sole_slip_max_m": sole_slip(arrays),
        "landing_error_max_m": max(errors) if errors else None,
        "step_lengths_measured_m": [s["step_length_m"] for s in steps],
        "footsteps": steps,
    }


def steady_push(arrays: Mapping[str, np.ndarray]) -> np.ndarray:
    """Per row: a steady push, the impedance pushing at the full desired force (``pushing``,
    ``desired_force`` at its largest value of the run) with its hand target moving (not held
    at a limit of eq 3: the push cap, the arms' reach)."""
    target = arrays["hand_target_x"]
    moving = np.concatenate([[False], np.diff(target) != 0.0])
    desired = arrays["desired_force"]
    full = desired >= desired.max() - 1e-9 if desired.size else np.zeros(0, dtype=bool)
    return np.asarray((arrays["pushing"] > 0.5) & (desired > 0.0) & full & moving)


def palm_force_chatter(arrays: Mapping[str, np.ndarray]) -> tuple[float, float] | None:
    """The palms' force along x during a steady push (:func:`steady_push`): its mean [N] and
    the RMS of its departure from its centred :data:`CHATTER_WINDOW` moving mean [N], over the
    rows whose whole window is steady; ``None`` without such a row."""
    t = arrays["t"]
    if len(t) < 2:
        return None
    n = max(1, round(CHATTER_WINDOW / float(t[1] - t[0])))
    half = n // 2
    force = (arrays["left_palm_force"] + arrays["right_palm_force"])[:, 0]
    kernel = np.ones(2 * half + 1) / (2 * half + 1)
    rows: list[np.ndarray] = []
    departures: list[np.ndarray] = []
    for a, b in runs(steady_push(arrays)):
        if b - a <= 2 * half:
            continue
        mean = np.convolve(force[a:b], kernel, mode="valid")
        rows.append(force[a + half:b - half])
        departures.append(rows[-1] - mean)
    if not rows:
        return None
    return float(np.concatenate(rows).mean()), float(np.sqrt(np.mean(np.concatenate(departures) ** 2)))


def pushing_figures(arrays: Mapping[str, np.ndarray], length: float, width: float,
                    hand_height: float, robot_mass: float) -> dict[str, Any]:
    """The figures of a push beyond :func:`stepping_figures`: the hand force (palm-object
    contact force) in single support, its tracking of ``f_xd`` and its peak, the wrist sensors'
    figure in single support, the object's motion in single support and the plan's ZMP shifted
    by eq (1) for the measured hand force, with eq (1)'s ``hand_height`` [m] and
    ``robot_mass`` [kg] (``docs/metrics.md``)."""
    t = arrays["t"]
    one = single_support(arrays)
    palm = arrays["left_palm_force"] + arrays["right_palm_force"]
    magnitude = np.linalg.norm(palm, axis=1)
    wrist = np.linalg.norm(arrays["hand_force"], axis=1)
    pushing = arrays["pushing"] > 0.5
    error = palm[pushing, 0] - arrays["desired_force"][pushing]
    peak = int(np.argmax(magnitude))
    shifted = arrays["zmp_plan"] + hand_force_zmp_shift(palm[:, :2], hand_height, robot_mass)
    motion = None
    if "object_pose" in arrays:
        obj = arrays["object_pose"][:, :2]
        motion = max((float(np.linalg.norm(obj[a:b] - obj[a], axis=1).max()) for a, b in runs(one)),
                     default=0.0)
    chatter = palm_force_chatter(arrays)
    return {
        "hand_force_chatter_rms_n": None if chatter is None else chatter[1],
        "hand_force_steady_mean_n": None if chatter is None else chatter[0],
        "hand_force_chatter_ratio": None if chatter is None or chatter[0] <= 0.0 else chatter[1] / chatter[0],
        "hand_force_single_support_max_n": float(magnitude[one].max()) if one.any() else 0.0,
        "wrist_force_single_support_max_n": float(wrist[one].max()) if one.any() else 0.0,
        "object_motion_single_support_max_m": motion,
        "hand_force_tracking_rms_n": float(np.sqrt(np.mean(error**2))) if error.size else None,
        "hand_force_peak_n": float(magnitude[peak]),
        "hand_force_peak_t_s": float(t[peak]) if magnitude[peak] > 0.0 else None,
        "zmp_margin_planned_measured_force_min_m": _nanmin(
            planned_support_margin(arrays, shifted, length, width)),
    }


@dataclass(frozen=True)
class WalkSummary:
    """Outcome of a walk (``summary.json``; every figure defined in ``docs/metrics.md``).

    Attributes:
        planner: registry name of the COG planner.
        fell: the fall detector fired (base below its height limit or trunk tilt above its
            limit, :class:`~mpcpush.sim.fall.FallThresholds`). fell_at [s], fall_reason.
        max_tilt_deg: largest angle of the base z axis to the vertical [deg].
        com_tracking_error_max, com_tracking_error_rms: horizontal |measured - planned COG|
            [m]. com_tracking_error_relative_max: the same relative to the measured soles [m].
        zmp_margin_measured_min_m: smallest distance of the measured ZMP inside the soles in
            contact [m] (negative: outside). zmp_margin_planned_min_m: of the plan's ZMP inside
            the planted sole targets [m].
        sole_slip_max_m: largest horizontal travel of a sole within one loaded interval [m].
        landing_error_max_m: largest distance of a measured touchdown from its planned
            footstep [m] (``None`` without a touchdown).
        step_lengths_measured_m: at each measured touchdown, the landed sole ahead of the other
            [m]. footsteps: the measured touchdowns beside the planned footsteps.
        distance: horizontal travel of the measured COG [m]; planned_distance: of the plan.
        steps: footsteps planned. sim_time, wall_time [s]; real_time_factor: their ratio [-].
        plan_solve_s: time the planner spent solving [s].
        outcome: ``"ok"``, ``"fell"`` or ``"diverged"``; diverged_at [s]. mujoco_warnings:
            MuJoCo's warnings during the run (:attr:`~mpcpush.loop.log.RunLog.mujoco_warnings`).
        tracking_ok: the largest and the final COG error are within ``tracking_bound_m``
            [m] (:func:`tracking_ok`); final_com_error [m].
        options: every option of the run (:class:`~mpcpush.jobs.walk.WalkOptions`) and the
            scenario walked: the run is reproducible from them. effective_options: the options
            as run (the robot's defaults filled in).
        robot: the robot walked (:meth:`~mpcpush.jobs.robot.JobRobot.describe`: name, mass,
            soles, COM height).
        versions: Python and package versions.
    """

    planner: str
    fell: bool
    fell_at: float | None
    fall_reason: str | None
    max_tilt_deg: float
    com_tracking_error_max: float
    com_tracking_error_rms: float
    com_tracking_error_relative_max: float
    zmp_margin_measured_min_m: float
    zmp_margin_planned_min_m: float
    sole_slip_max_m: float
    landing_error_max_m: float | None
    step_lengths_measured_m: list[float]
    footsteps: list[dict[str, Any]]
    distance: float
    planned_distance: float
    steps: int
    sim_time: float
    wall_time: float
    real_time_factor: float
    plan_solve_s: float
    outcome: str = "ok"
    diverged_at: float | None = None
    mujoco_warnings: list[str] = field(default_factory=list)
    tracking_ok: bool = True
    tracking_bound_m: float = float("nan")
    final_com_error: float = float("nan")
    options: Mapping[str, Any] = field(default_factory=dict)
    effective_options: Mapping[str, Any] = field(default_factory=dict)
    robot: Mapping[str, Any] = field(default_factory=dict)
    versions: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (NaN as ``None``)."""
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in asdict(self).items()}


def summarize(planner: str, log: RunLog, arrays: Mapping[str, np.ndarray], sole: tuple[float, float],
              planned_com: np.ndarray, steps: int, plan_solve_s: float,
              tracking_bound: float) -> WalkSummary:
    """The :class:`WalkSummary` of a run: its ``log``, every array of its ``log.npz`` (the log,
    ``zmp_margin``, the contact channels and ``footsteps_planned``), the sole's length and width
    [m], its plan and the COG tracking bound [m] of a success."""
    error = log.com_error()
    final = final_com_error(log)
    com = log["com"][:, :2]
    return WalkSummary(
        planner=planner,
        fell=log.fell,
        fell_at=log.fell_at,
        fall_reason=log.fall_reason,
        max_tilt_deg=float(np.degrees(log["base_tilt"].max())),
        com_tracking_error_max=float(error.max()),
        com_tracking_error_rms=float(np.sqrt(np.mean(error**2))),
        com_tracking_error_relative_max=float(log.com_error(relative=True).max()),
        **stepping_figures(arrays, *sole),
        distance=float(np.linalg.norm(com[-1] - com[0])),
        planned_distance=float(np.linalg.norm(planned_com[-1] - planned_com[0])),
        steps=steps,
        sim_time=log.sim_time,
        wall_time=log.wall_time,
        real_time_factor=log.real_time_factor,
        plan_solve_s=float(plan_solve_s),
        outcome=log.outcome,
        diverged_at=log.diverged_at,
        mujoco_warnings=list(log.mujoco_warnings),
        tracking_ok=tracking_ok(float(error.max()), final, tracking_bound),
        tracking_bound_m=tracking_bound,
        final_com_error=final,
    )


def final_com_error(arrays: RunLog | Mapping[str, np.ndarray]) -> float:
    """Horizontal distance of the measured COG from the planned one at the end of the run [m]."""
    return float(np.linalg.norm(arrays["com"][-1, :2] - arrays["com_ref"][-1]))


def tracking_ok(error_max: float, error_final: float, bound: float) -> bool:
    """A run tracked its plan: its largest and its final COG error are within ``bound`` [m]."""
    return bool(error_max <= bound and error_final <= bound)
