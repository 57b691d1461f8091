"""Sweeps on the local engine (and Ray when installed): the table from the logs, the same table
on any worker count and engine, resume after a signal, timeouts and errors as rows.

Runs are 0.5 s pushes (the approach of the palms, ~0.3 s of simulation wall time each); the
module's sweeps take ~20 s together, most of it starting worker processes.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal

import numpy as np
import pytest
from conftest import default_signals

from mpcpush.errors import ScenarioError
from mpcpush.sweeps.engines import BLAS_ENV, LocalEngine, make_engine
from mpcpush.sweeps.run import (
    SweepInterrupted,
    comparable,
    push_result,
    read_table,
    run_directory,
    run_sweep,
)
from mpcpush.sweeps.spec import load_sweep

SMALL = {"job": "push", "base": {"duration": 0.5},
         "axes": {"mass": [5, 30], "mode": ["force", "position"]}}
"""4 runs of 0.5 s."""


class Recording(LocalEngine):
    """The local engine, recording the tasks it is given; sends itself SIGTERM after
    ``stop_after`` finished runs (as a user or a scheduler would)."""

    def __init__(self, workers: int, stop_after: int | None = None) -> None:
        super().__init__(workers)
        self.stop_after = stop_after
        self.given: list[str] = []

    def run(self, tasks, done):  # type: ignore[no-untyped-def]
        self.given += [t.run_id for t in tasks]
        count = [0]

        def counted(task, record):  # type: ignore[no-untyped-def]
            done(task, record)
            count[0] += 1
            if count[0] == self.stop_after:
                os.kill(os.getpid(), signal.SIGTERM)

        super().run(tasks, counted)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The 4-run sweep on 2 local workers: (spec, output directory, report, the sweep's own
    BLAS variables before and after)."""
    out = tmp_path_factory.mktemp("small")
    spec = load_sweep(SMALL)
    before = {k: os.environ.get(k) for k in BLAS_ENV}
    report = run_sweep(spec, out, LocalEngine(workers=2), progress=False)
    return spec, out, report, (before, {k: os.environ.get(k) for k in BLAS_ENV})


def test_one_row_per_run_with_its_options(small) -> None:
    """results.csv has one row per run, in order, with the run's options as dotted columns."""
    spec, out, report, _ = small
    rows = read_table(out / "results.csv")
    assert [int(r["run"]) for r in rows] == [0, 1, 2, 3]
    assert [(float(r["mass"]), r["mode"]) for r in rows] == [
        (5.0, "force"), (5.0, "position"), (30.0, "force"), (30.0, "position")]
    assert {r["impedance.desired_force"] for r in rows} == {"70.0"}
    assert [r["run_id"] for r in rows] == [run.run_id for run in spec.runs]
    assert report.ran == 4 and report.skipped == 0


def test_table_figures_computed_from_each_runs_log(small) -> None:
    """Object displacement, walking distance and simulated time in the table equal the ones
    computed from each run's log.npz (to 1e-12 m / 1e-9 s), every run lasted 0.5 s and none fell."""
    spec, out, report, _ = small
    for run, row in zip(spec.runs, report.rows, strict=True):
        log = np.load(run_directory(out, run) / "log.npz")
        obj, t = log["object_pos"][:, 0], log["t"]
        feet = 0.5 * (log["left_foot"][:, 0] + log["right_foot"][:, 0])
        assert row["object_displacement"] == pytest.approx(obj[-1] - obj[0], abs=1e-12)
        assert row["walking_distance"] == pytest.approx(feet[-1] - feet[0], abs=1e-12)
        assert t[-1] == pytest.approx(0.5 - 0.002, abs=1e-9)
        assert row["outcome"] == "ok" and row["push_result"] == "stuck"


def test_run_directory_is_named_by_its_options(small) -> None:
    """Each summary.json records options whose hash is the directory's name."""
    from mpcpush.sweeps.spec import run_hash

    spec, out, _, _ = small
    for run in spec.runs:
        summary = json.loads((run_directory(out, run) / "summary.json").read_text())
        assert run_hash("push", summary["options"], {}) == run.run_id == run_directory(out, run).name


