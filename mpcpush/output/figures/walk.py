"""The figure of a walk: COG and ZMP, planned and measured, per axis and from above."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol

import numpy as np
from matplotlib.figure import Figure

from mpcpush.loop.contacts import single_support
from mpcpush.output.figures import NAMES, new_figure
from mpcpush.output.figures.marks import COLORS, events, fall, finish, shade, sole, spans
from mpcpush.output.figures.rows import plotted_rows
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import Scenario


class WalkFigures(Protocol):
    """The figures of merit a walk's figure shows (a walk's summary has them)."""

    @property
    def planner(self) -> str:
        """Registry name of the planner."""

    @property
    def fell(self) -> bool:
        """Whether the robot fell."""

    @property
    def fell_at(self) -> float | None:
        """When it fell [s], if it did."""

    @property
    def fall_reason(self) -> str | None:
        """Why the fall detector fired, if it did."""

    @property
    def com_tracking_error_max(self) -> float:
        """Largest horizontal COG error [m]."""

    @property
    def com_tracking_error_rms(self) -> float:
        """RMS horizontal COG error [m]."""

    @property
    def zmp_margin_measured_min_m(self) -> float:
        """Smallest margin of the measured ZMP in the soles in contact [m]."""


class WalkRun(Protocol):
    """What the figure of a walk reads: the scenario walked, its footstep timeline and its
    figures of merit (a :class:`mpcpush.jobs.walk.WalkResult` is one)."""

    @property
    def scenario(self) -> Scenario:
        """The scenario walked."""

    @property
    def timeline(self) -> FootstepTimeline:
        """Its footstep timeline."""

    @property
    def summary(self) -> WalkFigures:
        """Its figures of merit."""


def _support_band(result: WalkRun, axis: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times and the lower/upper extent of the planned support polygon along ``axis`` [m]."""
    t, lo, hi = [], [], []
    for p in result.timeline.phases:
        v = p.support.vertices[:, axis]
        t += [p.t_begin, p.t_end]
        lo += [v.min()] * 2
        hi += [v.max()] * 2
    return np.array(t), np.array(lo), np.array(hi)


def walk_figure(result: WalkRun, arrays: Mapping[str, np.ndarray]) -> Figure:
    """COG and ZMP against time (x, y) with the planned support extents, single supports
    shaded (measured, :func:`~mpcpush.loop.contacts.single_support`, where ``arrays`` carry the
    contact channels; else the planned ones), the scenario's replans and disturbances and the
    fall marked; the footprints and paths from above.

    ``arrays`` are the logged channels (``zmp_plan``: the plan's ZMP at the log times); a long
    log is drawn at evenly spaced rows (:func:`~mpcpush.output.figures.rows.plotted_rows`).
    """
    arrays = plotted_rows(arrays)
    t = arrays["t"]
    s = result.summary
    if "left_sole_force" in arrays:
        single, shaded = spans(t, single_support(arrays)), "single_support"
    else:
        single = [(p.t_begin, p.t_end) for p in result.timeline.phases if p.kind == "single"]
        shaded = "single_support_planned"
    fig = new_figure(11, 11)
    grid = fig.add_gridspec(3, 1, height_ratios=(1.0, 1.0, 0.9))
    axes = [fig.add_subplot(grid[0]), fig.add_subplot(grid[1])]
    for k, (ax, name) in enumerate(zip(axes, ("x", "y"), strict=True)):
        bt, lo, hi = _support_band(result, k)
        ax.fill_between(bt, lo, hi, color="0.85", label=NAMES["support_planned"])
        shade(ax, single, shaded)
        ax.plot(t, arrays["zmp"][:, k], color="C1", lw=0.5, alpha=0.7, label=NAMES["zmp"])
        ax.plot(t, arrays["zmp_plan"][:, k], color="C1", lw=1.5, ls="--", label=NAMES["zmp_plan"])
        ax.plot(t, arrays["com"][:, k], color="C0", lw=1.2, label=NAMES["com"])
        ax.plot(t, arrays["com_ref"][:, k], color="C0", lw=1.5, ls="--", label=NAMES["com_ref"])
        events(ax, [r.t for r in result.scenario.replans], "replan", " (scenario)")
        events(ax, [d.t for d in result.scenario.disturbances], "disturbance", " (COG velocity kick)")
        fall(ax, s.fell_at, s.fall_reason)
        finish(ax, f"{name} [m]", legend=k == 0, ncol=2)
    axes[1].set_xlabel("t [s]")
    axes[0].set_title(f"planner {s.planner}: COG error max {1e3 * s.com_tracking_error_max:.1f} mm, "
                      f"rms {1e3 * s.com_tracking_error_rms:.1f} mm, measured ZMP margin min "
                      f"{1e3 * s.zmp_margin_measured_min_m:.1f} mm{', FELL' if s.fell else ''}", fontsize=9)
    top = fig.add_subplot(grid[2])
    length, width = result.scenario.foot_length, result.scenario.foot_width
    first = result.timeline.phases[0]
    prints = [("left", first.left), ("right", first.right)]
    prints += [(f.side, (f.x, f.y)) for f in result.timeline.footsteps]
    for k, (side, (x, y)) in enumerate(prints):
        sole(top, x, y, length, width, side, label=k < 2)
    for side in ("left", "right"):
        top.plot(arrays[f"{side}_foot"][:, 0], arrays[f"{side}_foot"][:, 1], color=COLORS[side],
                 lw=0.6, label=NAMES[f"{side}_foot"])
    top.plot(arrays["zmp"][:, 0], arrays["zmp"][:, 1], color="C1", lw=0.4, alpha=0.6,
             label=NAMES["zmp"])
    top.plot(arrays["zmp_plan"][:, 0], arrays["zmp_plan"][:, 1], "C1--", lw=1.2, label=NAMES["zmp_plan"])
    top.plot(arrays["com"][:, 0], arrays["com"][:, 1], "C0", lw=1.2, label=NAMES["com"])
    top.plot(arrays["com_ref"][:, 0], arrays["com_ref"][:, 1], "C0--", lw=1.2, label=NAMES["com_ref"])
    if s.fell_at is not None:
        i = min(int(np.searchsorted(t, s.fell_at)), len(t) - 1)
        top.plot(*arrays["com"][i, :2], "x", color=COLORS["fall"], ms=10, mew=2, gid="fall",
                 label=f"{NAMES['fall']} at {s.fell_at:.2f} s ({NAMES['com']})")
    top.set_aspect("equal", adjustable="box")
    top.set_xlabel("x [m]")
    finish(top, "y [m]", ncol=3)
    top.set_title("footprints (planned) and paths", fontsize=9)
    return fig
