"""A robot profile: everything mpcpush needs to know about a humanoid, loadable from TOML.

The kinematic and inertial model comes from a source (the built-in generator, a URDF with its
meshes, optionally an MJCF for MuJoCo); the profile says how to use it: which joints are legs,
arms and chest, where the soles, palms and trunk are (the canonical frames ``left_foot``,
``right_foot``, ``left_hand``, ``right_hand``, ``trunk`` that placo and the simulation use for
every robot), the home posture, the joint servos, and the walking, pushing and fall limits.

A TOML file holds one profile (keys below; units SI, angles in radians)::

    name = "g1"                              # default: the file name without .toml
    summary = "Unitree G1, 29 DoF"
    [model]
    urdf = "package://example-robot-data/robots/g1_description/urdf/g1_29dof_rev_1_0.urdf"
    # mjcf = "g1.xml"                        # optional: MuJoCo model instead of the URDF's
    # packages = { my_robot = "." }          # optional: package:// roots (relative to the file)
    [joints]                                 # legs hip to ankle; every other joint is "other"
    left_leg = [...]; right_leg = [...]; left_arm = [...]; right_arm = [...]; chest = [...]
    [frames.left_foot]                       # also right_foot, left_hand, right_hand, trunk
    link = "left_ankle_roll_link"; xyz = [0.035, 0.0, -0.035]; rpy = [0.0, 0.0, 0.0]
    [soles]                                  # sole box under each foot frame
    length = 0.2; width = 0.075; thickness = 0.01
    [palms]                                  # contact pad of each hand frame
    size = [0.05, 0.05, 0.02]
    [home]                                   # joint angles of the start posture (others 0)
    left_knee_joint = 0.6
    [gains.legs]                             # also arms, chest, other
    kp = 1200.0; kv = 30.0; armature = 0.02
    [com] / [walk] / [push] / [fall]         # optional limits (see the dataclasses)

A bad key or value raises :class:`ProfileError` naming it (``g1.toml: soles.length=-1: ...``).
Names of joints and links are checked against the model when it is built
(:mod:`models.urdf_model`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from mpcpush.errors import ScenarioError
from mpcpush.input_files import MAX_TEXT_BYTES, parse_toml, read_text

Vec3 = tuple[float, float, float]
Group = Literal["legs", "arms", "chest", "other"]

TRUNK_FRAME = "trunk"
"""Canonical frame of the trunk (placo's ``HumanoidRobot`` needs it)."""
FOOT_FRAMES = ("left_foot", "right_foot")
"""Canonical sole frames: at the sole centre, on the floor plane when standing, z up."""
HAND_FRAMES = ("left_hand", "right_hand")
"""Canonical palm frames: at the palm pad centre; the contact face points along -z. Oriented
like the world (x forward, z up) when the arm hangs straight down, so that the pushing pose
(palm facing forward) has x up and y to the left."""
FRAMES = (TRUNK_FRAME, *FOOT_FRAMES, *HAND_FRAMES)
GROUPS: tuple[Group, ...] = ("legs", "arms", "chest", "other")
LIMBS = ("left_leg", "right_leg", "left_arm", "right_arm", "chest")


MAXIMUM = {"m": 3.0, "s": 10.0, "kg": 1000.0, "N": 5000.0, "rad": 2.0 * math.pi,
           "N m/rad": 1e6, "N m s/rad": 1e5, "kg m^2": 100.0, "N m": 1e5}
"""The largest number of each unit a profile may state: lengths of a robot of at most 3 m
(``limits.com_height``), step times of 10 s, the object mass and the forces of
``mpcpush.scenario.limits`` (1000 kg, 5000 N), angles of one turn, servo gains, armatures and torques
far beyond any humanoid's (a stiffer servo is not simulated stably at the 2 ms step)."""


class ProfileError(ScenarioError):
    """A bad robot profile key or value (the message names the TOML key and the file)."""


@dataclass(frozen=True)
class ModelSource:
    """Where the model comes from.

    Attributes:
        kind: ``"builtin"`` (the generated humanoid, :mod:`models.humanoid`) or ``"urdf"``.
        urdf: URDF path or ``package://NAME/...`` URI (``"urdf"`` kind).
        mjcf: optional MJCF path for MuJoCo (otherwise MuJoCo converts the URDF).
        packages: ``package://`` roots by package name (directories).
        base: directory relative paths are resolved from (the TOML file's).
    """

    kind: Literal["builtin", "urdf"]
    urdf: str = ""
    mjcf: str = ""
    packages: Mapping[str, str] = field(default_factory=dict)
    base: str = "."


@dataclass(frozen=True)
class LinkFrame:
    """A frame rigidly attached to a model link.

    Attributes:
        link: URDF link (MuJoCo body) name.
        xyz: origin in the link frame [m].
        rpy: roll, pitch, yaw of the frame axes in the link frame (URDF convention) [rad].
    """

    link: str
    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ServoGains:
    """Position servo and joint parameters of one joint group (MuJoCo actuators and joints).

    Attributes:
        kp: stiffness [N m/rad]. kv: damping of the servo [N m s/rad].
        armature: rotor inertia on each joint [kg m^2].
        damping: passive viscous damping [N m s/rad]. frictionloss: dry friction [N m].
        effort: actuator force limit [N m]; ``None``: the URDF joint effort.
    """

    kp: float
    kv: float
    armature: float = 0.0
    damping: float = 0.0
    frictionloss: float = 0.0
    effort: float | None = None


@dataclass(frozen=True)
class ComLimits:
    """COM heights above the soles [m].

    Attributes:
        height: walking and pushing COM height; ``None``: the home posture's.
        min_height: lowest admissible; ``None``: derived from the leg reach.
        max_height: highest admissible; ``None``: derived from the leg reach.
    """

    height: float | None = None
    min_height: float | None = None
    max_height: float | None = None


@dataclass(frozen=True)
class WalkLimits:
    """Default gait of a generated walk and step limits.

    Attributes:
        step_length: default step length [m]. step_height: swing apex [m].
        single_support: [s]. double_support: [s].
        max_step_length: longest step [m]; ``None``: derived from the leg reach.
    """

    step_length: float = 0.17
    step_height: float = 0.05
    single_support: float = 0.7
    double_support: float = 0.3
    max_step_length: float | None = None


@dataclass(frozen=True)
class PushLimits:
    """Pushing defaults scaled to the robot.

    Attributes:
        hand_height: palm centre height while pushing [m].
        hand_y: lateral offset of each palm from the feet's middle [m].
        distance: object's near face ahead of the sole centres at the start [m].
        object_mass: default pushed mass [kg].
        object_width: box extent along y [m]. object_height: box extent along z [m].
        desired_force: desired pushing force ``f_xd`` of the arm impedance (eq 3) [N].
        max_push: cap of the hand travel in one pushing phase [m].
        step_time: duration of one step of a stepping phase [s], of which
            ``step_double_support`` [s] in double support.
        arm_reach: shoulder to palm centre, arm stretched [m]; ``None``: the length of the
            arm chain at zero angles (sum of the joint-to-joint distances, an upper bound).
        steer_hand_y: the palms' lateral offset while steering the object (``--goal``,
            ``--path``; docs/steering.md): a longer lever for the hand-force difference [m];
            ``None``: ``hand_y``.
    """

    hand_height: float = 0.95
    hand_y: float = 0.2
    distance: float = 0.28
    object_mass: float = 5.0
    object_width: float = 0.7
    object_height: float = 1.0
    desired_force: float = 70.0
    max_push: float = 0.17
    step_time: float = 0.8
    step_double_support: float = 0.2
    arm_reach: float | None = None
    steer_hand_y: float | None = None


@dataclass(frozen=True)
class FallLimits:
    """Beyond these the robot has fallen (a TOML file must state ``min_base_height``).

    Attributes:
        min_base_height: lowest root body height [m]. max_tilt: root z axis from vertical [rad].
    """

    min_base_height: float = 0.45
    max_tilt: float = 0.7


@dataclass(frozen=True)
class RobotProfile:
    """A humanoid as mpcpush uses it (see the module docstring for the TOML keys).

    Attributes:
        name: robot name. summary: one line. model: where the model comes from.
        limbs: joint names per limb (``left_leg`` ... ``chest``), legs ordered hip to ankle.
        frames: canonical frame name -> :class:`LinkFrame`.
        sole: sole box (length x, width y, thickness z) [m] under each foot frame.
        palm: palm pad box (x, y, z) [m] centred on each hand frame.
        home: joint angles of the start posture [rad] (missing joints: 0; knees bent).
        gains: servo parameters per group (``legs``, ``arms``, ``chest``, ``other``).
        com, walk, push, fall: limits (see their classes).
    """

    name: str
    model: ModelSource
    limbs: Mapping[str, tuple[str, ...]]
    frames: Mapping[str, LinkFrame]
    sole: Vec3
    palm: Vec3
    home: Mapping[str, float]
    gains: Mapping[str, ServoGains]
    summary: str = ""
    com: ComLimits = field(default_factory=ComLimits)
    walk: WalkLimits = field(default_factory=WalkLimits)
    push: PushLimits = field(default_factory=PushLimits)
    fall: FallLimits = field(default_factory=FallLimits)

    def group_of(self, joint: str) -> Group:
        """The gains group of ``joint``: ``legs``, ``arms``, ``chest`` or ``other``."""
        for limb, names in self.limbs.items():
            if joint in names:
                return "legs" if limb.endswith("leg") else "arms" if limb.endswith("arm") else "chest"
        return "other"

    def servo(self, joint: str) -> ServoGains:
        """Servo parameters of ``joint``."""
        return self.gains[self.group_of(joint)]

    @property
    def sole_length(self) -> float:
        """Sole extent along the foot frame x [m]."""
        return self.sole[0]

    @property
    def sole_width(self) -> float:
        """Sole extent along the foot frame y [m]."""
        return self.sole[1]

    @property
    def palm_reach(self) -> float:
        """Distance from the hand frame to the pad's contact face [m]."""
        return 0.5 * self.palm[2]


# --- parsing -------------------------------------------------------------------------------

class _Reader:
    """Typed access to a TOML table; errors name ``where`` + the dotted key."""

    def __init__(self, table: Mapping[str, Any], key: str, where: str) -> None:
        if not isinstance(table, Mapping):
            raise ProfileError(f"{where}{key}", table, "expected a table")
        self.table, self.key, self.where = table, key, where

    def name(self, sub: str) -> str:
        return f"{self.where}{self.key}{'.' if self.key else ''}{sub}"

    def keys(self, allowed: Sequence[str]) -> None:
        unknown = sorted(set(self.table) - set(allowed))
        if unknown:
            raise ProfileError(self.name(unknown[0]), self.table[unknown[0]],
                               f"unknown key (expected one of {', '.join(allowed)})")

    def sub(self, sub: str, required: bool = False) -> _Reader:
        if sub not in self.table:
            if required:
                raise ProfileError(self.name(sub), None, "missing table")
            return _Reader({}, f"{self.key}.{sub}" if self.key else sub, self.where)
        return _Reader(self.table[sub], f"{self.key}.{sub}" if self.key else sub, self.where)

    def number(self, sub: str, default: float | None = None, minimum: float = 0.0,
               strict: bool = True, unit: str = "") -> float:
        value = self.table.get(sub, default)
        if value is None:
            raise ProfileError(self.name(sub), None, f"missing number{' [' + unit + ']' if unit else ''}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ProfileError(self.name(sub), value, "expected a finite number")
        if value < minimum or (strict and value == minimum):
            raise ProfileError(self.name(sub), value,
                               f"must be {'>' if strict else '>='} {minimum:g}{' ' + unit if unit else ''}")
        most = MAXIMUM.get(unit, math.inf)
        if value > most:
            raise ProfileError(self.name(sub), value, f"must be <= {most:g} {unit} (a robot of "
                               "at most 3 m; models.profile.MAXIMUM)")
        return float(value)

    def optional(self, sub: str, unit: str = "") -> float | None:
        return self.number(sub, unit=unit) if sub in self.table else None

    def string(self, sub: str, default: str | None = None) -> str:
        value = self.table.get(sub, default)
        if not isinstance(value, str) or not value:
            raise ProfileError(self.name(sub), value, "expected a non-empty string")
        _printable(self.name(sub), value)
        return value

    def vec3(self, sub: str, default: Vec3 | None = None, positive: bool = False) -> Vec3:
        value = self.table.get(sub, default)
        if (not isinstance(value, Sequence) or isinstance(value, str) or len(value) != 3
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and math.isfinite(v) for v in value)):
            raise ProfileError(self.name(sub), value, "expected [x, y, z], three finite numbers")
        if positive and (min(value) <= 0.0 or max(value) > MAXIMUM["m"]):
            raise ProfileError(self.name(sub), value, f"sizes must be > 0 and <= {MAXIMUM['m']:g} m")
        return (float(value[0]), float(value[1]), float(value[2]))

    def names(self, sub: str, required: bool = True) -> tuple[str, ...]:
        value = self.table.get(sub, [] if not required else None)
        if (not isinstance(value, Sequence) or isinstance(value, str)
                or not all(isinstance(v, str) and v for v in value) or (required and not value)):
            raise ProfileError(self.name(sub), value, "expected a non-empty list of joint names")
        if len(set(value)) != len(value):
            raise ProfileError(self.name(sub), value, "lists a joint twice")
        for v in value:
            _printable(self.name(sub), v)
        return tuple(value)


def _printable(key: str, value: str) -> None:
    """A ProfileError if the string ``value`` holds a control character (NUL, a newline ...):
    names and paths of a profile reach MuJoCo's and placo's C++ parsers."""
    bad = next((c for c in value if not c.isprintable()), None)
    if bad is not None:
        raise ProfileError(key, value, f"holds the control character {bad!r}")


def _frame(r: _Reader) -> LinkFrame:
    r.keys(("link", "xyz", "rpy"))
    return LinkFrame(r.string("link"), r.vec3("xyz", (0.0, 0.0, 0.0)), r.vec3("rpy", (0.0, 0.0, 0.0)))


def _gains(r: _Reader) -> ServoGains:
    r.keys(("kp", "kv", "armature", "damping", "frictionloss", "effort"))
    return ServoGains(r.number("kp", unit="N m/rad"), r.number("kv", strict=False, unit="N m s/rad"),
                      r.number("armature", 0.0, strict=False, unit="kg m^2"),
                      r.number("damping", 0.0, strict=False, unit="N m s/rad"),
                      r.number("frictionloss", 0.0, strict=False, unit="N m"),
                      r.optional("effort", "N m"))


def profile_from_dict(raw: Mapping[str, Any], name: str = "", base: str | Path = ".",
                      where: str = "") -> RobotProfile:
    """A :class:`RobotProfile` from the parsed TOML ``raw``; relative paths from ``base``.

    ``where`` prefixes every key in error messages (e.g. ``"g1.toml: "``).
    """
    top = _Reader(raw, "", where)
    top.keys(("name", "summary", "model", "joints", "frames", "soles", "palms", "home", "gains",
              "com", "walk", "push", "fall"))
    m = top.sub("model", required=True)
    m.keys(("urdf", "mjcf", "packages"))
    packages = m.table.get("packages", {})
    if not isinstance(packages, Mapping) or not all(isinstance(v, str) for v in packages.values()):
        raise ProfileError(m.name("packages"), packages, "expected a table of package = directory")
    for key, directory in packages.items():
        _printable(m.name(f"packages.{key}"), f"{key}{directory}")
    model = ModelSource("urdf", m.string("urdf"), m.string("mjcf") if "mjcf" in m.table else "",
                        dict(packages), str(base))
    j = top.sub("joints", required=True)
    j.keys(LIMBS)
    limbs = {limb: j.names(limb, required=limb.endswith("leg")) for limb in LIMBS}
    seen: dict[str, str] = {}
    for limb, names in limbs.items():
        for n in names:
            if n in seen:
                raise ProfileError(j.name(limb), n, f"joint also listed in joints.{seen[n]}")
            seen[n] = limb
    f = top.sub("frames", required=True)
    f.keys(FRAMES)
    frames = {n: _frame(f.sub(n, required=True)) for n in FRAMES}
    s = top.sub("soles", required=True)
    s.keys(("length", "width", "thickness"))
    sole = (s.number("length", unit="m"), s.number("width", unit="m"), s.number("thickness", unit="m"))
    p = top.sub("palms", required=True)
    p.keys(("size",))
    palm = p.vec3("size", positive=True)
    h = top.sub("home", required=True)
    home = {k: h.number(k, minimum=-math.inf, unit="rad") for k in h.table}
    g = top.sub("gains", required=True)
    g.keys(GROUPS)
    missing = [grp for grp in ("legs", "arms", "chest") if grp not in g.table]
    gains: dict[str, ServoGains] = {grp: _gains(g.sub(grp)) for grp in GROUPS if grp in g.table}
    if missing:
        raise ProfileError(g.name(missing[0]), None, "missing table (kp, kv, ...)")
    gains.setdefault("other", gains["arms"])
    c = top.sub("com")
    c.keys(("height", "min_height", "max_height"))
    com = ComLimits(c.optional("height", "m"), c.optional("min_height", "m"), c.optional("max_height", "m"))
    w, wd = top.sub("walk"), WalkLimits()
    w.keys(("step_length", "step_height", "single_support", "double_support", "max_step_length"))
    walk = WalkLimits(w.number("step_length", wd.step_length, unit="m"),
                      w.number("step_height", wd.step_height, strict=False, unit="m"),
                      w.number("single_support", wd.single_support, unit="s"),
                      w.number("double_support", wd.double_support, unit="s"),
                      w.optional("max_step_length", "m"))
    u, ud = top.sub("push"), PushLimits()
    numbers = {"hand_height": "m", "hand_y": "m", "distance": "m", "object_mass": "kg",
               "object_width": "m", "object_height": "m", "desired_force": "N", "max_push": "m",
               "step_time": "s", "step_double_support": "s"}
    u.keys((*numbers, "arm_reach", "steer_hand_y"))
    push = PushLimits(**{k: u.number(k, getattr(ud, k), unit=unit) for k, unit in numbers.items()},
                      arm_reach=u.optional("arm_reach", "m"), steer_hand_y=u.optional("steer_hand_y", "m"))
    fl, fd = top.sub("fall", required=True), FallLimits()
    fl.keys(("min_base_height", "max_tilt"))
    fall = FallLimits(fl.number("min_base_height", strict=False, unit="m"),
                      fl.number("max_tilt", fd.max_tilt, unit="rad"))
    if fall.max_tilt > math.pi:
        raise ProfileError(fl.name("max_tilt"), fall.max_tilt, "must be <= pi rad")
    summary = top.table.get("summary", "")
    if not isinstance(summary, str):
        raise ProfileError(top.name("summary"), summary, "expected a string")
    profile = RobotProfile(top.string("name", name or None), model, limbs, frames, sole, palm, home,
                           gains, summary, com, walk, push, fall)
    check_profile(profile, where)
    return profile


def check_profile(profile: RobotProfile, where: str = "") -> None:
    """Consistency of the numbers among themselves (the model is checked when it is built)."""
    com = profile.com
    if com.min_height is not None and com.max_height is not None and com.min_height >= com.max_height:
        raise ProfileError(f"{where}com.min_height", com.min_height,
                           f"must be below com.max_height={com.max_height}")
    if com.height is not None:
        for key, bound, ok in (("min_height", com.min_height, lambda b: com.height >= b),
                               ("max_height", com.max_height, lambda b: com.height <= b)):
            if bound is not None and not ok(bound):
                raise ProfileError(f"{where}com.height", com.height, f"outside com.{key}={bound}")
    push = profile.push
    if push.step_double_support >= push.step_time:
        raise ProfileError(f"{where}push.step_double_support", push.step_double_support,
                           f"must be shorter than push.step_time={push.step_time} s")
    if 2.0 * push.hand_y >= push.object_width:
        raise ProfileError(f"{where}push.object_width", push.object_width,
                           f"the palms are 2 hand_y = {2.0 * push.hand_y:.3f} m apart: the box must be wider")
    walk = profile.walk
    if walk.max_step_length is not None and walk.step_length > walk.max_step_length:
        raise ProfileError(f"{where}walk.step_length", walk.step_length,
                           f"longer than walk.max_step_length={walk.max_step_length}")


def load_profile_file(path: str | Path) -> RobotProfile:
    """Read a profile from the TOML file ``path`` (relative paths inside are from its folder)."""
    path = Path(path)
    where = f"{path.name}: "
    text = read_text(path, "robot", MAX_TEXT_BYTES, "robot profile", ProfileError)
    raw = parse_toml(text, path.name, "TOML", ProfileError)
    return profile_from_dict(raw, path.stem, path.parent.resolve(), where)
