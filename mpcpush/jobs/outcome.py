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

TRACKING_BOUND = 0.04
"""Largest COG tracking error, and final distance of the measured COG from the plan, of a run
that counts as a success [m]: 2.2x the worst normal run (walks <= 18 mm, pushes <= 13 mm),
below the stabilizer's 0.05 m saturation."""

EXIT_OK, EXIT_FELL, EXIT_TRACKING, EXIT_DIVERGED = 0, 1, 3, 4
"""Exit codes of ``mpcpush push`` and ``mpcpush walk`` (see the module docstring)."""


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
