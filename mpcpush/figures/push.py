"""Figures of a pushing run like the paper's Figs 7-10."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from mpcpush.figures import new_figure
from mpcpush.models import humanoid


def _events(ax: Any, arrays: Mapping[str, np.ndarray]) -> None:
    for t in arrays["replan_t"]:
        ax.axvline(t, color="0.6", lw=0.6, ls=":")


def push_figures(arrays: Mapping[str, np.ndarray], summary: Mapping[str, Any]) -> dict[str, Figure]:
    """``positions`` (object, hands, COG, feet), ``force`` (hand force, desired force), ``zmp``
    (measured and planned ZMP in the support polygon, x), ``cog`` (COG x, y), by name."""
    t = arrays["t"]
    title = (f"{summary['mode']} mode, {summary['object_mass']:g} kg, mu = {summary['friction']:g}, "
             f"planner {summary['planner']}")
    figures: dict[str, Figure] = {}

    fig = new_figure(9, 4)
    ax = fig.subplots()
    ax.plot(t, arrays["object_pos"][:, 0], label="object (centre) x")
    ax.plot(t, 0.5 * (arrays["left_hand"][:, 0] + arrays["right_hand"][:, 0]), label="hands x")
    ax.plot(t, arrays["com"][:, 0], label="COG x (measured)")
    ax.plot(t, arrays["left_foot"][:, 0], lw=0.8, label="left foot x")
    ax.plot(t, arrays["right_foot"][:, 0], lw=0.8, label="right foot x")
    _events(ax, arrays)
    ax.set(xlabel="t [s]", ylabel="x [m]", title=f"Object and robot position ({title})")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    figures["positions"] = fig

    fig = new_figure(9, 4)
    ax = fig.subplots()
    ax.plot(t, arrays["hand_force"][:, 0], lw=0.7, label="hand force f_x (measured)")
    ax.plot(t, arrays["desired_force"], "k--", label="desired force f_xd")
    _events(ax, arrays)
    ax.set(xlabel="t [s]", ylabel="force [N]", title=f"Hand force ({title})")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    figures["force"] = fig

    fig = new_figure(9, 6)
    axes = fig.subplots(2, 1, sharex=True)
    half = 0.5 * humanoid.SOLE_LENGTH
    feet_x = np.stack([arrays["left_foot"][:, 0], arrays["right_foot"][:, 0]])
    loaded = np.stack([arrays["left_force_z"], arrays["right_force_z"]]) > 0.05 * np.max(
        arrays["left_force_z"] + arrays["right_force_z"])
    lo = np.where(loaded, feet_x - half, np.inf).min(axis=0)
    hi = np.where(loaded, feet_x + half, -np.inf).max(axis=0)
    ok = np.isfinite(lo) & np.isfinite(hi)
    axes[0].fill_between(t, np.where(ok, lo, np.nan), np.where(ok, hi, np.nan), color="C2", alpha=0.2,
                         label="support polygon (loaded soles)")
    axes[0].plot(t, arrays["zmp"][:, 0], lw=0.7, label="ZMP measured")
    axes[0].plot(t, arrays["zmp_expected"][:, 0], "k--", lw=1,
                 label="ZMP planned (virtual ZMP minus eq 1's shift for f_xd)")
    axes[0].plot(t, arrays["zmp_plan"][:, 0], "C3:", lw=1, label="virtual ZMP of the plan (leaning)")
    axes[0].set_ylabel("x [m]")
    axes[0].set_title(f"ZMP ({title})")
    axes[1].plot(t, arrays["zmp_margin"], lw=0.7, label="measured ZMP margin")
    axes[1].axhline(0.0, color="k", lw=0.8)
    axes[1].set(xlabel="t [s]", ylabel="margin [m]")
    for ax in axes:
        _events(ax, arrays)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    figures["zmp"] = fig

    fig = new_figure(9, 6)
    axes = fig.subplots(2, 1, sharex=True)
    for k, (ax, name) in enumerate(zip(axes, ("x", "y"), strict=True)):
        ax.plot(t, arrays["com_ref"][:, k], "k--", lw=1, label="COG planned")
        ax.plot(t, arrays["com"][:, k], lw=0.8, label="COG measured")
        ax.plot(t, arrays["zmp_plan"][:, k], lw=0.8, label="ZMP planned")
        _events(ax, arrays)
        ax.set_ylabel(f"{name} [m]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_title(f"COG ({title})")
    axes[-1].set_xlabel("t [s]")
    figures["cog"] = fig
    return figures
