"""Figures of a push sweep: where each planner and mode pushes, stays stuck or falls.

Both take the rows of a sweep's table (:func:`mpcpush.sweeps.run.run_row`) and draw one panel
per mode (rows of panels) and planner (columns), so planners and modes compare side by side.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from mpcpush.lipm.model import GRAVITY
from mpcpush.output.figures import new_figure

Row = Mapping[str, Any]
MARKERS = {"pushed": "o", "stuck": "s", "fell": "X", "failed": "^"}
"""Marker of each push result (``mpcpush.sweeps.run.push_result``)."""
NEEDED = ("mass", "friction", "planner", "mode", "push_result")


def _panels(rows: Sequence[Row], width: float, height: float,
            colorbar: bool = False) -> tuple[Figure, dict[tuple[str, str], Any], Any]:
    """One panel per (mode, planner), sharing axes; and a colour-bar axes on the right."""
    modes = list(dict.fromkeys(r["mode"] for r in rows))
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    fig = new_figure(width * len(planners) + (0.8 if colorbar else 0.0), height * len(modes))
    grid = fig.add_gridspec(len(modes), len(planners) + colorbar,
                            width_ratios=[1.0] * len(planners) + [0.05] * colorbar)
    axes: dict[tuple[str, str], Any] = {}
    for i, m in enumerate(modes):
        for j, p in enumerate(planners):
            first = next(iter(axes.values()), None)
            ax = axes[m, p] = fig.add_subplot(grid[i, j], sharex=first, sharey=first)
            ax.set_title(f"{p}, {m} mode", fontsize=10)
            ax.grid(alpha=0.3)
    return fig, axes, fig.add_subplot(grid[:, -1]) if colorbar else None


def _speed(r: Row) -> float:
    v = r.get("mean_walking_speed")
    return float(v) if v is not None else float("nan")


def outcome_map(rows: Sequence[Row]) -> Figure:
    """Mass x friction per planner and mode: marker = pushed (the object moved), stuck (it did
    not, no fall) or fell; colour = mean walking speed [m/s] (grey: failed runs). Force-mode
    panels show where Coulomb friction ``mu m g`` equals the desired force ``f_xd`` (one
    value in the sweep): heavier or rougher boxes should stay."""
    fig, axes, cax = _panels(rows, 3.6, 3.0, colorbar=True)
    speeds = [_speed(r) for r in rows if np.isfinite(_speed(r))]
    lo, hi = min([0.0, *speeds]), max(speeds, default=0.0)  # stuck robots walk slightly backwards
    norm = Normalize(lo, hi if hi > lo else lo + 1e-3)
    cmap = colormaps["viridis"]
    mus = np.array([float(r["friction"]) for r in rows])
    masses = np.array([float(r["mass"]) for r in rows])
    forces = {float(r.get("impedance.desired_force") or np.nan) for r in rows}
    for (m, p), ax in axes.items():
        for result, marker in MARKERS.items():
            sel = [r for r in rows if r["mode"] == m and r["planner"] == p and r["push_result"] == result]
            if not sel:
                continue
            colour = [cmap(norm(_speed(r))) if np.isfinite(_speed(r)) else "0.6" for r in sel]
            ax.scatter([r["mass"] for r in sel], [r["friction"] for r in sel], c=colour, marker=marker,
                       s=110, edgecolors="red" if result == "fell" else "k", linewidths=0.8,
                       label=result, zorder=3)
        f = next(iter(forces))
        if m == "force" and len(forces) == 1 and np.isfinite(f):
            mu = np.linspace(mus.min() * 0.9, mus.max() * 1.05, 100)
            ax.plot(f / (mu * GRAVITY), mu, "k--", lw=0.8, label=f"μ m g = f_xd ({f:g} N)")
        ax.set_xlabel("object mass [kg]", fontsize=9)
        ax.set_ylabel("friction μ", fontsize=9)
    span_m, span_mu = np.ptp(masses) or 1.0, np.ptp(mus) or 0.1
    first = next(iter(axes.values()))
    first.set_xlim(masses.min() - 0.08 * span_m, masses.max() + 0.08 * span_m)
    first.set_ylim(mus.min() - 0.1 * span_mu, mus.max() + 0.45 * span_mu)  # room for the legend
    handles: dict[str, Any] = {}
    for ax in axes.values():
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, h)
    first.legend(list(handles.values()), list(handles), fontsize=7, loc="upper center", ncols=2)
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=cax)
    bar.set_label("mean walking speed [m/s]")
    fig.suptitle("Push sweep: outcome per planner and mode", fontsize=11)
    return fig


def speed_vs_mass(rows: Sequence[Row]) -> Figure:
    """Mean walking speed [m/s] against object mass per planner and mode, one line per
    friction; falls marked with a red cross (the speed until the fall)."""
    fig, axes, _ = _panels(rows, 3.6, 2.8)
    frictions = sorted({float(r["friction"]) for r in rows})
    cmap = colormaps["plasma"]
    colour = {mu: cmap(0.85 * k / max(len(frictions) - 1, 1)) for k, mu in enumerate(frictions)}
    for (m, p), ax in axes.items():
        for mu in frictions:
            sel = sorted((r for r in rows if r["mode"] == m and r["planner"] == p
                          and float(r["friction"]) == mu), key=lambda r: r["mass"])
            if not sel:
                continue
            ax.plot([r["mass"] for r in sel], [_speed(r) for r in sel], "-o", ms=3, color=colour[mu],
                    label=f"μ = {mu:g}")
            fell = [r for r in sel if r["push_result"] == "fell"]
            ax.plot([r["mass"] for r in fell], [_speed(r) for r in fell], "x", color="red", ms=8, mew=2)
        ax.set_xlabel("object mass [kg]", fontsize=9)
        ax.set_ylabel("walking speed [m/s]", fontsize=9)
    first = next(iter(axes.values()))
    first.legend(fontsize=7)
    fig.suptitle("Walking speed against object mass (red x: fell)", fontsize=11)
    return fig


def sweep_figures(rows: Sequence[Row]) -> dict[str, Figure]:
    """``outcome_map`` and ``speed_vs_mass`` of a push sweep's rows, by name (none for a walk
    sweep or a table without those columns)."""
    rows = [r for r in rows if all(k in r and r[k] is not None for k in NEEDED)]
    if not rows:
        return {}
    return {"outcome_map": outcome_map(rows), "speed_vs_mass": speed_vs_mass(rows)}
