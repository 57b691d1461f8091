"""Sweeps: one job run over a grid or random samples of its options, nothing lost.

:func:`run_sweep` takes a validated :class:`~mpcpush.sweeps.spec.SweepSpec` (``load_sweep``),
an engine (:mod:`~mpcpush.sweeps.engines`) and an output directory::

    DIR/runs/<run id>/    one per run, named by the hash of its complete options (run_hash)
        summary.json, log.npz (figures with plots = true): the job's usual outputs
        run.json          how it ran: outcome, message, wall time, host, pid, options
    DIR/results.csv       one row per run of the spec (results.parquet too with pyarrow)
    DIR/outcome_map.png, DIR/speed_vs_mass.png   (push sweeps over mass and friction)

The driver writes every file (workers return theirs), each to a temporary name then renamed,
``summary.json`` last: a run is finished when its ``summary.json`` exists, or its ``run.json``
records an ``error`` or ``timeout``. Started again (after SIGINT, SIGTERM, a kill), a sweep
skips the finished runs and runs only the others; ``retry_failed`` runs the failed ones again.
The table is rewritten as runs finish and rebuilt from the run directories at the end, so a
resumed sweep has every row. Row columns: ``run``, ``run_id``, ``job``, ``outcome``,
``message``, ``push_result``, ``run_wall_time`` and ``run_cpu_time`` (of the worker) [s], every
option (dotted names), every scalar of the summary, ``versions.*``, ``host``, ``run_dir``.
"""

from __future__ import annotations

import contextlib
import csv
import functools
import io
import json
import signal
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

from tqdm import tqdm

from mpcpush.errors import ScenarioError
from mpcpush.files import write_file
from mpcpush.jobs.provenance import versions
from mpcpush.locks import DirLock, make_directory, refuse_links, remove_temporaries
from mpcpush.solvers.plugins import portable, registrations
from mpcpush.sweeps.engines import Engine, Record, Task
from mpcpush.sweeps.spec import Run, SweepSpec

RUNS = "runs"
SUMMARY = "summary.json"
RUN_INFO = "run.json"
FAILED = ("error", "timeout")
VARYING_COLUMNS = ("run_wall_time", "run_cpu_time", "wall_time", "real_time_factor", "plan_solve_s",
                   "host")
"""Columns that differ between two executions of the same run (clocks, machine)."""
PUSHED = 0.05
"""Object travel from which a push run counts as ``pushed`` [m] (the heaviest boxes that stay
creep a few mm per push under the 70 N of force mode)."""


class SweepInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped a sweep (``signum``); the finished runs are kept."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        self.kept = 0
        """Runs finished (now or before) whose results are kept, set by :func:`run_sweep`."""
        self.total = 0
        """Runs of the sweep, set by :func:`run_sweep`."""
        super().__init__(signal.Signals(signum).name)


@contextlib.contextmanager
def interrupt_signals() -> Iterator[None]:
    """Inside the block SIGINT and SIGTERM raise :class:`SweepInterrupted` (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        raise SweepInterrupted(signum)

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


@dataclass
class SweepReport:
    """What :func:`run_sweep` did: ``total`` runs, ``skipped`` (finished before), ``ran``
    now, ``outcomes`` counted over all rows, the ``rows``, the files written."""

    total: int
    skipped: int
    ran: int = 0
    outcomes: Counter[str] = field(default_factory=Counter)
    rows: list[dict[str, Any]] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def run_directory(out: Path, run: Run) -> Path:
    """The output directory of ``run`` in the sweep's directory ``out``."""
    return out / RUNS / run.run_id


