"""Figures of a pushing run like the paper's Figs 7-10, and a top view.

Every function takes the run's log ``arrays`` (the channels of
:data:`~mpcpush.loop.log.CHANNELS` and ``replan_t``) and its ``summary`` (``summary.json``:
mode, mass, friction force, disturbance, fall) and returns a ``Figure``. The time axes shade
the pushing phases and the stepping phases' single supports (log channel ``phase``), draw each
replan (push end), the disturbance window and the fall; every quantity is named by
:data:`~mpcpush.output.figures.NAMES`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, cast

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.patches import Polygon, Rectangle

from mpcpush.lipm.support import double_support_polygon
from mpcpush.loop.contacts import loaded, single_support
from mpcpush.output.figures import NAMES, new_figure
from mpcpush.output.figures.marks import COLORS, events, fall, finish, shade, sole, spans, window
from mpcpush.output.figures.rows import plotted_rows
from mpcpush.scenario.gait import PHASES
from mpcpush.scenario.types import BUILTIN_SOLE, Side
from mpcpush.sim.measurement import LOADED as CONTACT
from mpcpush.sim.measurement import moving_average

PUSHING = PHASES.index("pushing")
MIN_CONTACT = 0.1
"""A sole loaded for less than this is not drawn as a footprint [s] (a touch while swinging)."""
Arrays = Mapping[str, np.ndarray]
VIRTUAL: dict[str, Any] = {"color": "C3", "ls": "-.", "lw": 1.0, "gid": "zmp_virtual"}
"""The virtual ZMP's line: dash-dotted, unlike the replans' dotted grey verticals."""


def push_figures(arrays: Arrays, summary: Mapping[str, Any],
                 box: tuple[float, float] | None = None) -> dict[str, Figure]:
    """The figures of a push by file name: ``positions`` (Figs 7 and 9), ``force``, ``zmp``
    (Figs 8 and 10, x and y), ``cog`` and ``top`` (the view from above; ``box``: the pushed
    object's depth and width [m], drawn where it was at each push). A long log is drawn at
    evenly spaced rows (:func:`~mpcpush.output.figures.rows.plotted_rows`)."""
    arrays = plotted_rows(arrays)
    return {"positions": positions_figure(arrays, summary), "force": force_figure(arrays, summary),
            "zmp": zmp_figure(arrays, summary), "cog": cog_figure(arrays, summary),
            "top": top_view(arrays, summary, box)}


def title(summary: Mapping[str, Any]) -> str:
    """``force mode, 5 kg, mu = 0.3, planner analytic``."""
    return (f"{summary['mode']} mode, {summary['object_mass']:g} kg, mu = {summary['friction']:g}, "
            f"planner {summary['planner']}")


def phase_runs(arrays: Arrays, code: int) -> list[tuple[float, float]]:
    """The time spans [s] where the log channel ``phase`` is ``code`` (:data:`PHASES`)."""
    return spans(arrays["t"], arrays["phase"] == code)


def time_marks(ax: Axes, arrays: Arrays, summary: Mapping[str, Any]) -> None:
    """Pushing phases and the measured single supports shaded (a sole below
    :data:`~mpcpush.loop.contacts.LOADED`), replans, disturbance window, fall."""
    shade(ax, phase_runs(arrays, PUSHING), "pushing")
    shade(ax, spans(arrays["t"], single_support(arrays)), "single_support")
    events(ax, [float(t) for t in arrays["replan_t"]], "replan", " (push end)")
    end = float(arrays["t"][-1])
    force = summary.get("disturbance")
    if force:
        window(ax, force["t0"], min(force["t1"], end), "disturbance",
               f" (−{force['force']:g} N on the object)")
    held = summary.get("hold")
    if held:
        window(ax, held["t0"], min(held["t1"], end), "hold", f" (up to {held['max_force']:g} N)")
    fall(ax, summary.get("fell_at"), summary.get("fall_reason"))
    ax.set_xlim(0.0, end * (1.01 if summary.get("fell_at") is not None else 1.0))  # the fall line shows


def _time_axes(rows: int, height: float) -> tuple[Figure, list[Axes]]:
    fig = new_figure(10, height)
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    axes[-1].set_xlabel("t [s]")
    return fig, list(axes)


def positions_figure(arrays: Arrays, summary: Mapping[str, Any]) -> Figure:
    """Object, hands, COG and soles along x against time (Figs 7 and 9)."""
    t = arrays["t"]
    fig, (ax,) = _time_axes(1, 4.5)
    if "object_pos" in arrays:
        ax.plot(t, arrays["object_pos"][:, 0], color="0.3", label=NAMES["object"])
    ax.plot(t, 0.5 * (arrays["left_hand"][:, 0] + arrays["right_hand"][:, 0]), color="C4",
            label=NAMES["hands"])
    ax.plot(t, arrays["com"][:, 0], color="C0", label=NAMES["com"])
    for side in ("left", "right"):
        ax.plot(t, arrays[f"{side}_foot"][:, 0], color=COLORS[side], lw=0.8,
                label=NAMES[f"{side}_foot"])
    time_marks(ax, arrays, summary)
    ax.set_title(f"Object and robot along x ({title(summary)})", fontsize=10)
    finish(ax, "x [m]")
    return fig


def force_figure(arrays: Arrays, summary: Mapping[str, Any]) -> Figure:
    """Hand force f_x raw and averaged over 50 ms, f_xd of eq (3) (force mode only: the
    position mode does not use it) and the friction force."""
    t = arrays["t"]
    fx = arrays["hand_force"][:, 0]
    fig, (ax,) = _time_axes(1, 4.5)
    ax.plot(t, fx, color="C0", lw=0.5, alpha=0.45, label=NAMES["hand_force"])
    ax.plot(t, moving_average(fx, float(t[1] - t[0])), color="C0", lw=1.3,
            label=NAMES["hand_force_mean"])
    if summary["mode"] == "force":
        ax.plot(t, arrays["desired_force"], "k--", lw=1.0, gid="desired_force",
                label=NAMES["desired_force"])
    ax.axhline(summary["friction_force"], color="C5", lw=1.0, ls="-.",
               label=f"{NAMES['friction_force']} = {summary['friction_force']:.1f} N")
    time_marks(ax, arrays, summary)
    ax.set_title(f"Hand force ({title(summary)})", fontsize=10)
    finish(ax, "force [N]")
    return fig


def sole_size(summary: Mapping[str, Any]) -> tuple[float, float]:
    """The robot's sole length and width [m] (``summary["robot"]``; the built-in robot's in a
    summary written before runs named their robot)."""
    length, width = summary.get("robot", {}).get("sole", (BUILTIN_SOLE.length, BUILTIN_SOLE.width))
    return float(length), float(width)


def support_extent(arrays: Arrays, axis: int,
                   sole: tuple[float, float] = (BUILTIN_SOLE.length, BUILTIN_SOLE.width),
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper extent along ``axis`` (0: x, 1: y) of the soles (``sole``: length,
    width [m]) in contact (carrying more than ``CONTACT`` [N], the measured ZMP's support), per
    row [m]; NaN where none does."""
    half = 0.5 * sole[axis]
    feet = np.stack([arrays["left_foot"][:, axis], arrays["right_foot"][:, axis]])
    on = np.stack([arrays["left_force_z"], arrays["right_force_z"]]) > CONTACT
    lo = np.where(on, feet - half, np.inf).min(axis=0)
    hi = np.where(on, feet + half, -np.inf).max(axis=0)
    none = ~on.any(axis=0)
    return np.where(none, np.nan, lo), np.where(none, np.nan, hi)


