"""Hostile input, generated: scenario JSON (mutated bundled examples, random structures),
planner options and command lines. The invariant of every example: a finite plan that meets
its physics (eq 6, a continuous COG, the terminal condition), or an ``MpcpushError`` whose
message is one line; never another exception. Each example's time is bounded by the size
limits (mpcpush.scenario.limits), not by a timeout here.

The default suite runs a few hundred examples; ``-m slow`` runs more than 5 000. With
``MPCPUSH_FUZZ_COUNTS=FILE`` the counts of outcomes are written to FILE (JSON) at the end.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import save_fuzz_counts
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import mpcpush
from mpcpush.cli import main
from mpcpush.errors import MpcpushError
from mpcpush.examples import example_path, names

EXAMPLES = {n: json.loads(example_path(n).read_text()) for n in names()}
FAST_PLANNERS = ["analytic", "analytic", "preview", "lmpc"]
"""Planned in the fuzz (nmpc and preview-qp take seconds per plan: their options are fuzzed
through validation and construction, see test_fuzz_options)."""
COUNTS: Counter[str] = Counter()

TERMINAL_M = 1e-2  # terminal tolerance of every planner [m] (receding-horizon ones: 1 cm)


@pytest.fixture(scope="module", autouse=True)
def _write_counts() -> Iterator[None]:
    yield
    save_fuzz_counts(COUNTS)


# --- values a hostile or careless user gives -----------------------------------------------

SPECIAL = [None, True, False, 0, -1, 1, 0.0, -0.0, 1e-300, 5e-324, 1e-9, 1e-7, 1e6, 1e300,
           -1e300, 10**310, -(10**310), math.nan, math.inf, -math.inf, "", "1.6", "nan", "left",
           [], {}, [0.0], [0.0, 0.0, 0.0], [[0.0, 0.0]], {"x": 0.0}, [1e300, 1e300]]
leaves = st.one_of(
    st.sampled_from(SPECIAL).map(copy.deepcopy),
    st.none(), st.booleans(),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)
json_values = st.recursive(leaves, lambda kids: st.lists(kids, max_size=4)
                           | st.dictionaries(st.text(max_size=6), kids, max_size=4), max_leaves=12)
factors = st.sampled_from([0.0, -1.0, 1e-9, 1e-3, 0.1, 0.5, 0.9, 1.1, 2.0, 10.0, 100.0, 1e4, 1e9])


def children(node: Any) -> list:
    return list(node) if isinstance(node, dict) else list(range(len(node))) \
        if isinstance(node, list) else []


def draw_path(data: st.DataObject, raw: Any) -> tuple:
    """A path into the tree, drawn from the root down (every top-level key equally likely; at a
    container, stop or go on): ``()`` if the tree is empty."""
    path: tuple = ()
    node = raw
    while children(node):
        key = data.draw(st.sampled_from(children(node)), label="key")
        path, node = (*path, key), node[key]
        if not children(node) or data.draw(st.booleans(), label="stop"):
            break
    return path


def mutate(data: st.DataObject, raw: dict) -> dict:
    """One to three random edits of ``raw``: a value replaced (null, hostile, scaled or random),
    a key deleted, a list emptied or repeated, an unknown key added."""
    raw = copy.deepcopy(raw)
    for _ in range(data.draw(st.integers(1, 3), label="edits")):
        path = draw_path(data, raw)
        if not path:
            break
        parent = raw
        for k in path[:-1]:
            parent = parent[k]
        key, old = path[-1], parent[path[-1]]
        op = data.draw(st.sampled_from(["null", "special", "special", "scale", "scale", "random",
                                        "delete", "repeat", "add"]), label="op")
        if op == "null":
            parent[key] = None
        elif op == "special":
            parent[key] = copy.deepcopy(data.draw(st.sampled_from(SPECIAL)))
        elif op == "scale" and ((isinstance(old, float) and math.isfinite(old) and abs(old) < 1e300)
                                or (type(old) is int and abs(old) < 2**53)):
            parent[key] = old * data.draw(factors) + data.draw(st.sampled_from([0.0, 0.0, 0.05, -0.3]))
        elif op == "random":
            parent[key] = data.draw(json_values, label="value")
        elif op == "delete":
            del parent[key]
        elif op == "repeat" and isinstance(old, list):
            parent[key] = old * data.draw(st.sampled_from([0, 2, 5, 60]))
        elif op == "add" and isinstance(old, dict):
            old[data.draw(st.text(max_size=6))] = data.draw(json_values)
    return raw


# --- the invariant -------------------------------------------------------------------------


def assert_physical(p: mpcpush.Plan) -> None:
    """A returned plan: finite, sampled every dt at most, eq (6), a continuous COG, and its final
    state within 1 cm of the final reference ZMP (every terminal condition puts it there)."""
    for name, arr in p.arrays().items():
        assert np.all(np.isfinite(arr)), name
    dt = np.diff(p.t)
    assert np.all(dt > 0)
    w = p.omega
    assert np.abs(p.zmp - (p.com - p.com_acc / w**2)).max() <= 1e-9 * (1 + np.abs(p.zmp).max())
    # sampled COG continuous: a step of the position within what velocity and acceleration allow
    step = np.abs(np.diff(p.com, axis=0))
    v = np.maximum(np.abs(p.com_vel[:-1]), np.abs(p.com_vel[1:]))
    a = np.maximum(np.abs(p.com_acc[:-1]), np.abs(p.com_acc[1:]))
    assert np.all(step <= v * dt[:, None] + a * dt[:, None] ** 2 + 1e-9)
    assert np.abs(p.com[-1] - p.zmp_ref[-1]).max() <= TERMINAL_M


def outcome(kind: str, fn: Callable[[], Any]) -> str:
    """Run ``fn``; a plan must be physical, an error an MpcpushError on one line."""
    try:
        result = fn()
    except MpcpushError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg and len(msg) < 5000, msg
        COUNTS[f"{kind}: clean error"] += 1
        return "error"
    if isinstance(result, mpcpush.Plan):
        assert_physical(result)
    COUNTS[f"{kind}: valid"] += 1
    return "plan"


# --- scenario JSON -------------------------------------------------------------------------

FUZZ = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                     HealthCheck.data_too_large], database=None)


def _scenario_example(data: st.DataObject) -> None:
    raw = mutate(data, EXAMPLES[data.draw(st.sampled_from(sorted(EXAMPLES)), label="example")])
    planner = data.draw(st.sampled_from(FAST_PLANNERS), label="planner")
    outcome("scenario", lambda: mpcpush.plan(raw, planner))


@settings(FUZZ, max_examples=200)
@given(st.data())
def test_fuzz_mutated_scenarios(data: st.DataObject) -> None:
    """Mutated bundled scenarios: a physical plan or a one-line MpcpushError."""
    _scenario_example(data)


@pytest.mark.slow
@settings(FUZZ, max_examples=3500)
@given(st.data())
def test_fuzz_mutated_scenarios_slow(data: st.DataObject) -> None:
    """Mutated bundled scenarios, many more."""
    _scenario_example(data)


@settings(FUZZ, max_examples=60)
@given(json_values)
def test_fuzz_random_structures(raw: Any) -> None:
    """Random JSON structures as a scenario: a one-line MpcpushError."""
    assert outcome("structure", lambda: mpcpush.plan(raw)) == "error"


@pytest.mark.slow
@settings(FUZZ, max_examples=500)
@given(json_values)
def test_fuzz_random_structures_slow(raw: Any) -> None:
    """Random JSON structures as a scenario, many more."""
    assert outcome("structure", lambda: mpcpush.plan(raw)) == "error"


@settings(FUZZ, max_examples=30)
@given(st.sampled_from([None, 42, 4.2, b"three_steps", ["three_steps"], object(), "",
                        "no_such_example", "/", "/dev/null", "three_steps\0"]))
def test_fuzz_scenario_sources(source: Any) -> None:
    """Anything given where a scenario is taken: a one-line MpcpushError."""
    assert outcome("source", lambda: mpcpush.plan(source)) == "error"


file_contents = st.one_of(
    st.binary(max_size=60),
    st.sampled_from([b"", b"\xff\xfe{}", b"\xef\xbb\xbf{}", b"[" * 1000, b"[" * 100000,
                     b"{" * 5000, b"[" * 40 + b"]" * 40, b'{"com_height": 1' + b"0" * 310 + b"}",
                     b'{"com_height": 1' + b"0" * 5000 + b"}", b"NaN", b'{"a": Infinity}']),
    json_values.map(lambda v: json.dumps(v).encode()),
)


@settings(FUZZ, max_examples=40)
@given(file_contents)
def test_fuzz_scenario_files(tmp_path_factory: pytest.TempPathFactory, content: bytes) -> None:
    """Any bytes as a scenario file: a one-line MpcpushError naming the file or a field."""
    path = tmp_path_factory.mktemp("files") / "s.json"
    path.write_bytes(content)
    assert outcome("file", lambda: mpcpush.load_scenario(path)) == "error"


@pytest.mark.slow
@settings(FUZZ, max_examples=400)
@given(file_contents)
def test_fuzz_scenario_files_slow(tmp_path_factory: pytest.TempPathFactory, content: bytes) -> None:
    """Any bytes as a scenario file, many more."""
    path = tmp_path_factory.mktemp("files") / "s.json"
    path.write_bytes(content)
    assert outcome("file", lambda: mpcpush.load_scenario(path)) == "error"


# --- planner options -----------------------------------------------------------------------

PLAUSIBLE = {
    "horizon": st.floats(0.05, 3.0), "period": st.sampled_from([0.005, 0.01, 0.05, 0.1, 0.2]),
    "zmp_weight": st.floats(1e-3, 1e3), "jerk_weight": st.floats(1e-9, 1e-3),
    "state_weight": st.floats(0.0, 10.0), "terminal_weight": st.floats(0.0, 100.0),
    "points_per_period": st.integers(1, 4), "min_first_section": st.floats(0.0, 0.3),
    "solver": st.sampled_from([None, "osqp", "daqp", "quadprog", "clarabel", "proxqp", "ipopt"]),
    "bogus": st.just(1.0),
}
"""Option values a careful user gives (half the values drawn), the other half hostile."""
MPC = ["period", "horizon", "zmp_weight", "jerk_weight", "terminal_weight", "points_per_period",
       "solver"]
OPTIONS = {"analytic": ["min_first_section"], "lmpc": MPC, "nmpc": MPC,
           "preview": ["horizon", "zmp_weight", "state_weight", "jerk_weight"],
           "preview-qp": ["horizon", "zmp_weight", "state_weight", "jerk_weight", "solver"]}
"""Each planner's options (README), drawn three times in four; any name the fourth time."""
option_values = st.one_of(st.sampled_from(SPECIAL).map(copy.deepcopy), st.floats(),
                          st.integers(-5, 5000), st.sampled_from(["osqp", "x", "1.6"]))


