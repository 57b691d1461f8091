"""The figures of a steering run, computed from its log (docs/steering.md, docs/metrics.md).

- the object's final pose error against the goal (the path's end): its centre's distance [m]
  and its heading's difference [deg], from the logged ``object_pose``;
- the cross-track error: the largest distance of the object's centre from the path [m] (after
  the approach: once the object has moved 1 cm);
(the measured ZMP margin of a turning run is the summary's general
``zmp_margin_measured_min_m``: :func:`~mpcpush.jobs.metrics.loaded_support_margin` turns each
sole by its measured yaw).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from mpcpush.control.steer_path import ObjectPath
from mpcpush.control.turning import wrap, yaw


def steering_figures(arrays: Mapping[str, np.ndarray], path: Sequence[Sequence[float]],
                     goal_yaw: float) -> dict[str, float]:
    """The steering run's figures (module docstring); ``goal_yaw`` [rad] is the heading the
    object should end with."""
    pose = arrays["object_pose"]
    heading = yaw(pose[:, 3:])
    end = np.asarray(path[-1], dtype=float)
    route = ObjectPath(np.asarray(path, dtype=float))
    moved = np.hypot(*(pose[:, :2] - pose[0, :2]).T) > 0.01
    track = route.cross_track(pose[moved, :2][::10]) if moved.any() else np.zeros(1)
    return {"goal_position_error_m": float(np.hypot(*(pose[-1, :2] - end))),
            "goal_yaw_error_deg": float(abs(math.degrees(wrap(float(heading[-1]) - goal_yaw)))),
            "cross_track_max_m": float(track.max())}
