"""MuJoCo's warnings, kept for the run that caused them.

Without a warning callback MuJoCo appends each warning to ``MUJOCO_LOG.TXT`` in the working
directory (and prints it). :func:`record` installs a callback (``mujoco.set_mju_user_warning``,
process-wide) that keeps the messages in memory instead; :func:`take` returns those since the
last call and forgets them. The plant installs it, and the closed loop puts what a run caused
into its log (``RunLog.mujoco_warnings``) and so into ``summary.json``: a run writes nothing
outside its output directory.
"""

from __future__ import annotations

import mujoco

MAX_KEPT = 100
"""Messages kept between two :func:`take` calls; a run that warns more keeps the first ones and
the count of the rest."""

_messages: list[str] = []
_dropped = 0


def _keep(message: str) -> None:
    global _dropped
    if len(_messages) < MAX_KEPT:
        _messages.append(str(message).strip())
    else:
        _dropped += 1


def record() -> None:
    """Route MuJoCo's warnings into memory (idempotent)."""
    if mujoco.get_mju_user_warning() is not _keep:
        mujoco.set_mju_user_warning(_keep)


def take() -> list[str]:
    """The warnings since the last call (oldest first; a last line counts those beyond
    :data:`MAX_KEPT`), then forget them."""
    global _dropped
    out = list(_messages)
    if _dropped:
        out.append(f"... and {_dropped} more MuJoCo warnings")
    _messages.clear()
    _dropped = 0
    return out
