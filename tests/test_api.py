"""The public module of one's own controllers and planners, and the examples that use it.

``mpcpush.api`` re-exports names from where they live and imports each on first use; the
examples import nothing else of mpcpush (besides ``mpcpush`` itself and ``mpcpush.envs``).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import mpcpush.api

ROOT = Path(__file__).resolve().parents[1]
PUBLIC = {"mpcpush", "mpcpush.api", "mpcpush.envs"}


def test_every_public_name_resolves() -> None:
    """Every name of mpcpush.api.__all__ is an attribute of the module."""
    assert [n for n in mpcpush.api.__all__ if getattr(mpcpush.api, n, None) is None] == []


def test_planner_names_load_no_simulation() -> None:
    """The planner's names of mpcpush.api import neither MuJoCo nor placo."""
    code = ("import sys; from mpcpush.api import JerkTrajectory, Planner, PlanningProblem, cart_table, "
            "compare; print(sorted(m for m in ('mujoco', 'placo') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.stdout.strip() == "[]", done.stderr


def mpcpush_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    return {n for n in names if n == "mpcpush" or n.startswith("mpcpush.")}


def test_examples_use_public_modules_only() -> None:
    """The example scripts import from mpcpush, mpcpush.api and mpcpush.envs only."""
    found = {str(p.relative_to(ROOT)): mpcpush_imports(p) - PUBLIC for p in (ROOT / "examples").rglob("*.py")}
    assert {k: v for k, v in found.items() if v} == {}
