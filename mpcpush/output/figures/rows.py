"""The rows a figure of a run plots: every row of a short log, evenly spaced rows of a long one.

A figure is about 1000 pixels wide: a 300 s log at 500 Hz has 150 000 rows per channel, 150
per pixel column. :func:`plotted_rows` gives the figures of a log with more than
:data:`PLOT_ROWS` rows every k-th row (and the last one), read once per channel and kept,
so that a figure holds about ``PLOT_ROWS`` rows of each channel it draws whatever the run's
duration (a log is read from disk per channel, :class:`mpcpush.loop.log.LogArrays`). A log of
at most ``PLOT_ROWS`` rows (40 s at 500 Hz) is plotted exactly as it is.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

PLOT_ROWS = 20_000
"""Most rows of a channel a figure draws (k-th rows beyond it: 62.5 Hz for 300 s at 500 Hz)."""


class PlottedRows(Mapping[str, np.ndarray]):
    """``arrays`` with every array of the log's length (``len(arrays["t"])``) taken at
    ``rows`` (an index array); the others as they are. Each array is read once, when asked."""

    def __init__(self, arrays: Mapping[str, Any], rows: np.ndarray, length: int) -> None:
        self._arrays, self._rows, self._length = arrays, rows, length
        self._cache: dict[str, np.ndarray] = {}

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in self._cache:
            value = np.asarray(self._arrays[key])
            if value.ndim and len(value) == self._length:
                value = value[self._rows]  # a copy: the whole channel is not kept
            self._cache[key] = value
        return self._cache[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)


def plotted_rows(arrays: Mapping[str, Any], most: int = PLOT_ROWS) -> Mapping[str, Any]:
    """``arrays`` as a figure plots them (module docstring): as they are up to ``most`` rows."""
    if "t" not in arrays:
        return arrays
    length = len(arrays["t"])
    if length <= most:
        return arrays
    step = -(-length // most)
    rows = np.unique(np.r_[np.arange(0, length, step), length - 1])
    return PlottedRows(arrays, rows, length)
