"""Nothing let in, nothing lost: no module from the working directory in a sweep's workers, no
write through a symbolic link, special and hostile input files refused in one line, sweeps
locked and capped, plans that leave the support not a success, the log streamed to disk."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest
from hang_guard import hang_guard

from mpcpush.cli import main
from mpcpush.errors import MpcpushError, ScenarioError
from mpcpush.files import LOCK, DirLock, OutputDir, write_npz_file

MARKER_MODULE = """
import os, sys
here = os.path.dirname(os.path.abspath(__file__))
open(os.path.join(here, "MARKER-%s-%d" % (__name__, os.getpid())), "w").close()
# then behave as the real module, so that nothing but the marker shows the import
del sys.modules[__name__]
sys.path[:] = [p for p in sys.path if p not in ("", ".", here)]
sys.modules[__name__] = __import__(__name__)
"""
"""A module that leaves a marker file next to itself when imported, then is the real one."""

ROUND_TRIP_ATOL = 1e-12
"""Arrays written and read back (the spool, the streamed npz): within this [units of the array;
its values here are below 1e4] (measured: equal bit for bit; no arithmetic touches them)."""
ONE_RUN = 'job = "push"\n[base]\nduration = 0.5\n[axes]\nmass = [5]\n'
"""A sweep of one 0.5 s push."""


def mpcpush_script() -> str:
    """The console script of this environment (its sys.path[0] is its own folder)."""
    return str(Path(sys.executable).with_name("mpcpush"))


def run_cli(*argv: str) -> tuple[int, str]:
    """``main(argv)`` in this process: the exit code and stderr."""
    err = io.StringIO()
    with redirect_stdout(io.StringIO()), redirect_stderr(err):
        try:
            rc = main(list(argv))
        except SystemExit as exc:
            rc = exc.code if isinstance(exc.code, int) else 2
    return rc, err.getvalue()


def assert_one_line(err: str, *words: str) -> None:
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("mpcpush: error: "), err
    assert "=" in lines[0] and all(w in lines[0] for w in words), lines[0]


# --- the working directory ------------------------------------------------------------------


SPAWN_WORKER = """
import multiprocessing, os, sys
from concurrent.futures import ProcessPoolExecutor
from mpcpush.sweeps.engines import blas_env
os.chdir(sys.argv[1])  # now "" on sys.path is that directory, as under `python -m mpcpush`
with blas_env():  # as the local engine starts its workers
    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
    print(pool.submit(os.getpid).result())
