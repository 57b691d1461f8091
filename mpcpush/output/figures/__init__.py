"""Figures of plans and runs: functions that build and return matplotlib ``Figure`` objects.

They use matplotlib's object API only (``matplotlib.figure.Figure``, never ``pyplot``), so they
never select or switch the caller's backend (a notebook keeps its own); :func:`save_figure`
writes one as a PNG. Every quantity has one name in every figure: :data:`NAMES`.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

NAMES = {
    "zmp": "ZMP measured",
    "zmp_expected": "ZMP expected (virtual − eq 1 shift)",
    "zmp_virtual": "virtual ZMP (plan)",
    "zmp_plan": "ZMP planned (eq 6)",
    "zmp_ref": "ZMP reference",
    "zmp_margin": "ZMP margin in the loaded soles",
    "com_ref": "COG planned",
    "com": "COG measured",
    "support_loaded": "support polygon (loaded soles)",
    "support_planned": "support polygon (planned)",
    "support_push": "support polygon while pushing",
    "hand_force": "hand force f_x (measured)",
    "hand_force_mean": "hand force f_x, 50 ms mean",
    "desired_force": "desired force f_xd",
    "friction_force": "friction force μ·m·g",
    "object": "object centre",
    "object_outline": "object at each push",
    "object_end": "object at the end",
    "hands": "hands (palms' mean)",
    "left_foot": "left sole measured",
    "right_foot": "right sole measured",
    "left_print": "left footprint",
    "right_print": "right footprint",
    "pushing": "pushing phase",
    "single_support": "single support",
    "replan": "replan",
    "disturbance": "disturbance",
    "fall": "fall",
}
"""The legend name of each quantity, the same in every figure: ``zmp_virtual`` is the plan's
ZMP while pushing (it leans forward by eq 1's offset), ``zmp_expected`` the real ZMP that
plan expects (the virtual one minus eq 1's shift for ``f_xd``), ``zmp_plan`` the plan's ZMP of
a walk (eq 6 of the planned COG)."""


def new_figure(width: float, height: float) -> Figure:
    """An empty figure of ``width`` x ``height`` inches, not attached to pyplot."""
    return Figure(figsize=(width, height))


def save_figure(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Lay out ``fig`` and write it as a PNG at ``path``.

    The tight layout is computed once and kept (no layout engine left on the figure), so
    ``savefig`` draws the figure once instead of laying it out again first: the same pixels.
    """
    path = Path(path)
    fig.tight_layout()
    fig.set_layout_engine(None)
    fig.savefig(path, dpi=dpi)
    return path


__all__ = ["NAMES", "new_figure", "save_figure"]
