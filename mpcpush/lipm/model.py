"""The linear inverted pendulum: the one home of its constants and formulas.

Gravity, the rate ``omega`` (eq 6's ``T_c``), eq (6) (ZMP from the COG), the divergent component
of motion (DCM), eq (1)'s ZMP shift by a hand force, and the polynomial particular solution
(eqs 8-9). Planners, controllers, the whole body and the metrics all call these.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mpcpush.api_checks import real
from mpcpush.errors import ScenarioError
from mpcpush.lipm.spline import FloatArray

GRAVITY = 9.81
"""Standard gravity [m/s^2], the default of every scenario, planner, scene and controller."""


def omega(com_height: float, gravity: float = GRAVITY) -> float:
    """LIPM rate ``sqrt(g / (z_G - z_zmp))`` [1/s] (the paper's ``T_c``, a rate, not a time)."""
    if not real("com_height", com_height, "m") > 0.0:
        raise ScenarioError("com_height", com_height, "must be a finite height > 0 m")
    if not real("gravity", gravity, "m/s^2") > 0.0:
        raise ScenarioError("gravity", gravity, "must be finite and > 0 m/s^2")
    return math.sqrt(gravity / com_height)


def zmp_to_particular(degree: int, w: float) -> FloatArray:
    """Matrix ``N`` with ``A = N a``: COG particular coefficients from ZMP ones (eqs 8-9).

    ``A_n = a_n``, ``A_{n-1} = a_{n-1}``, ``A_i = a_i + (i+1)(i+2) A_{i+2} / omega^2``.
    """
    n = degree + 1
    N = np.zeros((n, n))
    for i in range(n - 1, -1, -1):
        N[i, i] = 1.0
        if i + 2 < n:
            N[i] += (i + 1) * (i + 2) / w**2 * N[i + 2]
    return N


def particular_to_zmp(degree: int, w: float) -> FloatArray:
    """Matrix ``M`` with ``a = M A`` (eq 8): ``a_i = A_i - (i+1)(i+2) A_{i+2} / omega^2``."""
    n = degree + 1
    M = np.eye(n)
    for i in range(n - 2):
        M[i, i + 2] = -(i + 1) * (i + 2) / w**2
    return M


@dataclass(frozen=True)
class LIPMState:
    """Horizontal state of the pendulum at time ``t`` (arrays of shape (2,): x, y).

    Attributes:
        t: time [s]. com: COG [m]. com_vel: [m/s]. zmp: [m]. zmp_vel: [m/s].
    """

    t: float
    com: FloatArray
    com_vel: FloatArray
    zmp: FloatArray
    zmp_vel: FloatArray

    @classmethod
    def make(cls, t: float, com: ArrayLike, com_vel: ArrayLike, zmp: ArrayLike,
             zmp_vel: ArrayLike = (0.0, 0.0)) -> LIPMState:
        """Build and validate a state (finite values, shape (2,))."""
        arrs = {}
        for name, v in (("com", com), ("com_vel", com_vel), ("zmp", zmp), ("zmp_vel", zmp_vel)):
            try:
                a = np.asarray(v, dtype=float).reshape(-1)
            except (TypeError, ValueError, OverflowError):  # not numbers
                raise ScenarioError(f"state.{name}", v, "expected 2 finite values") from None
            if a.shape != (2,) or not np.all(np.isfinite(a)):
                raise ScenarioError(f"state.{name}", np.asarray(v).tolist(), "expected 2 finite values")
            arrs[name] = a
        t = real("state.t", t, "s")
        return cls(float(t), arrs["com"], arrs["com_vel"], arrs["zmp"], arrs["zmp_vel"])

    def dcm(self, w: float) -> FloatArray:
        """Divergent component of motion ``x + x_dot / omega`` [m] (:func:`dcm`)."""
        return dcm(self.com, self.com_vel, w)

    def kicked(self, dv: ArrayLike) -> LIPMState:
        """The same state with the COG velocity changed by ``dv`` [m/s] (a push)."""
        return LIPMState(self.t, self.com, self.com_vel + np.asarray(dv, dtype=float),
                         self.zmp, self.zmp_vel)


def zmp_from_cog(com: Any, com_acc: Any, w: float) -> Any:
    """Eq (6): ``zmp = x_G - x_G_ddot / omega^2`` [m] (arrays or floats)."""
    return com - com_acc / w**2


def dcm(com: Any, com_vel: Any, w: float) -> Any:
    """Divergent component of motion ``xi = x + x_dot / omega`` [m] (arrays or floats)."""
    return com + com_vel / w


def hand_force_zmp_shift(force: Any, hand_height: float, mass: float,
                         gravity: float = GRAVITY) -> Any:
    """Eq (1): the ZMP displacement [m] caused by the hands applying ``force`` [N] to an object.

    ``force`` is the paper's ``f`` (x > 0 while pushing forward; a float or an (x, y) array),
    ``hand_height`` the hands' height above the ZMP plane [m], ``mass`` the robot's [kg]: the
    ZMP moves by ``-(z_H - z_zmp) f / (M g)``, backward while pushing.
    """
    if not (math.isfinite(mass) and mass > 0.0):
        raise ScenarioError("robot mass", mass, "must be > 0 kg")
    if not (math.isfinite(hand_height) and hand_height > 0.0):
        raise ScenarioError("hand height", hand_height, "must be > 0 m")
    return -hand_height * force / (mass * gravity)
