"""The MuJoCo model of a robot profile, built with ``mujoco.MjSpec``, and its scene.

From the profile's URDF (or MJCF), :func:`robot_spec` makes the robot mpcpush simulates:

- a free joint ``root`` on the root body (without it MuJoCo welds a URDF root to the world);
- every URDF link a body (``fusestatic`` off, so the frames' links exist), masses and inertias
  from the URDF only (``inertiafromgeom`` off: the same numbers pinocchio reads);
- the URDF's visual geoms kept for display, its collision geoms removed, no self-collision;
- the canonical frames (``trunk``, ``left_foot``, ... :mod:`models.profile`) as sites, a sole
  box (``left_sole``/``right_sole``) under each foot frame and a palm pad (``left_palm``/
  ``right_palm``) on each hand frame, the only robot geoms that touch anything
  (``contype=1 conaffinity=0``, as the built-in robot's);
- one position actuator per revolute joint, named like it, with the profile's gains, force
  limits, armature, damping and dry friction; ``<force>``/``<torque>`` sensors at the hand
  sites (``left_hand_force``, ...).

:func:`scene_spec` puts any robot (the built-in one included) in the same scene: floor, lights,
physics options and the tracking camera of :func:`models.mjcf.scene_mjcf`, an optional object
(anything with an ``mjcf()`` method returning a ``<body>`` element), and a ``"home"`` keyframe
with the soles on the floor. The built-in robot's scene is its generated MJCF, unchanged.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Protocol

import mujoco
import numpy as np

from .humanoid import humanoid_mjcf
from .mjcf import ROOT_JOINT, TRACK_CAMERA, SceneOptions, scene_mjcf, track_camera
from .profile import FOOT_FRAMES, HAND_FRAMES, LinkFrame, ProfileError, RobotProfile
from .source import check_mjcf_files, resolve, urdf_info, urdf_text

SOLE_GEOMS = ("left_sole", "right_sole")
PALM_GEOMS = ("left_palm", "right_palm")
_PAD_RGBA = (0.25, 0.27, 0.32, 1.0)
_COMPILER = ('<mujoco><compiler strippath="false" fusestatic="false" discardvisual="false" '
             'inertiafromgeom="false" angle="radian"/></mujoco>')


class SceneObject(Protocol):
    """An object placed in the scene: ``mjcf()`` returns its ``<body>`` element."""

    def mjcf(self) -> str:
        """The object's ``<body>`` element (MJCF text)."""


def rpy_quat(rpy: Sequence[float]) -> np.ndarray:
    """Quaternion (w, x, y, z) of URDF roll-pitch-yaw angles [rad] (R = Rz(y) Ry(p) Rx(r))."""
    out = np.zeros(4)
    mujoco.mju_euler2Quat(out, np.asarray(rpy, dtype=float), "XYZ")
    return out


def _frame_pose(frame: LinkFrame) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(frame.xyz, dtype=float), rpy_quat(frame.rpy)


def _offset(pos: np.ndarray, quat: np.ndarray, local: Sequence[float]) -> np.ndarray:
    """``pos + R(quat) local``: a point given in a frame, in the frame's parent [m]."""
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(local, dtype=float), quat)
    return pos + out


_GEOM_TAG = re.compile(r"<(?:visual|collision)\b[^>]*>")
_NAME = re.compile(r"""\sname\s*=\s*("[^"]*"|'[^']*')""")


def unique_geom_names(text: str) -> str:
    """The URDF ``text`` with the ``name`` of every ``<visual>`` or ``<collision>`` element that
    repeats an earlier one's removed: MuJoCo makes such a geom unnamed anyway, but prints a
    ``WARNING: Geom with duplicate name`` line on stderr for each (a visual and a collision of
    one link often share their name)."""
    seen: set[str] = set()

    def tag(m: re.Match[str]) -> str:
        name = _NAME.search(m.group(0))
        if name is None:
            return m.group(0)
        if name.group(1) in seen:
            return m.group(0)[:name.start()] + m.group(0)[name.end():]
        seen.add(name.group(1))
        return m.group(0)

    return _GEOM_TAG.sub(tag, text)