def _options_example(data: st.DataObject) -> None:
    name = data.draw(st.sampled_from([*mpcpush.available_planners(), "magic", ""]), label="planner")
    pool = sorted(PLAUSIBLE) if data.draw(st.integers(0, 3)) == 0 else OPTIONS.get(name, ["bogus"])
    keys = data.draw(st.lists(st.sampled_from(pool), max_size=3, unique=True), label="option names")
    options = {k: data.draw(st.one_of(PLAUSIBLE[k], option_values), label=k) for k in keys}
    if name in FAST_PLANNERS:
        outcome("options", lambda: mpcpush.plan("three_steps", name, **options))
    else:  # slow planners: validation and construction, as plan() does before its first solve
        from mpcpush.planning.options import check_planner
        from mpcpush.planning.scenario_plan import planner_for

        sc = mpcpush.load_scenario("three_steps")
        size = sc.size()
        outcome("options", lambda: check_planner(planner_for(name, options), sc.dt, size.samples,
                                                 size.planned))


@settings(FUZZ, max_examples=80)
@given(st.data())
def test_fuzz_planner_options(data: st.DataObject) -> None:
    """Planner names and options of any type: a physical plan or a one-line MpcpushError."""
    _options_example(data)


@pytest.mark.slow
@settings(FUZZ, max_examples=600)
@given(st.data())
def test_fuzz_planner_options_slow(data: st.DataObject) -> None:
    """Planner names and options, many more."""
    _options_example(data)


