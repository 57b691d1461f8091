"""The layer rule: the planning half (lipm -> scenario -> planning -> solvers) under the plant ->
controllers -> loop -> output -> jobs -> sweeps -> CLI, each importing only downward, and no
import cycle.

Checked on the source (every ``import`` statement of every module of the package, those inside
functions and under ``TYPE_CHECKING`` too) and at run time (the controllers and the whole body
load without MuJoCo).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

import mpcpush
import mpcpush.models
import mpcpush.solvers

PACKAGE = Path(mpcpush.__file__).resolve().parent
ROOTS = {"mpcpush": PACKAGE, "mpcpush.solvers": Path(mpcpush.solvers.__file__).resolve().parent,
         "mpcpush.models": Path(mpcpush.models.__file__).resolve().parent}
"""Where each part of the package lives: solvers/ and models/ are mapped into it (package-dir)."""

LAYERS = (
    ("mpcpush.errors", "mpcpush.files", "mpcpush.examples", "mpcpush.locks", "mpcpush.input_files",
     "mpcpush.api_checks"),
    ("mpcpush.lipm",),
    ("mpcpush.scenario",),
    ("mpcpush.planning",),
    ("mpcpush.solvers",),
    ("mpcpush.planning.scenario_plan", "mpcpush.planning.options", "mpcpush"),
    ("mpcpush.models",),
    ("mpcpush.sim",),
    ("mpcpush.control", "mpcpush.wholebody"),
    ("mpcpush.loop",),
    ("mpcpush.output",),
    ("mpcpush.jobs",),
    ("mpcpush.sweeps", "mpcpush.envs"),
    ("mpcpush.api",),
    ("mpcpush.cli", "mpcpush.cli_flags", "mpcpush.__main__"),
)
"""The layers from the bottom up, by module prefix (the longest prefix names a module's layer;
``mpcpush`` alone is the package's ``__init__``, the public API of the planning half). The
planners' base class and plan checks are below the planners, the plan of a scenario (which
looks planners up by name) above them."""
PLANNING_HALF = ("mpcpush.errors", "mpcpush.files", "mpcpush.examples", "mpcpush.locks",
                 "mpcpush.input_files", "mpcpush.api_checks", "mpcpush.lipm",
                 "mpcpush.scenario", "mpcpush.planning", "mpcpush.solvers")
"""The planning half: modules that know no robot, no simulation, no job."""


@cache
def modules() -> dict[str, Path]:
    """Every module of the package by dotted name (a package by its own name, for its
    ``__init__``)."""
    out = {}
    for prefix, root in ROOTS.items():
        for path in sorted(root.rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            if prefix == "mpcpush" and parts[0] in ("solvers", "models"):
                continue  # an installed package holds them: read from their own root
            name = ".".join((prefix, *parts)).removesuffix(".__init__")
            out[name] = path
    return out


def package_of(name: str) -> str:
    """The package a module's relative imports start from."""
    return name if modules()[name].name == "__init__.py" else name.rpartition(".")[0]


def imports(name: str) -> set[str]:
    """Every name imported by module ``name`` (relative imports resolved; ``from P import M``
    of a module ``M`` counts as ``P.M``)."""
    tree = ast.parse(modules()[name].read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package_of(name).rsplit(".", node.level - 1)[0]
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module or ""
            subs = {f"{base}.{a.name}" for a in node.names} & set(modules())
            out |= subs or {base}
            if len(subs) < len(node.names):
                out.add(base)
    return out


def module_of(name: str) -> str | None:
    """The package's module that an imported ``name`` loads (its longest prefix that is one),
    ``None`` for a name outside the package."""
    while name and name not in modules():
        name = name.rpartition(".")[0]
    return name or None


def graph() -> dict[str, set[str]]:
    """The package's import graph: each module and the package's modules it imports (not the
    parent packages Python initialises on the way: ``mpcpush.lipm.model`` imports
    ``mpcpush.lipm.spline``, not ``mpcpush``)."""
    out = {}
    for name in modules():
        targets = {module_of(i) for i in imports(name)} - {None, name}
        out[name] = {t for t in targets if t is not None}
    return out


def layer(name: str) -> int:
    """The layer of module ``name``: that of its longest prefix in :data:`LAYERS`."""
    best, level = "", -1
    for k, prefixes in enumerate(LAYERS):
        for p in prefixes:
            if (name == p or name.startswith(p + ".")) and len(p) > len(best):
                best, level = p, k
    assert level >= 0, f"{name} is in no layer"
    return level


def offending(names: list[str], forbidden: tuple[str, ...]) -> list[str]:
    return [f"{n} imports {i}" for n in names for i in sorted(imports(n))
            if any(i == f or i.startswith(f + ".") for f in forbidden)]


def under(*prefixes: str) -> list[str]:
    return sorted(n for n in modules() if any(n == p or n.startswith(p + ".") for p in prefixes))


def test_the_import_graph_has_no_cycle() -> None:
    """No module imports itself through others (a depth-first search finds no back edge)."""
    g, state, cycles = graph(), {}, []

    def visit(node: str, path: list[str]) -> None:
        state[node] = "open"
        for nxt in sorted(g[node]):
            if state.get(nxt) == "open":
                cycles.append(" -> ".join([*path[path.index(nxt):], nxt]))
            elif nxt not in state:
                visit(nxt, [*path, nxt])
        state[node] = "done"

    for node in sorted(g):
        if node not in state:
            visit(node, [node])
    assert cycles == []


def test_every_import_runs_downward_or_sideways() -> None:
    """A module imports modules of its own layer or of the layers below it (:data:`LAYERS`)."""
    upward = [f"{a} (layer {layer(a)}) imports {b} (layer {layer(b)})"
              for a, targets in graph().items() for b in sorted(targets) if layer(b) > layer(a)]
    assert upward == []


def test_imports_inside_functions_say_why() -> None:
    """An import inside a function (an optional extra, MuJoCo after its OpenGL backend is
    chosen, matplotlib's start-up cost) carries a comment on its line or the line above (one
    comment for a block of imports)."""
    silent = []
    for name, path in modules().items():
        lines = path.read_text().splitlines()
        nodes = sorted({node.lineno: node for fn in ast.walk(ast.parse("\n".join(lines)))
                        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef))
                        for node in ast.walk(fn) if isinstance(node, (ast.Import, ast.ImportFrom))
                        }.items())
        said = set()  # the last lines of imports that carry a reason
        for first, node in nodes:
            here = lines[first - 1 : node.end_lineno]
            if (any("#" in line for line in here) or lines[first - 2].strip().startswith("#")
                    or first - 1 in said):
                said.add(node.end_lineno)
            else:
                silent.append(f"{name}:{first}")
    assert silent == []


