"""Outputs that cannot be lost or half-written: checked targets, atomic files, a locked run
directory whose ``summary.json`` means the run is complete.

A job (walk, push) writes its results through an :class:`OutputDir`::

    with OutputDir(path) as out:          # checked and locked before any work
        log = simulate(...)
        out.write_npz("log.npz", arrays)  # each file: a temporary name, then a rename
        out.write_figure("walk.png", fig, save_figure)
        out.write_summary(summary)        # summary.json, last: the run is complete

- Before any work, ``path`` is created if needed and must be a writable directory that no
  other run is using: an exclusive lock (``fcntl.flock`` on ``.mpcpush.lock``, which holds the
  pid) refuses a second run into the same directory with a :class:`ScenarioError` naming the
  pid; a lock left by a run that died (the kernel released it) is taken over and reported in
  :attr:`OutputDir.stale_lock`. A previous run's ``summary.json`` is removed on entry, so the
  directory never claims a run complete while a new one writes into it.
- Every file is written to ``.NAME.tmp-PID-N.SUFFIX`` in the same directory, flushed to disk
  and renamed over ``NAME`` (``os.replace``: atomic), so a reader sees the old file or the new
  one, never a part.
- SIGTERM is handled like SIGINT (Ctrl-C): both raise :class:`Interrupted` (a
  ``KeyboardInterrupt``) in the job; leaving the ``with`` block removes the temporary files and
  the lock, and writes no summary. The command line prints one line and exits 130 or 143.

:func:`check_file_target` and :func:`write_file` do the same for one file (``plan --out``).
"""

from __future__ import annotations

import contextlib
import itertools
import json
import math
import os
import signal
import threading
import zipfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any

import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.locks import LOCK, TMP_GLOB, DirLock, _why, make_directory, refuse_links, remove_temporaries

__all__ = ["LOCK", "SUMMARY", "TMP_GLOB", "DirLock", "Interrupted", "OutputDir", "check_file_target",
           "make_directory", "refuse_links", "remove_temporaries", "signals_interrupt", "write_file",
           "write_npz_file"]

SUMMARY = "summary.json"
"""The file written last: its presence means the run completed."""
NPZ_LEVEL = 1
"""zlib level of a compressed ``.npz``: the log's floats compress little at any level (a 20 s
push's log: 7.02 MB at 1, 7.00 MB at numpy's default 6) and level 1 costs two thirds of the
CPU time (0.21 s against 0.32 s, bench/README.md section 7); the arrays read back the same."""

_counter = itertools.count()


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived while a job was running.

    Attributes:
        signum: the signal number. name: ``"SIGINT"`` or ``"SIGTERM"``.
        output_dir: the run directory left incomplete (set by :class:`OutputDir`), or None.
    """

    def __init__(self, signum: int) -> None:
        self.signum = signum
        self.name = signal.Signals(signum).name
        self.output_dir: Path | None = None
        super().__init__(self.name)


def _raise_interrupted(signum: int, frame: FrameType | None) -> None:
    raise Interrupted(signum)


@contextlib.contextmanager
def signals_interrupt() -> Iterator[None]:
    """SIGTERM (and SIGINT) raise :class:`Interrupted` inside the block, where their handlers
    are the defaults; the previous handlers come back after it. Main thread only (elsewhere
    a no-op: Python delivers signals to the main thread)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    defaults = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL}
    for s, h in previous.items():
        if h is defaults[s]:
            signal.signal(s, _raise_interrupted)
    try:
        yield
    finally:
        for s, h in previous.items():
            if h is defaults[s]:
                signal.signal(s, h)


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """SIGINT and SIGTERM held back (delivered after the block): cleanup is not cut short."""
    sigs = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


# --- one file -----------------------------------------------------------------------------


