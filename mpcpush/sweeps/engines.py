"""Where a sweep's runs execute: processes on this machine (``local``) or a Ray cluster (``ray``).

Both engines call :func:`execute` on :class:`Task`s, one simulation at a time per worker
process, the BLAS libraries limited to one thread (``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``,
``MKL_NUM_THREADS`` = 1 in the worker's environment from its start, before numpy is imported:
the problems are small, and several BLAS threads per run on shared cores only contend). The
worker runs the job into a temporary directory and returns the files it wrote with the
outcome (:data:`Record`); the driver writes them into the run directory, so workers need no
shared file system and a killed worker leaves nothing half-written. A run longer than
``run_timeout`` [s] (from its start on an idle worker) is stopped by killing its worker
process and reported as a ``timeout`` record; a worker that dies is an ``error`` record; the
engine goes on with the other runs.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import multiprocessing
import os
import signal
import socket
import tempfile
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mpcpush.errors import ScenarioError
from mpcpush.jobs.provenance import versions
from mpcpush.jobs.push import PushOptions, run_push, write_outputs
from mpcpush.jobs.walk import WalkOptions, walk
from mpcpush.solvers.plugins import Registration, apply
from mpcpush.sweeps.workers import clean_sys_path, worker_env

BLAS_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""Set in every worker's environment before it starts."""
ENGINES = ("local", "ray")

Record = dict[str, Any]
"""What a run produced: ``outcome`` (``ok``, ``fell``, ``diverged``, ``error``, ``timeout``),
``message``, ``wall_time`` and ``cpu_time`` (this process's) [s], ``files`` (name -> bytes),
``versions``, ``host``, ``pid``, ``started``
(UNIX time), ``blas_env`` (the worker's thread variables), ``traceback`` (errors)."""


@dataclass(frozen=True)
class Task:
    """One run to execute: its ``index`` in the sweep, ``run_id``, ``job``, complete
    ``options`` (``to_dict()``), job ``inputs``, whether to write the job's figures, and the
    driver's session planners (:func:`mpcpush.register_planner`), registered again in the
    worker before the run (entry point planners the worker finds itself)."""

    index: int
    run_id: str
    job: str
    options: Mapping[str, Any]
    inputs: Mapping[str, Any]
    plots: bool
    planners: tuple[Registration, ...] = ()


Done = Callable[[Task, Record], None]


def run_job(job: str, options: Mapping[str, Any], inputs: Mapping[str, Any], out: Path,
            plots: bool) -> dict[str, Any]:
    """Run ``job`` with ``options`` and write its usual outputs into ``out``; its summary."""
    if job == "push":
        result = run_push(PushOptions.from_dict(options))
        write_outputs(result, out, figures=plots)
        return result.summary
    if job == "walk":
        return walk(inputs.get("scenario"), WalkOptions.from_dict(options), out).summary.to_dict()
    raise ScenarioError("job", job, "expected push or walk")


def _message(summary: Mapping[str, Any]) -> str:
    if summary.get("diverged_at") is not None:
        return f"diverged at {summary['diverged_at']:.3f} s"
    if summary.get("fell"):
        return f"fell at {summary['fell_at']:.3f} s ({summary.get('fall_reason')})"
    return ""


def _record(outcome: str, message: str, **extra: Any) -> Record:
    return {"outcome": outcome, "message": message, "host": socket.gethostname(), **extra}


def execute(task: Task) -> Record:
    """Run one task in this process; every exception becomes an ``error`` record."""
    record = _record("error", "", pid=os.getpid(), started=time.time(), versions=versions(),
                     blas_env={k: os.environ.get(k) for k in BLAS_ENV})
    t0, c0 = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory(prefix="mpcpush-run-") as tmp:
        try:
            apply(task.planners)
            summary = run_job(task.job, task.options, task.inputs, Path(tmp), task.plots)
            record.update(outcome=summary.get("outcome", "ok"), message=_message(summary))
        except Exception as exc:  # a failing run is a row of the table; the sweep goes on
            text = " ".join(str(exc).split())
            record.update(message=f"{type(exc).__name__}: {text}", traceback=traceback.format_exc())
        record["files"] = {p.name: p.read_bytes() for p in sorted(Path(tmp).iterdir())
                           if p.is_file() and not p.name.startswith(".")}
    record.update(wall_time=time.perf_counter() - t0, cpu_time=time.process_time() - c0)
    return record


