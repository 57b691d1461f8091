"""The URDF of a robot profile: locate it (``package://`` without downloading), check the
profile's names against it, and write the texts placo and MuJoCo load.

``package://NAME/rest`` resolves, in order, from the profile's ``model.packages`` table, from an
installed Python distribution that ships the ROS package under ``cmeel.prefix/share/NAME`` (as
``example-robot-data`` does), and from the directories of ``ROS_PACKAGE_PATH``. Neither placo
nor MuJoCo resolves such URIs, so :func:`urdf_text` rewrites every mesh path to an absolute one.

:func:`placo_urdf` adds the canonical frames (``trunk``, ``left_foot``, ... see
:mod:`models.profile`) as massless links on fixed joints, so that pinocchio and placo's
``HumanoidRobot`` see them under those names; MuJoCo gets them as sites (:mod:`models.spec`).
A URDF that already has a link of a canonical name is used as it is (the profile's frame must
then be that link, without offset).
"""

from __future__ import annotations

import math
import os
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from xml.etree.ElementTree import Element
from xml.sax.saxutils import quoteattr

from mpcpush.errors import MpcpushError
from mpcpush.input_files import check_regular, parse_xml, read_xml

from .profile import FRAMES, LinkFrame, ProfileError, RobotProfile

PACKAGE_HINTS = {"example-robot-data": 'pip install ".[robots]"'}
"""Install command of the Python distributions known to ship ROS packages."""


class RobotNotFound(MpcpushError, KeyError):
    """An unknown robot name, or a robot whose model files are not installed here."""

    def __init__(self, name: str, reason: str) -> None:
        self.name, self.reason = name, reason
        super().__init__(f"robot {name!r}: {reason}")

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


def package_root(package: str, profile: RobotProfile | None = None) -> Path | None:
    """Directory of ROS package ``package``, or ``None`` if it is not installed (no download)."""
    if profile is not None and package in profile.model.packages:
        return (Path(profile.model.base) / profile.model.packages[package]).resolve()
    for entry in sys.path:
        candidate = Path(entry or ".") / "cmeel.prefix" / "share" / package
        if candidate.is_dir():
            return candidate
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry and (Path(entry) / package).is_dir():
            return Path(entry) / package
    return None


def resolve(uri: str, profile: RobotProfile, key: str = "model.urdf") -> Path:
    """Absolute path of a file URI of ``profile`` (``package://``, absolute or relative path).

    Raises :class:`RobotNotFound` (with the install command when known) if the package is not
    installed, a :class:`ProfileError` naming ``key`` if the file does not exist.
    """
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://"):].partition("/")
        root = package_root(package, profile)
        if root is None:
            hint = PACKAGE_HINTS.get(package)
            raise RobotNotFound(profile.name, f"its model needs the package {package!r}"
                                + (f": {hint}" if hint else " (set model.packages in the profile)"))
        path = root / rest
    else:
        path = Path(uri) if Path(uri).is_absolute() else Path(profile.model.base) / uri
    if not path.is_file():
        raise ProfileError(key, uri, f"no such file ({path})")
    return path.resolve()


@dataclass(frozen=True)
class UrdfJoint:
    """A URDF joint: ``kind`` (revolute, continuous, fixed...), limits [rad] and effort [N m]."""

    name: str
    kind: str
    parent: str
    child: str
    lower: float
    upper: float
    effort: float


@dataclass(frozen=True)
class UrdfInfo:
    """Names and limits read from a URDF text."""

    name: str
    links: frozenset[str]
    joints: dict[str, UrdfJoint]
    root: str

    @property
    def actuated(self) -> list[str]:
        """Revolute and continuous joints, in file order."""
        return [j.name for j in self.joints.values() if j.kind in ("revolute", "continuous")]


def urdf_info(text: str, source: str = "") -> UrdfInfo:
    """Parse link and joint names, joint kinds and limits of a URDF text (from ``source``, the
    file named in errors): invalid XML, a DTD or entities, a root other than ``<robot>`` or a
    joint limit that is not a finite number is a :class:`ProfileError`."""
    root = parse_xml(text, "model.urdf", source, ProfileError)
    if root.tag != "robot":
        raise ProfileError("model.urdf", source, f"not a URDF: its root element is <{root.tag}>, not <robot>")
    return _urdf_info(root, source)


