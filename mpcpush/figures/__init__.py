"""Figures of plans and runs: functions that build and return matplotlib ``Figure`` objects.

They use matplotlib's object API only (``matplotlib.figure.Figure``), so they never select or
switch the caller's backend (a notebook keeps its own); :func:`save_figure` writes one as a PNG.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure


def new_figure(width: float, height: float) -> Figure:
    """An empty figure of ``width`` x ``height`` inches, not attached to pyplot."""
    return Figure(figsize=(width, height))


def save_figure(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Lay out ``fig`` and write it as a PNG at ``path``."""
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    return path


__all__ = ["new_figure", "save_figure"]