def _parse(profile: RobotProfile) -> mujoco.MjSpec:
    if profile.model.mjcf:
        urdf_text(profile)  # the names are checked against the URDF placo loads
        path = resolve(profile.model.mjcf, profile, "model.mjcf")
        check_mjcf_files(path)  # kind, size, UTF-8, no DTD; included and asset files regular
        try:
            return mujoco.MjSpec.from_file(str(path))
        except ValueError as exc:
            raise ProfileError("model.mjcf", profile.model.mjcf, f"MuJoCo cannot load it: {exc}") from None
    text = unique_geom_names(urdf_text(profile))
    start = text.index(">", text.index("<robot")) + 1
    try:
        return mujoco.MjSpec.from_string(text[:start] + _COMPILER + text[start:])
    except ValueError as exc:
        raise ProfileError("model.urdf", profile.model.urdf, f"MuJoCo cannot load it: {exc}") from None


def robot_spec(profile: RobotProfile) -> mujoco.MjSpec:
    """The robot of ``profile`` (a URDF robot) ready to simulate (see the module docstring)."""
    if profile.model.kind == "builtin":
        raise ProfileError("model", "builtin", "the built-in robot has its own MJCF (scene_spec)")
    spec = _parse(profile)
    root = spec.worldbody.first_body()
    if root is None:
        key = "model.mjcf" if profile.model.mjcf else "model.urdf"
        raise ProfileError(key, profile.model.mjcf or profile.model.urdf, "MuJoCo finds no body in it: "
                           "not a robot model")
    free = [j for j in root.joints if j.type == mujoco.mjtJoint.mjJNT_FREE]
    if free:
        free[0].name = ROOT_JOINT
    else:
        root.add_freejoint(name=ROOT_JOINT)
    _contacts(spec, profile)
    _servos(spec, profile)
    sensors = ((mujoco.mjtSensor.mjSENS_FORCE, "force"), (mujoco.mjtSensor.mjSENS_TORQUE, "torque"))
    for site in HAND_FRAMES:
        for kind, suffix in sensors:
            spec.add_sensor(name=f"{site}_{suffix}", type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE,
                            objname=site)
    return spec


def _contacts(spec: mujoco.MjSpec, profile: RobotProfile) -> None:
    """Visual geoms kept, collision geoms removed, frames as sites, sole boxes, palm pads."""
    for body in spec.bodies:
        geoms = list(body.geoms)
        visual = [g for g in geoms if g.contype == 0 and g.conaffinity == 0]
        for g in geoms:
            if g in visual:
                continue
            if visual:
                spec.delete(g)
            else:  # a link drawn by its collision geoms only: keep them, as visuals
                g.contype, g.conaffinity, g.group = 0, 0, 1
    for g in spec.geoms:  # the names of the contact geoms added below are reserved
        if g.name in SOLE_GEOMS + PALM_GEOMS:
            g.name = ""
    used = {g.meshname for g in spec.geoms if g.type == mujoco.mjtGeom.mjGEOM_MESH}
    for mesh in list(spec.meshes):
        if mesh.name not in used:
            spec.delete(mesh)
    for name, where in profile.frames.items():
        pos, quat = _frame_pose(where)
        spec.body(where.link).add_site(name=name, pos=pos, quat=quat, size=[0.01, 0, 0], group=3)
    length, width, thickness = profile.sole
    for geom, frame in zip(SOLE_GEOMS, FOOT_FRAMES, strict=True):
        pos, quat = _frame_pose(profile.frames[frame])
        spec.body(profile.frames[frame].link).add_geom(
            name=geom, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.5 * length, 0.5 * width, 0.5 * thickness],
            pos=_offset(pos, quat, (0.0, 0.0, 0.5 * thickness)), quat=quat, rgba=_PAD_RGBA,
            contype=1, conaffinity=0)
    for geom, frame in zip(PALM_GEOMS, HAND_FRAMES, strict=True):
        pos, quat = _frame_pose(profile.frames[frame])
        spec.body(profile.frames[frame].link).add_geom(
            name=geom, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.5 * s for s in profile.palm],
            pos=pos, quat=quat, rgba=_PAD_RGBA, contype=1, conaffinity=0)


def _servos(spec: mujoco.MjSpec, profile: RobotProfile) -> None:
    """Joint parameters and one position actuator per hinge, from the profile's gains."""
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    efforts = {}
    if not profile.model.mjcf:
        efforts = {n: j.effort for n, j in urdf_info(urdf_text(profile)).joints.items()}
    for joint in spec.joints:
        if joint.type != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        servo = profile.servo(joint.name)
        joint.armature = servo.armature
        try:
            joint.damping = servo.damping
        except TypeError:  # MuJoCo 4 takes a 3-vector whose first entry is the linear damping
            joint.damping = [servo.damping, 0.0, 0.0]
        joint.frictionloss = servo.frictionloss
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        effort = servo.effort if servo.effort is not None else efforts.get(joint.name)
        if effort is None:
            raise ProfileError(f"gains.{profile.group_of(joint.name)}.effort", None,
                               f"joint {joint.name!r} has no effort limit in the model: state one [N m]")
        act = spec.add_actuator(name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=servo.kp, kv=servo.kv)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-effort, effort]
        if joint.limited != mujoco.mjtLimited.mjLIMITED_FALSE and joint.range[0] < joint.range[1]:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = list(joint.range)