def test_workers_had_one_blas_thread(small) -> None:
    """Every worker ran with the BLAS thread variables at 1; the sweep's own environment is
    left as it was."""
    spec, out, _, env = small
    for run in spec.runs:
        info = json.loads((run_directory(out, run) / "run.json").read_text())
        assert info["blas_env"] == BLAS_ENV
    assert env[0] == env[1]


def test_same_table_on_one_worker(small, tmp_path) -> None:
    """One worker gives the table of two workers, every column but the wall times."""
    spec, _, report, _ = small
    one = run_sweep(spec, tmp_path, LocalEngine(workers=1), progress=False, figures=False)
    assert comparable(one.rows) == comparable(report.rows)


def test_reused_worker_gives_a_fresh_process_run(small, tmp_path) -> None:
    """A run that a worker ran after another one (the same pid in run.json: the jobs imported,
    the robot's models built and its caches warm from the earlier run) writes the log.npz of
    the same run in a fresh process, every array bit for bit, and the same summary figures."""
    import subprocess
    import sys

    spec, out, _, _ = small
    seen: set[int] = set()
    reused = []
    for run in spec.runs:
        pid = json.loads((run_directory(out, run) / "run.json").read_text())["pid"]
        if pid in seen:
            reused.append(run)
        seen.add(pid)
    assert reused, "4 runs on 2 workers: some worker ran two"
    run = reused[-1]
    code = ("import json, sys; from pathlib import Path; from mpcpush.sweeps.engines import run_job; "
            "run_job('push', json.loads(sys.argv[1]), {}, Path(sys.argv[2]), False)")
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    done = subprocess.run([sys.executable, "-c", code, json.dumps(dict(run.options)), str(fresh)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    ours, theirs = np.load(run_directory(out, run) / "log.npz"), np.load(fresh / "log.npz")
    assert ours.files == theirs.files
    for name in ours.files:
        a, b = ours[name], theirs[name]
        assert a.dtype == b.dtype and a.shape == b.shape, name
        assert a.tobytes() == b.tobytes(), name  # bit for bit, NaNs and signed zeros included
    mine = json.loads((run_directory(out, run) / "summary.json").read_text())
    other = json.loads((fresh / "summary.json").read_text())
    varying = {"wall_time", "real_time_factor", "plan_solve_s", "replan_times_us"}
    assert {k: v for k, v in mine.items() if k not in varying} == \
        {k: v for k, v in other.items() if k not in varying}


def test_versions_are_a_new_dict_each_call() -> None:
    """The package versions, looked up once per process for every run of a worker, are the
    installed ones, and a caller changing its dict changes no later run's."""
    from importlib import metadata

    from mpcpush.jobs.provenance import versions

    first = versions()
    first["numpy"] = "changed"
    again = versions()
    assert again["numpy"] == metadata.version("numpy") and again["mujoco"] == metadata.version("mujoco")
    assert again is not versions()


def test_figures_written(small) -> None:
    """The outcome map and the speed plot are written for a push sweep over mass."""
    _, out, report, _ = small
    assert {p.name for p in report.files} >= {"results.csv", "outcome_map.png", "speed_vs_mass.png"}
    assert (out / "outcome_map.png").stat().st_size > 10_000


def test_parquet_equals_csv(small) -> None:
    """results.parquet (when pyarrow is installed) has the rows and columns of results.csv."""
    pq = pytest.importorskip("pyarrow.parquet", reason='needs pip install ".[parquet]"')
    _, out, report, _ = small
    table = pq.read_table(out / "results.parquet").to_pylist()
    assert table == [{k: r.get(k) for k in table[0]} for r in report.rows]
    assert list(table[0]) == list(read_table(out / "results.csv")[0])


def test_resume_after_sigterm_runs_each_run_once(tmp_path) -> None:
    """SIGTERM after 2 of 4 runs stops the sweep with the 2 kept (table and directories, the
    worker processes gone); started again it runs exactly the other 2, leaves the first 2
    untouched (same file, same mtime) and ends with all 4 rows."""
    spec = load_sweep(SMALL)
    first = Recording(workers=1, stop_after=2)
    with pytest.raises(SweepInterrupted) as info:
        run_sweep(spec, tmp_path, first, progress=False, figures=False)
    assert info.value.signum == signal.SIGTERM
    assert multiprocessing.active_children() == []
    done = [r for r in spec.runs if (run_directory(tmp_path, r) / "summary.json").exists()]
    assert len(done) == 2
    assert [r["run_id"] for r in read_table(tmp_path / "results.csv")] == [r.run_id for r in done]
    stamps = {r.run_id: os.stat(run_directory(tmp_path, r) / "summary.json") for r in done}
    again = Recording(workers=1)
    report = run_sweep(spec, tmp_path, again, progress=False, figures=False)
    assert sorted(again.given) == sorted(r.run_id for r in spec.runs if r not in done)
    assert (report.skipped, report.ran) == (2, 2)
    for rid, st in stamps.items():
        now = os.stat(tmp_path / "runs" / rid / "summary.json")
        assert (now.st_ino, now.st_mtime_ns) == (st.st_ino, st.st_mtime_ns)
    assert len(list((tmp_path / "runs").iterdir())) == 4
    assert [r["run_id"] for r in read_table(tmp_path / "results.csv")] == [r.run_id for r in spec.runs]


@pytest.mark.slow  # ~10 s: a run killed at 8 s (CI runs it)
def test_timeout_and_error_are_rows(tmp_path) -> None:
    """A run past --run-timeout is killed and a ``timeout`` row; a run that raises is an
    ``error`` row with its message; the others finish; neither is run again on resume.

    The 0.5 s push takes ~2 s in its worker on an idle 2-core machine (spawn, imports, run,
    files); 8 s leaves room for a loaded one, and the 120 s push needs ~25 s."""
    spec = load_sweep({"job": "push", "axes": {"duration": [0.5, 120.0]}})
    report = run_sweep(spec, tmp_path, LocalEngine(workers=2, run_timeout=8.0), progress=False,
                       figures=False)
    ok, slow = report.rows
    assert ok["outcome"] == "ok"
    assert slow["outcome"] == "timeout" and "killed after 8 s" in slow["message"]
    assert not (tmp_path / slow["run_dir"] / "summary.json").exists()
    assert multiprocessing.active_children() == []
    again = Recording(workers=1)
    run_sweep(spec, tmp_path, again, progress=False, figures=False)
    assert again.given == []


def test_walk_error_row(tmp_path) -> None:
    """A walk whose step the legs cannot reach raises in its worker: an error row naming the
    step length; the reachable walk of the same sweep is ``ok``."""
    spec = load_sweep({"job": "walk", "base": {"steps": 1, "settle": 0.1},
                       "axes": {"step_length": [0.1, 0.6]}})
    report = run_sweep(spec, tmp_path, LocalEngine(workers=2), progress=False, figures=False)
    ok, bad = report.rows
    assert ok["outcome"] == "ok" and ok["steps"] >= 1
    assert bad["outcome"] == "error" and bad["message"].startswith("ScenarioError: ")
    assert "step_length" in bad["message"] or "reach" in bad["message"]
    assert report.outcomes == {"ok": 1, "error": 1}


def test_push_result_classes() -> None:
    """fell (or diverged), pushed (object moved >= 5 cm; with mass 0 the walk), stuck, failed."""
    rows = [{"outcome": "fell"}, {"outcome": "diverged"}, {"outcome": "timeout"},
            {"outcome": "ok", "mass": 5.0, "object_displacement": 0.3},
            {"outcome": "ok", "mass": 40.0, "object_displacement": 0.004},
            {"outcome": "ok", "mass": 0.0, "object_displacement": 0.0, "walking_distance": 0.3}]
    assert [push_result(r) for r in rows] == ["fell", "fell", "failed", "pushed", "stuck", "pushed"]


def test_engine_arguments_checked() -> None:
    """Bad engine arguments are one-line errors before any run; Ray missing names the extra."""
    with pytest.raises(ScenarioError, match="needs at least 1 worker"):
        make_engine("local", workers=0)
    with pytest.raises(ScenarioError, match="only with --engine ray"):
        make_engine("local", address="auto")
    with pytest.raises(ScenarioError, match="must be > 0 s"):
        make_engine("local", run_timeout=0.0)


def test_ray_missing_names_the_extra(monkeypatch) -> None:
    """Without ray, --engine ray says how to install it."""
    import sys

    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ScenarioError, match=r'--engine=.ray.: Ray is not installed: pip install "\.\[ray\]"'):
        make_engine("ray")


def test_ray_address_checked() -> None:
    """A Ray address where nothing listens, or not HOST:PORT, is refused at once (Ray itself
    retries for minutes)."""
    pytest.importorskip("ray", reason='needs pip install ".[ray]"')
    import socket

    with socket.socket() as s:  # a free port: bound, never listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        with pytest.raises(ScenarioError, match="no Ray cluster answers there"):
            make_engine("ray", address=f"127.0.0.1:{port}")
    with pytest.raises(ScenarioError, match="expected auto, HOST:PORT or ray://HOST:PORT"):
        make_engine("ray", address="nonsense")


@pytest.mark.slow  # 26 s, most of it starting Ray; CI runs it (.ci/run: the extras' slow tests)
def test_ray_gives_the_local_table(small, tmp_path) -> None:
    """A local Ray runs the sweep to the same table as the local engine (all but wall times)."""
    pytest.importorskip("ray", reason='needs pip install ".[ray]"')
    spec, _, report, _ = small
    ray_report = run_sweep(spec, tmp_path, make_engine("ray", workers=2), progress=False, figures=False)
    assert comparable(ray_report.rows) == comparable(report.rows)
    assert {r["outcome"] for r in ray_report.rows} == {"ok"}


@pytest.mark.slow
def test_cli_killed_and_resumed(tmp_path) -> None:
    """``mpcpush sweep`` interrupted with SIGINT after its first finished run exits 130 with
    its workers gone; the same command then completes, running each remaining run once and
    leaving the finished ones untouched (4 runs of 3 s on 1 worker, ~40 s)."""
    import subprocess
    import sys
    import time

    spec = tmp_path / "spec.toml"
    spec.write_text('job = "push"\n[base]\nduration = 3.0\n[axes]\nmass = [5, 10, 15, 20]\n')
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "mpcpush", "sweep", str(spec), "--out", str(out), "--workers", "1",
           "--quiet"]
    # its workers share its process group
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=default_signals)
    while not list(out.glob("runs/*/summary.json")):
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "the same command resumes" in err
    # the workers are killed and joined before the exit; multiprocessing's resource tracker
    # (same group) ends when its pipe from the sweep closes, just after: a process still there
    # after 20 s was left behind
    assert wait_for_empty_group(proc.pid, 20.0) == []
    first = {p.parent.name: os.stat(p) for p in out.glob("runs/*/summary.json")}
    assert 1 <= len(first) < 4
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"4 runs ({len(first)} finished before, {4 - len(first)} run now): 4 ok" in done.stdout
    for rid, st in first.items():
        now = os.stat(out / "runs" / rid / "summary.json")
        assert (now.st_ino, now.st_mtime_ns) == (st.st_ino, st.st_mtime_ns)
    assert len(read_table(out / "results.csv")) == len(list((out / "runs").iterdir())) == 4


