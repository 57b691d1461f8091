"""The start of a local sweep's worker processes: nothing imported from the working directory.

A ``spawn`` worker is a new interpreter started as ``python -c "from multiprocessing.spawn
import spawn_main; ..."``: Python puts the working directory first on ``sys.path`` for ``-c``,
so a ``multiprocessing.py`` (or ``numpy.py``, ...) there would run in every worker, and the
worker then takes the driver's ``sys.path`` (which holds the working directory under
``python -m mpcpush``). Two guards, both set while the workers start:

- ``PYTHONSAFEPATH=1`` in the worker's environment (Python 3.11+, ``-P``): the interpreter adds
  no working directory for ``-c``; the same holds for multiprocessing's resource tracker;
- the ``sys.path`` the worker receives is the driver's without the working directory (``""``,
  ``"."`` or the directory itself), with the package's own location first when mpcpush was
  found only there (``python -m mpcpush`` from a source checkout).

On Python 3.10 (no ``PYTHONSAFEPATH``) the interpreter's bootstrap import of ``multiprocessing``
still searches the working directory: start sweeps from a directory you trust.

When the driver is killed (SIGKILL) multiprocessing's resource tracker removes the semaphores
it left and says so with a ``UserWarning`` per kind; the workers' environment silences that
one warning (``PYTHONWARNINGS``), the clean-up itself is unchanged.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from pathlib import Path

TRACKER_WARNING = "ignore:resource_tracker:UserWarning"
"""The ``PYTHONWARNINGS`` filter of the resource tracker's leaked-semaphore warning."""


def worker_env() -> dict[str, str]:
    """The environment variables a worker starts with (besides the BLAS ones)."""
    warnings = os.environ.get("PYTHONWARNINGS", "")
    if TRACKER_WARNING not in warnings.split(","):
        warnings = ",".join(w for w in (warnings, TRACKER_WARNING) if w)
    return {"PYTHONSAFEPATH": "1", "PYTHONWARNINGS": warnings}


def _is_cwd(entry: str, cwd: Path) -> bool:
    if entry in ("", "."):
        return True
    try:
        return Path(entry).resolve() == cwd
    except (OSError, RuntimeError):
        return False


def worker_sys_path(path: list[str] | None = None, cwd: str | None = None) -> list[str]:
    """``path`` (default ``sys.path``) without the working directory ``cwd`` (default
    ``os.getcwd()``); the directory holding the ``mpcpush`` package first if it was among
    the entries removed (a source checkout run with ``python -m``)."""
    path = list(sys.path if path is None else path)
    here = Path(os.getcwd() if cwd is None else cwd).resolve()
    kept = [p for p in path if not _is_cwd(p, here)]
    root = Path(__file__).resolve().parents[2]  # mpcpush/sweeps/workers.py -> the root
    if len(kept) < len(path) and root == here:
        kept.insert(0, str(root))
    return list(dict.fromkeys(kept))


@contextlib.contextmanager
def clean_sys_path() -> Iterator[None]:
    """``sys.path`` is :func:`worker_sys_path` inside the block (the spawned processes take
    it), the driver's own again after it."""
    saved = sys.path[:]
    sys.path[:] = worker_sys_path(saved)
    try:
        yield
    finally:
        sys.path[:] = saved
