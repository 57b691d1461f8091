"""Smoke test of ``bench/walk_push.py --quick`` (``-m slow``: about a minute of simulation)."""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"


@pytest.mark.slow
def test_walk_push_bench_quick_writes_its_table_and_figures(tmp_path: Path) -> None:
    """The quick run writes the JSON (machine, args, masses, holds, impulses) and both figures;
    the continuous gait's 5 kg row walks faster than the stop-and-push gait's."""
    sys.path.insert(0, str(BENCH))
    try:
        importlib.import_module("walk_push").main(["--quick", "--out", str(tmp_path)])
    finally:
        sys.path.remove(str(BENCH))
    data = json.loads((tmp_path / "walk_push.json").read_text())
    assert {"masses", "holds", "impulses"} <= data["results"].keys()
    speed = {r["gait"]: r["speed"] for r in data["results"]["masses"]}
    assert speed["continuous"] > speed["stop-and-push"]
    assert (tmp_path / "walk_push_speed.png").exists() and (tmp_path / "walk_push_hold.png").exists()
