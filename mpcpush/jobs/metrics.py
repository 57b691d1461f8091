"""Figures of merit of a closed-loop run computed from its log: fall, tilt, COG tracking,
measured ZMP margin."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from mpcpush.lipm.support import double_support_margin
from mpcpush.loop.log import RunLog
from mpcpush.sim.measurement import LOADED

SETTLE = 0.01  # [s]: the run starts with the soles on the floor and contact forces still zero


def loaded_support_margin(log: RunLog | Mapping[str, np.ndarray], length: float, width: float,
                          loaded: float = LOADED, settle: float = SETTLE) -> np.ndarray:
    """Signed distance of the measured ZMP to the hull of the loaded soles, per row [m].

    The soles are ``length`` x ``width`` rectangles at the measured sole frames (axis-aligned:
    the walks do not turn). NaN before ``settle`` [s] and where no sole carries ``loaded`` [N].
    """
    t, zmp = log["t"], log["zmp"]
    feet = {s: (log[f"{s}_foot"][:, :2], log[f"{s}_force_z"] > loaded) for s in ("left", "right")}
    out = np.full(len(t), np.nan)
    half = np.array([0.5 * length, 0.5 * width])
    for side, (pos, on) in feet.items():
        other = feet["right" if side == "left" else "left"][1]
        single = on & ~other & (t >= settle)
        out[single] = np.min(half - np.abs(zmp[single] - pos[single]), axis=1)
    both = feet["left"][1] & feet["right"][1] & (t >= settle)
    out[both] = double_support_margin(feet["left"][0][both], feet["right"][0][both], zmp[both],
                                      length, width)
    return out


@dataclass(frozen=True)
class WalkSummary:
    """Outcome of a walk (``summary.json``).

    Attributes:
        planner: registry name of the COG planner.
        fell: the fall detector fired (base below its height limit or trunk tilt above its
            limit, :class:`~mpcpush.sim.fall.FallThresholds`). fell_at [s], fall_reason.
        max_tilt_deg: largest angle of the base z axis to the vertical [deg].
        com_tracking_error_max, com_tracking_error_rms: horizontal |measured - planned COG|
            [m]. com_tracking_error_relative_max: the same relative to the measured soles [m].
        min_zmp_margin: smallest distance of the measured ZMP inside the loaded soles [m]
            (negative: outside). planned_zmp_margin_min: the plan's own ZMP margin [m].
        distance: horizontal travel of the measured COG [m]; planned_distance: of the plan.
        steps: footsteps taken. sim_time, wall_time [s]; real_time_factor: their ratio [-].
        plan_solve_s: time the planner spent solving [s].
        outcome: ``"ok"``, ``"fell"`` or ``"diverged"``; diverged_at [s]. mujoco_warnings:
            MuJoCo's warnings during the run (:attr:`~mpcpush.loop.log.RunLog.mujoco_warnings`).
        tracking_ok: the largest and the final COG error are within ``tracking_bound_m``
            [m] (:func:`tracking_ok`); final_com_error [m].
        options: every option of the run (:class:`~mpcpush.jobs.walk.WalkOptions`) and the
            scenario walked: the run is reproducible from them.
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
    min_zmp_margin: float
    planned_zmp_margin_min: float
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
    robot: Mapping[str, Any] = field(default_factory=dict)
    versions: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (NaN as ``None``)."""
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in asdict(self).items()}


def summarize(planner: str, log: RunLog, margins: np.ndarray, planned_com: np.ndarray,
              planned_margin: float, steps: int, plan_solve_s: float,
              tracking_bound: float) -> WalkSummary:
    """The :class:`WalkSummary` of a run, its loaded-sole ZMP ``margins``, its plan and the COG
    tracking bound [m] of a success."""
    error = log.com_error()
    final = final_com_error(log)
    com = log["com"][:, :2]
    finite = margins[np.isfinite(margins)]
    return WalkSummary(
        planner=planner,
        fell=log.fell,
        fell_at=log.fell_at,
        fall_reason=log.fall_reason,
        max_tilt_deg=float(np.degrees(log["base_tilt"].max())),
        com_tracking_error_max=float(error.max()),
        com_tracking_error_rms=float(np.sqrt(np.mean(error**2))),
        com_tracking_error_relative_max=float(log.com_error(relative=True).max()),
        min_zmp_margin=float(finite.min()) if finite.size else float("nan"),
        planned_zmp_margin_min=float(planned_margin),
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


CARRYING = 50.0
"""[N]: a planted sole carrying more than this holds the robot (its slip is measured)."""


def sole_slip(arrays: Mapping[str, np.ndarray], carrying: float = CARRYING) -> float:
    """The largest horizontal distance of a planted, loaded sole from its planned target [m].

    Planted: the sole's target is on the floor; loaded: it carries more than ``carrying`` [N].
    A foot that lands off its target, or slides once down, counts; a swinging foot does not.
    """
    worst = 0.0
    for side in ("left", "right"):
        foot, target = arrays[f"{side}_foot"], arrays[f"{side}_target"]
        planted = (target[:, 2] < 1e-9) & (arrays[f"{side}_force_z"] > carrying)
        if planted.any():
            error = np.linalg.norm(foot[planted, :2] - target[planted, :2], axis=1)
            worst = max(worst, float(error.max()))
    return worst


def single_support_hand_force(arrays: Mapping[str, np.ndarray], loaded: float = LOADED,
                              settle: float = SETTLE) -> float:
    """The largest hand force magnitude (wrist sensors) while one sole carries less than
    ``loaded`` [N]: the paper's robot steps without pushing [N]."""
    one = (arrays["left_force_z"] < loaded) | (arrays["right_force_z"] < loaded)
    one &= arrays["t"] >= settle
    force = np.linalg.norm(arrays["hand_force"], axis=1)
    return float(force[one].max()) if one.any() else 0.0


def stepping_object_motion(arrays: Mapping[str, np.ndarray]) -> float:
    """The largest motion of the object along x within one stretch without pushing (a
    stepping phase, or a release and transfer), after the first push [m]."""
    pushing = arrays["pushing"] > 0.5
    x = arrays["object_pos"][:, 0]
    started = np.flatnonzero(pushing)
    if not started.size:
        return 0.0
    off = ~pushing
    off[: started[0]] = False
    edges = np.flatnonzero(np.diff(np.concatenate([[0], off.astype(np.int8), [0]])))
    return max((float(np.ptp(x[a:b])) for a, b in zip(edges[::2], edges[1::2], strict=True)),
               default=0.0)


def final_com_error(arrays: RunLog | Mapping[str, np.ndarray]) -> float:
    """Horizontal distance of the measured COG from the planned one at the end of the run [m]."""
    return float(np.linalg.norm(arrays["com"][-1, :2] - arrays["com_ref"][-1]))


def tracking_ok(error_max: float, error_final: float, bound: float) -> bool:
    """A run tracked its plan: its largest and its final COG error are within ``bound`` [m]."""
    return bool(error_max <= bound and error_final <= bound)
