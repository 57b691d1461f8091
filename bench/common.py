"""Shared helpers of the benchmarks: timing, machine report, tables, JSON and plots.

Every script in ``bench/`` is run as ``python bench/NAME.py [--quick] [--out DIR]``; it prints
markdown tables, writes ``DIR/NAME.json`` (the machine, the arguments and the results) and
log-scale plots ``DIR/NAME*.png``. Timings are wall-clock (:func:`time.perf_counter_ns`) of
one call each, after one warm-up call; candidates that are compared are timed interleaved
(one call of each in turn), so that the load of a shared machine hits them alike and their
ratios stay meaningful even when the absolute numbers move.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

BENCH_DIR = Path(__file__).resolve().parent
DEFAULT_OUT = BENCH_DIR / "results"
PACKAGES = ("mpcpush", "numpy", "scipy", "osqp", "qpsolvers", "daqp", "quadprog", "proxsuite",
            "clarabel", "casadi", "placo", "pin", "mujoco", "matplotlib")
"""Distributions whose versions the machine report lists."""


@dataclass(frozen=True)
class Stats:
    """Summary of one timed candidate [µs]: ``n`` calls, median, 99th percentile, mean, min."""

    n: int
    median_us: float
    p99_us: float
    mean_us: float
    min_us: float

    @classmethod
    def of(cls, samples_ns: Sequence[float]) -> Stats:
        a = np.asarray(samples_ns, dtype=float) / 1e3
        if a.size == 0:
            return cls(0, float("nan"), float("nan"), float("nan"), float("nan"))
        return cls(int(a.size), float(np.median(a)), float(np.percentile(a, 99)), float(a.mean()),
                   float(a.min()))

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def time_once(fn: Callable[[], Any]) -> float:
    """Wall time of one call [ns]."""
    t = time.perf_counter_ns()
    fn()
    return float(time.perf_counter_ns() - t)


def repetitions(one_call_ns: float, budget_s: float, lo: int, hi: int) -> int:
    """How many calls fit in ``budget_s`` at ``one_call_ns`` each, clipped to ``[lo, hi]``."""
    return int(np.clip(budget_s * 1e9 / max(one_call_ns, 1.0), lo, hi))


def time_interleaved(fns: Mapping[str, Callable[[], Any]], budget_s: float = 0.5, lo: int = 5,
                     hi: int = 20000, repeat: int | None = None,
                     between: Callable[[], Any] | None = None) -> dict[str, Stats]:
    """Time every candidate with one warm-up, then ``repeat`` rounds of one call each in turn.

    ``repeat`` defaults to what fits in ``budget_s`` (from the warm-up times, and the time of
    ``between``), within ``[lo, hi]``. ``between`` is called, untimed, before every timed call
    (:func:`evict_caches`: every candidate starts cold). Returns the :class:`Stats` of each
    candidate, in the order given.
    """
    gc.collect()
    warm = sum(time_once(fn) for fn in fns.values())
    if between is not None:
        warm += len(fns) * time_once(between)
    n = repeat if repeat is not None else repetitions(warm, budget_s, lo, hi)
    samples: dict[str, list[int]] = {name: [] for name in fns}
    clock = time.perf_counter_ns
    items = [(samples[name], fn) for name, fn in fns.items()]
    for _ in range(n):
        for out, fn in items:
            if between is not None:
                between()
            t = clock()
            fn()
            out.append(clock() - t)
    return {name: Stats.of(s) for name, s in samples.items()}


EVICT_BYTES = 8 << 20
_evict_buffer = np.zeros(EVICT_BYTES // 8)


def evict_caches() -> None:
    """Write an 8 MiB buffer: the data of the previous call leaves L1 and L2 (and much of L3),
    as the rest of a control loop's tick (MuJoCo, IK) would evict it between two replans."""
    np.add(_evict_buffer, 1.0, out=_evict_buffer)


class CallTimer:
    """Wraps a callable and records the wall time of every call [ns] (per-tick costs).

    ``limit`` calls at most: the next call raises :class:`CallLimit` (to cap long runs).
    """

    def __init__(self, fn: Callable[..., Any], limit: int | None = None) -> None:
        self.fn = fn
        self.limit = limit
        self.samples: list[int] = []

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        if self.limit is not None and len(self.samples) >= self.limit:
            raise CallLimit(len(self.samples))
        t = time.perf_counter_ns()
        out = self.fn(*args, **kwargs)
        self.samples.append(time.perf_counter_ns() - t)
        return out

    def stats(self) -> Stats:
        return Stats.of(self.samples)


class CallLimit(Exception):
    """Raised by a :class:`CallTimer` past its ``limit`` (carries the number of calls made)."""


BLAS_SETTERS = ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
                "openblas_set_num_threads")


def single_thread_blas() -> list[str]:
    """Limit the OpenBLAS libraries bundled with numpy and scipy to one thread.

    The timed problems are small: a second BLAS thread only adds contention on a shared
    2-core machine (a dense inverse of 400 x 400 measured 30x slower with 2 threads under
    load). Returns the libraries set (also exports ``OPENBLAS_NUM_THREADS=1`` to children).
    """
    import ctypes

    import scipy

    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    done = []
    for pkg in (np, scipy):
        libs = Path(pkg.__file__).resolve().parents[1] / f"{pkg.__name__}.libs"
        for path in sorted(libs.glob("lib*openblas*.so*")):
            lib = ctypes.CDLL(str(path))
            setter = next((getattr(lib, n) for n in BLAS_SETTERS if hasattr(lib, n)), None)
            if setter is not None:
                setter(1)
                done.append(path.name)
    return done


def cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo (or the platform's processor string)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def git_commit() -> str:
    """The repository's HEAD commit, with ``+dirty`` if tracked files changed."""
    root = BENCH_DIR.parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def machine() -> dict[str, Any]:
    """CPU, cores, load, Python and package versions: what the numbers were measured on."""
    versions = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "cores_usable": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "load_average": [round(x, 2) for x in os.getloadavg()],
        "platform": platform.platform(),
        "versions": versions,
        "commit": git_commit(),
        "blas_single_thread": single_thread_blas(),
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def machine_line(m: Mapping[str, Any]) -> str:
    """One-line summary of :func:`machine`."""
    v = m["versions"]
    return (f"{m['cpu']}, {m['cores']} cores, load {m['load_average']}; python {v['python']}, "
            f"numpy {v['numpy']}, scipy {v['scipy']}; commit {m['commit']}")


def parser(description: str) -> argparse.ArgumentParser:
    """The common command line: ``--quick`` (smoke run) and ``--out DIR``."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--quick", action="store_true", help="fast smoke run: fewer cases and repetitions")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    return p


@dataclass(frozen=True)
class Column:
    """A table column: ``key`` of the row dicts, header, format (``"{:.2f}"``), alignment."""

    key: str
    header: str
    fmt: str = "{}"

    def cell(self, row: Mapping[str, Any]) -> str:
        v = row.get(self.key)
        if v is None or (isinstance(v, float) and not np.isfinite(v)):
            return "–"
        return self.fmt.format(v) if not isinstance(v, str) else v


def table(rows: Sequence[Mapping[str, Any]], columns: Sequence[Column]) -> str:
    """A markdown table of ``rows`` (dicts) with ``columns``, aligned for the terminal."""
    cells = [[c.header for c in columns]] + [[c.cell(r) for c in columns] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(columns))]
    fmt = lambda row: "| " + " | ".join(s.rjust(w) for s, w in zip(row, widths, strict=True)) + " |"  # noqa: E731
    sep = "|" + "|".join("-" * (w + 1) + ":" for w in widths) + "|"
    return "\n".join([fmt(cells[0]), sep, *map(fmt, cells[1:])])


def jsonable(x: Any) -> Any:
    """``x`` with numpy scalars/arrays, dataclasses, tuples and paths made JSON-serialisable."""
    if isinstance(x, Stats):
        return x.as_dict()
    if isinstance(x, Mapping):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not np.isfinite(x):
        return None
    if isinstance(x, Path):
        return str(x)
    return x


def write_json(out: Path, name: str, args: argparse.Namespace, results: Mapping[str, Any],
               info: Mapping[str, Any]) -> dict[str, Any]:
    """Write ``out/NAME.json``: ``benchmark``, ``machine``, ``args``, ``results``; return it."""
    out.mkdir(parents=True, exist_ok=True)
    payload = {"benchmark": name, "machine": info, "args": jsonable(vars(args)),
               "results": jsonable(results)}
    payload["machine"]["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
    (out / f"{name}.json").write_text(json.dumps(payload, indent=1) + "\n")
    return payload


def pyplot() -> Any:
    """matplotlib.pyplot on the headless Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, out: Path, name: str) -> Path:
    """Save ``fig`` as ``out/NAME.png`` and close it."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.png"
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    pyplot().close(fig)
    return path


def header(title: str, info: Mapping[str, Any]) -> None:
    """Print the benchmark title and the machine line."""
    print(f"## {title}\n\n{machine_line(info)}\n", flush=True)


def report(path: Path) -> None:
    """Print where a result file went."""
    print(f"wrote {path}", file=sys.stderr)


def example(name: str) -> dict[str, Any]:
    """A bundled example scenario (``mpcpush/examples/NAME.json``) as a dict."""
    from mpcpush import examples

    return json.loads((Path(examples.__file__).parent / f"{name}.json").read_text())


WALK_TIMING = {"single_support": 0.6, "double_support": 0.2, "final_stop": 1.5, "start": 0.8}
"""Timing of the generated walks [s] (the bundled examples' HRP-2-like walk)."""


def walk_scenario(steps: int, stride: float = 0.17, width: float = 0.2, initial_stop: float = 0.0,
                  com_height: float = 0.8, timing: Mapping[str, float] | None = None,
                  x0: float = 0.0) -> dict[str, Any]:
    """``steps`` alternating steps of ``stride`` [m] (right foot first) from feet at ``x0``,
    ``width`` apart, COG ``com_height`` high, on ``timing`` (default :data:`WALK_TIMING`) after
    ``initial_stop`` [s] of standing."""
    y = width / 2
    return {
        "description": f"{steps} steps of {stride} m (generated by bench/common.py)",
        "com_height": com_height, "gravity": 9.81, "dt": 0.005,
        "initial": {"com": [x0, 0.0], "com_vel": [0.0, 0.0], "zmp": [x0, 0.0]},
        "feet": {"left": [x0, y], "right": [x0, -y]},
        "foot": {"length": 0.22, "width": 0.12},
        "footsteps": [{"side": "right" if k % 2 else "left", "x": x0 + stride * k, "y": -y if k % 2 else y}
                      for k in range(1, steps + 1)],
        "timing": {**(timing or WALK_TIMING), "initial_stop": initial_stop},
        "zmp_velocity_conditions": True, "terminal": "rest",
    }
