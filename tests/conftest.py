"""Shared fixtures: bundled scenarios as dicts. Offscreen rendering through EGL (no display)."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

if sys.platform.startswith("linux"):  # before anything imports mujoco, which reads it once
    os.environ.setdefault("MUJOCO_GL", "egl")

EXAMPLES = Path(__file__).resolve().parents[1] / "mpcpush" / "examples"


def example(name: str) -> dict:
    return json.loads((EXAMPLES / f"{name}.json").read_text())


@pytest.fixture
def three_steps() -> dict:
    return example("three_steps")


@pytest.fixture
def replan_shorter() -> dict:
    return example("replan_shorter")