def wait_for_empty_group(pgid: int, patience: float) -> list[int]:
    """The live members of process group ``pgid`` once it is empty, or after ``patience`` [s]."""
    import time

    end = time.monotonic() + patience
    while (members := group_members(pgid)) and time.monotonic() < end:
        time.sleep(0.05)
    return members


def group_members(pgid: int) -> list[int]:
    """Live (not zombie) processes of process group ``pgid`` (Linux /proc)."""
    from pathlib import Path

    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            state, _, group = stat.read_text().rsplit(")", 1)[1].split()[:3]
        except (OSError, ValueError):
            continue
        if int(group) == pgid and state != "Z":
            members.append(int(stat.parent.name))
    return members


def test_figures_of_robots_that_did_not_walk() -> None:
    """The figures are drawn when every robot stood (walking speeds all <= 0, a 3 s push)."""
    from mpcpush.output.figures.sweep import sweep_figures

    rows = [{"mass": m, "friction": 0.3, "planner": "analytic", "mode": "force", "push_result": "stuck",
             "outcome": "ok", "mean_walking_speed": -0.002, "impedance.desired_force": 70.0}
            for m in (5.0, 10.0)]
    assert set(sweep_figures(rows)) == {"outcome_map", "speed_vs_mass"}


def friction_rows(frictions: tuple[float, ...]) -> list[dict]:
    """Rows of a push sweep over masses 5-30 kg and ``frictions``, all pushed."""
    return [{"mass": m, "friction": mu, "planner": "analytic", "mode": "force", "push_result": "pushed",
             "outcome": "ok", "mean_walking_speed": 0.05, "impedance.desired_force": 70.0}
            for m in (5.0, 10.0, 30.0) for mu in frictions]


