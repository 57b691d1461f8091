r"""Static gravity feed-forward with the weight split between the feet by support share.

In static equilibrium the generalized gravity :math:`g(q)` is balanced by the joint torques and
the foot wrenches :math:`w_i = (f_i, m_i)` (world axes, at the sole frames):

.. math:: g = S^T \tau + \sum_i J_i^T w_i .

The six free-flyer rows fix :math:`\sum_i J_{i,b}^T w_i = g_b` (6 equations, 12 unknowns). Among
its solutions we take the one of minimum weighted norm
:math:`\sum_i \frac{1}{s_i} (\|f_i\|^2 + \|m_i\|^2 / \ell^2)`, where :math:`s_i` is the support
share of foot :math:`i` (a foot with share 0 carries nothing) and :math:`\ell` a length that
makes moments comparable with forces (penalising moments keeps each foot's centre of pressure
near its sole centre). The joint rows then give :math:`\tau = g_j - \sum_i J_{i,j}^T w_i`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import placo

from mpcpush.errors import ControlError
from mpcpush.models.profile import FOOT_FRAMES
from mpcpush.wholebody.hand_wrench import hand_generalized_force

try:  # numpy's LAPACK gufunc behind np.linalg.solve, without its per-call checks (same bits)
    from numpy.linalg import _umath_linalg

    def _solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        x = _umath_linalg.solve1(a, b, signature="dd->d")
        # a NaN or inf anywhere makes the sum non-finite: then numpy's own solve (which raises
        # on a singular matrix) decides
        return x if math.isfinite(sum(x.tolist())) else np.linalg.solve(a, b)
except ImportError:  # pragma: no cover - a numpy without the private module
    _solve = np.linalg.solve


@dataclass(frozen=True)
class FootWrenches:
    """Result of a feed-forward solve.

    Attributes:
        tau: generalized forces (pinocchio ``v`` order, base rows zero) [N, N m].
        left: wrench of the floor on the left sole (force [N], moment [N m]) in world axes.
        right: same for the right sole.
    """

    tau: np.ndarray
    left: np.ndarray
    right: np.ndarray


class GravityFeedForward:
    """Gravity compensation torques of a placo robot in double or single support."""

    def __init__(self, robot: placo.HumanoidRobot, moment_scale: float = 0.11,
                 feet: tuple[str, str] = FOOT_FRAMES) -> None:
        """Args:
            robot: placo robot; its current state (``update_kinematics`` done) is used.
            moment_scale: length ``l`` weighting foot moments against forces [m].
            feet: sole frame names (left, right).
        """
        if not moment_scale > 0.0:
            raise ControlError(f"GravityFeedForward: moment_scale={moment_scale!r} m must be > 0")
        self.robot = robot
        self.feet = feet
        self._metric = np.array([1.0, 1.0, 1.0] + [moment_scale**2] * 3)
        # free-flyer columns of both feet's Jacobians, transposed, in the (Fortran) layout
        # np.hstack gave them: the products below then run the same BLAS calls, same bits
        self._a = np.empty((6, 12), order="F")
        self._weight = np.empty(12)

    def solve(self, left_share: float, hand_force: np.ndarray | None = None) -> FootWrenches:
        """Feed-forward torques with ``left_share`` [0, 1] of the support on the left foot (and
        ``hand_force``, the force the hands apply [N], if given)."""
        tau, wrench = self._solve(left_share, hand_force)
        return FootWrenches(tau, wrench[:6], wrench[6:])

    def torques(self, left_share: float, hand_force: np.ndarray | None = None) -> np.ndarray:
        """Only the torques of :meth:`solve` (the control loop's call); with ``hand_force``,
        the force the hands apply [N], carried too (:mod:`~mpcpush.wholebody.hand_wrench`)."""
        return self._solve(left_share, hand_force)[0]

    def _solve(self, left_share: float, hand_force: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        if not 0.0 <= left_share <= 1.0:
            raise ControlError(f"GravityFeedForward: left_share={left_share!r} is not in [0, 1]")
        robot, (left, right) = self.robot, self.feet
        g = robot.generalized_gravity()
        if hand_force is not None:
            g = g + hand_generalized_force(robot, hand_force)
        j_left = robot.frame_jacobian(left, "local_world_aligned")
        j_right = robot.frame_jacobian(right, "local_world_aligned")
        a, weight = self._a, self._weight
        a[:, :6] = j_left[:, :6].T
        a[:, 6:] = j_right[:, :6].T
        np.multiply(self._metric, left_share, out=weight[:6])
        np.multiply(self._metric, 1.0 - left_share, out=weight[6:])
        aw = a * weight
        wrench = aw.T @ _solve(aw @ a.T, g[:6])
        tau = g - j_left.T @ wrench[:6] - j_right.T @ wrench[6:]
        tau[:6] = 0.0
        return tau, wrench