def finished(directory: Path, retry_failed: bool = False) -> bool:
    """Whether the run in ``directory`` needs no new execution."""
    if (directory / SUMMARY).exists():
        return True
    if retry_failed or not (directory / RUN_INFO).exists():
        return False
    return json.loads((directory / RUN_INFO).read_text()).get("outcome") in FAILED


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``path`` through a temporary name in the same folder and a rename
    (:func:`mpcpush.files.write_file`: the temporary file created exclusively, never through
    a symbolic link; a link at ``path`` is replaced, its target untouched)."""
    write_file(path, lambda tmp: tmp.write_bytes(data))


def run_folder(out: Path, directory: Path) -> None:
    """Create the run directory ``directory`` (in ``out/runs``); a ScenarioError if it is a
    symbolic link or resolves outside ``out`` (nothing is written through it)."""
    with contextlib.suppress(FileExistsError):
        directory.mkdir()
    if directory.is_symlink() or not directory.is_dir() or \
            not directory.resolve().is_relative_to((out / RUNS).resolve()):
        raise ScenarioError("--out", str(out), f"{directory.relative_to(out)} is not a directory of "
                            "its own inside --out (a symbolic link?); nothing is written through it")


def store(out: Path, run: Run, record: Record) -> None:
    """Write a run's files and ``run.json`` into its directory, ``summary.json`` last."""
    directory = run_directory(out, run)
    run_folder(out, directory)
    files = dict(record.get("files", {}))
    summary = files.pop(SUMMARY, None)
    for name, data in files.items():
        write_atomic(directory / name, data)
    info = {k: v for k, v in record.items() if k != "files"}
    info |= {"run_id": run.run_id, "job": run.job, "options": run.options, "inputs": run.inputs}
    if "versions" not in info:
        info["versions"] = versions()
    write_atomic(directory / RUN_INFO, (json.dumps(info, indent=2, default=str) + "\n").encode())
    if summary is not None and record["outcome"] not in FAILED:
        write_atomic(directory / SUMMARY, summary)


def flatten(value: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted keys -> scalars (numbers, strings, booleans, None) of nested mappings; lists are
    left out."""
    out: dict[str, Any] = {}
    for k, v in value.items():
        if isinstance(v, Mapping):
            out |= flatten(v, f"{prefix}{k}.")
        elif v is None or isinstance(v, (bool, int, float, str)):
            out[f"{prefix}{k}"] = v
        elif not isinstance(v, (list, tuple)) and prefix == "":
            out[f"{prefix}{k}"] = str(v)
    return out


def push_result(row: Mapping[str, Any]) -> str:
    """``fell`` (or diverged), ``pushed`` (the object moved at least :data:`PUSHED`; with no
    object, mass 0, the robot walked that far), ``stuck``, or ``failed`` (error, timeout)."""
    if row.get("outcome") in ("fell", "diverged"):
        return "fell"
    if row.get("outcome") != "ok":
        return "failed"
    moved = row.get("walking_distance") if row.get("mass") == 0 else row.get("object_displacement")
    return "pushed" if moved is not None and moved >= PUSHED else "stuck"


def run_row(out: Path, run: Run) -> dict[str, Any]:
    """The table row of ``run`` from its directory (outcome ``missing`` if it has not run)."""
    directory = run_directory(out, run)
    read = lambda name: json.loads((directory / name).read_text()) if (directory / name).exists() else {}  # noqa: E731
    info, summary = read(RUN_INFO), read(SUMMARY)
    row: dict[str, Any] = {"run": run.index, "run_id": run.run_id, "job": run.job,
                           "outcome": info.get("outcome") or summary.get("outcome") or "missing",
                           "message": info.get("message", ""), "push_result": None,
                           "run_wall_time": info.get("wall_time"), "run_cpu_time": info.get("cpu_time")}
    row |= flatten(run.options)
    # the options the run resolved (a robot's defaults in place of None), as summary.json has them
    row |= {k: v for k, v in flatten(summary.get("options") or {}).items() if v is not None}
    for k, v in flatten({k: v for k, v in summary.items() if k not in ("options", "versions")}).items():
        row.setdefault(k, v)
    row |= flatten(summary.get("versions") or info.get("versions") or {}, "versions.")
    row |= {"host": info.get("host"), "run_dir": str(directory.relative_to(out))}
    if run.job == "push":
        row["push_result"] = push_result(row)
    else:
        del row["push_result"]
    return row


def comparable(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """``rows`` without :data:`VARYING_COLUMNS`: equal for the same spec on any engine."""
    return [{k: v for k, v in r.items() if k not in VARYING_COLUMNS} for r in rows]


def write_table(rows: Sequence[Mapping[str, Any]], out: Path) -> list[Path]:
    """``results.csv`` (every column of every row, empty where a row has none) and, when
    pyarrow is importable, ``results.parquet``; both written atomically."""
    columns = list(dict.fromkeys(k for r in rows for k in r))
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_atomic(out / "results.csv", text.getvalue().encode())
    written = [out / "results.csv"]
    try:
        import pyarrow as pa  # the parquet extra
        import pyarrow.parquet as pq
    except ImportError:
        return written
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    write_atomic(out / "results.parquet", sink.getvalue().to_pybytes())
    return [*written, out / "results.parquet"]


def read_table(path: str | Path) -> list[dict[str, str]]:
    """The rows of a ``results.csv`` (values as written)."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def run_sweep(spec: SweepSpec, out: str | Path, engine: Engine, progress: bool = True,
              retry_failed: bool = False, figures: bool = True,
              on_start: Callable[[], None] | None = None) -> SweepReport:
    """Run every unfinished run of ``spec`` on ``engine`` into ``out``; write the table and
    the figures. SIGINT and SIGTERM stop it with :class:`SweepInterrupted` after writing the
    table of the finished runs (the same call again resumes). ``out`` is locked for the
    sweep (:class:`~mpcpush.locks.DirLock`): a second sweep into it is a ScenarioError.
    ``on_start`` is called once ``out`` is locked and checked, before any run."""
    out = Path(out)
    make_directory(out, "--out")
    with DirLock(out, "--out"):  # a second sweep into the same --out is refused
        prepare(out)
        if on_start is not None:
            on_start()
        return _run_sweep(spec, out, engine, progress, retry_failed, figures)


