"""Figures of plans: COG, ZMP (eq 6) and the reference ZMP against time."""

from __future__ import annotations

from collections.abc import Mapping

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


def plans_figure(plans: Mapping[str, Plan]) -> Figure:
    """COG (solid) and ZMP (dashed) of several plans of one scenario over time, per axis."""
    fig = new_figure(9, 6)
    axes = fig.subplots(2, 1, sharex=True)
    first = next(iter(plans.values()))
    for ax, k, label in zip(axes, (0, 1), ("x", "y"), strict=True):
        ax.plot(first.t, first.zmp_ref[:, k], "k:", lw=1, label=NAMES["zmp_ref"])
        for name, p in plans.items():
            (line,) = ax.plot(p.t, p.com[:, k], lw=1.5, label=f"{NAMES['com_ref']}, {name}")
            ax.plot(p.t, p.zmp[:, k], lw=0.8, ls="--", color=line.get_color(),
                    label=f"{NAMES['zmp_plan']}, {name}")
        finish(ax, f"{label} [m]", legend=k == 0, fontsize=7, ncol=3)
    axes[-1].set_xlabel("t [s]")
    return fig