def zmp_figure(arrays: Arrays, summary: Mapping[str, Any]) -> Figure:
    """ZMP measured, expected and virtual in x and y over the loaded soles' extent, and the
    measured ZMP's margin in the loaded soles (Figs 8 and 10)."""
    t = arrays["t"]
    fig, axes = _time_axes(3, 9.0)
    for k, (ax, name) in enumerate(zip(axes, ("x", "y"), strict=False)):
        lo, hi = support_extent(arrays, k, sole_size(summary))
        ax.fill_between(t, lo, hi, color="C2", alpha=0.2, lw=0, label=NAMES["support_loaded"])
        ax.plot(t, arrays["zmp"][:, k], color="C1", lw=0.6, label=NAMES["zmp"])
        ax.plot(t, arrays["zmp_expected"][:, k], "k--", lw=1.0, label=NAMES["zmp_expected"])
        ax.plot(t, arrays["zmp_plan"][:, k], **VIRTUAL, label=NAMES["zmp_virtual"])
        time_marks(ax, arrays, summary)
        finish(ax, f"ZMP {name} [m]", legend=k == 0)
    axes[2].plot(t, arrays["zmp_margin"], color="C1", lw=0.7, label=NAMES["zmp_margin"])
    axes[2].axhline(0.0, color="k", lw=0.8)
    time_marks(axes[2], arrays, summary)
    finish(axes[2], "margin [m]", legend=True, loc="lower left", ncol=1)
    axes[0].set_title(f"ZMP ({title(summary)})", fontsize=10)
    return fig


def cog_figure(arrays: Arrays, summary: Mapping[str, Any]) -> Figure:
    """COG planned and measured and the virtual ZMP the plan follows, in x and y."""
    t = arrays["t"]
    fig, axes = _time_axes(2, 6.5)
    for k, (ax, name) in enumerate(zip(axes, ("x", "y"), strict=True)):
        ax.plot(t, arrays["com_ref"][:, k], "k--", lw=1.0, label=NAMES["com_ref"])
        ax.plot(t, arrays["com"][:, k], color="C0", lw=0.9, label=NAMES["com"])
        ax.plot(t, arrays["zmp_plan"][:, k], **VIRTUAL, label=NAMES["zmp_virtual"])
        time_marks(ax, arrays, summary)
        finish(ax, f"{name} [m]", legend=k == 0)
    axes[0].set_title(f"COG ({title(summary)})", fontsize=10)
    return fig


