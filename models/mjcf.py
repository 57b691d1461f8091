"""MJCF export of a :class:`~models.description.RobotDescription` inside a scene (for MuJoCo).

Choices that keep MuJoCo equal to the URDF: ``inertiafromgeom="false"`` with an
explicit ``<inertial>`` per body (``pos`` always set), no joint origin rotation, robot geoms
``contype=1 conaffinity=0`` (no self-collision, contacts with the floor and with objects), one
``<position>`` actuator per joint named like the joint, integrator ``implicitfast``.

The scene holds a floor with friction, lights, a camera that tracks the robot (``"track"``) and
a keyframe ``"home"``; the robot carries the ``<contact>`` sensors of its floor reaction
(:func:`floor_sensors`). Extra MJCF snippets (``<body>`` elements of a pushed object, extra
``<sensor>`` children, ...) are inserted verbatim, so later issues can add objects without
touching the robot.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np

from mpcpush.lipm.model import GRAVITY

from .description import AXES, Geom, Link, ModelError, RobotDescription, fmt
from .profile import FOOT_FRAMES

CONES = ("pyramidal", "elliptic")
"""MuJoCo friction cone types."""
OFFSCREEN = (1280, 720)
"""Offscreen framebuffer of the scenes [px]: the largest video frame (width, height)."""
ROOT_JOINT = "root"
"""Name of the MJCF free joint of the root link."""
FLOOR_GEOM = "floor"
"""Name of the floor plane geom."""
TRACK_CAMERA = "track"
"""Name of the camera that follows the robot's COM."""
FLOOR_CONTACT = "floor_contact"
"""Name of the contact sensor of the robot on the floor: every contact of the root link's subtree
with the floor reduced to one net force (found, force, torque, pos: 10 values, world frame; the
torque about the force-weighted centroid ``pos`` of the contact points)."""
FOOT_CONTACT = "floor_contact_{frame}"
"""Name of the contact sensor of the link holding sole frame ``frame`` on the floor (found, net
force: 4 values, world frame)."""


@dataclass(frozen=True)
class SceneOptions:
    """Physics and scene parameters of the generated MJCF.

    Attributes:
        timestep: integration step [s].
        floor_friction: sliding friction coefficient of the floor [-] (MuJoCo takes the larger
            of the two geoms' coefficients, unless one has a higher ``priority``).
        floor_half_size: half side of the floor plane [m].
        gravity: gravity along z [m/s^2] (negative: downwards).
        camera_distance: distance of the tracking camera from the robot [m].
        cone: friction cone, ``"elliptic"`` (default here) or ``"pyramidal"`` (MuJoCo's).
        impratio: ratio of the frictional to the normal constraint impedance [-] (elliptic
            cones only; MuJoCo's default is 1).
        noslip_iterations: iterations of MuJoCo's no-slip post-solver [-] (0: off).

    Why not MuJoCo's defaults: its contacts are soft, and a friction constraint holding a steady
    tangential force ``f`` slides at a speed proportional to ``f`` divided by the friction
    impedance. With the defaults (pyramidal, impratio 1) the standing humanoid's soles creep at
    3.3 mm/s under a 70 N horizontal push on the pelvis (the reaction of a push on an object
    that does not move: 4 cm in a 20 s run), and a 30 kg box held below its Coulomb limit creeps
    as well. An elliptic cone with ``impratio = 100`` (as MuJoCo Menagerie's legged robots use)
    makes friction 100 times stiffer: 0.015 mm/s at 70 N, at no measurable cost per step,
    with the Coulomb limit unchanged. The no-slip solver (``noslip_iterations`` 3) also stops
    the soles but let the 30 kg box creep 2 cm in 20 s and costs ~30 % of ``mj_step``.
    """

    timestep: float = 0.002
    floor_friction: float = 1.0
    floor_half_size: float = 10.0
    gravity: float = -GRAVITY
    camera_distance: float = 3.0
    cone: str = "elliptic"
    impratio: float = 100.0
    noslip_iterations: int = 0

    def __post_init__(self) -> None:
        if not self.timestep > 0.0:
            raise ModelError(f"SceneOptions.timestep={self.timestep!r} s must be positive")
        if not self.floor_friction > 0.0:
            raise ModelError(f"SceneOptions.floor_friction={self.floor_friction!r} must be "
                             "positive")
        if self.cone not in CONES:
            raise ModelError(f"SceneOptions.cone={self.cone!r} must be one of {CONES}")
        if not self.impratio >= 1.0:
            raise ModelError(f"SceneOptions.impratio={self.impratio!r} must be >= 1")
        if isinstance(self.noslip_iterations, bool) or not isinstance(self.noslip_iterations, int) \
                or self.noslip_iterations < 0:
            raise ModelError(f"SceneOptions.noslip_iterations={self.noslip_iterations!r} must be an "
                             "integer >= 0")
        if not self.floor_half_size > 0.0:
            raise ModelError(f"SceneOptions.floor_half_size={self.floor_half_size!r} m must be "
                             "positive")


