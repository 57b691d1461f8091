"""Smoke test of the benchmarks: each `bench/NAME.py --quick` runs and writes its JSON (no timings)."""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"

EXPECTED = {
    "replan": {"horizons", "targets", "paper_us", "in_loop"},
    "planners": {"rows", "tick_limit"},
    "peer_placo": {"rows", "targets"},
    "closed_loop": {"runs", "parts", "push_status", "rates"},
    "push_cases": {"cases"},
    "robots": {"rows"},
    "placo_walk": {"rows", "runs", "target"},
    "plan_sampling": {"rows", "logs_differ"},
    "heavy_push": {"cases"},
    "pushing_pose": {"timings", "poses"},
}


def run_quick(name: str, out: Path) -> dict:
    """``bench/NAME.py --quick --out OUT``: its returned payload, checked equal to the JSON written."""
    sys.path.insert(0, str(BENCH))
    try:
        module = importlib.import_module(name)
        payload = module.main(["--quick", "--out", str(out)])
    finally:
        sys.path.remove(str(BENCH))
    written = json.loads((out / f"{name}.json").read_text())
    assert written["results"].keys() == payload["results"].keys()
    return written


SLOW = {"closed_loop", "push_cases", "planners", "robots", "placo_walk", "plan_sampling", "heavy_push",
        "pushing_pose"}
"""Benchmarks whose quick run simulates or solves for seconds: behind ``slow`` (CI runs them)."""


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n
                                  for n in EXPECTED])
def test_bench_quick_runs_and_writes_expected_keys(name: str, tmp_path: Path) -> None:
    """Each benchmark's quick run writes JSON with the machine, the args and its result keys;
    the replan benchmark's dense and banded solutions agree (1e-9 of the unknowns' scale)."""
    data = run_quick(name, tmp_path)
    assert data["benchmark"] == name
    assert {"cpu", "cores", "versions", "load_average"} <= data["machine"].keys()
    assert data["args"]["quick"] is True
    assert EXPECTED[name] <= data["results"].keys()
    assert (tmp_path / f"{name}.png").exists() or name in ("replan", "peer_placo", "push_cases", "robots",
                                                                          "placo_walk", "plan_sampling",
                                                                          "heavy_push", "pushing_pose")
    if name == "replan":
        for h in data["results"]["horizons"]:
            a = h["agreement"]
            assert max(a["unknowns_solve"], a["unknowns_inv"]) <= 1e-9 * max(a["unknowns_scale"], 1.0)
            assert a["com"] < 1e-9
            assert {"banded", "dense_solve", "dense_inv", "rhs", "solve", "trajectory"} <= h["times"].keys()
        (loop,) = data["results"]["in_loop"]  # the analytic planner's replan in a 4 s push
        assert loop["replans"]
        assert {"loop_replan_us", "warm_connect_us", "loop_over_micro_connect"} <= loop.keys()
    if name == "plan_sampling":  # the push's logs with the whole-grid and the block references
        assert data["results"]["logs_differ"] == []
    if name == "planners":
        assert {r["planner"] for r in data["results"]["rows"]} >= {"analytic"}
    if name == "closed_loop":
        assert data["results"]["runs"][0]["ticks"] > 0
    if name == "push_cases":
        assert [c["summary"]["object_mass"] for c in data["results"]["cases"]] == [5.0, 30.0]
    if name == "robots":
        assert [(r["robot"], r["job"]) for r in data["results"]["rows"]] == [
            ("builtin", "walk, 1 step"), ("builtin", "push, 2 s")]
