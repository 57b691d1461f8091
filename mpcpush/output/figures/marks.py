"""Marks the figures of runs share: shaded phases, event lines, a time window, a fall, soles.

Each mark carries a ``gid`` naming what it is (``"pushing"``, ``"replan"``, ...: the keys of
:data:`~mpcpush.output.figures.NAMES`), and only its first instance in an axes is labelled, with that
name, so a legend lists each once.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Rectangle

from mpcpush.output.figures import NAMES

Span = tuple[float, float]

COLORS = {"pushing": "tab:orange", "single_support": "tab:blue", "replan": "0.45",
          "disturbance": "tab:red", "fall": "red", "left": "C2", "right": "C3"}
"""Colours of the marks (and of the left and right soles)."""


def spans(t: np.ndarray, mask: np.ndarray) -> list[Span]:
    """``[t_begin, t_end)`` of each run of ``True`` in ``mask`` over the rows at times ``t`` [s]
    (a run ends at the next row's time, the last one a row period after the last row)."""
    m = np.asarray(mask, dtype=bool)
    if not m.any():
        return []
    edges = np.diff(np.concatenate([[0], m.astype(np.int8), [0]]))
    period = float(t[1] - t[0]) if len(t) > 1 else 0.0
    times = np.append(t, t[-1] + period)
    return [(float(times[b]), float(times[e])) for b, e in
            zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True)]


def shade(ax: Axes, runs: Sequence[Span], name: str, alpha: float = 0.12) -> None:
    """Shade the time ``runs`` [s] of quantity ``name`` (a :data:`NAMES` key).

    Each run is the rectangle ``axvspan`` would draw (x in data, y over the whole axes), added
    without ``axvspan``'s update of the data limits (the time axes set their x range): a tenth
    of the cost for the same pixels.
    """
    transform = ax.get_xaxis_transform()
    for k, (t0, t1) in enumerate(runs):
        ax.add_artist(Rectangle((t0, 0.0), t1 - t0, 1.0, transform=transform, color=COLORS[name],
                                alpha=alpha, lw=0, gid=name,
                                label=NAMES[name] if k == 0 else "_nolegend_"))


def events(ax: Axes, times: Sequence[float], name: str, detail: str = "") -> None:
    """A dotted vertical line at each of ``times`` [s], named ``NAMES[name]`` + ``detail``."""
    for k, t in enumerate(times):
        ax.axvline(t, color=COLORS[name], lw=0.9, ls=":", gid=name,
                   label=NAMES[name] + detail if k == 0 else "_nolegend_")


def window(ax: Axes, t0: float, t1: float, name: str, detail: str = "") -> None:
    """A hatched time window ``[t0, t1]`` [s] named ``NAMES[name]`` + ``detail``."""
    ax.axvspan(t0, t1, facecolor="none", edgecolor=COLORS[name], hatch="///", lw=0.0,
               alpha=0.35, gid=name, label=NAMES[name] + detail)


def fall(ax: Axes, t: float | None, reason: str | None = None) -> None:
    """A red vertical line at the fall time ``t`` [s] (nothing if ``None``)."""
    if t is not None:
        ax.axvline(t, color=COLORS["fall"], lw=1.5, gid="fall",
                   label=f"{NAMES['fall']} at {t:.2f} s" + (f" ({reason})" if reason else ""))


def sole(ax: Axes, x: float, y: float, length: float, width: float, side: str,
         label: bool = False, **style: Any) -> Rectangle:
    """A ``length`` x ``width`` [m] sole outline centred at (``x``, ``y``), axis-aligned."""
    options: dict[str, Any] = {"fill": False, "ec": COLORS[side], "lw": 1.0, "gid": f"{side}_print",
                               "label": NAMES[f"{side}_print"] if label else "_nolegend_"}
    patch = Rectangle((x - 0.5 * length, y - 0.5 * width), length, width, **(options | style))
    ax.add_patch(patch)
    return patch


def finish(ax: Axes, ylabel: str, legend: bool = True, **legend_options: Any) -> None:
    """Grid, y label and (``legend``) a compact legend."""
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(**({"fontsize": 7, "loc": "upper left", "ncol": 3, "framealpha": 0.85}
                     | legend_options))