def check_file_target(path: str | os.PathLike[str], suffix: str, field: str = "--out") -> Path:
    """``path`` as the target of one output file, checked before any work: it must end in
    ``suffix``, its directory must exist and be writable, and it must not exist or be a
    regular file (overwritten). A directory, a device (``/dev/null``), a missing directory or
    a read-only one is a ScenarioError naming ``field``. Returns the path written exactly."""
    p = Path(path)
    if "\0" in str(p):
        raise ScenarioError(field, str(p), "a path cannot hold a NUL character")
    if p.is_dir():
        raise ScenarioError(field, str(p), "is a directory; give a file name ending in " + suffix)
    if p.is_symlink():
        raise ScenarioError(field, str(p), "is a symbolic link; it is not written through "
                            "(name the file itself)")
    if p.exists() and not p.is_file():
        raise ScenarioError(field, str(p), "exists and is not a regular file")
    if p.suffix != suffix:
        raise ScenarioError(field, str(p), f"must end in {suffix} (this exact path is written)")
    parent = p.parent
    if not parent.is_dir():
        raise ScenarioError(field, str(p), f"the directory {str(parent)!r} does not exist")
    probe = parent / f".{p.name}.tmp-{os.getpid()}-probe"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ScenarioError(field, str(p), f"cannot write in {str(parent)!r} ({_why(exc)})") from None
    return p


def _temp_name(path: Path) -> Path:
    return path.with_name(f".{path.stem}.tmp-{os.getpid()}-{next(_counter)}{path.suffix}")


def write_file(path: str | os.PathLike[str], write: Callable[[Path], Any]) -> Path:
    """Write ``path`` atomically: ``write(tmp)`` writes a temporary file beside it, which is
    flushed to disk and renamed over ``path``. On any exception (an interrupt included) the
    temporary file is removed and ``path`` is untouched. Returns ``path``."""
    path = Path(path)
    tmp = _temp_name(path)
    try:
        # created here, exclusively and not through a link: the writer opens our own file
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644))
        write(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        with _signals_blocked():
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        raise
    return path


def _npz_writer(arrays: Mapping[str, Any], compressed: bool) -> Callable[[Path], None]:
    """A writer of ``arrays`` as ``.npz`` to exactly the path given, one array after the other
    (the arrays numpy's ``savez`` writes, the same file to ``numpy.load``). A mapping with
    ``chunks(name)`` and ``shape(name)`` (a run's log, :class:`mpcpush.loop.log.LogArrays`)
    is written a block of rows at a time: the whole log is never in memory."""
    method = zipfile.ZIP_DEFLATED if compressed else zipfile.ZIP_STORED
    blocks = getattr(arrays, "chunks", None)

    def member(zf: zipfile.ZipFile, name: str) -> None:
        with zf.open(f"{name}.npy", "w", force_zip64=True) as f:
            if blocks is None:
                np.lib.format.write_array(f, np.asanyarray(arrays[name]), allow_pickle=True)
                return
            shape = tuple(getattr(arrays, "shape")(name))  # noqa: B009 (duck-typed mapping)
            parts = iter(blocks(name))
            first = np.asanyarray(next(parts, np.empty((0, *shape[1:]))))
            if first.ndim == 0 or first.dtype.hasobject or len(first) == shape[0]:
                rest = list(parts)  # one block: an added array, or a log shorter than a chunk
                whole = np.concatenate([first, *rest]) if rest else first
                np.lib.format.write_array(f, whole, allow_pickle=True)
                return
            header = {"descr": np.lib.format.dtype_to_descr(first.dtype), "fortran_order": False,
                      "shape": shape}
            np.lib.format.write_array_header_1_0(f, header)
            f.write(np.ascontiguousarray(first).data)
            for block in parts:
                f.write(np.ascontiguousarray(block, dtype=first.dtype).data)

    def write(tmp: Path) -> None:
        level = NPZ_LEVEL if compressed else None
        with zipfile.ZipFile(tmp, "w", compression=method, compresslevel=level, allowZip64=True) as zf:
            for name in arrays:
                member(zf, name)

    return write


def write_npz_file(path: str | os.PathLike[str], arrays: Mapping[str, Any],
                   compressed: bool = False) -> Path:
    """Arrays into an ``.npz`` at exactly ``path``, atomically (:func:`write_file`)."""
    return write_file(path, _npz_writer(arrays, compressed))


def _jsonable(obj: Any) -> Any:
    """``obj`` with numpy values as Python ones and non-finite floats as None (strict JSON)."""
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, Path):
        return str(obj)
    return obj


# --- a run directory ----------------------------------------------------------------------