# --- command lines -------------------------------------------------------------------------

words = st.one_of(st.sampled_from(["", "-", "--", "-h", "--bogus", "nan", "1e300", "analytic",
                                   ",", "analytic,analytic", "lmpc", "osqp", "x.npz", "x.png"]),
                  st.text(max_size=6))


def _file(tmp: Path, data: st.DataObject) -> str:
    """A scenario argument: an example name, a missing file, a directory, or a file whose
    content is mutated JSON, invalid UTF-8, deep nesting or a huge integer."""
    kind = data.draw(st.sampled_from(["example", "mutated", "bytes", "deep", "huge", "missing",
                                      "dir"]), label="scenario")
    if kind == "example":
        return data.draw(st.sampled_from(sorted(EXAMPLES)))
    if kind == "missing":
        return str(tmp / "missing.json")
    if kind == "dir":
        return str(tmp)
    path = tmp / f"s{data.draw(st.integers(0, 10**9))}.json"
    if kind == "mutated":
        raw = mutate(data, EXAMPLES[data.draw(st.sampled_from(sorted(EXAMPLES)))])
        path.write_text(json.dumps(raw))
    elif kind == "bytes":
        path.write_bytes(data.draw(st.binary(max_size=40)) + b"\xff\xfe")
    elif kind == "deep":
        path.write_text("[" * data.draw(st.sampled_from([40, 1000, 100000])))
    else:
        path.write_text('{"com_height": 1' + "0" * 310 + "}")
    return str(path)