def _geom(geom: Geom) -> str:
    if geom.kind == "box":
        size = fmt(*(0.5 * s for s in geom.size))
    elif geom.kind == "cylinder":
        size = fmt(geom.size[0], 0.5 * geom.size[1])
    else:
        size = fmt(geom.size[0])
    contact = 'contype="1" conaffinity="0"' if geom.collide else \
        'contype="0" conaffinity="0" group="1"'
    return (f"<geom name={quoteattr(geom.name)} type=\"{geom.kind}\" size=\"{size}\" "
            f"pos=\"{fmt(*geom.pos)}\" rgba=\"{fmt(*geom.rgba)}\" {contact}/>")


def _body(link: Link, pos: Sequence[float], head: str, indent: str, out: list[str]) -> None:
    inertial = link.inertial
    out.append(f"{indent}<body name={quoteattr(link.name)} pos=\"{fmt(*pos)}\">")
    inner = indent + "  "
    if head:
        out.append(inner + head)
    out.append(f"{inner}<inertial pos=\"{fmt(*inertial.com)}\" mass=\"{fmt(inertial.mass)}\" "
               f"diaginertia=\"{fmt(*inertial.inertia)}\"/>")
    out.extend(inner + _geom(g) for g in link.geoms)
    out.extend(f"{inner}<site name={quoteattr(f.name)} pos=\"{fmt(*f.pos)}\" size=\"0.01\" "
               "group=\"3\"/>" for f in link.frames)
    for j, child in link.children:
        head = (f"<joint name={quoteattr(j.name)} type=\"hinge\" axis=\"{fmt(*AXES[j.axis])}\" "
                f"range=\"{fmt(j.lower, j.upper)}\" armature=\"{fmt(j.armature)}\" "
                f"damping=\"{fmt(j.damping)}\"/>")
        _body(child, j.origin, head, inner, out)
    out.append(f"{indent}</body>")


def _actuators(robot: RobotDescription) -> list[str]:
    return [
        f"    <position name={quoteattr(j.name)} joint={quoteattr(j.name)} kp=\"{fmt(j.kp)}\" "
        f"kv=\"{fmt(j.kv)}\" ctrlrange=\"{fmt(j.lower, j.upper)}\" "
        f"forcerange=\"{fmt(-j.effort, j.effort)}\"/>"
        for j in robot.joints()
    ]


def to_mjcf(robot: RobotDescription, base_pos: Sequence[float] | np.ndarray,
            options: SceneOptions | None = None,
            force_sensor_sites: Sequence[str] = (),
            extra_bodies: Sequence[str] = (),
            extra_sensors: Sequence[str] = (),
            extra_assets: Sequence[str] = ()) -> str:
    """The MJCF text of ``robot`` standing on a floor.

    Args:
        robot: the description.
        base_pos: root link position of the start pose and of the ``"home"`` keyframe [m].
        options: physics and scene parameters (defaults if ``None``).
        force_sensor_sites: frames that get ``<force>`` and ``<torque>`` sensors named
            ``<site>_force`` and ``<site>_torque``.
        extra_bodies: MJCF ``<body>`` (or ``<geom>``, ``<light>``...) elements added to the
            worldbody.
        extra_sensors: MJCF sensor elements added to ``<sensor>``.
        extra_assets: MJCF asset elements added to ``<asset>``.
    """
    opt = SceneOptions() if options is None else options
    frames = set(robot.frame_names())
    missing = [s for s in force_sensor_sites if s not in frames]
    if missing:
        raise ModelError(f"force_sensor_sites {missing} are not frames of {robot.name!r}")
    if len(base_pos) != 3:
        raise ModelError(f"base_pos={base_pos!r} must have 3 coordinates [m]")
    home = [robot.home.get(name, 0.0) for name in robot.joint_names()]
    pos, xyaxes = track_camera(opt)
    body: list[str] = []
    axes = " ".join(f"{v:g}" for v in xyaxes)
    camera = f'<camera name="{TRACK_CAMERA}" mode="trackcom" pos="{fmt(*pos)}" xyaxes="{axes}"/>'
    _body(robot.root, [float(v) for v in base_pos], f'<freejoint name="{ROOT_JOINT}"/>\n      ' + camera,
          "    ", body)
    sensors = [s for site in force_sensor_sites for s in (
        f"    <force name={quoteattr(site + '_force')} site={quoteattr(site)}/>",
        f"    <torque name={quoteattr(site + '_torque')} site={quoteattr(site)}/>")]
    sensors += ["    " + s for s in floor_sensors(robot)]
    sensors += ["    " + s for s in extra_sensors]
    key = f'    <key name="home" qpos="{fmt(*base_pos, 1.0, 0.0, 0.0, 0.0, *home)}" ctrl="{fmt(*home)}"/>'
    return scene_mjcf(robot.name, opt, [*body, *("    " + b for b in extra_bodies)],
                      _actuators(robot), sensors, [key], extra_assets)


