"""The joints' peak torque against their limits, recorded from the simulation (a ``run_push``
hook).

Each actuator's force (MuJoCo's ``actuator_force``: the position servo plus the feed-forward,
after the actuator's ``forcerange`` clamp, i.e. the joint torque the plant applied) is compared
with its limit (``forcerange``: the robot model's effort, ``models/mjcf.py``). A ratio of 1 means
the servo saturated at its limit; below 1 the joint stayed within the model's limits.
"""

from __future__ import annotations

import mujoco
import numpy as np


class PeakTorque:
    """``hook(t, data)`` keeping each actuator's largest ``|actuator_force|`` [N m] from
    ``start`` [s] on (the first rows settle the robot on its feet)."""

    def __init__(self, start: float = 0.0) -> None:
        self.start = start
        self.peak: np.ndarray | None = None
        self.limit: np.ndarray | None = None
        self.names: list[str] = []

    def __call__(self, t: float, data: mujoco.MjData) -> None:
        if t < self.start:
            return
        if self.peak is None:
            model = data.model
            self.peak = np.zeros(model.nu)
            self.limit = np.where(model.actuator_forcelimited > 0, model.actuator_forcerange[:, 1], np.inf)
            self.names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, k) or str(k)
                          for k in range(model.nu)]
        np.maximum(self.peak, np.abs(data.actuator_force), out=self.peak)

    def ratio(self) -> tuple[float, str]:
        """The largest peak over limit [-] and its actuator's name (NaN before any record)."""
        if self.peak is None or self.limit is None:
            return float("nan"), ""
        ratios = self.peak / self.limit
        k = int(np.argmax(ratios))
        return float(ratios[k]), self.names[k]
