"""Your own controller in the closed loop, public names only: a weight shift onto the left foot
and back (the COG 30 % of the feet's distance to the left, a cosine over 4 s), both feet planted;
the whole body (IK, stabilizer) tracks it in MuJoCo. ``python own_controller.py [SECONDS]``."""

import sys

import numpy as np

from mpcpush import api

size = (api.robot_profile("builtin").sole_length, api.robot_profile("builtin").sole_width)


class WeightShift(api.Controller):
    def __init__(self, left: np.ndarray, right: np.ndarray, omega: float) -> None:
        super().__init__()
        self.omega = omega  # the LIPM rate sqrt(g / COM height) [1/s]
        self.mid, self.shift = 0.5 * (left + right), 0.3 * (left - right)
        stand = api.Phase("stop", 0.0, 1e3, tuple(left), tuple(right), tuple(self.mid), tuple(self.mid),
                          api.double_support_polygon(left, right, *size))
        self.feet = api.TimelineFeet(api.PhaseTimeline((stand,), *size))

    def start(self) -> api.References:
        return self.step(None)

    def step(self, m) -> api.References:  # m: the Measurement (None before the first)
        t, w = (0.0 if m is None else m.t), np.pi / 2.0
        com = self.mid + (0.5 - 0.5 * np.cos(w * t)) * self.shift
        vel, acc = 0.5 * w * np.sin(w * t) * self.shift, 0.5 * w * w * np.cos(w * t) * self.shift
        return api.References(t, com, vel, com - acc / self.omega**2, self.feet(t), phase="shift")  # eq 6


loop = api.ClosedLoop.humanoid()
left, right = loop.robot.get_T_world_left()[:2, 3], loop.robot.get_T_world_right()[:2, 3]
log = loop.run(WeightShift(left, right, loop.body.omega), float(sys.argv[1]) if len(sys.argv) > 1 else 4.0)
print(f"fell: {log.fell}; COG error max {1e3 * log.com_error().max():.1f} mm; "
      f"min ZMP margin {1e3 * np.nanmin(api.loaded_support_margin(log, *size)):.1f} mm")
