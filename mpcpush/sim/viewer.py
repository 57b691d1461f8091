"""MuJoCo's passive viewer for the simulations (``--viewer``), only where a display exists."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from typing import Any

from mpcpush.errors import ScenarioError
from mpcpush.sim.scene import Scene


def check_display() -> None:
    """Raise a ScenarioError if there is no display for the viewer (Linux without X/Wayland)."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                 or os.environ.get("WAYLAND_DISPLAY")):
        raise ScenarioError("viewer", True, "no display here (DISPLAY and WAYLAND_DISPLAY are "
                            "unset); run without --viewer")


def passive_viewer(scene: Scene) -> tuple[Any, Callable[[float, Any], None]]:
    """MuJoCo's passive viewer on ``scene`` and a hook ``sync(t, data)`` that syncs it in real
    time."""
    import mujoco.viewer  # GLFW and a window: only when a viewer is opened

    handle = mujoco.viewer.launch_passive(scene.model, scene.data)
    start = time.perf_counter()

    def sync(t: float, data: Any = None) -> None:
        if handle.is_running():
            handle.sync()
            time.sleep(max(0.0, t - (time.perf_counter() - start)))

    return handle, sync
