"""A PEP 517 build backend for the test's planner package: one wheel of its top-level modules.

The wheel holds every ``*.py`` beside ``pyproject.toml`` (but this file) and a ``.dist-info``
with ``METADATA``, ``WHEEL``, ``entry_points.txt`` (the ``[project.entry-points]`` tables) and
``RECORD``, as the wheel format (PEP 427, PEP 491) lays them out; pip installs it as it would a
wheel from an index.
"""

from __future__ import annotations

import base64
import hashlib
import sys
import zipfile
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # mpcpush depends on tomli on 3.10
    import tomli as tomllib

HERE = Path(__file__).resolve().parent


def _record_line(path: str, data: bytes) -> str:
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{path},sha256={digest},{len(data)}"


def _files() -> tuple[str, dict[str, bytes]]:
    """The wheel's name stem and its files (path in the wheel -> bytes), RECORD last."""
    project = tomllib.loads((HERE / "pyproject.toml").read_text())["project"]
    stem = f"{project['name'].replace('-', '_')}-{project['version']}"
    info = f"{stem}.dist-info"
    files = {p.name: p.read_bytes() for p in sorted(HERE.glob("*.py")) if p.name != Path(__file__).name}
    files[f"{info}/METADATA"] = (f"Metadata-Version: 2.1\nName: {project['name']}\n"
                                 f"Version: {project['version']}\nSummary: {project['description']}\n"
                                 ).encode()
    files[f"{info}/WHEEL"] = (b"Wheel-Version: 1.0\nGenerator: build_wheel.py\nRoot-Is-Purelib: true\n"
                              b"Tag: py3-none-any\n")
    groups = project.get("entry-points", {})
    files[f"{info}/entry_points.txt"] = "".join(
        f"[{group}]\n" + "".join(f"{name} = {target}\n" for name, target in entries.items()) + "\n"
        for group, entries in groups.items()).encode()
    record = [_record_line(path, data) for path, data in files.items()] + [f"{info}/RECORD,,"]
    files[f"{info}/RECORD"] = ("\n".join(record) + "\n").encode()
    return stem, files


def build_wheel(wheel_directory: str, config_settings: dict | None = None,
                metadata_directory: str | None = None) -> str:
    """Write the wheel into ``wheel_directory`` and return its file name."""
    stem, files = _files()
    name = f"{stem}-py3-none-any.whl"
    with zipfile.ZipFile(Path(wheel_directory) / name, "w", zipfile.ZIP_DEFLATED) as whl:
        for path, data in files.items():
            whl.writestr(path, data)
    return name
