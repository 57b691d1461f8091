r"""DCM feedback on the COM command.

With the LIPM of height :math:`z_c`, :math:`\omega = \sqrt{g / z_c}` and the divergent component
of motion :math:`\xi = c + \dot c / \omega`. The stabilizer shifts the horizontal COM command
against the DCM error:

.. math:: c_{cmd} = c_{ref} - k (\xi_{meas} - \xi_{ref}),

so that a robot ahead of its plan is pulled back (its ankles then push the ZMP forward, which
slows the DCM down).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpcpush.errors import ControlError
from mpcpush.lipm.model import dcm, omega


@dataclass(frozen=True)
class DCMGains:
    """Gains of :class:`DCMStabilizer`.

    Attributes:
        k: DCM error to COM command offset [m/m].
        max_offset: saturation of the COM command offset per axis [m].
    """

    k: float = 1.5
    max_offset: float = 0.05

    def __post_init__(self) -> None:
        if not self.k >= 0.0:
            raise ControlError(f"DCMGains.k={self.k!r} must be >= 0")
        if not self.max_offset >= 0.0:
            raise ControlError(f"DCMGains.max_offset={self.max_offset!r} m must be >= 0")


class DCMStabilizer:
    """Horizontal COM command from the reference and the measured DCM."""

    def __init__(self, com_height: float, gains: DCMGains | None = None) -> None:
        """Args:
            com_height: LIPM height ``z_c`` [m].
            gains: feedback gains (defaults if ``None``).
        """
        if not com_height > 0.0:
            raise ControlError(f"DCMStabilizer: com_height={com_height!r} m must be positive")
        self.gains = DCMGains() if gains is None else gains
        self.omega = omega(com_height)

    def command(self, com_ref: np.ndarray, com_vel_ref: np.ndarray, com_meas: np.ndarray,
                com_vel_meas: np.ndarray) -> np.ndarray:
        """COM command (xy) [m] from reference and measured COM position/velocity (xy).

        Per axis in plain floats (the same operations as :func:`dcm` on arrays, a tenth of the
        cost at two elements).
        """
        return np.array(self.command_xy(*(np.asarray(a, dtype=float).tolist() for a in (
            com_ref, com_vel_ref, com_meas, com_vel_meas))))

    def command_xy(self, com_ref: list[float], com_vel_ref: list[float], com_meas: list[float],
                   com_vel_meas: list[float]) -> list[float]:
        """:meth:`command` on lists of floats (one per axis)."""
        w, k, limit = self.omega, self.gains.k, self.gains.max_offset
        out = []
        for c, v, cm, vm in zip(com_ref, com_vel_ref, com_meas, com_vel_meas, strict=True):
            error = dcm(cm, vm, w) - dcm(c, v, w)
            out.append(c + min(max(-k * error, -limit), limit))
        return out