@contextlib.contextmanager
def blas_env() -> Iterator[None]:
    """:data:`BLAS_ENV` and :func:`~mpcpush.sweeps.workers.worker_env` in ``os.environ``,
    and :func:`~mpcpush.sweeps.workers.clean_sys_path` as ``sys.path``, inside the block:
    the workers started in it inherit them (a clean import path, never the working directory);
    the previous values come back after it."""
    env = {**BLAS_ENV, **worker_env()}
    previous = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        with clean_sys_path():
            yield
    finally:
        for k, v in previous.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class Engine:
    """Runs tasks and reports each one's record to ``done`` as soon as it is finished.

    Attributes:
        workers: runs at the same time. run_timeout: limit per run [s] (``None``: none).
        startup_s: time to have the workers ready in the last :meth:`run` [s].
    """

    name = ""

    def __init__(self, workers: int | None = None, run_timeout: float | None = None) -> None:
        if workers is not None and (isinstance(workers, bool) or workers < 1):
            raise ScenarioError("--workers", workers, "needs at least 1 worker")
        if run_timeout is not None and not run_timeout > 0:
            raise ScenarioError("--run-timeout", run_timeout, "must be > 0 s")
        self.workers = workers
        self.run_timeout = run_timeout
        self.startup_s = 0.0

    def run(self, tasks: Sequence[Task], done: Done) -> None:
        """Run ``tasks``, calling ``done(task, record)`` as each finishes."""
        raise NotImplementedError

    def _timeout_record(self) -> Record:
        return _record("timeout", f"killed after {self.run_timeout:g} s (--run-timeout)",
                       wall_time=self.run_timeout)


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:  # the sweep died (SIGKILL): stop, its run is redone on resume
            os._exit(1)


def _init_worker(parent: int) -> None:
    """Start of a local worker: Ctrl-C is the sweep's to handle (the terminal sends it to the
    whole process group), exit with the sweep (the jobs are imported with this module, once
    per worker)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


class _Slot:
    """One worker process (a one-process pool, so that killing it affects no other run)."""

    def __init__(self, context: Any) -> None:
        with blas_env():  # the process starts in submit(), inside this block
            self.pool = ProcessPoolExecutor(1, mp_context=context, initializer=_init_worker,
                                            initargs=(os.getpid(),))
            self.ready: Future[int] = self.pool.submit(os.getpid)
        self.task: Task | None = None
        self.future: Future[Record] | None = None
        self.timeout: float | None = None
        self._deadline: float | None = None

    def start(self, task: Task, timeout: float | None) -> None:
        """Queue ``task`` behind the worker's start-up (the clock starts when it is up)."""
        self.task, self.future = task, self.pool.submit(execute, task)
        self.timeout, self._deadline = timeout, None

    @property
    def deadline(self) -> float:
        """When the running task is overdue (monotonic clock) [s]."""
        if self.timeout is None:
            return float("inf")
        if self._deadline is None:
            if not self.ready.done():
                return time.monotonic() + self.timeout
            self._deadline = time.monotonic() + self.timeout
        return self._deadline

    def finish(self) -> Task:
        task, self.task, self.future = self.task, None, None
        assert task is not None
        return task

    def kill(self) -> None:
        """SIGKILL the worker; the pool notices its death, ends and is joined."""
        pids = set(getattr(self.pool, "_processes", None) or ())  # still starting: no pid reported
        if self.ready.done() and self.ready.exception() is None:
            pids.add(self.ready.result())
        for pid in pids:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        self.pool.shutdown(wait=True, cancel_futures=True)


class LocalEngine(Engine):
    """Worker processes on this machine (``concurrent.futures``, spawn start method),
    ``workers`` of them (default: the usable cores)."""

    name = "local"

    def run(self, tasks: Sequence[Task], done: Done) -> None:
        """Run ``tasks`` on worker processes of this machine, calling ``done`` as each finishes."""
        pending = deque(tasks)
        if not pending:
            return
        context = multiprocessing.get_context("spawn")
        count = self.workers or usable_cores()
        t0 = time.perf_counter()
        slots: list[_Slot | None] = []
        try:
            for _ in range(min(count, len(pending))):
                slots.append(_Slot(context))
            wait([s.ready for s in slots if s is not None])
            self.startup_s = time.perf_counter() - t0
            while True:
                for i, slot in enumerate(slots):
                    if pending and (slot is None or slot.task is None):
                        slot = slots[i] = slot or _Slot(context)
                        slot.start(pending.popleft(), self.run_timeout)
                busy = [s for s in slots if s is not None and s.future is not None]
                if not busy:
                    return
                left = min(s.deadline for s in busy) - time.monotonic()
                wait([s.future for s in busy if s.future is not None], timeout=max(0.0, min(left, 1.0)),
                     return_when=FIRST_COMPLETED)
                for i, slot in enumerate(slots):
                    if slot is None or slot.future is None:
                        continue
                    if slot.future.done():
                        future = slot.future
                        task = slot.finish()
                        try:
                            record = future.result()
                        except Exception as exc:  # the worker process died (crash, OOM kill)
                            record = _record("error", f"worker process died: {type(exc).__name__}: {exc}")
                            slot.kill()
                            slots[i] = None
                        done(task, record)
                    elif time.monotonic() > slot.deadline:
                        task = slot.finish()
                        slot.kill()
                        slots[i] = None
                        done(task, self._timeout_record())
        finally:
            for slot in slots:
                if slot is not None:
                    if slot.task is not None:
                        slot.kill()
                    else:
                        slot.pool.shutdown(wait=True)