class OutputDir:
    """A job's output directory: checked and locked before any work, files written
    atomically, ``summary.json`` last (see the module docstring).

    Args:
        path: the directory (created with its parents if missing).
        field: the name of the option in error messages (``"--out"``).

    Attributes:
        path: the directory. files: name -> path of every file written, in order.
        complete: True once the summary is written. stale_lock: pid of a dead run whose lock
            was found (and taken over), else None.
    """

    def __init__(self, path: str | os.PathLike[str], field: str = "--out") -> None:
        self.path = Path(path)
        self.field = field
        self.files: dict[str, Path] = {}
        self.complete = False
        self.stale_lock: int | None = None
        self._fd: int | None = None
        self._dirlock = DirLock(self.path, field)
        self._signals: contextlib.ExitStack | None = None

    # --- entry: check, lock, clean ---------------------------------------------------------

    def _error(self, reason: str) -> ScenarioError:
        return ScenarioError(self.field, str(self.path), reason)

    def __enter__(self) -> OutputDir:
        if self._fd is not None:
            raise RuntimeError("OutputDir is not reentrant")
        p = self.path
        make_directory(p, self.field)
        self._lock()
        try:
            refuse_links(p, self.field)
            remove_temporaries(p)
            with contextlib.suppress(FileNotFoundError):
                (p / SUMMARY).unlink()
        except OSError as exc:
            self._unlock()
            raise self._error(f"cannot be cleaned ({_why(exc)})") from None
        except ScenarioError:
            self._unlock()
            raise
        self._signals = contextlib.ExitStack()
        self._signals.enter_context(signals_interrupt())
        return self

    def _lock(self) -> None:
        self._dirlock.acquire()
        self.stale_lock = self._dirlock.stale_lock
        self._fd = self._dirlock.fd

    def _unlock(self) -> None:
        self._dirlock.release()
        self._fd = None

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        with _signals_blocked():
            if self._signals is not None:
                self._signals.close()
                self._signals = None
            remove_temporaries(self.path)
            self._unlock()
        if isinstance(exc, Interrupted):
            exc.output_dir = self.path

    # --- writing ---------------------------------------------------------------------------

    def file(self, name: str) -> Path:
        """The final path of output ``name`` (a plain file name, no directories)."""
        if not name or name in (".", "..") or Path(name).name != name or name.startswith("."):
            raise ValueError(f"output name {name!r}: a plain file name")
        return self.path / name

    def write_with(self, name: str, write: Callable[[Path], Any]) -> Path:
        """Write output ``name`` with ``write(tmp_path)``, atomically (:func:`write_file`)."""
        if self._fd is None:
            raise RuntimeError("write inside `with OutputDir(...)`")
        if self.complete:
            raise RuntimeError(f"{SUMMARY} is written last; {name!r} comes after it")
        if self.file(name).is_symlink():  # made while the run ran: never written through
            raise self._error(f"{name!r} became a symbolic link; not written through it")
        path = write_file(self.file(name), write)
        self.files[name] = path
        return path

    def write_bytes(self, name: str, data: bytes) -> Path:
        """``data`` into ``name``, atomically."""
        return self.write_with(name, lambda tmp: tmp.write_bytes(data))

    def write_text(self, name: str, text: str) -> Path:
        """``text`` (UTF-8) into ``name``, atomically."""
        return self.write_with(name, lambda tmp: tmp.write_text(text, encoding="utf-8"))

    def write_json(self, name: str, obj: Any) -> Path:
        """``obj`` as indented strict JSON (numpy values converted, NaN and inf as null)."""
        if name == SUMMARY:
            return self.write_summary(obj)
        return self.write_text(name, json.dumps(_jsonable(obj), indent=2, allow_nan=False) + "\n")

    def write_npz(self, name: str, arrays: Mapping[str, Any], compressed: bool = False) -> Path:
        """Arrays into ``name`` (``.npz``), atomically."""
        return self.write_with(name, _npz_writer(arrays, compressed))

    def write_figure(self, name: str, fig: Any, save: Callable[[Any, Path], Any]) -> Path:
        """A figure into ``name``, atomically, written by ``save(fig, path)`` (the figures' own
        :func:`mpcpush.output.figures.save_figure`: this module imports no plotting)."""
        return self.write_with(name, lambda tmp: save(fig, tmp))

    def write_summary(self, obj: Any) -> Path:
        """``summary.json``, the last file: after it the run is complete (:attr:`complete`)."""
        text = json.dumps(_jsonable(obj), indent=2, allow_nan=False) + "\n"
        path = self.write_with(SUMMARY, lambda tmp: tmp.write_text(text, encoding="utf-8"))
        self.complete = True
        return path