def home_qpos(model: mujoco.MjModel, profile: RobotProfile) -> np.ndarray:
    """``qpos`` of the home posture of a compiled robot: joints at ``profile.home``, root upright
    above the origin with the lower sole on the floor plane ``z = 0``."""
    data = mujoco.MjData(model)
    qpos = model.qpos0.copy()
    for name, value in profile.home.items():
        qpos[model.joint(name).qposadr[0]] = value
    adr = int(model.joint(ROOT_JOINT).qposadr[0])
    qpos[adr:adr + 7] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    sole_z = min(float(data.site(f).xpos[2]) for f in FOOT_FRAMES)
    qpos[adr + 2] = -sole_z
    return qpos


def scene_spec(profile: RobotProfile, obj: SceneObject | None = None,
               options: SceneOptions | None = None) -> mujoco.MjSpec:
    """The robot of ``profile`` on the floor, with ``obj`` in front of it, and a ``"home"`` key.

    The built-in robot's scene is exactly :func:`models.humanoid.humanoid_mjcf`'s. Other robots
    get the same scene (:func:`models.mjcf.scene_mjcf`: its physics options, visual settings,
    floor, lights and tracking camera). Compile the returned spec (``spec.compile()``): its XML
    export (``to_xml``) rounds numbers.
    """
    opt = SceneOptions() if options is None else options
    bodies = [obj.mjcf()] if obj is not None else []
    if profile.model.kind == "builtin":
        return mujoco.MjSpec.from_string(humanoid_mjcf(opt, extra_bodies=bodies))
    spec = robot_spec(profile)
    kinematic = _kinematic_copy(spec).compile()
    home = home_qpos(kinematic, profile)
    ctrl = [home[kinematic.jnt_qposadr[kinematic.actuator_trnid[a, 0]]] for a in range(kinematic.nu)]
    root = spec.worldbody.first_body()
    root.pos = home[0:3]
    pos, xyaxes = track_camera(opt)
    camera = root.add_camera(name=TRACK_CAMERA, mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM, pos=pos)
    camera.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    camera.alt.xyaxes = xyaxes
    world = mujoco.MjSpec.from_string(scene_mjcf(profile.name, opt))
    spec.modelname = world.modelname
    spec.option, spec.visual = world.option, world.visual
    parts = [world] + [mujoco.MjSpec.from_string(f"<mujoco><worldbody>{b}</worldbody></mujoco>")
                       for b in bodies]
    qpos = list(home)
    for k, part in enumerate(parts):
        qpos += part.compile().qpos0.tolist()
        # MuJoCo warns (and writes MUJOCO_LOG.TXT) on an empty prefix: attach under a prefix
        # and take it off the attached names again (they are the scene's and the object's)
        spec.attach(part, frame=spec.worldbody.add_frame(), prefix=f"{_PREFIX}{k}:")
    _strip_prefix(spec)
    spec.add_key(name="home", qpos=qpos, ctrl=ctrl)
    return spec


_PREFIX = "mpcpush-scene"


def _strip_prefix(spec: mujoco.MjSpec) -> None:
    """Remove the attach prefixes from element names and from the references to them."""
    pattern = re.compile(rf"^{_PREFIX}\d+:")

    def strip(name: str) -> str:
        return pattern.sub("", name)

    for kind in ("bodies", "joints", "geoms", "sites", "cameras", "lights", "materials", "textures",
                 "meshes", "frames", "sensors", "actuators"):
        for element in getattr(spec, kind):
            element.name = strip(element.name)
    for geom in spec.geoms:
        geom.material, geom.meshname = strip(geom.material), strip(geom.meshname)
    for material in spec.materials:
        material.textures = [strip(t) for t in material.textures]


def _kinematic_copy(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    """A copy without meshes (fast to compile) for forward kinematics."""
    copy = spec.copy()
    for geom in list(copy.geoms):
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH:
            copy.delete(geom)
    for mesh in list(copy.meshes):
        copy.delete(mesh)
    return copy