def _warm() -> int:
    """Import the jobs in a Ray worker (with this module, before the first run is timed)."""
    return os.getpid()


class RayEngine(Engine):
    """Ray tasks (one CPU each, no retries): a local Ray started for the sweep, or the running
    cluster at ``address`` (``"auto"``, ``"ray://host:10001"``, ``"host:6379"``); mpcpush must be
    installed on every node. ``workers`` limits the runs in flight (default: the cluster's CPUs)."""

    name = "ray"

    def __init__(self, workers: int | None = None, run_timeout: float | None = None,
                 address: str | None = None) -> None:
        super().__init__(workers, run_timeout)
        try:
            self.ray: Any = importlib.import_module("ray")  # typed Any: ray is optional
        except ImportError:
            raise ScenarioError("--engine", "ray", 'Ray is not installed: pip install ".[ray]"') from None
        if address is not None:
            reachable(address)
        self.address = address

    def run(self, tasks: Sequence[Task], done: Done) -> None:
        """Run ``tasks`` on the Ray cluster, calling ``done`` as each finishes."""
        ray = self.ray
        pending = deque(tasks)
        if not pending:
            return
        t0 = time.perf_counter()
        started = not ray.is_initialized()
        # an empty working_dir: Ray then puts neither the working directory nor the script's
        # folder on the workers' sys.path (nothing found there is imported by a worker)
        empty = tempfile.TemporaryDirectory(prefix="mpcpush-ray-")
        try:
            if started:
                local = {} if self.address else {"num_cpus": self.workers, "include_dashboard": False}
                try:
                    ray.init(address=self.address,
                             runtime_env={"env_vars": dict(BLAS_ENV), "working_dir": empty.name},
                             log_to_driver=False, logging_level=logging.WARNING, **local)
                except (ConnectionError, RuntimeError, ValueError) as exc:
                    raise ScenarioError("--address", self.address,
                                        f"cannot join a Ray cluster: {exc}") from None
            capacity = self.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
            options = {"num_cpus": 1, "max_retries": 0}
            remote = ray.remote(**options)(execute)
            try:
                ray.get([ray.remote(**options)(_warm).remote() for _ in range(min(capacity, len(pending)))])
            except Exception as exc:  # a worker that cannot import mpcpush (not installed there)
                text = " ".join(str(exc).split())[:300]
                raise ScenarioError("--engine", "ray", f"Ray workers cannot load mpcpush: {text}") from None
            self.startup_s = time.perf_counter() - t0
            flight: dict[Any, tuple[Task, float]] = {}
            try:
                while pending or flight:
                    while pending and len(flight) < capacity:
                        task = pending.popleft()
                        deadline = time.monotonic() + (self.run_timeout or float("inf"))
                        flight[remote.remote(task)] = (task, deadline)
                    left = min(d for _, d in flight.values()) - time.monotonic()
                    ready, _ = ray.wait(list(flight), num_returns=1, timeout=max(0.0, min(left, 1.0)))
                    for ref in ready:
                        task, _ = flight.pop(ref)
                        try:
                            record = ray.get(ref)
                        except Exception as exc:  # the worker died, or could not load the task
                            text = " ".join(str(exc).split())[:300]
                            record = _record("error", f"worker failed: {type(exc).__name__}: {text}")
                        done(task, record)
                    now = time.monotonic()
                    for ref, (task, deadline) in list(flight.items()):
                        if now > deadline:
                            ray.cancel(ref, force=True)  # kills the worker process
                            del flight[ref]
                            done(task, self._timeout_record())
            finally:
                for ref in flight:
                    ray.cancel(ref, force=True)
        finally:
            if started:
                ray.shutdown()
            empty.cleanup()


def reachable(address: str, timeout: float = 5.0) -> None:
    """Refuse a Ray ``address`` (``host:port`` or ``ray://host:port``; ``auto`` is Ray's to
    resolve) where nothing accepts a TCP connection: Ray itself retries for minutes."""
    if address == "auto":
        return
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        raise ScenarioError("--address", address, "expected auto, HOST:PORT or ray://HOST:PORT")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        reason = f"no Ray cluster answers there ({exc.strerror or exc})"
        raise ScenarioError("--address", address, reason) from None


def usable_cores() -> int:
    """The cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def make_engine(name: str, workers: int | None = None, address: str | None = None,
                run_timeout: float | None = None) -> Engine:
    """The engine called ``name`` (:data:`ENGINES`), its arguments checked before any run."""
    if name == "local":
        if address is not None:
            raise ScenarioError("--address", address, "only with --engine ray")
        return LocalEngine(workers, run_timeout)
    if name == "ray":
        return RayEngine(workers, run_timeout, address)
    raise ScenarioError("--engine", name, f"expected one of {list(ENGINES)}")
