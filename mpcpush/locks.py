"""The lock and the checks of an output directory: one run at a time, no symbolic link
followed, no temporary file left behind (used by :class:`mpcpush.files.OutputDir` and by
sweeps, :func:`mpcpush.sweeps.run.run_sweep`)."""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import socket
import stat
import time
from pathlib import Path
from typing import Any

from .errors import ScenarioError

LOCK = ".mpcpush.lock"
"""The lock file of a run directory (holds the running process's pid, host and start)."""
TMP_GLOB = ".*.tmp-*"
"""Temporary files of :mod:`mpcpush.files` (removed on entry and on exit)."""


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def make_directory(path: Path, field: str) -> None:
    """Create the output directory ``path`` (and its parents) if missing; a ScenarioError
    naming ``field`` if it cannot be, exists and is not a directory, or is a symbolic link
    (outputs are never written through one; the folders above it are the caller's path)."""
    if "\0" in str(path):
        raise ScenarioError(field, str(path), "a path cannot hold a NUL character")
    if path.is_symlink():
        raise ScenarioError(field, str(path), "is a symbolic link; outputs are never written through "
                            "links (name the directory itself)")
    if path.exists() and not path.is_dir():
        raise ScenarioError(field, str(path), "exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ScenarioError(field, str(path), f"cannot be created ({_why(exc)})") from None


def refuse_links(path: Path, field: str) -> None:
    """A ScenarioError naming ``field`` if the directory ``path`` holds a symbolic link: no
    output is written through one (the file it points to stays untouched)."""
    try:
        links = sorted(e.name for e in os.scandir(path) if e.is_symlink())
    except OSError as exc:
        raise ScenarioError(field, str(path), f"cannot be read ({_why(exc)})") from None
    if links:
        raise ScenarioError(field, str(path), f"holds a symbolic link, {links[0]!r}: outputs are "
                            "never written through links; remove it or choose another directory")


def remove_temporaries(path: Path) -> None:
    """Remove the temporary files (:data:`TMP_GLOB`) a killed or failed run left in ``path``."""
    for stale in path.glob(TMP_GLOB):
        if stale.is_file() or stale.is_symlink():
            with contextlib.suppress(OSError):
                stale.unlink()


class DirLock:
    """The exclusive lock of an output directory (``LOCK``, ``fcntl.flock``, holding the pid,
    host and start): a second run into the same directory is a ScenarioError naming the pid; a
    lock left by a run that died (the kernel released it) is taken over (:attr:`stale_lock`).
    The lock file is opened without following a symbolic link (``O_NOFOLLOW``) and must be a
    regular file with no other name: a link, a FIFO or a hard link to another file there is
    refused, the file it points to untouched.
    ``with DirLock(path, field):`` or :meth:`acquire` / :meth:`release`."""

    def __init__(self, path: str | os.PathLike[str], field: str = "--out") -> None:
        self.path = Path(path)
        self.field = field
        self.fd: int | None = None
        self.stale_lock: int | None = None

    def _error(self, reason: str) -> ScenarioError:
        return ScenarioError(self.field, str(self.path), reason)

    def acquire(self) -> None:
        lock = self.path / LOCK
        flags = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC
        for _ in range(5):
            try:
                fd = os.open(lock, flags, 0o644)
            except OSError as exc:
                if exc.errno == errno.ELOOP:
                    raise self._error(f"its lock {LOCK} is a symbolic link (never followed); "
                                      "remove it") from None
                raise self._error(f"not writable ({_why(exc)})") from None
            st = os.fstat(fd)
            if not stat.S_ISREG(st.st_mode):
                os.close(fd)
                raise self._error(f"its lock {LOCK} is not a regular file; remove it")
            if st.st_nlink != 1:  # a hard link: writing the lock would change the other file
                os.close(fd)
                raise self._error(f"its lock {LOCK} is a hard link to another file (never written); "
                                  "remove it")
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                info = _read_lock(fd)
                os.close(fd)
                if exc.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                    who = f"pid {info.get('pid', '?')} on {info.get('host', '?')}"
                    raise self._error(f"in use by another run ({who}; lock {str(lock)!r})") from None
                raise self._error(f"cannot be locked ({_why(exc)})") from None
            try:  # the lock file may have been replaced between open and flock: retry
                same = os.fstat(fd).st_ino == os.lstat(lock).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            pid = _read_lock(fd).get("pid")
            if isinstance(pid, int):  # left by a run that ended without releasing it (killed)
                self.stale_lock = pid
            os.ftruncate(fd, 0)
            os.pwrite(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                      "started": time.time()}).encode(), 0)
            self.fd = fd
            return
        raise self._error("cannot be locked (the lock file keeps changing)")

    def release(self) -> None:
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path / LOCK)
        os.close(self.fd)
        self.fd = None

    def __enter__(self) -> DirLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _read_lock(fd: int) -> dict[str, Any]:
    try:
        info = json.loads(os.pread(fd, 4096, 0).decode() or "{}")
    except (OSError, ValueError):
        return {}
    return info if isinstance(info, dict) else {}
