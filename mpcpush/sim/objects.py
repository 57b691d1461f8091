"""The pushed object: a box sliding on the floor in front of the robot.

The object is a free box whose own friction applies against the floor and the palms: MuJoCo
combines the friction of two geoms by taking the larger one unless one has a higher
``priority``, so the box geom has ``priority="1"``. Its inertial frame is set explicitly
(MuJoCo 4 leaves ``ipos`` unset otherwise, and the box would roll away by itself). A box of
depth ``d`` pushed at height ``h`` with friction ``mu`` tips before it slides when
``h > d / (2 mu)``; :meth:`PushedObject.check` refuses such a box.

The box's contacts (with the floor and the palms alike: it has the priority) have the impedance
:data:`CONTACT_SOLIMP`, soft where they barely touch and as stiff as MuJoCo's default once they
carry load (:data:`CONTACT_SOLIMP`'s docstring).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mpcpush.errors import ScenarioError
from mpcpush.lipm.model import GRAVITY
from mpcpush.scenario.model import positive_fields

OBJECT_BODY = "pushed_object"
OBJECT_GEOM = "pushed_object_geom"
PATCH_RADIUS = 0.005
"""Radius of the spheres of a contact patch (:attr:`PushedObject.patch`) [m]."""
CONTACT_SOLIMP = (0.3, 0.95, 0.001)
"""The box's contact impedance (MuJoCo ``solimp``: ``d`` from 0.3 at no penetration to 0.95 at
1 mm [-, -, m]; MuJoCo's default is 0.9 to 0.95). Pushed at 0.95 m, a sliding box carries most
of its weight on its far edge (its near corners ~7 N of 49 N at 5 kg); with the default those
near corners left and touched the floor at 50-60 Hz, the box rocked and the palm force
chattered (RMS about its 50 ms mean 55 % of its mean in the default push, 0-34 N). Softer where
they barely touch, the lightly loaded corners stay on the floor: 5.5 % (``docs/pushing.md``, "A
quiet contact": measured side by side with softer time constants, the arms' servo gains and the
impedance's discretisation). Softer still (``d`` from 0.1) is quieter (0.3 %) but the friction
follows the normal impedance: a 30 kg box at 80 % of its Coulomb limit moved 0.149 mm in 2 s
(0.092 mm here, 0.059 mm with the default; ``tests/test_contact.py`` bounds it at 0.1 mm)."""


@dataclass(frozen=True)
class PushedObject:
    """A box on the floor in front of the robot.

    Attributes:
        mass: [kg].
        friction: object-floor (and object-palm) Coulomb friction coefficient [-].
        depth: extent along x, the pushing direction [m].
        width: extent along y [m].
        height: extent along z [m].
        near_face: x of the face the palms push, at the start [m].
        patch: 0 (the box geom touches the floor: MuJoCo's box-plane contacts are its four
            bottom corners) or n >= 2: the floor carries the box on an n x n grid of small
            spheres spread over its bottom face, its friction distributed over the contact
            patch (the friction torque a turning push meets, docs/steering.md); the box geom
            is then raised by ``PATCH_RADIUS`` (its top stays at ``height``).
    """

    mass: float = 5.0
    friction: float = 0.3
    depth: float = 0.8
    width: float = 0.7
    height: float = 1.0
    near_face: float = 0.35
    patch: int = 0

    def __post_init__(self) -> None:
        positive_fields(self, {"mass": "kg", "friction": "-", "depth": "m", "width": "m",
                               "height": "m"}, "object.")
        if isinstance(self.patch, bool) or not isinstance(self.patch, int) or self.patch == 1 \
                or not 0 <= self.patch <= 10:
            raise ScenarioError("object.patch", self.patch, "expected 0 or a grid of 2 to 10 points a side")
        if not math.isfinite(self.near_face):
            raise ScenarioError("object.near_face", self.near_face, "must be finite [m]")

    @property
    def friction_force(self) -> float:
        """Coulomb force ``mu m g`` that a push must exceed to slide the object [N]."""
        return self.friction * self.mass * GRAVITY

    def tipping_height(self) -> float:
        """Push height above which the box tips before it slides, ``d / (2 mu)`` [m]."""
        return self.depth / (2.0 * self.friction)

    def check(self, push_height: float) -> None:
        """Refuse a box that the push at ``push_height`` [m] would tip or miss."""
        if push_height >= self.height:
            raise ScenarioError("object.height", self.height,
                                f"the palms push at {push_height:.3f} m, above the object")
        if push_height >= self.tipping_height():
            raise ScenarioError("object.depth", self.depth,
                                f"a push at {push_height:.3f} m tips it before it slides "
                                f"(needs depth > 2 mu h = {2 * self.friction * push_height:.3f} m)")

    def mjcf(self) -> str:
        """The ``<body>`` element of the box (free joint, explicit inertial, priority 1)."""
        d, w, h, m = self.depth, self.width, self.height, self.mass
        solimp = " ".join(f"{v:g}" for v in CONTACT_SOLIMP)
        friction = f'friction="{self.friction:.6g} 0.005 0.0001" solimp="{solimp}" priority="1"'
        body, lift = "", 0.0
        if self.patch:
            r, n = PATCH_RADIUS, self.patch
            lift = r  # the box geom's bottom 2 r above the floor, the spheres' bottoms on it
            body = "".join(
                f'<geom name="{OBJECT_GEOM}_patch{i}_{j}" type="sphere" size="{r:.6g}" '
                f'pos="{(i / (n - 1) - 0.5) * (d - 2 * r):.6g} {(j / (n - 1) - 0.5) * (w - 2 * r):.6g} '
                f'{-0.5 * h + r:.6g}" {friction} contype="1" conaffinity="1" mass="0" '
                'rgba="0.3 0.3 0.3 1"/>' for i in range(n) for j in range(n))
        raised = f'pos="0 0 {lift:.6g}" ' if lift else ""
        ixx, iyy, izz = (m / 12 * (w**2 + h**2), m / 12 * (d**2 + h**2), m / 12 * (d**2 + w**2))
        x = self.near_face + 0.5 * d
        return (
            f'<body name="{OBJECT_BODY}" pos="{x:.6g} 0 {0.5 * h:.6g}">'
            f'<freejoint name="{OBJECT_BODY}_joint"/>'
            f'<inertial pos="0 0 0" mass="{m:.6g}" diaginertia="{ixx:.6g} {iyy:.6g} {izz:.6g}"/>'
            f'<geom name="{OBJECT_GEOM}" type="box" size="{0.5 * d:.6g} {0.5 * w:.6g} '
            f'{0.5 * h - lift:.6g}" {raised}'
            f'{friction} contype="1" conaffinity="1" '
            f'rgba="0.6 0.45 0.3 1"/>{body}</body>'
        )
