"""A primitive-geometry humanoid at HRP-2 scale (about 1.54 m, 58 kg), described once.

The robot is written in Python as a :class:`~models.description.RobotDescription` and exported
to URDF (placo / pinocchio) and MJCF (MuJoCo) from that single tree, so the two cannot disagree.
Both texts are generated on load (a few milliseconds) and never written to the package: call
:func:`humanoid_urdf` and :func:`humanoid_mjcf`, or :func:`write_models` when a file path is
needed.

Kinematics (x forward, y left, z up; all joints revolute):

- legs (6 DoF each): ``{side}_hip_yaw`` (z), ``{side}_hip_roll`` (x), ``{side}_hip_pitch`` (y),
  ``{side}_knee`` (y), ``{side}_ankle_pitch`` (y), ``{side}_ankle_roll`` (x); thigh and shank
  0.30 m, ankle 0.105 m above the sole;
- chest (2 DoF): ``chest_yaw`` (z), ``chest_pitch`` (y); the head is part of the chest link;
- arms (5 DoF each): ``{side}_shoulder_pitch`` (y), ``{side}_shoulder_roll`` (x),
  ``{side}_shoulder_yaw`` (z), ``{side}_elbow`` (y), ``{side}_wrist_yaw`` (z); the hand is a
  palm pad at the end of the forearm whose contact face points along the hand's -z axis.

Frames: ``left_foot`` / ``right_foot`` at the sole centre (on the floor plane when standing),
``trunk`` at the waist (root link) origin, ``chest``, ``left_hand`` / ``right_hand`` at the palm
centre. The home pose has bent knees (straight knees are singular for the IK).
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path

import numpy as np

from mpcpush.scenario.types import BUILTIN_SOLE

from .description import (
    Frame,
    Geom,
    Inertial,
    Joint,
    Link,
    ModelError,
    RobotDescription,
    box_inertial,
    cylinder_inertial,
    forward_kinematics,
)
from .mjcf import SceneOptions, to_mjcf
from .profile import FOOT_FRAMES, HAND_FRAMES, TRUNK_FRAME, LinkFrame, ModelSource, RobotProfile, ServoGains
from .urdf import to_urdf

SOLE_LENGTH = BUILTIN_SOLE.length
"""Foot sole length along x [m]."""
SOLE_WIDTH = BUILTIN_SOLE.width
"""Foot sole width along y [m]."""
SOLE_THICKNESS = 0.025
"""Foot sole box height [m]."""
SOLE_OFFSET_X = 0.02
"""Sole centre ahead of the ankle axis [m]."""
ANKLE_HEIGHT = 0.105
"""Ankle axes above the sole [m]."""
THIGH_LENGTH = 0.30
"""Hip pitch to knee [m]."""
SHANK_LENGTH = 0.30
"""Knee to ankle pitch [m]."""
HIP_OFFSET_Y = 0.09
"""Lateral offset of each hip from the waist centre [m] (feet 0.18 m apart at home)."""
HIP_OFFSET_Z = -0.08
"""Hip joints below the waist origin [m]."""

LEG_GAINS = (3000.0, 60.0)
"""Leg position servo (kp [N m/rad], kv [N m s/rad])."""
CHEST_GAINS = (2000.0, 40.0)
"""Chest position servo (kp [N m/rad], kv [N m s/rad])."""
ARM_GAINS = (400.0, 10.0)
"""Arm position servo (kp [N m/rad], kv [N m s/rad])."""

_LEG_EFFORT, _CHEST_EFFORT, _ARM_EFFORT = 300.0, 200.0, 80.0  # [N m]
_ARMATURE = 0.1  # [kg m^2]
_VELOCITY = 6.0  # [rad/s]
_SKIN = (0.75, 0.75, 0.8, 1.0)
_DARK = (0.25, 0.27, 0.32, 1.0)
_ACCENT = (0.85, 0.35, 0.2, 1.0)


def _small_link(name: str, mass: float) -> Inertial:
    return box_inertial(mass, (0.06, 0.06, 0.06))


def _joint(name: str, axis: str, origin: tuple[float, float, float], lower: float,
           upper: float, group: str) -> Joint:
    effort, (kp, kv) = {"leg": (_LEG_EFFORT, LEG_GAINS), "chest": (_CHEST_EFFORT, CHEST_GAINS),
                        "arm": (_ARM_EFFORT, ARM_GAINS)}[group]
    return Joint(name, axis, origin, lower, upper, effort, _VELOCITY, kp, kv,  # type: ignore[arg-type]
                 _ARMATURE)


def _leg(side: str) -> tuple[Joint, Link]:
    s = 1.0 if side == "left" else -1.0
    out, inward = (0.8, 0.4)  # hip roll range away from / towards the other leg [rad]
    roll = (-inward, out) if s > 0 else (-out, inward)
    sole_z = -ANKLE_HEIGHT + 0.5 * SOLE_THICKNESS
    foot = Link(
        f"{side}_foot_link",
        box_inertial(1.4, (SOLE_LENGTH, SOLE_WIDTH, 0.06), com=(SOLE_OFFSET_X, 0.0, -0.07)),
        geoms=(
            Geom(f"{side}_sole", "box", (SOLE_LENGTH, SOLE_WIDTH, SOLE_THICKNESS),
                 (SOLE_OFFSET_X, 0.0, sole_z), _DARK),
            Geom(f"{side}_ankle", "box", (0.09, 0.08, 0.07), (0.0, 0.0, -0.045), _SKIN, False),
        ),
        frames=(Frame(f"{side}_foot", (SOLE_OFFSET_X, 0.0, -ANKLE_HEIGHT)),),
    )
    ankle = Link(f"{side}_ankle_link", _small_link(side, 0.4),
                 children=((_joint(f"{side}_ankle_roll", "x", (0, 0, 0), -0.6, 0.6, "leg"),
                            foot),))
    shank = Link(
        f"{side}_shank",
        cylinder_inertial(3.0, 0.05, SHANK_LENGTH, com=(0.0, 0.0, -0.13)),
        geoms=(Geom(f"{side}_shank_geom", "cylinder", (0.05, SHANK_LENGTH - 0.04, 0.0),
                    (0.0, 0.0, -0.5 * SHANK_LENGTH), _SKIN),),
        children=((_joint(f"{side}_ankle_pitch", "y", (0, 0, -SHANK_LENGTH), -1.2, 0.8, "leg"),
                   ankle),),
    )
    thigh = Link(
        f"{side}_thigh",
        cylinder_inertial(5.5, 0.06, THIGH_LENGTH, com=(0.0, 0.0, -0.12)),
        geoms=(Geom(f"{side}_thigh_geom", "cylinder", (0.06, THIGH_LENGTH - 0.04, 0.0),
                    (0.0, 0.0, -0.5 * THIGH_LENGTH), _SKIN),
               Geom(f"{side}_knee_geom", "sphere", (0.055, 0.0, 0.0),
                    (0.0, 0.0, -THIGH_LENGTH), _ACCENT, False)),
        children=((_joint(f"{side}_knee", "y", (0, 0, -THIGH_LENGTH), 0.0, 2.4, "leg"), shank),),
    )
    hip_roll = Link(f"{side}_hip_roll_link", _small_link(side, 0.8),
                    geoms=(Geom(f"{side}_hip_geom", "sphere", (0.065, 0.0, 0.0), (0, 0, 0),
                                _ACCENT, False),),
                    children=((_joint(f"{side}_hip_pitch", "y", (0, 0, 0), -2.0, 0.7, "leg"),
                               thigh),))
    hip_yaw = Link(f"{side}_hip_yaw_link", _small_link(side, 0.8),
                   children=((_joint(f"{side}_hip_roll", "x", (0, 0, 0), *roll, "leg"),
                              hip_roll),))
    return (_joint(f"{side}_hip_yaw", "z", (0.0, s * HIP_OFFSET_Y, HIP_OFFSET_Z), -0.8, 0.8,
                   "leg"), hip_yaw)


def _arm(side: str) -> tuple[Joint, Link]:
    s = 1.0 if side == "left" else -1.0
    roll = (-0.3, 1.6) if s > 0 else (-1.6, 0.3)
    hand = Link(
        f"{side}_hand_link",
        box_inertial(0.5, (0.09, 0.09, 0.05), com=(0.0, 0.0, -0.04)),
        geoms=(Geom(f"{side}_palm", "box", (0.09, 0.09, 0.04), (0.0, 0.0, -0.04), _DARK),),
        frames=(Frame(f"{side}_hand", (0.0, 0.0, -0.04)),),
    )
    forearm = Link(
        f"{side}_forearm",
        cylinder_inertial(1.2, 0.04, 0.22, com=(0.0, 0.0, -0.10)),
        geoms=(Geom(f"{side}_forearm_geom", "cylinder", (0.04, 0.20, 0.0), (0.0, 0.0, -0.11),
                    _SKIN, False),),
        children=((_joint(f"{side}_wrist_yaw", "z", (0, 0, -0.22), -1.5, 1.5, "arm"), hand),),
    )
    upper_arm = Link(
        f"{side}_upper_arm",
        cylinder_inertial(1.8, 0.045, 0.25, com=(0.0, 0.0, -0.11)),
        geoms=(Geom(f"{side}_upper_arm_geom", "cylinder", (0.045, 0.23, 0.0),
                    (0.0, 0.0, -0.125), _SKIN, False),
               Geom(f"{side}_elbow_geom", "sphere", (0.045, 0.0, 0.0), (0.0, 0.0, -0.25),
                    _ACCENT, False)),
        children=((_joint(f"{side}_elbow", "y", (0, 0, -0.25), -2.5, 0.0, "arm"), forearm),),
    )
    roll_link = Link(f"{side}_shoulder_roll_link", _small_link(side, 0.6),
                     children=((_joint(f"{side}_shoulder_yaw", "z", (0, 0, 0), -1.5, 1.5, "arm"),
                                upper_arm),))
    pitch_link = Link(f"{side}_shoulder_pitch_link", _small_link(side, 0.6),
                      geoms=(Geom(f"{side}_shoulder_geom", "sphere", (0.06, 0.0, 0.0),
                                  (0, 0, 0), _ACCENT, False),),
                      children=((_joint(f"{side}_shoulder_roll", "x", (0, 0, 0), *roll, "arm"),
                                 roll_link),))
    return (_joint(f"{side}_shoulder_pitch", "y", (0.0, s * 0.20, 0.32), -3.0, 1.0, "arm"),
            pitch_link)


@lru_cache(maxsize=1)
def humanoid_description() -> RobotDescription:
    """The humanoid tree (cached; immutable)."""
    chest = Link(
        "chest",
        box_inertial(15.5, (0.22, 0.30, 0.50), com=(0.0, 0.0, 0.24)),
        geoms=(Geom("torso", "box", (0.22, 0.30, 0.38), (0.0, 0.0, 0.19), _SKIN),
               Geom("head", "sphere", (0.11, 0.0, 0.0), (0.0, 0.0, 0.53), _SKIN)),
        frames=(Frame("chest_frame", (0.0, 0.0, 0.0)),),
        children=(_arm("left"), _arm("right")),
    )
    chest_yaw = Link("chest_yaw_link", _small_link("chest", 1.0),
                     children=((_joint("chest_pitch", "y", (0, 0, 0.05), -0.2, 1.0, "chest"),
                                chest),))
    waist = Link(
        "waist",
        box_inertial(8.3, (0.18, 0.26, 0.14)),
        geoms=(Geom("waist_geom", "box", (0.18, 0.26, 0.14), (0, 0, 0), _DARK),),
        frames=(Frame(TRUNK_FRAME, (0.0, 0.0, 0.0)),),
        children=(_leg("left"), _leg("right"),
                  (_joint("chest_yaw", "z", (0, 0, 0.07), -0.8, 0.8, "chest"), chest_yaw)),
    )
    home: dict[str, float] = {}
    for side, s in (("left", 1.0), ("right", -1.0)):
        home |= {f"{side}_hip_pitch": -0.4, f"{side}_knee": 0.8, f"{side}_ankle_pitch": -0.4,
                 f"{side}_shoulder_pitch": 0.1, f"{side}_shoulder_roll": 0.1 * s,
                 f"{side}_elbow": -0.4}
    return RobotDescription("mpcpush_humanoid", waist, home)


def home_base_position() -> np.ndarray:
    """Waist position [m] of the home pose with both soles on the floor plane z = 0."""
    poses = forward_kinematics(humanoid_description(), humanoid_description().home)
    sole_z = min(poses[f][2, 3] for f in FOOT_FRAMES)
    return np.array([0.0, 0.0, -sole_z])


@lru_cache(maxsize=1)
def humanoid_profile() -> RobotProfile:
    """The built-in humanoid as a :class:`~models.profile.RobotProfile`, read off its tree.

    Frames are the tree's (sole centres, palm centres, waist); the sole box is
    ``SOLE_LENGTH`` x ``SOLE_WIDTH`` x ``SOLE_THICKNESS``, the palm pad the ``left_palm`` geom;
    servo gains are ``LEG_GAINS``, ``CHEST_GAINS`` and ``ARM_GAINS`` with the joints' own
    effort limits and armature. Walking, pushing and fall limits are the profile defaults
    (they are this robot's), the COM range and step limit are derived from its legs.
    """
    tree = humanoid_description()
    frames = {f.name: LinkFrame(link.name, f.pos) for _, link in tree.links() for f in link.frames}
    palm = next(g for _, link in tree.links() for g in link.geoms if g.name == "left_palm")
    legs = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
    arms = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw")
    limbs = {f"{side}_{limb}": tuple(f"{side}_{j}" for j in joints) for side in ("left", "right")
             for limb, joints in (("leg", legs), ("arm", arms))}
    limbs["chest"] = ("chest_yaw", "chest_pitch")
    gains = {group: ServoGains(kp, kv, _ARMATURE) for group, (kp, kv) in
             (("legs", LEG_GAINS), ("arms", ARM_GAINS), ("chest", CHEST_GAINS))}
    return RobotProfile(
        name="builtin", model=ModelSource("builtin"), limbs=limbs,
        frames={n: frames[n] for n in (TRUNK_FRAME, *FOOT_FRAMES, *HAND_FRAMES)},
        sole=(SOLE_LENGTH, SOLE_WIDTH, SOLE_THICKNESS), palm=palm.size, home=dict(tree.home),
        gains=gains | {"other": gains["arms"]},
        summary="the built-in primitive-geometry humanoid (HRP-2 scale, 1.54 m, 58 kg, 24 DoF)")


def humanoid_urdf() -> str:
    """URDF text of the humanoid (no free flyer: placo and pinocchio add it)."""
    return to_urdf(humanoid_description())


def humanoid_mjcf(options: SceneOptions | None = None, extra_bodies: Sequence[str] = (),
                  extra_sensors: Sequence[str] = (), extra_assets: Sequence[str] = ()) -> str:
    """MJCF text of the scene: floor, lights, tracking camera, the humanoid at home.

    Args:
        options: physics and scene parameters (:class:`SceneOptions` defaults if ``None``).
        extra_bodies: MJCF elements added to the worldbody (e.g. the pushed object).
        extra_sensors: MJCF sensor elements.
        extra_assets: MJCF asset elements.
    """
    return to_mjcf(humanoid_description(), home_base_position(), options,
                   force_sensor_sites=HAND_FRAMES, extra_bodies=extra_bodies,
                   extra_sensors=extra_sensors, extra_assets=extra_assets)


def write_models(directory: str | Path | None = None) -> tuple[Path, Path]:
    """Write ``humanoid.urdf`` and ``humanoid.xml`` into ``directory`` (a new temp dir if None).

    Returns:
        The URDF and MJCF paths.
    """
    path = Path(tempfile.mkdtemp(prefix="mpcpush_model_")) if directory is None else \
        Path(directory)
    if not path.is_dir():
        raise ModelError(f"write_models: directory {str(path)!r} does not exist")
    urdf, mjcf = path / "humanoid.urdf", path / "humanoid.xml"
    urdf.write_text(humanoid_urdf())
    mjcf.write_text(humanoid_mjcf())
    return urdf, mjcf