def _target(tmp: Path, data: st.DataObject, suffix: str) -> str:
    return data.draw(st.sampled_from([str(tmp / f"out{suffix}"), str(tmp), "/dev/null",
                                      str(tmp / "missing" / f"x{suffix}"), str(tmp / "out.txt"),
                                      str(tmp / f"out{suffix}")]), label="target")


def _cli_example(tmp: Path, data: st.DataObject) -> None:
    cmd = data.draw(st.sampled_from(["plan", "plan", "compare", "examples", "planners", "bogus"]),
                    label="command")
    argv = [cmd]
    if cmd in ("plan", "compare"):
        argv.append(_file(tmp, data))
        argv += ["--planners", data.draw(st.sampled_from(["analytic", "analytic,preview",
                                                          "lmpc,analytic", ",", "x", "analytic,"]))
                 ] if cmd == "compare" else []
    flags = {"plan": ["--planner", "--out", "--plot", "--bogus"],
             "compare": ["--solver", "--plot", "--bogus"]}.get(cmd, ["--bogus", "-h"])
    for flag in data.draw(st.lists(st.sampled_from(flags), max_size=2, unique=True), label="flags"):
        if flag == "--out":
            argv += [flag, _target(tmp, data, ".npz")]
        elif flag == "--plot" and data.draw(st.integers(0, 4)) == 0:  # a PNG costs ~0.3 s
            argv += [flag, _target(tmp, data, ".png")]
        elif flag == "--planner":
            argv += [flag, data.draw(st.sampled_from([*FAST_PLANNERS, "magic", ""]))]
        elif flag in ("--bogus", "-h"):
            argv.append(flag)
        elif flag != "--plot":
            argv += [flag, data.draw(words)]
    if data.draw(st.booleans()):
        argv.append(data.draw(words))
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:  # --help (0) or an argparse error (2)
            rc = exc.code if isinstance(exc.code, int) else 2
    lines = [line for line in err.getvalue().splitlines()
             if not line.startswith("compare: ")]  # compare's progress lines, one per planner
    assert rc in (0, 1, 2, 3), (argv, rc, err.getvalue())
    assert "Traceback" not in err.getvalue()
    if rc == 2:
        assert len(lines) == 1 and lines[0].startswith("mpcpush: error: "), (argv, lines)
        COUNTS["cli: clean error"] += 1
    elif rc in (1, 3) and cmd == "plan":  # the plan leaves the support or misses its reference
        assert len(lines) == 1 and lines[0].startswith("mpcpush: plan failed: "), (argv, lines)
        COUNTS["cli: failed plan"] += 1
    else:
        assert not lines, (argv, lines)
        COUNTS["cli: ran"] += 1
    if rc == 0 and "--out" in argv and not out.getvalue().startswith("usage:"):  # not --help
        target = argv[argv.index("--out") + 1]
        assert f"wrote {target}" in out.getvalue() and Path(target).is_file()


@settings(FUZZ, max_examples=60)
@given(st.data())
def test_fuzz_cli(tmp_path_factory: pytest.TempPathFactory, data: st.DataObject) -> None:
    """`mpcpush plan/compare/examples/planners` with hostile arguments and files: exit 0/1, or
    2 with exactly one `mpcpush: error:` line; never a traceback or an internal error."""
    _cli_example(tmp_path_factory.mktemp("cli"), data)


@pytest.mark.slow
@settings(FUZZ, max_examples=600)
@given(st.data())
def test_fuzz_cli_slow(tmp_path_factory: pytest.TempPathFactory, data: st.DataObject) -> None:
    """Command lines, many more."""
    _cli_example(tmp_path_factory.mktemp("cli"), data)
