"""A small kinematic-tree description of a robot, written once and exported to URDF and MJCF.

The description is restricted on purpose so that both exports are exact copies of the same
numbers:

- joint origins are pure translations (no rotation between a parent link and its child at
  zero angle), and revolute axes are unit vectors of the parent link frame;
- inertias are diagonal in the link frame (principal axes aligned with the link);
- geoms are boxes, cylinders (along the link z axis) or spheres, without rotation;
- frames (URDF fixed links, MJCF sites) are translations of their link.

:mod:`models.urdf` and :mod:`models.mjcf` write this tree; :func:`forward_kinematics` gives
frame positions without pinocchio or MuJoCo (used to place the robot on the floor).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from mpcpush.errors import ModelError

Vec3 = tuple[float, float, float]
GeomKind = Literal["box", "cylinder", "sphere"]

AXES: dict[str, Vec3] = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class Inertial:
    """Mass properties of a link, in the link frame.

    Attributes:
        mass: link mass [kg].
        com: centre of mass in the link frame [m].
        inertia: principal moments about axes parallel to the link frame through the COM
            [kg m^2].
    """

    mass: float
    com: Vec3
    inertia: Vec3

    def __post_init__(self) -> None:
        if not self.mass > 0.0:
            raise ModelError(f"Inertial.mass={self.mass!r} kg must be positive")
        ixx, iyy, izz = self.inertia
        if min(self.inertia) <= 0.0 or ixx + iyy < izz or iyy + izz < ixx or izz + ixx < iyy:
            raise ModelError(f"Inertial.inertia={self.inertia!r} kg m^2 violates the triangle "
                             "inequality or is not positive")


def box_inertial(mass: float, size: Vec3, com: Vec3 = (0.0, 0.0, 0.0)) -> Inertial:
    """Inertial of a solid box of full extents ``size`` [m] and ``mass`` [kg] centred at ``com``."""
    sx, sy, sz = size
    k = mass / 12.0
    return Inertial(mass, com, (k * (sy**2 + sz**2), k * (sx**2 + sz**2), k * (sx**2 + sy**2)))


def cylinder_inertial(mass: float, radius: float, length: float,
                      com: Vec3 = (0.0, 0.0, 0.0)) -> Inertial:
    """Inertial of a solid cylinder along z of ``radius``, ``length`` [m] and ``mass`` [kg]."""
    i_r = mass * (3.0 * radius**2 + length**2) / 12.0
    return Inertial(mass, com, (i_r, i_r, 0.5 * mass * radius**2))


@dataclass(frozen=True)
class Geom:
    """A primitive shape attached to a link (visual and collision).

    Attributes:
        name: unique geom name.
        kind: ``"box"``, ``"cylinder"`` (axis along the link z) or ``"sphere"``.
        size: box full extents (x, y, z); cylinder (radius, length, 0); sphere (radius, 0, 0)
            [m].
        pos: centre in the link frame [m].
        rgba: colour.
        collide: whether the geom takes part in contacts (MJCF contype=1, conaffinity=0);
            otherwise it is visual only.
    """

    name: str
    kind: GeomKind
    size: Vec3
    pos: Vec3 = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.75, 1.0)
    collide: bool = True

    def __post_init__(self) -> None:
        if self.kind not in ("box", "cylinder", "sphere"):
            raise ModelError(f"Geom {self.name!r}: kind={self.kind!r} is not box/cylinder/sphere")
        used = {"box": 3, "cylinder": 2, "sphere": 1}[self.kind]
        if min(self.size[:used]) <= 0.0:
            raise ModelError(f"Geom {self.name!r}: size={self.size!r} m must be positive")


@dataclass(frozen=True)
class Frame:
    """A named point of a link: URDF fixed link, MJCF site (same name in both).

    Attributes:
        name: frame name (e.g. ``"left_foot"``).
        pos: origin in the link frame [m]; axes are those of the link.
    """

    name: str
    pos: Vec3


@dataclass(frozen=True)
class Joint:
    """A revolute joint between a parent link and its child, with its position servo.

    Attributes:
        name: joint name, also the MJCF actuator name.
        axis: ``"x"``, ``"y"`` or ``"z"`` of the parent link frame.
        origin: child link origin in the parent link frame at zero angle [m].
        lower: lower position limit [rad].
        upper: upper position limit [rad].
        effort: torque limit [N m] (URDF effort, MJCF actuator forcerange).
        velocity: velocity limit [rad/s].
        kp: position servo stiffness [N m/rad].
        kv: position servo damping [N m s/rad].
        armature: rotor inertia added on the joint (MuJoCo only) [kg m^2].
        damping: passive viscous damping [N m s/rad].
    """

    name: str
    axis: Literal["x", "y", "z"]
    origin: Vec3
    lower: float
    upper: float
    effort: float
    velocity: float
    kp: float
    kv: float
    armature: float = 0.1
    damping: float = 0.0

    def __post_init__(self) -> None:
        if self.axis not in AXES:
            raise ModelError(f"Joint {self.name!r}: axis={self.axis!r} is not x, y or z")
        if not self.lower < self.upper:
            raise ModelError(f"Joint {self.name!r}: lower={self.lower!r} rad must be below "
                             f"upper={self.upper!r} rad")
        for attr in ("effort", "velocity", "kp"):
            if not getattr(self, attr) > 0.0:
                raise ModelError(f"Joint {self.name!r}: {attr}={getattr(self, attr)!r} "
                                 "must be positive")


@dataclass(frozen=True)
class Link:
    """A rigid body with its geoms, frames and child links (each reached through a joint)."""

    name: str
    inertial: Inertial
    geoms: tuple[Geom, ...] = ()
    frames: tuple[Frame, ...] = ()
    children: tuple[tuple[Joint, Link], ...] = ()


@dataclass(frozen=True)
class RobotDescription:
    """A floating-base robot: the root link (free flyer) and the home joint angles [rad].

    Attributes:
        name: robot name.
        root: root link, attached to the world by a free joint.
        home: joint angles of the start pose [rad]; missing joints are zero.
    """

    name: str
    root: Link
    home: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = [link.name for _, link in self.links()]
        names += [f.name for _, link in self.links() for f in link.frames]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ModelError(f"duplicate link/frame names: {sorted(dup)}")
        joints = set(self.joint_names())
        unknown = set(self.home) - joints
        if unknown:
            raise ModelError(f"home pose names unknown joints: {sorted(unknown)}")
        for joint in self.joints():
            value = self.home.get(joint.name, 0.0)
            if not joint.lower <= value <= joint.upper:
                raise ModelError(f"home[{joint.name!r}]={value!r} rad is outside "
                                 f"[{joint.lower}, {joint.upper}]")

    def links(self) -> Iterator[tuple[Joint | None, Link]]:
        """Depth-first (joint, link) pairs; the root comes first with joint ``None``."""
        stack: list[tuple[Joint | None, Link]] = [(None, self.root)]
        while stack:
            joint, link = stack.pop()
            yield joint, link
            stack.extend(reversed(link.children))

    def joints(self) -> list[Joint]:
        """Revolute joints in depth-first order."""
        return [j for j, _ in self.links() if j is not None]

    def joint_names(self) -> list[str]:
        """Revolute joint names in depth-first order."""
        return [j.name for j in self.joints()]

    def frame_names(self) -> list[str]:
        """Names of all frames (sites)."""
        return [f.name for _, link in self.links() for f in link.frames]

    def total_mass(self) -> float:
        """Sum of link masses [kg]."""
        return sum(link.inertial.mass for _, link in self.links())


def axis_rotation(axis: Vec3, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` [rad] about the unit ``axis``."""
    x, y, z = axis
    c, s = np.cos(angle), np.sin(angle)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def forward_kinematics(robot: RobotDescription, q: Mapping[str, float],
                       base: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """World poses (4x4) of every link and frame for joint angles ``q`` [rad].

    Args:
        robot: the description.
        q: joint angles by name [rad]; missing joints are zero.
        base: 4x4 pose of the root link in the world (identity if ``None``).
    """
    poses: dict[str, np.ndarray] = {}

    def visit(link: Link, pose: np.ndarray) -> None:
        poses[link.name] = pose
        for frame in link.frames:
            t = np.eye(4)
            t[:3, 3] = frame.pos
            poses[frame.name] = pose @ t
        for joint, child in link.children:
            t = np.eye(4)
            t[:3, :3] = axis_rotation(AXES[joint.axis], q.get(joint.name, 0.0))
            t[:3, 3] = joint.origin
            visit(child, pose @ t)

    visit(robot.root, np.eye(4) if base is None else np.asarray(base, dtype=float))
    return poses


def fmt(*values: float) -> str:
    """Space-separated shortest round-trip representation of floats (exact in both exports)."""
    return " ".join(repr(float(v)) for v in values)
