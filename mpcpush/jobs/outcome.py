"""How a simulation run ended, in words and as the command's exit status.

A run is a success only if it ran to its end, did not fall, and tracked its plan (its largest
and its final COG error within a stated bound): a robot that stands but lags its plan by
10 cm has not done what was asked.

=========  ===================================================================
exit code  meaning
=========  ===================================================================
0          the run completed, no fall, COG tracking within its bound
1          the robot fell (the fall detector fired)
2          bad input (one line names the value), nothing simulated
3          no fall, but the COG tracking error or the final error exceeded the bound
4          the simulation diverged (MuJoCo's bad-acceleration warning)
70         an internal error (a bug in mpcpush)
130, 143   interrupted (SIGINT, SIGTERM); nothing half-written is left
=========  ===================================================================
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

TRACKING_BOUND = 0.04
"""Largest COG tracking error, and final distance of the measured COG from the plan, of a run
that counts as a success [m]: 2.2x the worst normal run (walks <= 18 mm, pushes <= 13 mm),
below the stabilizer's 0.05 m saturation."""

EXIT_OK, EXIT_FELL, EXIT_TRACKING, EXIT_DIVERGED = 0, 1, 3, 4
"""Exit codes of ``mpcpush push`` and ``mpcpush walk`` (see the module docstring); ``mpcpush
plan`` exits 1 for a plan whose ZMP leaves the support, 3 for one that misses its reference
(:func:`plan_verdict`)."""
PLAN_MARGIN_TOLERANCE = 1e-3
"""How far outside the support polygon (the hull of the soles) a plan's ZMP may be [m]: the
bundled plans keep it 3 cm inside; beyond this the plan is one no robot can follow."""
PLAN_REFERENCE_BOUND = 0.1
"""Largest distance of a plan's ZMP from its reference ZMP [m]: twice the worst bundled plan
(0.05 m, ``disturbed``); a plan further off does not walk the footsteps asked for."""


def exit_code(summary: Mapping[str, Any]) -> int:
    """The exit code of a run from its summary (``outcome`` and ``tracking_ok``)."""
    if summary.get("outcome") == "diverged":
        return EXIT_DIVERGED
    if summary.get("fell"):
        return EXIT_FELL
    return EXIT_OK if summary.get("tracking_ok", True) else EXIT_TRACKING


def describe(summary: Mapping[str, Any]) -> str:
    """The outcome in a few words: ``no fall``, ``FELL at 5.90 s (reason)``, ..."""
    if summary.get("outcome") == "diverged":
        return f"DIVERGED at {summary['diverged_at']:.3f} s (the simulation blew up)"
    if summary.get("fell"):
        return f"FELL at {summary['fell_at']:.2f} s ({summary['fall_reason']})"
    if not summary.get("tracking_ok", True):
        bound = 1e3 * summary["tracking_bound_m"]
        return (f"no fall, but NOT TRACKING the plan (COG error max "
                f"{1e3 * summary['com_tracking_error_max']:.1f} mm, final "
                f"{1e3 * summary['final_com_error']:.1f} mm; bound {bound:.0f} mm)")
    return "no fall"


def mm(value: float | None) -> str:
    """A length [m] as printed in the outcome: ``12.3 mm``, or ``none`` when not measured."""
    return "none" if value is None else f"{1e3 * value:.1f} mm"


def newtons(value: float | None) -> str:
    """A force [N] as printed in the outcome: ``12.3 N``, or ``none`` when not measured."""
    return "none" if value is None else f"{value:.1f} N"


def plan_verdict(t: Any, zmp: Any, zmp_ref: Any, margin: Any) -> tuple[int, str]:
    """The exit code of ``mpcpush plan`` and, for a failed plan, one line naming the figure:
    :data:`EXIT_FELL` if the ZMP leaves the support by more than :data:`PLAN_MARGIN_TOLERANCE`
    (``margin``: the ZMP's distance inside the support at each sample, or None), else
    :data:`EXIT_TRACKING` if it is further than :data:`PLAN_REFERENCE_BOUND` from its reference."""
    if margin is not None and len(margin) and np.nanmin(margin) < -PLAN_MARGIN_TOLERANCE:
        k = int(np.nanargmin(margin))
        return EXIT_FELL, (f"the plan's ZMP leaves the support: min ZMP margin {margin[k]:.4f} m at "
                           f"t = {t[k]:.3f} s, below -{PLAN_MARGIN_TOLERANCE:g} m")
    error = np.abs(np.asarray(zmp) - np.asarray(zmp_ref)).max(axis=1)
    k = int(np.argmax(error))
    if error[k] > PLAN_REFERENCE_BOUND:
        return EXIT_TRACKING, (f"the plan misses its reference: max |ZMP - ref| {error[k]:.4f} m at "
                               f"t = {t[k]:.3f} s, above {PLAN_REFERENCE_BOUND:g} m")
    return EXIT_OK, ""
