"""Every script of ``examples/`` and the notebook run, as a user runs them, to a success.

The scripts run in this process (``runpy``, with their command line) unless they start worker
processes; the notebook's code cells run in order in one namespace (what a kernel does). The
ones that simulate are short (a few simulated seconds) and slow.
"""

from __future__ import annotations

import json
import os
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

from mpcpush.solvers import plugins

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(autouse=True)
def session_registry(monkeypatch: pytest.MonkeyPatch):
    """The examples register planners: each test starts and ends with this session's registry."""
    monkeypatch.setattr(plugins, "_SESSION", dict(plugins._SESSION))
    monkeypatch.setattr(sys, "path", list(sys.path))
    yield
    sys.modules.pop("own_planner", None)


def run(script: str, *args: str, capsys: pytest.CaptureFixture) -> str:
    """Run ``examples/SCRIPT ARGS`` here; its stdout (a non-zero exit fails the test)."""
    path = EXAMPLES / script
    argv = sys.argv
    sys.argv = [str(path), *args]
    try:
        runpy.run_path(str(path), run_name="__main__")
    except SystemExit as exc:
        assert exc.code in (0, None), capsys.readouterr().out
    finally:
        sys.argv = argv
    return capsys.readouterr().out


def test_every_script_is_tested() -> None:
    """Each script in examples/ has a test in this module (by its file name)."""
    source = Path(__file__).read_text()
    scripts = sorted(p.relative_to(EXAMPLES).as_posix() for p in EXAMPLES.rglob("*.py"))
    assert [s for s in scripts if f'"{s}"' not in source] == []


def test_plan_and_compare(capsys: pytest.CaptureFixture) -> None:
    """plan_and_compare.py plans and cross-validates preview against analytic: every check passes."""
    out = run("planning/plan_and_compare.py", "three_steps", "preview", capsys=capsys)
    assert "PASS  preview     inner |COG - analytic|" in out


def test_own_planner(capsys: pytest.CaptureFixture) -> None:
    """own_planner.py's SmallMPC passes the cross-validation against the analytic planner."""
    out = run("planning/own_planner.py", capsys=capsys)
    assert "PASS  small-mpc   inner |COG - analytic|" in out


def test_planner_timing(capsys: pytest.CaptureFixture) -> None:
    """planner_timing.py prints a build, solve and replan time for each planner asked."""
    out = run("planning/planner_timing.py", "analytic,preview", "2", capsys=capsys)
    assert [line.split()[0] for line in out.splitlines()[1:]] == ["analytic", "preview"]


def test_own_controller(capsys: pytest.CaptureFixture) -> None:
    """own_controller.py runs its controller 1 s in the closed loop without a fall."""
    out = run("walking/own_controller.py", "1.0", capsys=capsys)
    assert out.startswith("fell: False")


def test_notebook(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    """The notebook's code cells run in order from its folder (its own assertion included)."""
    path = EXAMPLES / "notebooks" / "tour.ipynb"
    cells = [c for c in json.loads(path.read_text())["cells"] if c["cell_type"] == "code"]
    monkeypatch.chdir(path.parent)
    namespace: dict = {"__name__": "__main__"}
    for k, cell in enumerate(cells):
        exec(compile("".join(cell["source"]), f"{path.name}[{k}]", "exec"), namespace)
    assert "PASS  small-mpc" in capsys.readouterr().out


@pytest.mark.slow
def test_walk(capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    """walk.py walks 2 steps without a fall and writes the walk's files."""
    out = run("walking/walk.py", "2", "analytic", str(tmp_path / "walk"), capsys=capsys)
    assert "fell: False" in out and (tmp_path / "walk" / "summary.json").exists()


@pytest.mark.slow
def test_push_and_log(capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    """push_and_log.py pushes 6 s and reads the pushing share and the force from log.npz."""
    out = run("pushing/push_and_log.py", "6", str(tmp_path), capsys=capsys)
    assert "pushing" in out and "mean hand force" in out


@pytest.mark.slow
def test_sweep_from_python(tmp_path: Path) -> None:
    """sweep_from_python.py: the session's planner runs in the sweep's worker processes (ok rows)."""
    done = subprocess.run([sys.executable, str(EXAMPLES / "sweeps/sweep_from_python.py"), str(tmp_path), "1"],
                          capture_output=True, text=True, timeout=600, env=dict(os.environ))
    assert done.returncode == 0 and "small-mpc  ok" in done.stdout, done.stdout + done.stderr


@pytest.mark.slow
def test_gym_random_and_baseline(capsys: pytest.CaptureFixture) -> None:
    """random_and_baseline.py runs a random and a baseline episode of 2 s to their end."""
    pytest.importorskip("gymnasium", reason='needs pip install ".[gym]"')
    out = run("gym/random_and_baseline.py", "2", capsys=capsys)
    assert "baseline: return" in out and "random: return" in out
