"""Run files and run flags: ``push``/``walk --config`` (a sweep's [base] keys, or a run's own
summary.json), flags over the file, ``--force``, ``--version``, unknown flags, the push report."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from mpcpush import __version__
from mpcpush.cli import main, parser
from mpcpush.cli_flags import fixed, push_options, push_report, walk_options
from mpcpush.jobs.push import PushOptions, run_push, write_outputs


def args_of(*argv: str):
    return parser().parse_args(list(argv))


def one_error(capsys: pytest.CaptureFixture) -> str:
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def same_arrays(a, b) -> list[str]:
    """The names of the arrays of ``a`` that differ in ``b`` (NaN equal to NaN)."""
    assert set(a) == set(b)
    return [k for k in a if not np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f")]


def test_config_from_a_summary_gives_the_same_log(tmp_path: Path) -> None:
    """The options `push --config RUN/summary.json` builds simulate the same log again."""
    first = run_push(PushOptions(duration=0.5, mass=8.0, friction=0.4))
    write_outputs(first, tmp_path, figures=False)
    options = push_options(args_of("push", "--config", str(tmp_path / "summary.json"), "--out", "x"))
    again = run_push(options)
    assert same_arrays(dict(np.load(tmp_path / "log.npz")), {**again.arrays, **again.video_log}) == []


@pytest.mark.slow
def test_push_config_from_its_summary_gives_the_same_log(tmp_path: Path) -> None:
    """`mpcpush push --config RUN/summary.json` writes the same log.npz (~10 s)."""
    first, again = tmp_path / "first", tmp_path / "again"
    assert main(["push", "--duration", "0.5", "--force", "60", "--mass", "8", "--quiet",
                 "--out", str(first)]) == 0
    assert main(["push", "--config", str(first / "summary.json"), "--quiet", "--out", str(again)]) == 0
    assert same_arrays(np.load(first / "log.npz"), np.load(again / "log.npz")) == []


def test_summary_options_as_toml_give_the_same_options(tmp_path: Path) -> None:
    """A summary's options written as TOML (nested tables) are the same options."""
    options = PushOptions(mass=8.0, friction=0.4).resolved()
    lines = []

    def table(prefix: str, values: dict) -> None:
        nested = {k: v for k, v in values.items() if isinstance(v, dict)}
        lines.append(f"[{prefix}]" if prefix else "")
        for k, v in values.items():
            if k not in nested and v is not None:
                lines.append(f"{k} = {json.dumps(v)}")
        for k, v in nested.items():
            table(f"{prefix}.{k}" if prefix else k, v)

    table("", options.to_dict())
    (tmp_path / "run.toml").write_text("\n".join(lines) + "\n")
    assert push_options(args_of("push", "--config", str(tmp_path / "run.toml"), "--out", "x")) == options


def test_flags_override_the_run_file(tmp_path: Path) -> None:
    """A flag given wins over the file; the file's other keys stay."""
    (tmp_path / "run.toml").write_text("mass = 10\nfriction = 0.4\n")
    options = push_options(args_of("push", "--config", str(tmp_path / "run.toml"), "--friction",
                                   "0.5", "--out", "x"))
    assert (options.mass, options.friction) == (10.0, 0.5)


def test_force_sets_the_desired_force_alone() -> None:
    """`--force 50` sets impedance.desired_force; the robot's push cap stays."""
    options = push_options(args_of("push", "--force", "50", "--out", "x"))
    robot = PushOptions().resolved().impedance
    assert (options.desired_force, options.impedance.max_push) == (50.0, robot.max_push)


def test_hold_defaults_to_the_given_force() -> None:
    """`--hold T0:T1` resists with up to the desired force in effect (here `--force 40`)."""
    options = push_options(args_of("push", "--force", "40", "--hold", "1:2", "--out", "x"))
    assert options.hold.max_force == 40.0


