"""`mpcpush compare`: the cross-validation table and its checks."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import mpcpush
from mpcpush.cli import example_path, main
from mpcpush.jobs.compare import AGREEMENT_M, EDGE_S, checks, compare


@pytest.fixture
def three_steps_path() -> Path:
    """The bundled three_steps example's file (conftest's ``three_steps`` is its dict)."""
    return example_path("three_steps")


def test_preview_agrees_with_analytic(three_steps_path: Path) -> None:
    """Same footsteps: preview's COG within 5 mm of the analytic one except the first and last
    0.5 s, where preview needs its window (measured 1.0 mm)."""
    a = mpcpush.plan(three_steps_path, "analytic")
    b = mpcpush.plan(three_steps_path, "preview")
    inner = (a.t > a.t[0] + EDGE_S) & (a.t < a.t[-1] - EDGE_S)
    assert np.abs(a.com - b.com)[inner].max() < AGREEMENT_M


def test_every_check_passes_on_the_bundled_start(three_steps_path: Path) -> None:
    """Every available planner passes the cross-validation checks on the standing start."""
    rows = compare(three_steps_path, ["analytic", "preview", "lmpc", "nmpc"])
    results = checks(rows)
    assert results and all(c.passed for c in results), [c for c in results if not c.passed]
    assert rows[0].com_max == (0.0, 0.0)  # the analytic row is the baseline itself


def test_checks_fail_when_planners_disagree(three_steps_path: Path) -> None:
    """A plan far from the analytic one fails the agreement check (the check can fail)."""
    rows = compare(three_steps_path, ["analytic", "lmpc"], {"lmpc": {"zmp_weight": 1e-3}})
    bad = [c for c in checks(rows) if not c.passed]
    assert [c.planner for c in bad] == ["lmpc"]


def test_cli_prints_table_and_checks(tmp_path: Path) -> None:
    """`mpcpush compare NAME --plot` prints one row per planner, PASS lines, writes the PNG."""
    png = tmp_path / "cmp.png"
    r = subprocess.run([sys.executable, "-m", "mpcpush", "compare", "three_steps",
                        "--planners", "analytic,preview,lmpc", "--plot", str(png)],
                       capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert sum(line.startswith(("analytic", "preview", "lmpc")) for line in lines) == 3
    assert any(line.startswith("PASS") for line in lines) and "FAIL" not in r.stdout
    assert png.stat().st_size > 10_000


def test_cli_unknown_planner_exits_2(capsys: pytest.CaptureFixture) -> None:
    """An unknown name in --planners fails before planning, naming it and the known ones."""
    assert main(["compare", "three_steps", "--planners", "analytic,foo"]) == 2
    err = capsys.readouterr().err
    assert "foo" in err and "lmpc" in err
