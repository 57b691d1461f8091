"""Balance against the hand force, eq (1).

With ``f_x`` the force the hands apply to the object (the paper's sign: > 0 while pushing
forward) at height ``z_H`` above the ZMP plane, eq (1) moves the ZMP by
``-(z_H - z_zmp) f_x / (M g)``: backward while pushing. To keep the real ZMP on its
reference, the pendulum is planned for a *virtual* ZMP shifted forward by the same amount,
so that the COG leans into the push.
"""

from __future__ import annotations

from mpcpush.lipm.model import GRAVITY, hand_force_zmp_shift


def lean_offset(push_force: float, hand_height: float, mass: float, gravity: float = GRAVITY) -> float:
    """Forward shift [m] of the virtual ZMP (and so of the COG) cancelling eq (1)'s shift
    (:func:`mpcpush.lipm.model.hand_force_zmp_shift`) for ``push_force`` [N] at ``hand_height`` [m]."""
    return -hand_force_zmp_shift(push_force, hand_height, mass, gravity)