def test_walk_config_sets_the_generated_walk(tmp_path: Path) -> None:
    """A walk run file's steps and planner reach WalkOptions; no scenario: a generated walk."""
    (tmp_path / "walk.toml").write_text('steps = 3\nplanner = "preview"\n')
    options, scenario = walk_options(args_of("walk", "--config", str(tmp_path / "walk.toml"), "--out", "x"))
    assert (options.steps, options.planner, scenario) == (3, "preview", None)


def test_bad_run_file_key_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """An unknown key of a run file: exit 2, one line naming it."""
    (tmp_path / "run.toml").write_text("mas = 5\n")
    assert main(["push", "--config", str(tmp_path / "run.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "mas=5" in one_error(capsys)


def test_version(capsys: pytest.CaptureFixture) -> None:
    """`mpcpush --version` prints the package version."""
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out.strip() == f"mpcpush {__version__}"


def test_unknown_flag_points_to_the_subcommand_help(capsys: pytest.CaptureFixture) -> None:
    """`push --forse 3`: the subcommand's help and the closest flag are named."""
    with pytest.raises(SystemExit) as info:
        main(["push", "--forse", "3", "--out", "x"])
    line = one_error(capsys)
    assert info.value.code == 2
    assert "(did you mean --force?)" in line and "`mpcpush push --help`" in line


def test_push_report_has_no_negative_zero_nor_empty_steps() -> None:
    """A robot that stood still: `walking 0.000 m/s` and `no step`."""
    summary = {"mode": "force", "object_mass": 5.0, "friction": 0.3, "planner": "analytic",
               "outcome": "ok", "fell": False, "object_displacement": -0.0001,
               "step_lengths_measured_m": [], "mean_walking_speed": -0.0002,
               "zmp_margin_measured_min_m": 0.05, "zmp_margin_planned_min_m": 0.06,
               "zmp_margin_planned_measured_force_min_m": 0.04, "sole_slip_max_m": 0.001,
               "landing_error_max_m": None, "hand_force_single_support_max_n": 0.0,
               "object_motion_single_support_max_m": 0.0, "hand_force_peak_n": 70.0,
               "hand_force_tracking_rms_n": 5.0, "max_tilt_deg": 1.0, "replan_times_us": [],
               "real_time_factor": 0.5}
    text = push_report(summary)
    assert "walking 0.000 m/s" in text and "no step" in text and "-0.000" not in text


def test_fixed_keeps_the_sign_of_nonzero_values() -> None:
    """`fixed` drops only the sign of a value that rounds to zero."""
    assert (fixed(-0.0004), fixed(-0.002)) == ("0.000", "-0.002")


def test_control_rate_help_lists_every_rate(capsys: pytest.CaptureFixture) -> None:
    """`push --help` lists 166.667 Hz among the control rates."""
    with pytest.raises(SystemExit):
        main(["push", "--help"])
    assert "166.667" in capsys.readouterr().out


@pytest.mark.parametrize(("make", "reason"), [
    (lambda p: os.mkfifo(p), "FIFO"),
    (lambda p: p.mkdir(), "directory"),
    (lambda p: p.write_text("a = " + "[" * 100_000), "TOML"),
    (lambda p: p.write_bytes(b"mass = 3\n# \xff\xfe\n"), "UTF-8"),
    (lambda p: p.write_text("# " + "x" * 1_100_000), "bytes"),
])
def test_hostile_run_file_is_one_line_at_once(tmp_path: Path, capsys: pytest.CaptureFixture,
                                              make, reason: str) -> None:
    """A run file read as every input file is: a FIFO does not hang, a directory, TOML nested
    100 000 deep, bytes that are not UTF-8 and a file over the 1 MB cap are each one line
    naming the file, exit 2, nothing written."""
    run = tmp_path / "run.toml"
    make(run)
    assert main(["push", "--config", str(run), "--out", str(tmp_path / "out")]) == 2
    line = one_error(capsys)
    assert "--config" in line and str(run) in line and reason in line, line
    assert not (tmp_path / "out").exists()