pool.shutdown()
"""
"""A driver that starts one worker the way the local engine does from the directory argv[1],
which is on its sys.path (as "", started with -c elsewhere: it imports the real modules)."""


@pytest.mark.parametrize("module", ["multiprocessing.py", "numpy.py"])
def test_spawned_workers_import_nothing_from_the_working_directory(tmp_path, module) -> None:
    """A worker started where a ``multiprocessing.py`` or ``numpy.py`` lies imports it in no
    process (workers and multiprocessing's resource tracker: PYTHONSAFEPATH, a clean sys.path);
    a whole sweep: tests/test_fuzz_hostile.py, -m slow."""
    (tmp_path / module).write_text(MARKER_MODULE)
    (tmp_path / "here").mkdir()
    done = subprocess.run([sys.executable, "-c", SPAWN_WORKER, str(tmp_path)], cwd=tmp_path / "here",
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().isdigit()
    assert sorted(p.name for p in tmp_path.glob("MARKER-*")) == []


def test_worker_sys_path_without_the_working_directory(tmp_path) -> None:
    """The sys.path given to workers drops "", "." and the working directory, keeps the rest."""
    from mpcpush.sweeps.workers import worker_sys_path

    path = ["", str(tmp_path), ".", "/usr/lib/python3", str(tmp_path / "sub")]
    assert worker_sys_path(path, str(tmp_path)) == ["/usr/lib/python3", str(tmp_path / "sub")]


# --- no write through a link ----------------------------------------------------------------


def test_lock_that_is_a_symlink_is_refused_and_its_target_untouched(tmp_path) -> None:
    """A ``.mpcpush.lock`` symlink is refused in one line; the file it points to is unchanged."""
    target = tmp_path / "precious.txt"
    target.write_text("keep me")
    out = tmp_path / "out"
    out.mkdir()
    (out / LOCK).symlink_to(target)
    with pytest.raises(ScenarioError, match="symbolic link"):
        OutputDir(out).__enter__()
    assert target.read_text() == "keep me"


def test_output_directory_holding_a_symlink_is_refused(tmp_path) -> None:
    """A push into a directory where ``log.npz`` is a symlink exits 2 before any work and leaves
    the link's target as it was."""
    target = tmp_path / "elsewhere.npz"
    target.write_bytes(b"old")
    out = tmp_path / "out"
    out.mkdir()
    (out / "log.npz").symlink_to(target)
    rc, err = run_cli("push", "--duration", "0.5", "--quiet", "--out", str(out))
    assert rc == 2
    assert_one_line(err, "symbolic link", "'log.npz'")
    assert target.read_bytes() == b"old"


def test_plan_out_that_is_a_symlink_is_refused(tmp_path) -> None:
    """``plan --out LINK.npz`` is refused; the link's target keeps its bytes."""
    target = tmp_path / "target.npz"
    target.write_bytes(b"old")
    (tmp_path / "link.npz").symlink_to(target)
    rc, err = run_cli("plan", "three_steps", "--out", str(tmp_path / "link.npz"))
    assert rc == 2
    assert_one_line(err, "--out=", "symbolic link")
    assert target.read_bytes() == b"old"


@pytest.mark.parametrize("link", ["run.mp4", "run.part.mp4"])
def test_video_through_a_symlink_is_refused(tmp_path, link) -> None:
    """A ``--video`` path, or the ``.part.mp4`` ffmpeg writes first, that is a symlink is
    refused before simulating; the target keeps its bytes."""
    from mpcpush.output.video import check_video

    target = tmp_path / "target.txt"
    target.write_bytes(b"old")
    (tmp_path / link).symlink_to(target)
    with pytest.raises(ScenarioError, match="symbolic link"):
        check_video(tmp_path / "run.mp4")
    assert target.read_bytes() == b"old"


def test_empty_out_is_refused(tmp_path, monkeypatch) -> None:
    """``push --out ""`` exits 2 naming --out; nothing is written in the working directory."""
    monkeypatch.chdir(tmp_path)
    rc, err = run_cli("push", "--duration", "0.5", "--quiet", "--out", "")
    assert rc == 2
    assert_one_line(err, "--out=''")
    assert list(tmp_path.iterdir()) == []


def test_sweep_run_directory_that_is_a_symlink_is_refused(tmp_path) -> None:
    """A symlink among a sweep's ``runs/`` stops the sweep before any run; its target directory
    stays empty."""
    from mpcpush.sweeps.engines import LocalEngine
    from mpcpush.sweeps.run import run_sweep
    from mpcpush.sweeps.spec import load_sweep

    spec = load_sweep({"job": "push", "base": {"duration": 0.5}, "axes": {"mass": [5]}})
    outside = tmp_path / "outside"
    outside.mkdir()
    (tmp_path / "out" / "runs").mkdir(parents=True)
    (tmp_path / "out" / "runs" / spec.runs[0].run_id).symlink_to(outside)
    with pytest.raises(ScenarioError, match="symbolic link"):
        run_sweep(spec, tmp_path / "out", LocalEngine(workers=1), progress=False)
    assert list(outside.iterdir()) == []


def test_second_sweep_into_the_same_out_is_refused(tmp_path) -> None:
    """While a sweep holds ``--out``, another one into it is refused, naming the first one's pid."""
    from mpcpush.sweeps.engines import LocalEngine
    from mpcpush.sweeps.run import run_sweep
    from mpcpush.sweeps.spec import load_sweep

    spec = load_sweep({"job": "push", "base": {"duration": 0.5}, "axes": {"mass": [5]}})
    with DirLock(tmp_path, "--out"):
        with pytest.raises(ScenarioError, match=f"in use by another run \\(pid {os.getpid()}"):
            run_sweep(spec, tmp_path, LocalEngine(workers=1), progress=False)
    assert not (tmp_path / "runs").exists()


def test_resume_removes_the_temporaries_of_an_interrupted_sweep(tmp_path) -> None:
    """The temporary files a killed sweep left (in --out and in run directories) are removed
    when it starts again; finished files stay."""
    from mpcpush.sweeps.run import prepare

    run = tmp_path / "runs" / "0123456789abcdef"
    run.mkdir(parents=True)
    left = [tmp_path / ".results.csv.tmp-123", run / ".log.npz.tmp-456", run / ".run.tmp-7-0.json"]
    for path in left:
        path.write_bytes(b"")
    (run / "summary.json").write_text("{}")
    prepare(tmp_path)
    assert [p for p in left if p.exists()] == []
    assert (run / "summary.json").exists()


# --- input files ------------------------------------------------------------------------------


@pytest.fixture
def special_files(tmp_path) -> dict[str, Path]:
    """A FIFO, a symlink to /dev/zero, a directory, a non-UTF-8 file and a file over the size
    limit, each named like a robot profile."""
    os.mkfifo(tmp_path / "fifo.toml")
    (tmp_path / "zero.toml").symlink_to("/dev/zero")
    (tmp_path / "dir.toml").mkdir()
    (tmp_path / "latin.toml").write_bytes(b'name = "caf\xe9"\n')
    with open(tmp_path / "huge.toml", "wb") as f:
        f.truncate(2_000_000)  # sparse: no disk used
    return {p.stem: p for p in tmp_path.iterdir()}


@pytest.mark.parametrize("kind, reason", [
    ("fifo", "is a FIFO"), ("zero", "is a character device"), ("dir", "is a directory"),
    ("latin", "not UTF-8 text (byte 0xe9"), ("huge", "2000000 bytes"),
])
def test_special_profile_files_are_one_line(special_files, kind, reason) -> None:
    """A robot profile that is not a small regular UTF-8 file: exit 2 naming it, at once (a FIFO
    is opened without blocking)."""
    with hang_guard():  # a FIFO opened for a blocking read would never return
        rc, err = run_cli("push", "--robot", str(special_files[kind]), "--quiet", "--out",
                          str(special_files["dir"].parent / "out"))
    assert rc == 2
    assert_one_line(err, "robot=", reason)


@pytest.mark.parametrize("command", ["plan", "sweep"])
def test_special_scenario_and_spec_files_are_one_line(special_files, command) -> None:
    """A FIFO as a scenario or a sweep spec is refused in one line, without hanging."""
    fifo = str(special_files["fifo"])
    argv = ["plan", fifo] if command == "plan" else ["sweep", fifo, "--out", fifo + ".out"]
    rc, err = run_cli(*argv)
    assert rc == 2
    assert_one_line(err, "is a FIFO")


def user_profile(tmp_path: Path, urdf: str) -> Path:
    """The test robot profile of test_robot_profiles, its URDF text ``urdf``."""
    from test_robot_profiles import USER_TOML

    (tmp_path / "robot.urdf").write_text(urdf)
    path = tmp_path / "robot.toml"
    path.write_text(USER_TOML)
    return path


@pytest.mark.parametrize("case, reason", [
    ("entities", "XML with a DTD or entities is refused"),
    ("external", "XML with a DTD or entities is refused"),
    ("truncated", "not valid XML"),
    ("passwd", "not valid XML"),
    ("root", "not a URDF"),
])
def test_hostile_urdf_is_one_line(tmp_path, case, reason) -> None:
    """A profile's URDF with entities, truncated, not XML or not a robot: exit 2 naming
    model.urdf (entities are never expanded)."""
    from mpcpush.models.humanoid import humanoid_urdf

    urdf = humanoid_urdf()
    text = {
        "entities": '<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;">]>\n'
                    + urdf.replace('<robot name="', '<robot name="&b;', 1),
        "external": '<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
                    + urdf.replace('<robot name="', '<robot name="&x;', 1),
        "truncated": urdf[: len(urdf) // 2],
        "passwd": "root:x:0:0:root:/root:/bin/bash\n",
        "root": "<mujoco/>",
    }[case]
    rc, err = run_cli("push", "--robot", str(user_profile(tmp_path, text)), "--quiet",
                      "--out", str(tmp_path / "out"))
    assert rc == 2
    assert_one_line(err, "model.urdf=", reason)


def test_custom_urdf_prints_no_mujoco_warnings(tmp_path, capfd) -> None:
    """Compiling a URDF whose visual and collision share names writes nothing on stderr."""
    from mpcpush.models.humanoid import humanoid_urdf
    from mpcpush.models.profile import load_profile_file
    from mpcpush.models.spec import scene_spec

    urdf = humanoid_urdf()
    assert urdf.count('<collision name="') > 0  # the duplicates MuJoCo warns about
    scene_spec(load_profile_file(user_profile(tmp_path, urdf))).compile()
    assert capfd.readouterr().err == ""


# --- huge numbers, sweep sizes, plans -----------------------------------------------------------


@pytest.mark.parametrize("argv, field", [
    (["push", "--mass", "1e308"], "mass=1e+308"),
    (["push", "--friction", "1e308"], "friction=1e+308"),
    (["push", "--push-robot", "0.1:1e308:10,0"], "push_robot="),
    (["push", "--disturb", "0.1:0.3:1e308"], "disturb="),
])
def test_huge_numbers_are_one_line(tmp_path, argv, field) -> None:
    """Values beyond the physical limits (limits.py) exit 2 naming the value, before any work."""
    rc, err = run_cli(*argv, "--duration", "5", "--quiet", "--out", str(tmp_path / "out"))
    assert rc == 2
    assert_one_line(err, field)
    assert not (tmp_path / "out").exists()


def test_huge_scenario_timing_is_one_line(tmp_path) -> None:
    """``timing.single_support = 1e308`` is refused by name (no overflow)."""
    from conftest import example

    sc = example("three_steps")
    sc["timing"]["single_support"] = 1e308
    (tmp_path / "sc.json").write_text(json.dumps(sc))
    rc, err = run_cli("plan", str(tmp_path / "sc.json"))
    assert rc == 2
    assert_one_line(err, "timing.single_support=1e+308", "the plan would last 1e+308 s or more")


@pytest.mark.parametrize("spec", [
    {"job": "push", "samples": 2**63 - 1},
    {"job": "push", "samples": 10**9, "axes": {"mass": {"min": 1, "max": 30}}},
    {"job": "push", "axes": {"mass": list(range(1, 101)), "friction": [0.05 * k for k in range(1, 11)],
                             "duration": [1.0 + k for k in range(11)]}},
])
def test_sweep_size_capped_before_expansion(spec, monkeypatch) -> None:
    """A sweep beyond limits.max_sweep_runs is refused, its size computed, never expanded (the
    expansion into runs is not called)."""
    from mpcpush.sweeps import spec as sweep_spec

    def expanded(*args, **kwargs):
        raise AssertionError("the runs were expanded before the size was checked")

    monkeypatch.setattr(sweep_spec, "_runs", expanded)
    with pytest.raises(sweep_spec.SweepSpecError, match=r"limits\.max_sweep_runs"):
        sweep_spec.load_sweep(spec)


def test_sweep_job_of_the_wrong_type_is_an_error() -> None:
    """``job = ["push"]`` is a SweepSpecError naming job, not a TypeError."""
    from mpcpush.sweeps.spec import SweepSpecError, load_sweep

    with pytest.raises(SweepSpecError, match=r"job=\['push'\]"):
        load_sweep({"job": ["push"]})


def test_plan_that_leaves_the_support_exits_1(tmp_path) -> None:
    """A kick that throws the plan's ZMP outside the soles: exit 1, one line with the margin."""
    from conftest import example

    sc = example("three_steps")
    sc["disturbances"] = [{"t": 0, "com_vel_delta": [0.5, 0]}]
    (tmp_path / "sc.json").write_text(json.dumps(sc))
    rc, err = run_cli("plan", str(tmp_path / "sc.json"))
    assert rc == 1
    assert err.startswith("mpcpush: plan failed: planner analytic: the plan's ZMP leaves the support: "
                          "min ZMP margin -") and len(err.splitlines()) == 1


def test_plan_verdict_names_a_missed_reference() -> None:
    """A plan inside the support but 0.2 m from its reference ZMP exits 3 naming the distance."""
    from mpcpush.jobs.outcome import EXIT_TRACKING, plan_verdict

    t = np.linspace(0.0, 1.0, 11)
    zmp = np.zeros((11, 2))
    code, line = plan_verdict(t, zmp, zmp + np.array([0.2, 0.0]), np.full(11, 0.05))
    assert code == EXIT_TRACKING and "max |ZMP - ref| 0.2000 m" in line


# --- the public API ---------------------------------------------------------------------------------


@pytest.mark.parametrize("call", [
    "run_push({})", "run_push(None)", "walk(None, {})", "get_planner(np.array(np.nan))",
    "get_planner('analytic', min_first_section=np.array([1.0, 2.0]))", "omega(Path('x'))",
    "omega(0.8, None)", "PushOptions(loop='')", "PushOptions(timing={})", "PushOptions(mass=10**400)",
    "PushOptions(planner={})", "LIPMState.make(None, (0, 0), (0, 0), (0, 0))",
    "LIPMState.make(0.0, {}, (0, 0), (0, 0))", "LoopOptions(control_every=10**400)",
    "WalkOptions(settle={})",
])
def test_api_wrong_types_raise_mpcpush_errors(call) -> None:
    """Wrong types at the API's entry points raise an MpcpushError, not AttributeError/TypeError."""
    from mpcpush import LIPMState, get_planner, omega  # noqa: F401
    from mpcpush.jobs.push import PushOptions, run_push  # noqa: F401
    from mpcpush.jobs.walk import WalkOptions, walk  # noqa: F401
    from mpcpush.loop.closed_loop import LoopOptions  # noqa: F401

    with pytest.raises(MpcpushError):
        eval(call)


# --- the log ------------------------------------------------------------------------------------


def test_log_memory_is_its_chunk_buffers() -> None:
    """Rows beyond a chunk go to disk: the in-memory buffers keep their size and every row is
    read back in order."""
    from mpcpush.loop.log import Channels

    rows = Channels({"t": (), "v": (3,)}, capacity=100)
    before = sum(b.nbytes for b in rows._buffers)
    for k in range(1050):
        rows.add(float(k), (k, -k, 2 * k))
    assert sum(b.nbytes for b in rows._buffers) == before
    np.testing.assert_allclose(rows["t"], np.arange(1050.0), rtol=0, atol=ROUND_TRIP_ATOL)
    np.testing.assert_allclose(rows["v"][:, 2], 2 * np.arange(1050.0), rtol=0, atol=ROUND_TRIP_ATOL)


def test_streamed_npz_equals_numpy_savez(tmp_path) -> None:
    """A log written a block at a time (compressed) loads to the arrays np.savez writes."""
    from mpcpush.loop.log import Channels

    rows = Channels({"t": (), "q": (4,), "d": (2,)}, capacity=64, derived=("d",))
    for k in range(300):
        rows.add(0.01 * k, np.arange(4.0) * k)
    rows.fill("d", np.stack([rows["t"], -rows["t"]], axis=1))
    arrays = rows.arrays().with_extra({"names": np.array(["a", "bc"]), "x": np.float64(1.5)})
    write_npz_file(tmp_path / "streamed.npz", arrays, compressed=True)
    np.savez(tmp_path / "plain.npz", **dict(arrays.items()))
    with np.load(tmp_path / "streamed.npz") as a, np.load(tmp_path / "plain.npz") as b:
        assert a.files == b.files == ["t", "q", "d", "names", "x"]
        for name in a.files:
            assert a[name].dtype == b[name].dtype
            if a[name].dtype.kind == "f":
                np.testing.assert_allclose(a[name], b[name], rtol=0, atol=ROUND_TRIP_ATOL)
            else:
                np.testing.assert_array_equal(a[name], b[name])


# --- signals ----------------------------------------------------------------------------------------


def children(pid: int) -> list[int]:
    """The child processes of ``pid`` (Linux /proc)."""
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="Linux /proc")
def test_killed_sweep_prints_no_semaphore_warnings(tmp_path) -> None:
    """A SIGKILLed sweep leaves no "leaked semaphore" warning on stderr (its workers and
    multiprocessing's resource tracker, which share the stderr pipe, say nothing)."""
    (tmp_path / "spec.toml").write_text(ONE_RUN.replace("duration = 0.5", "duration = 30.0"))
    proc = subprocess.Popen([mpcpush_script(), "sweep", "spec.toml", "--out", "out", "--quiet",
                             "--workers", "1"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(children(proc.pid)) < 2 and time.monotonic() < deadline:  # tracker and worker
        time.sleep(0.1)
    time.sleep(3.0)  # the worker imports the jobs and starts its run
    proc.send_signal(signal.SIGKILL)
    _, err = proc.communicate(timeout=60)  # EOF once the workers and the tracker are gone
    assert "leaked" not in err and "resource_tracker" not in err, err