def footprints(arrays: Arrays, side: str) -> list[tuple[float, float]]:
    """Where the ``side`` sole stood: its median (x, y) over each time it carried more than
    ``LOADED`` [N] (loaded, :mod:`mpcpush.loop.contacts`) for at least ``MIN_CONTACT`` [s], in
    order [m]."""
    t, foot = arrays["t"], arrays[f"{side}_foot"]
    prints = []
    for t0, t1 in spans(t, loaded(arrays, cast(Side, side))):
        rows = (t >= t0) & (t < t1)
        if t1 - t0 >= MIN_CONTACT:
            x, y = np.median(foot[rows, :2], axis=0)
            prints.append((float(x), float(y)))
    return prints


def top_view(arrays: Arrays, summary: Mapping[str, Any],
             box: tuple[float, float] | None = None) -> Figure:
    """The push from above: footprints, the support polygon of each push, the object's
    outline (``box``: depth and width [m]) when each push begins and at the end, and the ZMP
    (measured, expected, virtual) and COG paths. The soles and the box are drawn axis-aligned
    (the push goes along x)."""
    t = arrays["t"]
    fig = new_figure(11, 5.2)
    ax = fig.subplots()
    length, width = sole_size(summary)
    box = box if "object_pos" in arrays else None
    pushes = phase_runs(arrays, PUSHING)
    for k, (t0, t1) in enumerate(pushes):
        i, mid = int(np.searchsorted(t, t0)), int(np.searchsorted(t, 0.5 * (t0 + t1)))
        polygon = double_support_polygon(arrays["left_foot"][mid, :2], arrays["right_foot"][mid, :2],
                                         length, width)
        ax.add_patch(Polygon(polygon.vertices, closed=True, fill=False, ec="C2", lw=1.2, ls="-.",
                             gid="support_push", label=NAMES["support_push"] if k == 0 else "_nolegend_"))
        if box is None:
            continue
        depth, box_width = box
        x, y = arrays["object_pos"][i, :2]
        ax.add_patch(Rectangle((x - 0.5 * depth, y - 0.5 * box_width), depth, box_width, fill=False,
                               ec="0.45", lw=0.8, gid="object_outline",
                               label=NAMES["object_outline"] if k == 0 else "_nolegend_"))
        ax.annotate(f"{k + 1}", (x - 0.5 * depth, y + 0.5 * box_width), fontsize=7, color="0.35",
                    xytext=(2, 2), textcoords="offset points")
    if box is not None:
        depth, box_width = box
        x, y = arrays["object_pos"][-1, :2]
        ax.add_patch(Rectangle((x - 0.5 * depth, y - 0.5 * box_width), depth, box_width,
                               fill=False, ec="k", lw=1.0, ls="--", gid="object_end",
                               label=NAMES["object_end"]))
    for side in ("left", "right"):
        prints = footprints(arrays, side)
        for k, (fx, fy) in enumerate(prints):
            sole(ax, fx, fy, length, width, side, label=k == 0, fill=True,
                 fc=(*to_rgb(COLORS[side]), 0.08))
        if prints:
            ax.plot(*np.array(prints).T, "+", color=COLORS[side], ms=6, gid=f"{side}_print_centre",
                    label="_nolegend_")
    zmp = arrays["zmp"]
    ax.plot(zmp[:, 0], zmp[:, 1], color="C1", lw=0.4, alpha=0.7, label=NAMES["zmp"])
    ax.plot(arrays["zmp_expected"][:, 0], arrays["zmp_expected"][:, 1], "k--", lw=0.9,
            label=NAMES["zmp_expected"])
    ax.plot(arrays["zmp_plan"][:, 0], arrays["zmp_plan"][:, 1], **VIRTUAL, label=NAMES["zmp_virtual"])
    ax.plot(arrays["com"][:, 0], arrays["com"][:, 1], color="C0", lw=1.0, label=NAMES["com"])
    fell = summary.get("fell_at")
    if fell is not None:
        i = min(int(np.searchsorted(t, fell)), len(t) - 1)
        ax.plot(*arrays["com"][i, :2], "x", color=COLORS["fall"], ms=10, mew=2, gid="fall",
                label=f"{NAMES['fall']} at {fell:.2f} s ({NAMES['com']})")
    ax.autoscale_view()
    low, high = ax.get_ylim()
    ax.set_ylim(low - 0.22 * (high - low), high)  # a strip below the paths for the legend
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_title(f"From above ({title(summary)})", fontsize=10)
    finish(ax, "y [m]", fontsize=7, loc="lower center", ncol=5)
    return fig