def test_outcome_map_of_one_friction_is_not_zoomed() -> None:
    """With one friction value (0.3) the friction axis spans more than ±0.1 around it."""
    from mpcpush.output.figures.sweep import outcome_map

    low, high = outcome_map(friction_rows((0.3,))).axes[0].get_ylim()
    assert low <= 0.2 and high >= 0.4


def test_outcome_map_of_one_friction_marks_the_limit_mass() -> None:
    """With one friction, mu m g = f_xd is the vertical line at m = f_xd / (mu g), not a segment."""
    from mpcpush.lipm.model import GRAVITY
    from mpcpush.output.figures.sweep import outcome_map

    (line,) = [a for a in outcome_map(friction_rows((0.3,))).axes[0].lines
               if a.get_gid() == "friction_limit"]
    assert list(line.get_xdata()) == pytest.approx([70.0 / (0.3 * GRAVITY)] * 2)


def test_outcome_map_limit_curve_spans_the_friction_axis() -> None:
    """With several frictions the mu m g = f_xd curve runs over the whole friction axis."""
    from mpcpush.output.figures.sweep import outcome_map

    ax = outcome_map(friction_rows((0.2, 0.4))).axes[0]
    (line,) = [a for a in ax.lines if a.get_gid() == "friction_limit"]
    assert line.get_ydata().max() == pytest.approx(ax.get_ylim()[1])


