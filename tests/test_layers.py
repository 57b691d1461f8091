"""The layer rule: plant -> controllers -> jobs -> CLI, each importing only downward.

Checked on the source (every ``import`` statement of every module) and at run time (the
controllers and the whole body load without MuJoCo).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import mpcpush

PACKAGE = Path(mpcpush.__file__).resolve().parent
PLANNING = ("errors", "lipm", "spline", "gait", "support", "scenario", "trajectory", "planner",
            "planning")
"""The planning half: modules that know no robot, no simulation, no job."""


def imports(path: Path) -> set[str]:
    """Every module name imported by the file at ``path`` (relative imports resolved)."""
    tree = ast.parse(path.read_text())
    package = ".".join(("mpcpush", *path.relative_to(PACKAGE).parent.parts))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                out.add(f"{base}.{node.module}" if node.module else base)
            else:
                out.add(node.module or "")
    return out


def modules(*parts: str) -> list[Path]:
    return sorted((PACKAGE.joinpath(*parts)).glob("*.py"))


def offending(paths: list[Path], forbidden: tuple[str, ...]) -> list[str]:
    return [f"{p.relative_to(PACKAGE)} imports {name}" for p in paths for name in sorted(imports(p))
            if any(name == f or name.startswith(f + ".") for f in forbidden)]


def test_plant_imports_no_controller_gait_planner_or_job() -> None:
    """mpcpush/sim imports nothing from control, wholebody, jobs, the gait or the planners."""
    forbidden = tuple(f"mpcpush.{m}" for m in ("control", "wholebody", "jobs", "figures", "cli",
                                               "gait", "planner", "planning", "solvers"))
    assert offending(modules("sim"), forbidden) == []


@pytest.mark.parametrize("layer", ["control", "wholebody"])
def test_controllers_import_no_mujoco_and_no_job(layer: str) -> None:
    """Controllers and the whole body import neither MuJoCo nor the jobs, figures or CLI; from
    the plant only its MuJoCo-free data types."""
    forbidden = ("mujoco", "mpcpush.jobs", "mpcpush.figures", "mpcpush.cli", "mpcpush.sim.plant",
                 "mpcpush.sim.scene", "mpcpush.sim.sensors", "mpcpush.sim.perturbations",
                 "mpcpush.sim.joint_map", "mpcpush.sim.viewer", "mpcpush.sim.fall")
    assert offending(modules(layer), forbidden) == []


def test_jobs_and_figures_do_not_import_the_cli() -> None:
    """The jobs and the figures are below the CLI."""
    assert offending(modules("jobs") + modules("figures"), ("mpcpush.cli",)) == []


def test_planning_half_knows_no_robot_or_simulation() -> None:
    """The planning modules import no MuJoCo, placo, plant, controller or job."""
    paths = [PACKAGE / f"{m}.py" for m in PLANNING]
    forbidden = ("mujoco", "placo", "pinocchio", "mpcpush.sim", "mpcpush.control",
                 "mpcpush.wholebody", "mpcpush.jobs", "mpcpush.cli")
    assert offending(paths, forbidden) == []


def test_controllers_load_without_mujoco() -> None:
    """Importing the controllers and the whole body does not load MuJoCo (a fresh process)."""
    code = ("import sys, mpcpush.control, mpcpush.wholebody, mpcpush.control.pushing; "
            "print('mujoco' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
