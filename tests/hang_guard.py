"""A guard that turns a hang into a test failure (not a speed check: the bound is generous).

A FIFO opened for reading blocks until a writer comes, forever in a test; ``hang_guard``
interrupts the call after ``seconds`` with :class:`Hung`, so a blocking read fails its test
instead of stopping the suite. Speed is measured in ``bench/``, never asserted here.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator


class Hung(AssertionError):
    """The guarded call did not return: it blocked."""


@contextlib.contextmanager
def hang_guard(seconds: float = 120.0) -> Iterator[None]:
    """Fail with :class:`Hung` if the block has not returned after ``seconds`` (SIGALRM, main
    thread, POSIX)."""

    def hung(signum: int, frame: object) -> None:
        raise Hung(f"still blocked after {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, hung)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
