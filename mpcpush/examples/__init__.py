"""Bundled example scenarios, usable by name wherever a scenario is taken (``mpcpush examples``).

``mpcpush.plan("three_steps")``, ``mpcpush plan three_steps``: a name that is not an existing
path and names a bundled example is that example's JSON file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from mpcpush.errors import ScenarioError

EXAMPLES = Path(__file__).parent
"""The directory of the bundled ``NAME.json`` files."""


def names() -> list[str]:
    """The bundled example names, sorted."""
    return sorted(p.stem for p in EXAMPLES.glob("*.json"))


def example_path(name: str) -> Path:
    """Path of a bundled example scenario (``mpcpush/examples/NAME.json``)."""
    return EXAMPLES / f"{name}.json"


def description(name: str) -> str:
    """The example's ``description`` field ("" if none)."""
    raw = json.loads(example_path(name).read_text(encoding="utf-8"))
    return str(raw.get("description", "")) if isinstance(raw, dict) else ""


def scenario_source(arg: str) -> Path:
    """A scenario file path, or the name of a bundled example (``mpcpush examples``)."""
    path = Path(arg)
    if arg in names() and not path.exists():  # a name first: no stat of a long or odd path
        return example_path(arg)
    return path


def resolve(source: Any) -> Path:
    """The file of ``source``: an existing path, else a bundled example name; a ScenarioError
    names anything else (a missing file, ``None``, a number...)."""
    if not isinstance(source, (str, os.PathLike)):
        raise ScenarioError("scenario", source, "expected a file path, a bundled example name "
                            "(mpcpush examples), a dict or a Scenario")
    try:
        path = scenario_source(os.fspath(source)) if isinstance(source, str) else Path(source)
        exists = path.exists()
    except (OSError, ValueError) as exc:  # embedded NUL, name too long...
        raise ScenarioError("scenario", os.fspath(source), f"not a usable path ({exc})") from None
    if not exists:
        raise ScenarioError("scenario", str(source), "no such file, nor a bundled example "
                            f"(known: {', '.join(names())})")
    return path
