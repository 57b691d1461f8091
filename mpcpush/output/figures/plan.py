"""Figures of plans: COG, ZMP (eq 6) and the reference ZMP against time."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from mpcpush.output.figures import NAMES, new_figure
from mpcpush.output.figures.marks import events, finish
from mpcpush.planning.interface import Plan


def plan_figure(plan: Plan) -> Figure:
    """COG, ZMP (eq 6) and the reference ZMP against time, one panel per axis, the scenario's
    events (replans and disturbances) marked."""
    fig = new_figure(9, 6)
    axes = fig.subplots(2, 1, sharex=True)
    for k, (ax, name) in enumerate(zip(axes, ("x", "y"), strict=True)):
        ax.plot(plan.t, plan.zmp_ref[:, k], "k--", lw=1, label=NAMES["zmp_ref"])
        ax.plot(plan.t, plan.zmp[:, k], "C1", label=NAMES["zmp_plan"])
        ax.plot(plan.t, plan.com[:, k], "C0", label=NAMES["com_ref"])
        events(ax, list(plan.events), "replan", " or disturbance (scenario events)")
        finish(ax, f"{name} [m]", legend=k == 0, loc="best", ncol=1)
    axes[0].set_title(f"planner {plan.planner}")
    axes[-1].set_xlabel("t [s]")
    return fig


def plans_figure(plans: Mapping[str, Plan], reference: str = "analytic") -> Figure:
    """COG (solid) and ZMP (dashed) of several plans of one scenario over time, per axis, and a
    panel of each plan's COG difference to the ``reference`` plan's (the first plan if that one
    is not among them) [mm], x solid and y dashed: the overlaid curves are near-identical."""
    fig = new_figure(9, 8.5)
    axes = fig.subplots(3, 1, sharex=True, height_ratios=(1.0, 1.0, 0.9))
    base_name = reference if reference in plans else next(iter(plans))
    base = plans[base_name]
    colours: dict[str, str] = {}
    for ax, k, label in zip(axes, (0, 1), ("x", "y"), strict=False):
        ax.plot(base.t, base.zmp_ref[:, k], "k:", lw=1, label=NAMES["zmp_ref"])
        for name, p in plans.items():
            (line,) = ax.plot(p.t, p.com[:, k], lw=1.5, label=f"{NAMES['com_ref']}, {name}")
            colours[name] = line.get_color()
            ax.plot(p.t, p.zmp[:, k], lw=0.8, ls="--", color=line.get_color(),
                    label=f"{NAMES['zmp_plan']}, {name}")
        finish(ax, f"{label} [m]", legend=k == 0, fontsize=7, ncol=3)
    diff = axes[2]
    for name, p in plans.items():
        if name == base_name:
            continue
        for k, ls in ((0, "-"), (1, "--")):
            gap = 1e3 * (p.com[:, k] - np.interp(p.t, base.t, base.com[:, k]))
            diff.plot(p.t, gap, lw=1.0, ls=ls, color=colours[name], gid="com_difference",
                      label=f"{name}, {'xy'[k]}")
    diff.axhline(0.0, color="k", lw=0.6)
    finish(diff, f"COG − {base_name} COG [mm]", legend=len(plans) > 1, fontsize=7, ncol=4)
    axes[-1].set_xlabel("t [s]")
    return fig
