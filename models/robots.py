"""The known robots (``builtin``, ``g1``, ``talos``) and a user's own, by name or TOML path.

``builtin`` is always there. ``g1`` and ``talos`` are profiles shipped with mpcpush
(``g1.toml``, ``talos.toml`` next to this module) whose URDFs and meshes come from the
``example-robot-data`` wheel, installed with ``pip install ".[robots]"``; nothing is ever
downloaded at run time. Any other ``*.toml`` path is a user's profile (see
:mod:`models.profile` for its keys).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .humanoid import humanoid_profile
from .profile import RobotProfile, load_profile_file
from .source import PACKAGE_HINTS, RobotNotFound, package_root

PROFILE_DIR = Path(__file__).parent
BUNDLED = ("g1", "talos")
"""Robots whose profile ships with mpcpush (``<name>.toml`` in this package)."""


@dataclass(frozen=True)
class KnownRobot:
    """A robot :func:`robot_profile` knows by name.

    Attributes:
        name: the name to ask for. summary: one line about it.
        available: its model files are installed here. hint: how to install them if not.
    """

    name: str
    summary: str
    available: bool
    hint: str = ""


def _package(profile: RobotProfile) -> str:
    uri = profile.model.urdf
    return uri[len("package://"):].partition("/")[0] if uri.startswith("package://") else ""


def known_robots() -> list[KnownRobot]:
    """The built-in robot and the bundled profiles, with whether each can be loaded here."""
    out = [KnownRobot("builtin", humanoid_profile().summary, True)]
    for name in BUNDLED:
        profile = load_profile_file(PROFILE_DIR / f"{name}.toml")
        package = _package(profile)
        available = not package or package_root(package, profile) is not None
        out.append(KnownRobot(name, profile.summary, available,
                              "" if available else PACKAGE_HINTS.get(package, f"install {package!r}")))
    return out


def robot_profile(robot: str | Path | RobotProfile = "builtin") -> RobotProfile:
    """The profile of ``robot``: a known name, a path to a TOML profile, or a profile.

    Raises :class:`~models.source.RobotNotFound` for an unknown name or a bundled robot whose
    package is not installed (naming the install command), and
    :class:`~models.profile.ProfileError` for a bad TOML file.
    """
    if isinstance(robot, RobotProfile):
        return robot
    text = str(robot)
    if text == "builtin":
        return humanoid_profile()
    if text in BUNDLED:
        profile = load_profile_file(PROFILE_DIR / f"{text}.toml")
        package = _package(profile)
        if package and package_root(package, profile) is None:
            hint = PACKAGE_HINTS.get(package, f"install the package {package!r}")
            raise RobotNotFound(text, f"needs {package} ({hint})")
        return profile
    if text.endswith(".toml"):
        return load_profile_file(text)
    known = ", ".join(["builtin", *BUNDLED])
    raise RobotNotFound(text, f"unknown robot; known robots: {known}, or a path to a .toml profile")
