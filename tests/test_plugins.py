"""Planners from outside the package: an installed package's entry point, a session registration.

The installed package is ``tests/data/planner_package`` (a ``pyproject.toml`` declaring the
entry point group ``mpcpush.planners``) with ``examples/planning/own_planner.py`` as its
module, installed by pip (``pip install --target``, no network: the package's own build
backend) into a temporary directory on ``PYTHONPATH`` of a subprocess. Its planner is
``SmallMPC``; two more entries are broken (a module that does not exist, a function that is not
a Planner).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import mpcpush
from mpcpush.errors import PlannerNotFound, ScenarioError
from mpcpush.solvers import plugins
from mpcpush.solvers.analytic import AnalyticPlanner

ROOT = Path(__file__).resolve().parents[1]
OWN_PLANNER = ROOT / "examples" / "planning" / "own_planner.py"


PACKAGE = ROOT / "tests" / "data" / "planner_package"


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A directory into which pip has installed the package ``mpcpush-small-mpc`` (module
    ``own_planner``, three entry points)."""
    source, root = tmp_path_factory.mktemp("package"), tmp_path_factory.mktemp("site")
    for path in (*PACKAGE.iterdir(), OWN_PLANNER):
        shutil.copy(path, source / path.name)
    done = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-index",
                           "--no-build-isolation", "--no-deps", "--target", str(root), str(source)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (root / "mpcpush_small_mpc-0.1.dist-info" / "entry_points.txt").is_file()
    return root


def cli(site: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", "mpcpush", *args], capture_output=True, text=True,
                          env=env, timeout=300)


@pytest.fixture(scope="module")
def listing(site: Path) -> subprocess.CompletedProcess:
    return cli(site, "planners")


def line_of(out: str, name: str) -> str:
    return next(line for line in out.splitlines() if line.startswith(f"{name} "))


def test_installed_planner_is_listed_available(listing: subprocess.CompletedProcess) -> None:
    """`mpcpush planners` lists the entry point's planner as available, naming its package."""
    assert listing.returncode == 0, listing.stderr
    line = line_of(listing.stdout, "small-mpc")
    assert "available" in line and "mpcpush-small-mpc 0.1" in line


def test_broken_entries_are_one_line_each(listing: subprocess.CompletedProcess) -> None:
    """A missing module and a non-Planner are each one 'broken' line naming the cause."""
    assert "broken" in line_of(listing.stdout, "no-module")
    assert "ModuleNotFoundError" in line_of(listing.stdout, "no-module")
    assert "not a class" in line_of(listing.stdout, "not-planner")


def test_broken_entries_leave_the_builtins_listed(listing: subprocess.CompletedProcess) -> None:
    """Every built-in planner is still listed, and nothing reaches stderr (no traceback)."""
    for name in mpcpush.solvers.REGISTRY:
        assert "available" in line_of(listing.stdout, name)
    assert listing.stderr == ""


def test_installed_planner_passes_compare(site: Path) -> None:
    """`mpcpush compare` runs the installed planner against analytic: every check passes."""
    done = cli(site, "compare", "three_steps", "--planners", "analytic,small-mpc", "--quiet")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "PASS  small-mpc   inner |COG - analytic|" in done.stdout


@pytest.fixture
def installed(site: Path, monkeypatch: pytest.MonkeyPatch):
    """The installed package on this process's path, the entry points read again."""
    monkeypatch.syspath_prepend(str(site))
    plugins.rescan()
    yield
    monkeypatch.undo()
    plugins.rescan()
    sys.modules.pop("own_planner", None)


def test_broken_entry_used_by_name_names_the_entry_point(installed: None) -> None:
    """Planning with a broken entry is a PlannerNotFound naming the entry point and its package."""
    with pytest.raises(PlannerNotFound, match=r"entry point not_a_module_here:X from mpcpush-small-mpc"):
        mpcpush.plan("three_steps", "no-module")


def test_broken_entry_is_not_available(installed: None) -> None:
    """Broken entries are left out of available_planners(), the working one is in."""
    names = mpcpush.available_planners()
    assert "small-mpc" in names and not {"no-module", "not-planner"} & set(names)


class Session(AnalyticPlanner):
    """The analytic planner under another name (a session registration)."""

    name = "session-analytic"


@pytest.fixture
def registered():
    mpcpush.register_planner("session-analytic", Session, summary="for a test")
    yield "session-analytic"
    plugins.unregister_planner("session-analytic")


def test_session_planner_plans(registered: str) -> None:
    """A registered planner is available and plans a scenario by name."""
    assert registered in mpcpush.available_planners()
    assert mpcpush.plan("three_steps", registered).planner == registered


def test_builtin_name_is_refused() -> None:
    """Registering under a built-in name is a ScenarioError naming it."""
    with pytest.raises(ScenarioError, match="built-in"):
        mpcpush.register_planner("analytic", Session)


def test_non_planner_is_refused() -> None:
    """Registering a class that is not a Planner subclass is a ScenarioError."""
    with pytest.raises(ScenarioError, match=r"not a subclass of mpcpush\.Planner"):
        mpcpush.register_planner("dicts", dict)


def test_name_must_match_the_class() -> None:
    """The registered name must be the class's ``name`` (it labels the plans)."""
    with pytest.raises(ScenarioError, match="must be the registered name"):
        mpcpush.register_planner("other-name", Session)


def test_unregistered_session_planner_is_unknown(registered: str) -> None:
    """After unregister_planner the name is unknown again."""
    plugins.unregister_planner(registered)
    with pytest.raises(PlannerNotFound):
        mpcpush.solvers.planner_class(registered)


def test_registration_is_applied_again(registered: str) -> None:
    """A task's registration (``module:Class``) registers the class again where it is unknown."""
    reg = next(r for r in plugins.registrations() if r.name == registered)
    plugins.unregister_planner(registered)
    plugins.apply([reg])
    assert mpcpush.solvers.planner_class(registered) is Session


def test_unimportable_registration_is_one_error() -> None:
    """A registration whose module cannot be imported is a ScenarioError naming it."""
    with pytest.raises(ScenarioError, match="cannot import nowhere_module:X"):
        plugins.apply([plugins.Registration("nowhere", "nowhere_module:X", "", ())])


def test_main_module_planner_refused_for_ray(registered: str) -> None:
    """A session planner defined in ``__main__`` is refused before a Ray sweep starts."""
    reg = plugins.Registration("x", "__main__:X", "", ())
    with pytest.raises(ScenarioError, match="Ray workers"):
        plugins.portable([reg], "ray")


@pytest.mark.slow
def test_session_planner_reaches_ray_workers(tmp_path: Path) -> None:
    """examples/sweeps/sweep_from_python.py on Ray: the session planner's runs are ok rows."""
    pytest.importorskip("ray", reason='needs pip install ".[ray]"')
    script = ROOT / "examples" / "sweeps" / "sweep_from_python.py"
    done = subprocess.run([sys.executable, str(script), str(tmp_path), "1", "ray"], capture_output=True,
                          text=True, timeout=900)
    assert done.returncode == 0 and "small-mpc  ok" in done.stdout, done.stdout + done.stderr[-2000:]
