"""The command line: subcommands, outputs, and one-line errors with exit status 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mpcpush.cli import example_path, main


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """The installed command line, run outside the source tree (so the installed package runs)."""
    return subprocess.run([sys.executable, "-m", "mpcpush", *args], capture_output=True, text=True,
                          timeout=120, cwd=cwd)


def test_planners_lists_analytic(capsys: pytest.CaptureFixture) -> None:
    """`mpcpush planners` lists the analytic planner and the QP solvers."""
    assert main(["planners"]) == 0
    out = capsys.readouterr().out
    assert "analytic" in out and "QP solvers" in out


def test_plan_writes_npz_with_contract_arrays(tmp_path: Path) -> None:
    """`mpcpush plan --out` writes t, com, com_vel, com_acc, zmp, zmp_ref and knots."""
    out = tmp_path / "plan.npz"
    assert main(["plan", str(example_path("three_steps")), "--out", str(out)]) == 0
    data = np.load(out)
    n = len(data["t"])
    for key in ("com", "com_vel", "com_acc", "zmp", "zmp_ref"):
        assert data[key].shape == (n, 2)
    assert data["knots"][0] == 0.0


def test_plan_plot_is_written(tmp_path: Path) -> None:
    """`--plot` writes a PNG headlessly."""
    png = tmp_path / "plan.png"
    assert main(["plan", str(example_path("replan_shorter")), "--plot", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["plan", "missing.json"], "missing.json"),
        (["plan", "{example}", "--planner", "nope"], "nope"),
        (["plan", "{bad}"], "com_height"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path: Path, args: list[str], needle: str) -> None:
    """Bad input prints one line naming the problem on stderr, no traceback, exit 2."""
    bad = tmp_path / "bad.json"
    raw = json.loads(example_path("three_steps").read_text())
    raw["com_height"] = -1
    bad.write_text(json.dumps(raw))
    args = [a.format(example=example_path("three_steps"), bad=bad) for a in args]
    proc = run(*args, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in proc.stderr


def one_error_line(err: str) -> str:
    """The single stderr line of a refused command (fails if there are more)."""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mpcpush: error: "), lines
    return lines[0]


@pytest.mark.parametrize(("argv", "needle"), [
    ([], "the following arguments are required: COMMAND"),
    (["bogus"], "COMMAND='bogus': invalid choice"),
    (["plan"], "the following arguments are required: scenario (see `mpcpush plan --help`)"),
    (["plan", "three_steps", "--bogus"], "unrecognized arguments: --bogus"),
    (["push", "--out", "x", "--mass", "heavy"], "--mass='heavy': invalid float value"),
])
def test_argparse_errors_are_one_line(capsys: pytest.CaptureFixture, argv: list[str],
                                      needle: str) -> None:
    """Usage errors: exit 2 and one `mpcpush: error:` line, no usage block."""
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert needle in one_error_line(capsys.readouterr().err)


@pytest.mark.parametrize(("cmd", "needle"), [
    ("plan", "--planner PLANNER registry name (see `mpcpush planners`) (default: analytic)"),
    ("push", "(default: force)"),
    ("compare", "(default: every available planner, analytic,"),
])
def test_help_shows_defaults(capsys: pytest.CaptureFixture, cmd: str, needle: str) -> None:
    """`--help` shows each option's default."""
    with pytest.raises(SystemExit) as info:
        main([cmd, "--help"])
    assert info.value.code == 0
    assert needle in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize(("planners", "reason"), [
    (",", "no planner named"),
    ("analytic,", "an empty name between commas"),
    ("analytic,analytic", "analytic listed twice"),
    ("analytic,foo", "unknown planner 'foo'"),
])
def test_compare_planner_lists_refused(capsys: pytest.CaptureFixture, planners: str,
                                       reason: str) -> None:
    """`compare --planners` with no name, an empty one, a repeated or unknown one: exit 2 before
    planning, one line."""
    assert main(["compare", "three_steps", "--planners", planners]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and reason in one_error_line(cap.err)


def test_compare_solver_needs_a_qp_planner(capsys: pytest.CaptureFixture) -> None:
    """`--solver` without a planner taking a QP solver (lmpc, preview-qp, herdt) in --planners
    would be ignored: refused."""
    assert main(["compare", "three_steps", "--planners", "analytic,preview", "--solver", "osqp"]) == 2
    assert "--solver='osqp': only preview-qp, lmpc, herdt take a QP solver" in one_error_line(
        capsys.readouterr().err)


def test_compare_solver_reaches_every_qp_planner(capsys: pytest.CaptureFixture) -> None:
    """`--solver osqp` with herdt (a QP planner like lmpc) is taken, not refused."""
    assert main(["compare", "three_steps", "--planners", "analytic,herdt", "--solver", "osqp",
                 "--quiet"]) in (0, 1)
    assert "--solver" not in capsys.readouterr().err


def test_internal_error_is_one_line_exit_70(monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture) -> None:
    """An exception that is not an MpcpushError (a bug): exit 70, one line naming it a bug,
    no traceback."""
    import mpcpush.cli as cli

    def buggy(args: object) -> int:
        return 1 // 0

    monkeypatch.setitem(cli.COMMANDS, "planners", buggy)
    assert main(["planners"]) == 70
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mpcpush: internal error (a bug in mpcpush")
    assert "ZeroDivisionError" in err[0]


def test_examples_by_name(capsys: pytest.CaptureFixture) -> None:
    """`mpcpush examples` lists every bundled example and sweep with its description."""
    assert main(["examples"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out] == ["disturbed", "replan_shorter", "three_steps",
                                                 "push_map", "speed_vs_mass"]
    assert all(len(line.split()) > 3 for line in out)


def test_all_errors_of_a_scenario_on_one_line(tmp_path: Path) -> None:
    """A scenario file with several bad fields: one line listing each `path=value: reason`."""
    raw = json.loads(example_path("three_steps").read_text())
    raw["foot"] = None
    raw["footsteps"][1]["x"] = 1e300
    raw["timing"]["double_support"] = 1e-7
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(raw))
    proc = run("plan", str(bad), cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    line = one_error_line(proc.stderr)
    for part in ("foot=None: expected an object", "footsteps[1].x=1e+300: must be in [-1000, 1000] m",
                 "timing.double_support=1e-07: shorter than 4 dt = 0.02 s"):
        assert part in line


def test_figures_none_writes_the_summary_and_the_log_only(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture) -> None:
    """`push --figures none`: summary.json and log.npz, no PNG, each file reported; `walk`'s
    flag sets its options' ``plots``."""
    from mpcpush.cli import parser
    from mpcpush.cli_flags import walk_options

    out = tmp_path / "run"
    assert main(["push", "--duration", "0.5", "--figures", "none", "--quiet", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == ["log.npz", "summary.json"]
    wrote = [line for line in capsys.readouterr().out.splitlines() if line.startswith("wrote ")]
    assert len(wrote) == 2
    for flag, plots in (([], True), (["--figures", "png"], True), (["--figures", "none"], False)):
        options, _ = walk_options(parser().parse_args(["walk", "--out", "x", *flag]))
        assert options.plots is plots