def prepare(out: Path) -> None:
    """Check the locked ``out`` before any run: no symbolic link in it, in ``runs/`` or
    inside a run directory (nothing is written through one); remove the temporary files an
    interrupted or failed sweep left."""
    refuse_links(out, "--out")
    runs = out / RUNS
    if runs.is_symlink():
        raise ScenarioError("--out", str(out), f"{RUNS} is a symbolic link; nothing is written through it")
    runs.mkdir(exist_ok=True)
    refuse_links(runs, "--out")
    remove_temporaries(out)
    for directory in runs.iterdir():
        if directory.is_dir():
            refuse_links(directory, "--out")
            remove_temporaries(directory)


def _run_sweep(spec: SweepSpec, out: Path, engine: Engine, progress: bool, retry_failed: bool,
               figures: bool) -> SweepReport:
    planners = registrations()  # the session's planners, to register again in the workers
    portable([reg for reg in planners if any(r.options.get("planner") == reg.name for r in spec.runs)],
             engine.name)
    runs = {r.index: r for r in spec.runs}
    todo = [r for r in spec.runs if not finished(run_directory(out, r), retry_failed)]
    report = SweepReport(total=len(runs), skipped=len(runs) - len(todo))
    waiting = {r.index for r in todo}
    rows = {r.index: run_row(out, r) for r in spec.runs if r.index not in waiting}
    bar = tqdm(total=len(runs), initial=report.skipped, unit="run", file=sys.stderr,
               disable=not progress, desc=f"sweep [{engine.name}]", dynamic_ncols=True)
    last_write = [time.monotonic()]

    def done(task: Task, record: Record) -> None:
        run = runs[task.index]
        store(out, run, record)
        rows[run.index] = run_row(out, run)
        report.ran += 1
        bar.update()
        bar.set_postfix(Counter(r["outcome"] for r in rows.values()), refresh=False)
        if time.monotonic() - last_write[0] > 5.0:
            write_table([rows[i] for i in sorted(rows)], out)
            last_write[0] = time.monotonic()

    tasks = [Task(r.index, r.run_id, r.job, r.options, r.inputs, spec.plots, planners) for r in todo]
    try:
        with interrupt_signals():
            engine.run(tasks, done)
    except BaseException as exc:
        bar.close()
        if isinstance(exc, SweepInterrupted):
            exc.kept, exc.total = len(rows), len(runs)
        if rows:
            write_table([rows[i] for i in sorted(rows)], out)
        raise
    bar.close()
    report.rows = [run_row(out, r) for r in spec.runs]  # rebuilt from the run directories
    report.outcomes = Counter(r["outcome"] for r in report.rows)
    report.files = write_table(report.rows, out)
    if figures:
        from mpcpush.output.figures import save_figure  # matplotlib, ~1 s of start-up
        from mpcpush.output.figures.sweep import sweep_figures

        for name, fig in sweep_figures(report.rows).items():
            report.files.append(write_file(out / f"{name}.png", functools.partial(save_figure, fig)))
    return report
