"""Your own controller in the closed loop, public names only: a weight shift onto the left foot
and back (the COG 30 % of the feet's distance to the left, a cosine over 4 s), both feet planted;
the whole body (IK, stabilizer) tracks it in MuJoCo. ``python own_controller.py [SECONDS]``."""

import sys

import numpy as np

from mpcpush.api import (ClosedLoop, Controller, Phase, PhaseTimeline, References, TimelineFeet,
                         double_support_polygon, loaded_support_margin, robot_profile)

size = (robot_profile("builtin").sole_length, robot_profile("builtin").sole_width)


class WeightShift(Controller):
    def __init__(self, left: np.ndarray, right: np.ndarray, omega: float) -> None:
        super().__init__()
        self.omega = omega  # the LIPM rate sqrt(g / COM height) [1/s]
        self.mid, self.shift = 0.5 * (left + right), 0.3 * (left - right)
        stand = Phase("stop", 0.0, 1e3, tuple(left), tuple(right), tuple(self.mid), tuple(self.mid),
                      double_support_polygon(left, right, *size))
        self.feet = TimelineFeet(PhaseTimeline((stand,), *size))

    def start(self) -> References:
        return self.step(None)

    def step(self, m) -> References:  # m: the Measurement (None before the first)
        t, w = (0.0 if m is None else m.t), np.pi / 2.0
        com = self.mid + (0.5 - 0.5 * np.cos(w * t)) * self.shift
        vel, acc = 0.5 * w * np.sin(w * t) * self.shift, 0.5 * w * w * np.cos(w * t) * self.shift
        return References(t, com, vel, com - acc / self.omega**2, self.feet(t), phase="shift")  # eq 6


loop = ClosedLoop.humanoid()
left, right = loop.robot.get_T_world_left()[:2, 3], loop.robot.get_T_world_right()[:2, 3]
log = loop.run(WeightShift(left, right, loop.body.omega), float(sys.argv[1]) if len(sys.argv) > 1 else 4.0)
print(f"fell: {log.fell}; COG error max {1e3 * log.com_error().max():.1f} mm; "
      f"min ZMP margin {1e3 * np.nanmin(loaded_support_margin(log, *size)):.1f} mm")
