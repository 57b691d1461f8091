"""Fall detection from the base height and the trunk tilt."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from mpcpush.errors import ModelError


@dataclass(frozen=True)
class FallThresholds:
    """Limits beyond which the robot is considered fallen (the defaults are the built-in
    robot's; the jobs take them from the robot profile's ``[fall]`` table).

    Attributes:
        min_base_height: lowest admissible root body height [m] (the built-in robot's home
            waist is at 0.74 m; a deep crouch still stays above 0.5 m).
        max_tilt: largest admissible angle between the root body z axis and the vertical
            [rad].
    """

    min_base_height: float = 0.45
    max_tilt: float = 0.7

    def __post_init__(self) -> None:
        if not self.min_base_height >= 0.0:
            raise ModelError(f"FallThresholds.min_base_height={self.min_base_height!r} m must "
                             "be >= 0")
        if not 0.0 < self.max_tilt <= np.pi:
            raise ModelError(f"FallThresholds.max_tilt={self.max_tilt!r} rad is not in (0, pi]")


def tilt_angle(zz: float) -> float:
    """Angle between a body's z axis and the vertical [rad], from the z component ``zz`` of that
    axis (its rotation matrix's entry (2, 2))."""
    return float(np.arccos(min(max(zz, -1.0), 1.0)))  # numpy's arccos: the logged bits


class FallDetector:
    """Checks the root body of a MuJoCo model against :class:`FallThresholds`."""

    def __init__(self, root_body: int, thresholds: FallThresholds | None = None) -> None:
        self.root_body = root_body
        self.thresholds = FallThresholds() if thresholds is None else thresholds

    def tilt(self, data: mujoco.MjData) -> float:
        """Angle between the root z axis and the world vertical [rad]."""
        return tilt_angle(float(data.xmat[self.root_body, 8]))

    def check(self, base_height: float, tilt: float) -> str | None:
        """Why a robot with its root body at ``base_height`` [m] and ``tilt`` [rad] has fallen
        (a sentence with the value), or ``None`` if it stands."""
        if base_height < self.thresholds.min_base_height:
            return (f"base height {base_height:.3f} m below "
                    f"{self.thresholds.min_base_height:.3f} m")
        if tilt > self.thresholds.max_tilt:
            return f"trunk tilt {tilt:.3f} rad above {self.thresholds.max_tilt:.3f} rad"
        return None