def floor_sensors(robot: RobotDescription) -> list[str]:
    """The ``<contact>`` sensors of the robot on the floor: :data:`FLOOR_CONTACT` (the whole
    robot) and one :data:`FOOT_CONTACT` per sole frame of :data:`~models.profile.FOOT_FRAMES`
    the robot has (its link's geoms).

    MuJoCo sums the contact forces in C at every step (``reduce="netforce"``), in contact order
    and with the rotation from the contact frames that a loop over ``mj_contactForce`` would
    use, so the plant reads the floor reaction in one slice of ``sensordata``. The floor is
    ``geom1``: the forces are those of the floor on the robot. Sensors do not act on the
    physics.
    """
    data = 'reduce="netforce"'
    out = [f'<contact name="{FLOOR_CONTACT}" geom1="{FLOOR_GEOM}" subtree2={quoteattr(robot.root.name)} '
           f'data="found force torque pos" {data}/>']
    holder = {f.name: link.name for _, link in robot.links() for f in link.frames}
    out += [f'<contact name="{FOOT_CONTACT.format(frame=frame)}" geom1="{FLOOR_GEOM}" '
            f'body2={quoteattr(holder[frame])} data="found force" {data}/>'
            for frame in FOOT_FRAMES if frame in holder]
    return out


def track_camera(options: SceneOptions) -> tuple[tuple[float, float, float], tuple[float, ...]]:
    """Position (in the robot root body) and ``xyaxes`` of the ``"track"`` camera."""
    d = options.camera_distance
    return (0.6 * d, -0.8 * d, 0.3), (0.8, 0.6, 0.0, -0.1, 0.1, 0.99)


def scene_mjcf(model: str, options: SceneOptions, bodies: Sequence[str] = (),
               actuators: Sequence[str] = (), sensors: Sequence[str] = (),
               keys: Sequence[str] = (), extra_assets: Sequence[str] = ()) -> str:
    """The MJCF text of the scene around a robot: compiler, physics options, visual, floor,
    lights, and the given worldbody, actuator, sensor and keyframe lines (indented as written).

    Every robot's scene is this one (:mod:`models.spec` attaches other robots to it).
    """
    opt = options
    out = [
        f"<mujoco model={quoteattr(model)}>",
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option timestep="{fmt(opt.timestep)}" integrator="implicitfast" '
        f'gravity="0 0 {fmt(opt.gravity)}" cone="{opt.cone}" impratio="{fmt(opt.impratio)}" '
        f'noslip_iterations="{opt.noslip_iterations}"/>',
        '  <visual><headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5"/>'
        f'<global offwidth="{OFFSCREEN[0]}" offheight="{OFFSCREEN[1]}"/></visual>',
        "  <asset>",
        '    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" '
        'rgb2="0.3 0.4 0.5" width="512" height="512"/>',
        '    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>',
        *("    " + a for a in extra_assets),
        "  </asset>",
        "  <worldbody>",
        '    <light name="sun" directional="true" pos="0 0 5" dir="0.3 0.2 -1" '
        'diffuse="0.6 0.6 0.6"/>',
        '    <light name="spot" mode="trackcom" pos="0 -2 4" dir="0 0.5 -1" '
        'diffuse="0.4 0.4 0.4"/>',
        f'    <geom name="{FLOOR_GEOM}" type="plane" size="{fmt(opt.floor_half_size)} '
        f'{fmt(opt.floor_half_size)} 0.1" friction="{fmt(opt.floor_friction)} 0.005 0.0001" '
        'material="grid" contype="1" conaffinity="1"/>',
        *bodies,
        "  </worldbody>",
    ]
    if actuators:
        out += ["  <actuator>", *actuators, "  </actuator>"]
    if sensors:
        out += ["  <sensor>", *sensors, "  </sensor>"]
    if keys:
        out += ["  <keyframe>", *keys, "  </keyframe>"]
    out.append("</mujoco>")
    return "\n".join(out) + "\n"