def test_plant_imports_no_controller_gait_planner_or_job() -> None:
    """mpcpush/sim imports nothing from control, wholebody, loop, output, jobs, the planning or
    the planners."""
    forbidden = tuple(f"mpcpush.{m}" for m in ("control", "wholebody", "loop", "output", "jobs",
                                               "sweeps", "cli", "planning", "solvers"))
    assert offending(under("mpcpush.sim"), forbidden) == []


@pytest.mark.parametrize("layer_name", ["control", "wholebody"])
def test_controllers_import_no_mujoco_and_no_job(layer_name: str) -> None:
    """Controllers and the whole body import neither MuJoCo nor the loop, outputs, jobs or CLI;
    from the plant only its MuJoCo-free data types."""
    forbidden = ("mujoco", "mpcpush.loop", "mpcpush.output", "mpcpush.jobs", "mpcpush.sweeps",
                 "mpcpush.cli", "mpcpush.sim.plant", "mpcpush.sim.scene", "mpcpush.sim.sensors",
                 "mpcpush.sim.perturbations", "mpcpush.sim.joint_map", "mpcpush.sim.viewer",
                 "mpcpush.sim.fall")
    assert offending(under(f"mpcpush.{layer_name}"), forbidden) == []


def test_outputs_import_no_job_or_sweep() -> None:
    """Figures, videos and recordings take plain arrays and values: no job or sweep type."""
    forbidden = ("mpcpush.jobs", "mpcpush.sweeps", "mpcpush.cli")
    assert offending(under("mpcpush.output"), forbidden) == []


def test_jobs_and_sweeps_do_not_import_the_cli() -> None:
    """The jobs, the sweeps and the outputs are below the CLI."""
    assert offending(under("mpcpush.jobs", "mpcpush.sweeps", "mpcpush.output"), ("mpcpush.cli",)) == []


def test_planning_half_knows_no_robot_or_simulation() -> None:
    """The planning half imports no MuJoCo, placo, robot model (nor its generators), plant,
    controller, whole body or job."""
    names = [n for n in under(*PLANNING_HALF)]
    assert "mpcpush.planning.scenario_plan" in names and "mpcpush.solvers.analytic" in names
    forbidden = ("mujoco", "placo", "pinocchio", "mpcpush.models", "mpcpush.sim", "mpcpush.control",
                 "mpcpush.wholebody", "mpcpush.loop", "mpcpush.output", "mpcpush.jobs",
                 "mpcpush.sweeps", "mpcpush.cli")
    assert offending(names, forbidden) == []
    root = [i for i in imports("mpcpush") if module_of(i) is not None]
    assert offending(["mpcpush"], forbidden) == [] and root


def test_controllers_load_without_mujoco() -> None:
    """Importing the controllers and the whole body does not load MuJoCo (a fresh process)."""
    code = ("import sys, mpcpush.control, mpcpush.wholebody, mpcpush.control.pushing; "
            "print('mujoco' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_planning_half_loads_without_the_robot() -> None:
    """Planning a scenario loads neither MuJoCo, placo nor the robot models (a fresh process)."""
    code = ("import sys, mpcpush; mpcpush.plan('three_steps'); "
            "print(sorted(m for m in ('mujoco', 'placo', 'mpcpush.models') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
