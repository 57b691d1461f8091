"""The progress line of a run: a tqdm bar with the ETA on a terminal, plain lines in a file."""

from __future__ import annotations

import io

from mpcpush.loop.closed_loop import ProgressLine


class Terminal(io.StringIO):
    """A stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def simulate(line: ProgressLine, clock: list[float], total: float = 20.0, dt: float = 0.002,
             wall_per_step: float = 0.004) -> None:
    """Drive ``line`` over ``total`` [s] of simulated time, the wall clock advancing too."""
    for k in range(1, round(total / dt) + 1):
        clock[0] += wall_per_step
        line(k * dt)
    line.close()


def test_file_gets_a_plain_line_every_five_seconds() -> None:
    """Not a terminal: a line per 5 s of wall-clock time (40 s here: 7 or 8, and the last)."""
    stream, clock = io.StringIO(), [0.0]
    simulate(ProgressLine("push", 20.0, stream, clock=lambda: clock[0]), clock)
    lines = stream.getvalue().splitlines()
    assert 8 <= len(lines) <= 9 and "\r" not in stream.getvalue()


def test_plain_lines_give_the_eta() -> None:
    """A plain line names the simulated time and the ETA in wall-clock seconds."""
    stream, clock = io.StringIO(), [0.0]
    simulate(ProgressLine("push", 20.0, stream, clock=lambda: clock[0]), clock)
    first = stream.getvalue().splitlines()[0]
    assert first.startswith("push: t = 2.5") and first.endswith(" s, 5 s wall-clock, ETA 35 s")


def test_last_plain_line_says_when_it_finished() -> None:
    """The line written at the end gives the final simulated time and the wall-clock total."""
    stream, clock = io.StringIO(), [0.0]
    simulate(ProgressLine("push", 20.0, stream, clock=lambda: clock[0]), clock)
    assert stream.getvalue().splitlines()[-1] == "push: t = 20.00 / 20.00 s, finished in 40 s wall-clock"


def test_terminal_gets_a_bar_with_the_remaining_time() -> None:
    """On a terminal: a tqdm bar rewritten in place, simulated time and ETA in it."""
    stream = Terminal()
    line = ProgressLine("push", 2.0, stream)
    for k in range(1, 1001):
        line(k * 0.002)
    line.close()
    text = stream.getvalue()
    assert "\r" in text and "t = 2.00 / 2.00 s" in text and "<" in text.rsplit("\r", 1)[-1]
