"""The top view of a steering run (``steer.png``): the object's path, its footprint over time
and the footsteps, all drawn at their logged yaw (docs/steering.md)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from mpcpush.control.turning import Foothold, sole_corners, yaw
from mpcpush.loop.contacts import loaded
from mpcpush.output.figures import new_figure
from mpcpush.output.figures.marks import COLORS, finish, spans
from mpcpush.output.figures.push import MIN_CONTACT, sole_size, title
from mpcpush.scenario.types import Side

Arrays = Mapping[str, np.ndarray]


def steer_view(arrays: Arrays, summary: Mapping[str, Any], box: tuple[float, float] | None,
               every: float = 4.0) -> Figure:
    """The object's path (``summary["steer_path"]``), its centre's trace and its outline every
    ``every`` [s] (darker as time goes on), and each footstep's sole at its measured pose."""
    fig = new_figure(8, 7)
    ax = fig.subplots()
    path = np.asarray(summary["steer_path"])
    ax.plot(path[:, 0], path[:, 1], "k--", lw=1.2, label="object path (asked)", gid="steer_path")
    t, pose = arrays["t"], arrays["object_pose"]
    ax.plot(pose[:, 0], pose[:, 1], color="C3", lw=1.0, label="object centre", gid="object_trace")
    if box is not None:
        depth, width = box
        rows = np.searchsorted(t, np.arange(t[0], t[-1] + 1e-9, every))
        rows = np.unique(np.append(np.minimum(rows, len(t) - 1), len(t) - 1))
        heading = yaw(pose[rows, 3:])
        for n, (k, h) in enumerate(zip(rows, heading, strict=True)):
            corners = sole_corners(Foothold(float(pose[k, 0]), float(pose[k, 1]), float(h)), depth, width)
            shade = 0.8 - 0.6 * n / max(len(rows) - 1, 1)
            ax.add_patch(Polygon(corners, closed=True, fill=False, ec=str(shade), lw=0.8,
                                 gid="object_footprint",
                                 label=f"object every {every:g} s" if n == 0 else "_nolegend_"))
    length, width = sole_size(summary)
    sides: tuple[Side, Side] = ("left", "right")
    for side in sides:
        sole_pose = arrays[f"{side}_sole_pose"]
        for n, (t0, t1) in enumerate(spans(t, loaded(arrays, side))):
            if t1 - t0 < MIN_CONTACT:
                continue
            stood = (t >= t0) & (t < t1)
            x, y = np.median(sole_pose[stood, :2], axis=0)
            h = float(np.median(yaw(sole_pose[stood, 3:])))
            ax.add_patch(Polygon(sole_corners(Foothold(float(x), float(y), h), length, width),
                                 closed=True, fill=False, ec=COLORS[side], lw=0.9, gid=f"{side}_print",
                                 label=f"{side} footstep" if n == 0 else "_nolegend_"))
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_title(f"Steering from above ({title(summary)})", fontsize=10)
    finish(ax, "y [m]", fontsize=7, loc="best")
    return fig