def test_speed_vs_mass_title_fits_the_figure(tmp_path) -> None:
    """speed_vs_mass.png's title lies inside the saved figure, 2 % of its width from each side
    (one planner, one mode: the narrowest figure)."""
    from mpcpush.output.figures import save_figure
    from mpcpush.output.figures.sweep import speed_vs_mass

    fig = speed_vs_mass(friction_rows((0.3,)))
    save_figure(fig, tmp_path / "speed.png")
    box = fig._suptitle.get_window_extent(fig._get_renderer())
    margin = 0.02 * fig.bbox.width
    assert box.x0 >= margin and box.x1 <= fig.bbox.width - margin and box.y1 <= fig.bbox.height


def test_interrupted_sweep_counts_the_kept_runs(tmp_path) -> None:
    """A sweep interrupted before any run finished says it kept 0 of its runs."""
    class Interrupting:
        name = "test"

        def run(self, tasks, done) -> None:
            raise SweepInterrupted(signal.SIGINT)

    spec = load_sweep({"job": "push", "base": {"duration": 1.0}, "axes": {"mass": [5.0, 10.0]}})
    with pytest.raises(SweepInterrupted) as info:
        run_sweep(spec, tmp_path, Interrupting(), progress=False)
    assert (info.value.kept, info.value.total) == (0, 2)
