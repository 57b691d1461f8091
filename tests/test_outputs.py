"""Outputs that cannot be lost or half-written (mpcpush.files): run directories checked and
locked before any work, atomic files, summary.json last, SIGINT/SIGTERM at several moments,
two runs into one directory, and `plan --out` writing exactly its path."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import default_signals

from mpcpush.cli import main
from mpcpush.errors import ScenarioError
from mpcpush.files import LOCK, SUMMARY, Interrupted, OutputDir, check_file_target, write_file


def leftovers(path: Path) -> list[str]:
    """Temporary or lock files left in a run directory."""
    return sorted(p.name for p in path.iterdir() if p.name.startswith("."))


# --- a run directory -----------------------------------------------------------------------


def test_files_written_and_summary_last(tmp_path: Path) -> None:
    """Every file lands under its name, summary.json marks the run complete, nothing else is
    left (no temporary file, no lock)."""
    out = tmp_path / "run"
    with OutputDir(out) as o:
        o.write_npz("log.npz", {"t": np.arange(5.0)})
        o.write_json("extra.json", {"nan": float("nan"), "v": np.float64(2.5)})
        assert not (out / SUMMARY).exists()
        o.write_summary({"ok": True, "x": np.arange(2)})
    assert o.complete and list(o.files) == ["log.npz", "extra.json", SUMMARY]
    assert np.array_equal(np.load(out / "log.npz")["t"], np.arange(5.0))
    assert json.loads((out / "extra.json").read_text()) == {"nan": None, "v": 2.5}
    assert json.loads((out / SUMMARY).read_text()) == {"ok": True, "x": [0, 1]}
    assert leftovers(out) == []


def test_nothing_after_the_summary(tmp_path: Path) -> None:
    """A file written after summary.json is a programming error."""
    with OutputDir(tmp_path) as o:
        o.write_summary({})
        with pytest.raises(RuntimeError, match="last"):
            o.write_text("late.txt", "x")


def test_previous_summary_removed_on_entry(tmp_path: Path) -> None:
    """A new run into a finished run's directory removes its summary first: the directory never
    claims a run complete while another writes into it."""
    with OutputDir(tmp_path) as o:
        o.write_summary({"run": 1})
    with OutputDir(tmp_path) as o:
        assert not (tmp_path / SUMMARY).exists()
        o.write_text("log.txt", "2")
    assert not (tmp_path / SUMMARY).exists()


def test_failed_write_keeps_the_old_file(tmp_path: Path) -> None:
    """A writer that fails half-way leaves the previous file intact and no temporary file."""
    target = tmp_path / "a.npz"
    target.write_bytes(b"old")

    def broken(tmp: Path) -> None:
        tmp.write_bytes(b"half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_file(target, broken)
    assert target.read_bytes() == b"old" and leftovers(tmp_path) == []


@pytest.mark.parametrize("name", ["", ".", "..", "a/b", "../x", ".hidden"])
def test_output_names_are_plain(tmp_path: Path, name: str) -> None:
    """Output names are plain file names (no directories, no dot files: those are reserved)."""
    with OutputDir(tmp_path) as o, pytest.raises(ValueError, match="plain file name"):
        o.write_text(name, "x")


# --- --out targets -------------------------------------------------------------------------


def test_out_is_a_file(tmp_path: Path) -> None:
    """An existing file as --out is refused, naming --out and the path."""
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(ScenarioError, match=r"--out=.*f'?: exists and is not a directory"):
        OutputDir(f).__enter__()


def test_out_is_dev_null() -> None:
    """/dev/null as --out is refused (not a directory)."""
    with pytest.raises(ScenarioError, match="not a directory"):
        OutputDir("/dev/null").__enter__()


def test_out_under_a_file(tmp_path: Path) -> None:
    """A directory that cannot be created (its parent is a file) is refused before any work."""
    (tmp_path / "f").write_text("x")
    with pytest.raises(ScenarioError, match="cannot be created"):
        OutputDir(tmp_path / "f" / "run").__enter__()


def test_out_not_writable() -> None:
    """A directory where no file can be created is refused (/proc: not writable even by root)."""
    with pytest.raises(ScenarioError, match="not writable"):
        OutputDir("/proc").__enter__()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_out_read_only(tmp_path: Path) -> None:
    """A read-only directory is refused."""
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    with pytest.raises(ScenarioError, match="not writable"):
        OutputDir(ro).__enter__()


def test_out_created_with_parents(tmp_path: Path) -> None:
    """A missing directory is created with its parents."""
    with OutputDir(tmp_path / "a" / "b") as o:
        o.write_text("x.txt", "x")
    assert (tmp_path / "a" / "b" / "x.txt").read_text() == "x"


# --- two runs, stale locks -------------------------------------------------------------------

HOLD = textwrap.dedent("""
    import sys, time
    from mpcpush.files import OutputDir
    with OutputDir(sys.argv[1]) as out:
        print("locked", flush=True)
        time.sleep(60)
""")


def hold(path: Path) -> subprocess.Popen:
    """A process that holds ``path`` as its run directory (until killed)."""
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_signals)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "locked"
    return proc


def test_second_run_into_one_directory_is_refused(tmp_path: Path) -> None:
    """While one run holds a directory, a second one is refused, naming the first one's pid."""
    proc = hold(tmp_path)
    try:
        with pytest.raises(ScenarioError, match=rf"in use by another run \(pid {proc.pid}\b"):
            OutputDir(tmp_path).__enter__()
    finally:
        proc.kill()
        proc.wait()


def test_second_run_in_one_process_is_refused(tmp_path: Path) -> None:
    """Two OutputDir of one process on one directory: the second is refused."""
    with OutputDir(tmp_path), pytest.raises(ScenarioError, match="in use"):
        OutputDir(tmp_path).__enter__()


