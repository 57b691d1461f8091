"""Figures of plans: COG, ZMP (eq 6) and the reference ZMP against time."""

from __future__ import annotations

from collections.abc import Mapping

from matplotlib.figure import Figure

from mpcpush.figures import new_figure
from mpcpush.planner import Plan


def plan_figure(plan: Plan) -> Figure:
    """COG, ZMP (eq 6) and the reference ZMP against time, one panel per axis."""
    fig = new_figure(9, 6)
    axes = fig.subplots(2, 1, sharex=True)
    for k, (ax, name) in enumerate(zip(axes, ("x", "y"), strict=True)):
        ax.plot(plan.t, plan.zmp_ref[:, k], "k--", lw=1, label="ZMP reference")
        ax.plot(plan.t, plan.zmp[:, k], "C1", label="ZMP (eq 6)")
        ax.plot(plan.t, plan.com[:, k], "C0", label="COG")
        for e in plan.events:
            ax.axvline(e, color="C3", lw=0.8, ls=":")
        ax.set_ylabel(f"{name} [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[0].set_title(f"planner {plan.planner}")
    axes[-1].set_xlabel("t [s]")
    return fig


def plans_figure(plans: Mapping[str, Plan]) -> Figure:
    """COG (solid) and ZMP (dashed) of several plans of one scenario over time, per axis."""
    fig = new_figure(9, 6)
    axes = fig.subplots(2, 1, sharex=True)
    first = next(iter(plans.values()))
    for ax, k, label in zip(axes, (0, 1), ("x", "y"), strict=True):
        ax.plot(first.t, first.zmp_ref[:, k], "k:", lw=1, label="ZMP ref")
        for name, p in plans.items():
            (line,) = ax.plot(p.t, p.com[:, k], lw=1.5, label=f"{name} COG")
            ax.plot(p.t, p.zmp[:, k], lw=0.8, ls="--", color=line.get_color())
        ax.set_ylabel(f"{label} [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("t [s]")
    return fig
