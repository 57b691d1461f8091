"""The figure of a walk: COG and ZMP, planned and measured, per axis and from above."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from mpcpush.figures import new_figure
from mpcpush.models import humanoid

if TYPE_CHECKING:
    from mpcpush.jobs.walk import WalkResult


def _support_band(result: WalkResult, axis: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times and the lower/upper extent of the planned support polygon along ``axis`` [m]."""
    t, lo, hi = [], [], []
    for p in result.timeline.phases:
        v = p.support.vertices[:, axis]
        t += [p.t_begin, p.t_end]
        lo += [v.min()] * 2
        hi += [v.max()] * 2
    return np.array(t), np.array(lo), np.array(hi)


def walk_figure(result: WalkResult, arrays: Mapping[str, np.ndarray]) -> Figure:
    """COG and ZMP against time (x, y) with the support extents, and the footprints from above.

    ``arrays`` are the logged channels (``zmp_plan``: the plan's ZMP at the log times).
    """
    t = arrays["t"]
    fig = new_figure(11, 11)
    grid = fig.add_gridspec(3, 1, height_ratios=(1.0, 1.0, 0.9))
    axes = [fig.add_subplot(grid[0]), fig.add_subplot(grid[1])]
    for k, (ax, name) in enumerate(zip(axes, ("x", "y"), strict=True)):
        bt, lo, hi = _support_band(result, k)
        ax.fill_between(bt, lo, hi, color="0.85", label="support polygon")
        ax.plot(t, arrays["zmp"][:, k], color="C1", lw=0.5, alpha=0.7, label="ZMP measured")
        ax.plot(t, arrays["zmp_plan"][:, k], color="C1", lw=1.5, ls="--", label="ZMP planned")
        ax.plot(t, arrays["com"][:, k], color="C0", lw=1.2, label="COG measured")
        ax.plot(t, arrays["com_ref"][:, k], color="C0", lw=1.5, ls="--", label="COG planned")
        for e in result.plan.events:
            ax.axvline(e, color="C3", lw=0.8, ls=":")
        ax.set_ylabel(f"{name} [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=7)
    axes[1].set_xlabel("t [s]")
    s = result.summary
    axes[0].set_title(f"planner {s.planner}: COG error max {1e3 * s.com_tracking_error_max:.1f} mm, "
                      f"rms {1e3 * s.com_tracking_error_rms:.1f} mm, min ZMP margin "
                      f"{1e3 * s.min_zmp_margin:.1f} mm{', FELL' if s.fell else ''}", fontsize=9)
    top = fig.add_subplot(grid[2])
    length, width = humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH
    first = result.timeline.phases[0]
    prints = [("left", first.left), ("right", first.right)]
    prints += [(f.side, (f.x, f.y)) for f in result.timeline.footsteps]
    for side, (x, y) in prints:
        top.add_patch(Rectangle((x - 0.5 * length, y - 0.5 * width), length, width, fill=False,
                                ec="C2" if side == "left" else "C3", lw=1.0))
    for side, color in (("left", "C2"), ("right", "C3")):
        top.plot(arrays[f"{side}_foot"][:, 0], arrays[f"{side}_foot"][:, 1], color=color, lw=0.6,
                 label=f"{side} sole measured")
    top.plot(arrays["zmp"][:, 0], arrays["zmp"][:, 1], color="C1", lw=0.4, alpha=0.6,
             label="ZMP measured")
    top.plot(arrays["zmp_plan"][:, 0], arrays["zmp_plan"][:, 1], "C1--", lw=1.2, label="ZMP planned")
    top.plot(arrays["com"][:, 0], arrays["com"][:, 1], "C0", lw=1.2, label="COG measured")
    top.plot(arrays["com_ref"][:, 0], arrays["com_ref"][:, 1], "C0--", lw=1.2, label="COG planned")
    top.set_aspect("equal", adjustable="box")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.grid(alpha=0.3)
    top.legend(fontsize=7, loc="upper left", ncol=3)
    top.set_title("footprints (planned) and paths", fontsize=9)
    return fig