def _limit(bounds: Mapping[str, str], key: str, joint: str, source: str) -> float:
    """The joint limit ``key`` (0 if absent): a finite number, else a ProfileError."""
    try:
        value = float(bounds.get(key, 0.0))
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise ProfileError("model.urdf", source, f"joint {joint!r}: limit {key}={bounds.get(key)!r} "
                           "is not a finite number")
    return value


def _urdf_info(root: Element, source: str) -> UrdfInfo:
    links = frozenset(e.get("name", "") for e in root.findall("link"))
    joints: dict[str, UrdfJoint] = {}
    for e in root.findall("joint"):
        limit = e.find("limit")
        bounds = {} if limit is None else limit.attrib
        kind, name = e.get("type", ""), e.get("name", "")
        lo, hi = ((_limit(bounds, "lower", name, source), _limit(bounds, "upper", name, source))
                  if kind == "revolute" else (-math.inf, math.inf))
        parent, child = e.find("parent"), e.find("child")
        joints[name] = UrdfJoint(
            name, kind, "" if parent is None else parent.get("link", ""),
            "" if child is None else child.get("link", ""), lo, hi, _limit(bounds, "effort", name, source))
    children = {j.child for j in joints.values()}
    roots = sorted(links - children)
    if len(roots) != 1:
        raise ProfileError("model.urdf", root.get("name"), f"expected one root link, found {roots}")
    return UrdfInfo(root.get("name", ""), links, joints, roots[0])


_PACKAGE_URI = re.compile(r'filename="package://([^/"]+)/')
_MESH_FILE = re.compile(r'filename="(/[^"]*)"')
"""The absolute file names of a URDF whose mesh paths are resolved (:func:`_read_urdf`)."""


@lru_cache(maxsize=8)
def _read_urdf(path: str, roots: tuple[tuple[str, str], ...]) -> str:
    text = Path(path).read_text()
    table = dict(roots)
    text = _PACKAGE_URI.sub(lambda m: f'filename="{table[m.group(1)]}/', text)
    folder = Path(path).parent
    # remaining relative mesh paths are relative to the URDF file
    return re.sub(r'filename="(?![/]|[a-z]+://)([^"]+)"',
                  lambda m: f'filename="{(folder / m.group(1)).resolve()}"', text)


def urdf_text(profile: RobotProfile) -> str:
    """The profile's URDF with absolute mesh paths (``package://`` resolved), checked."""
    path = resolve(profile.model.urdf, profile)
    # a regular file of at most MAX_MODEL_BYTES, UTF-8, XML without DTD (checked before any read)
    packages = sorted(set(_PACKAGE_URI.findall(read_xml(path, "model.urdf", ProfileError, "URDF file"))))
    roots = []
    for package in packages:
        root = package_root(package, profile)
        if root is None:
            hint = PACKAGE_HINTS.get(package)
            raise RobotNotFound(profile.name, f"its meshes need the package {package!r}"
                                + (f": {hint}" if hint else " (set model.packages in the profile)"))
        roots.append((package, str(root)))
    text = _read_urdf(str(path), tuple(roots))
    for mesh in _MESH_FILE.findall(text):  # MuJoCo and placo open them: regular files only
        check_regular(mesh, "model.urdf", profile.model.urdf, ProfileError)
    check_names(profile, urdf_info(text, profile.model.urdf))
    return text


ASSET_DIRS = ("meshdir", "texturedir", "assetdir")
"""The ``<compiler>`` attributes of an MJCF that name folders of its files."""
MJCF_INCLUDES = 8
"""Deepest chain of ``<include>`` files of an MJCF that is checked (MuJoCo's models use one)."""