def test_stale_lock_of_a_killed_run_is_taken_over(tmp_path: Path) -> None:
    """A run killed with SIGKILL leaves its lock file; the next run takes it over and names the
    dead pid."""
    proc = hold(tmp_path)
    proc.kill()
    proc.wait()
    assert (tmp_path / LOCK).exists()
    with OutputDir(tmp_path) as o:
        o.write_summary({})
    assert o.stale_lock == proc.pid and leftovers(tmp_path) == []


# --- SIGINT and SIGTERM at several moments -----------------------------------------------------

JOB = textwrap.dedent("""
    import signal, sys, time
    from pathlib import Path
    import numpy as np
    from mpcpush.files import Interrupted, OutputDir

    out, moment = Path(sys.argv[1]), sys.argv[2]

    def ready():
        print("ready", flush=True)
        time.sleep(30)

    try:
        with OutputDir(out) as o:
            if moment == "simulating":
                ready()
            o.write_npz("log.npz", {"t": np.arange(1000.0)})
            if moment == "between files":
                ready()
            def slow(tmp):
                tmp.write_bytes(b"half a figure")
                ready()
            o.write_with("fig.png", slow)
            o.write_summary({"done": True})
    except Interrupted as exc:
        print(f"interrupted by {exc.name}", file=sys.stderr)
        sys.exit(128 + exc.signum)
""")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("moment", ["simulating", "between files", "writing a file"])
def test_signal_leaves_nothing_half_written(tmp_path: Path, sig: int, moment: str) -> None:
    """SIGINT or SIGTERM before any file, between two files or in the middle of one: exit
    128 + signal, one message, no summary, no temporary file, no lock; finished files intact."""
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-c", JOB, str(out), moment], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_signals)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + sig
    assert err.strip() == f"interrupted by {signal.Signals(sig).name}"
    files = sorted(p.name for p in out.iterdir())
    assert files == ([] if moment == "simulating" else ["log.npz"])
    if files:
        assert np.array_equal(np.load(out / "log.npz")["t"], np.arange(1000.0))


CLI = textwrap.dedent("""
    import sys
    from mpcpush.cli import main
    print("ready", flush=True)
    sys.exit(main(sys.argv[1:]))
""")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_cli_interrupted_while_planning(tmp_path: Path, sig: int) -> None:
    """`mpcpush plan` interrupted while planning (preview-qp takes seconds): one line, exit
    130 (SIGINT) or 143 (SIGTERM), no traceback, no --out file."""
    out = tmp_path / "p.npz"
    proc = subprocess.Popen([sys.executable, "-c", CLI, "plan", "three_steps", "--planner",
                             "preview-qp", "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                            preexec_fn=default_signals)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig
    assert err.strip() == f"mpcpush: interrupted by {signal.Signals(sig).name}"
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_cli_interrupt_names_the_incomplete_directory(monkeypatch: pytest.MonkeyPatch,
                                                      tmp_path: Path,
                                                      capsys: pytest.CaptureFixture) -> None:
    """A job interrupted inside an OutputDir: the one line names the directory left incomplete."""
    import mpcpush.cli as cli

    def job(args: object) -> int:
        with OutputDir(tmp_path):
            raise Interrupted(signal.SIGTERM)

    monkeypatch.setitem(cli.COMMANDS, "planners", job)
    assert main(["planners"]) == 143
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"mpcpush: interrupted by SIGTERM; {tmp_path} is incomplete (no summary.json, "
                   "no partial file)"]


# --- plan --out: exactly the path printed --------------------------------------------------


def test_plan_out_writes_exactly_its_path(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """`plan --out P.npz` writes P.npz, prints it, and leaves nothing else."""
    target = tmp_path / "p.npz"
    assert main(["plan", "three_steps", "--out", str(target)]) == 0
    assert f"wrote {target}\n" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.npz"]
    assert np.load(target)["com"].shape[1] == 2


def test_plan_out_replaces_an_existing_file(tmp_path: Path) -> None:
    """An existing .npz is replaced (atomically: by a rename)."""
    target = tmp_path / "p.npz"
    target.write_bytes(b"old")
    assert main(["plan", "three_steps", "--out", str(target)]) == 0
    assert np.load(target)["t"][0] == 0.0


@pytest.mark.parametrize(("target", "reason"), [
    ("{tmp}", "is a directory"),
    ("/dev/null", "not a regular file"),
    ("{tmp}/p", "must end in .npz"),
    ("{tmp}/p.txt", "must end in .npz"),
    ("{tmp}/missing/p.npz", "does not exist"),
    ("/proc/p.npz", "cannot write"),
])
def test_plan_out_refused_before_planning(tmp_path: Path, capsys: pytest.CaptureFixture,
                                          target: str, reason: str) -> None:
    """Bad --out targets: exit 2, one line naming --out and why, before planning (no summary
    printed), and nothing written."""
    arg = target.format(tmp=tmp_path)
    assert main(["plan", "three_steps", "--out", arg]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"mpcpush: error: --out='{arg}': ") and reason in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_failed_plan_keeps_the_old_out_file(tmp_path: Path) -> None:
    """A plan that fails leaves an existing --out file as it was."""
    target = tmp_path / "p.npz"
    target.write_bytes(b"old")
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    assert main(["plan", str(bad), "--out", str(target)]) == 2
    assert target.read_bytes() == b"old"


def test_file_target_refuses_nul() -> None:
    """A path with a NUL character is refused as a bad input."""
    with pytest.raises(ScenarioError, match="NUL"):
        check_file_target("a\0.npz", ".npz")
