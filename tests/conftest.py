"""Shared fixtures: bundled scenarios as dicts. Offscreen rendering through EGL (no display).

The report's header names the numerical kernels that ran (numpy's SIMD extensions, the BLAS
libraries and their kernels); its last line names the extras whose absence skipped tests.
"""

from __future__ import annotations

import json
import os
import re
import signal
import sys
from pathlib import Path

import pytest
from kernels import describe

if sys.platform.startswith("linux"):  # before anything imports mujoco, which reads it once
    os.environ.setdefault("MUJOCO_GL", "egl")

EXAMPLES = Path(__file__).resolve().parents[1] / "mpcpush" / "examples"
EXTRA_HINT = re.compile(r'pip install "\.\[(\w+)\]"')
"""How a skip reason names the extra that would run the test (``pip install ".[robots]"``)."""


def pytest_report_header(config: pytest.Config) -> str:
    """numpy's SIMD extensions and the BLAS kernels (:mod:`kernels`): a result that depends on
    them names them in the report."""
    try:
        return describe()
    except ImportError as exc:  # threadpoolctl comes with the test extra
        return f"kernels: unknown ({exc})"


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:
    """One line naming the extras that would run the tests skipped for want of them."""
    missing: dict[str, int] = {}
    for report in terminalreporter.stats.get("skipped", []):
        reason = str(report.longrepr[-1]) if isinstance(report.longrepr, tuple) else str(report.longrepr)
        for extra in set(EXTRA_HINT.findall(reason)):
            missing[extra] = missing.get(extra, 0) + 1
    if missing:
        counts = ", ".join(f"{name} ({n})" for name, n in sorted(missing.items()))
        terminalreporter.write_line(f"skipped for missing extras: {counts}; run them with "
                                    f'pip install ".[{",".join(sorted(missing))}]"')


def default_signals() -> None:
    """``preexec_fn`` of the subprocesses that tests interrupt: SIGINT and SIGTERM at their
    default dispositions, as in a terminal (a test runner started in the background, e.g. by
    ``nohup ... &``, passes SIGINT on ignored, and Python then never raises KeyboardInterrupt)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def save_fuzz_counts(counts: dict[str, int]) -> None:
    """Merge ``counts`` into the JSON file that ``MPCPUSH_FUZZ_COUNTS`` names (when it is set):
    the fuzz modules' outcome counts, one file for all of them."""
    path = os.environ.get("MPCPUSH_FUZZ_COUNTS")
    if path:
        old = json.loads(Path(path).read_text()) if Path(path).is_file() else {}
        Path(path).write_text(json.dumps(dict(sorted({**old, **counts}.items())), indent=2))


def example(name: str) -> dict:
    return json.loads((EXAMPLES / f"{name}.json").read_text())


@pytest.fixture
def three_steps() -> dict:
    return example("three_steps")


@pytest.fixture
def replan_shorter() -> dict:
    return example("replan_shorter")


@pytest.fixture(scope="session")
def light():
    """The push job: 5 kg, mu = 0.3, 10.1 s: the first push, two steps, the second push, two
    more steps (shared by the push test files)."""
    from mpcpush.jobs.push import PushOptions, run_push

    return run_push(PushOptions(mass=5.0, duration=10.1))


@pytest.fixture(scope="session")
def heavy():
    """The push job: 30 kg (mu m g = 88 N > f_xd = 70 N), 5.5 s: one push and the cycle after it."""
    from mpcpush.jobs.push import PushOptions, run_push

    return run_push(PushOptions(mass=30.0, duration=5.5))


@pytest.fixture(scope="module")
def gl() -> str:
    """The offscreen OpenGL backend's name; skips the test where none renders."""
    from mpcpush.errors import ScenarioError
    from mpcpush.sim.render import check_rendering

    try:
        return check_rendering()
    except ScenarioError as exc:
        pytest.skip(f"no offscreen rendering here: {exc}")