def check_mjcf_files(path: Path, field: str = "model.mjcf", depth: int = 0) -> None:
    """Every file the MJCF at ``path`` names (``<include file>``, meshes, textures, height
    fields: attributes ``file*``, relative to the model's folder or its ``compiler`` asset
    directories) is a regular file if it exists; an included model is read as the MJCF itself
    (:func:`read_xml`: kind, size, UTF-8, no DTD) and checked the same way. A ProfileError
    names ``field`` otherwise."""
    root = parse_xml(read_xml(path, field, ProfileError, "MJCF file"), field, str(path), ProfileError)
    compiler = root.find("compiler")
    dirs = [path.parent] + [path.parent / compiler.get(key, "") for key in ASSET_DIRS
                            if compiler is not None and compiler.get(key)]
    for element in root.iter():
        for key, name in element.attrib.items():
            if not key.startswith("file") or not name:
                continue
            for candidate in [Path(name)] if Path(name).is_absolute() else [d / name for d in dirs]:
                check_regular(candidate, field, str(path), ProfileError)
                if element.tag == "include" and candidate.is_file():
                    if depth >= MJCF_INCLUDES:
                        raise ProfileError(field, str(path), f"includes nested deeper than {MJCF_INCLUDES}")
                    check_mjcf_files(candidate, field, depth + 1)


def check_names(profile: RobotProfile, info: UrdfInfo) -> None:
    """Raise a :class:`ProfileError` naming the profile key whose joint or link is not in the model."""
    actuated = set(info.actuated)
    for limb, names in profile.limbs.items():
        for name in names:
            if name not in actuated:
                raise ProfileError(f"joints.{limb}", name,
                                   f"not a revolute joint of {info.name!r}")
    for frame, where in profile.frames.items():
        if where.link not in info.links:
            raise ProfileError(f"frames.{frame}.link", where.link, f"no link of that name in {info.name!r}")
    for name in sorted(set(FRAMES) & (info.links | set(info.joints))):
        if profile.frames[name] != LinkFrame(name):
            raise ProfileError(f"frames.{name}", profile.frames[name],
                               f"the model already has a link or joint {name!r}: use it (link = "
                               f"{name!r}, no xyz/rpy) or rename it")
    for name, value in profile.home.items():
        joint = info.joints.get(name)
        if joint is None or name not in actuated:
            raise ProfileError(f"home.{name}", value, f"not a revolute joint of {info.name!r}")
        if not joint.lower <= value <= joint.upper:
            raise ProfileError(f"home.{name}", value,
                               f"outside the joint range [{joint.lower}, {joint.upper}] rad")
    for name in actuated:
        effort = profile.servo(name).effort
        if effort is None and not info.joints[name].effort > 0.0:
            raise ProfileError(f"gains.{profile.group_of(name)}.effort", None,
                               f"the URDF gives joint {name!r} no effort limit: state one [N m]")


def _fmt(values: tuple[float, ...]) -> str:
    return " ".join(repr(float(v)) for v in values)


def frame_links(frames: Mapping[str, LinkFrame]) -> str:
    """URDF elements of frames: a massless link on a fixed joint each, named like the frame."""
    out = []
    for name, f in frames.items():
        out.append(f"  <link name={quoteattr(name)}/>\n"
                   f"  <joint name={quoteattr(name + '_fixed')} type=\"fixed\">"
                   f"<parent link={quoteattr(f.link)}/><child link={quoteattr(name)}/>"
                   f"<origin xyz=\"{_fmt(f.xyz)}\" rpy=\"{_fmt(f.rpy)}\"/></joint>\n")
    return "".join(out)


_GEOMETRY = re.compile(r"<(visual|collision)\b.*?</\1>|<(visual|collision)\b[^>]*/>", re.DOTALL)


def placo_urdf(profile: RobotProfile) -> str:
    """URDF text for placo / pinocchio: :func:`urdf_text` without its visual and collision
    elements (placo needs neither; loading meshes takes seconds), plus the canonical frames."""
    text = _GEOMETRY.sub("", urdf_text(profile))
    end = text.rindex("</robot>")
    missing = {n: f for n, f in profile.frames.items() if f.link != n}  # others are links already
    return text[:end] + frame_links(missing) + text[end:]
