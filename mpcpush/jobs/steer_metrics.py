"""The figures of a steering run, computed from its log (docs/steering.md, docs/metrics.md).

- the object's final pose error against the goal (the path's end): its centre's distance [m]
  and its heading's difference [deg], from the logged ``object_pose``;
- the cross-track error: the largest distance of the object's centre from the path [m] (after
  the approach: once the object has moved 1 cm);
- the measured ZMP margin against the *rotated* soles: the hull of the soles carrying
  ``CONTACT`` newtons, each the sole rectangle at its logged pose (position and yaw).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from mpcpush.control.steer_path import ObjectPath
from mpcpush.control.turning import Foothold, sole_corners, wrap
from mpcpush.jobs.metrics import CONTACT
from mpcpush.lipm.support import SupportPolygon
from mpcpush.loop.contacts import SETTLE, SIDES, yaw


def yawed_support_margin(arrays: Mapping[str, np.ndarray], length: float, width: float,
                         loaded: float = CONTACT, settle: float = SETTLE) -> np.ndarray:
    """Signed distance of the measured ZMP to the hull of the loaded rotated soles, per row
    [m] (NaN before ``settle`` [s] and where no sole carries ``loaded`` [N])."""
    t = arrays["t"]
    on = [(arrays[f"{s}_force_z"] > loaded) & (t >= settle) for s in SIDES]
    poses = [arrays[f"{s}_sole_pose"] for s in SIDES]
    yaws = [yaw(p[:, 3:]) for p in poses]
    out = np.full(len(t), np.nan)
    for k in np.flatnonzero(on[0] | on[1]):
        corners = [sole_corners(Foothold(float(poses[i][k, 0]), float(poses[i][k, 1]),
                                         float(yaws[i][k])), length, width)
                   for i in range(2) if on[i][k]]
        out[k] = SupportPolygon.from_points(np.vstack(corners)).margin(arrays["zmp"][k])
    return out


def steering_figures(arrays: Mapping[str, np.ndarray], path: Sequence[Sequence[float]],
                     goal_yaw: float, length: float, width: float) -> dict[str, float]:
    """The steering run's figures (module docstring); ``goal_yaw`` [rad] is the heading the
    object should end with."""
    pose = arrays["object_pose"]
    heading = yaw(pose[:, 3:])
    end = np.asarray(path[-1], dtype=float)
    route = ObjectPath(np.asarray(path, dtype=float))
    moved = np.hypot(*(pose[:, :2] - pose[0, :2]).T) > 0.01
    track = route.cross_track(pose[moved, :2][::10]) if moved.any() else np.zeros(1)
    margin = yawed_support_margin(arrays, length, width)
    return {"goal_position_error_m": float(np.hypot(*(pose[-1, :2] - end))),
            "goal_yaw_error_deg": float(abs(math.degrees(wrap(float(heading[-1]) - goal_yaw)))),
            "cross_track_max_m": float(track.max()),
            "yawed_zmp_margin_min_m": float(np.nanmin(margin)) if np.isfinite(margin).any() else math.nan}
