"""The one validation layer: typed readers that collect every error of an input, JSON loading
that cannot crash, and the checks of planner options.

A :class:`Checker` reads the values of one input (a scenario, a planner's options, a set of
parameters); each reader returns the parsed value, or ``None`` after recording a
:class:`~mpcpush.errors.FieldError` with its path, so that every error of the input is reported
together by :meth:`Checker.done` as one :class:`~mpcpush.errors.ScenarioError` (one line:
``a.b=V: reason; c[2].x=W: reason``). The ranges and sizes come from :mod:`mpcpush.scenario.limits`.

Hand-written rather than a schema library: the type layer is small, and the rules that matter
(sections at least a few ``dt`` long, sizes of the plan, reach of the feet) are physics across
fields that a schema would leave to code anyway.
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mpcpush.errors import FieldError, ScenarioError
from mpcpush.input_files import read_text
from mpcpush.scenario.limits import LIMITS, Limits


def fmt(x: float) -> str:
    """A number for messages: ``0.1``, ``1e-07``, ``600``."""
    return f"{x:g}"


def _unit(unit: str) -> str:
    return f" {unit}" if unit and unit != "-" else ""


class Checker:
    """Collects the errors of one input, each with its path; see the module docstring.

    Args:
        prefix: prepended to every path (e.g. ``"lmpc."``).
    """

    def __init__(self, prefix: str = "") -> None:
        self.prefix = prefix
        self.errors: list[FieldError] = []

    def fail(self, path: str, value: Any, reason: str) -> None:
        """Record that ``value`` at ``path`` is refused for ``reason``."""
        self.errors.append(FieldError(self.prefix + path, value, reason))

    @property
    def ok(self) -> bool:
        """No error recorded yet."""
        return not self.errors

    def done(self) -> None:
        """Raise one ScenarioError with every recorded error (the first one as ``.field``)."""
        if self.errors:
            raise ScenarioError.of(self.errors)

    # --- readers: the parsed value, or None after recording why not --------------------------

    def number(self, path: str, value: Any, lo: float | None = None, hi: float | None = None,
               unit: str = "", lo_open: bool = False, why: str = "") -> float | None:
        """A finite real number (not a bool) within ``[lo, hi]`` (``(lo, hi]`` if ``lo_open``);
        ``why`` (e.g. the limit's name) ends the message."""
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            self.fail(path, value, "expected a number")
            return None
        try:
            v = float(value)
        except (OverflowError, ValueError):
            self.fail(path, value, "out of the range of a float")
            return None
        if not math.isfinite(v):
            self.fail(path, value, "must be finite")
            return None
        ok_lo = lo is None or (v > lo if lo_open else v >= lo)
        ok_hi = hi is None or v <= hi
        if ok_lo and ok_hi:
            return v
        u, tail = _unit(unit), f" ({why})" if why else ""
        if lo is not None and hi is not None:
            self.fail(path, value, f"must be in {'(' if lo_open else '['}{fmt(lo)}, {fmt(hi)}]{u}{tail}")
        elif lo is not None:
            self.fail(path, value, f"must be {'>' if lo_open else '>='} {fmt(lo)}{u}{tail}")
        else:
            self.fail(path, value, f"must be <= {fmt(hi)}{u}{tail}")  # type: ignore[arg-type]
        return None

    def positive(self, path: str, value: Any, unit: str = "") -> float | None:
        """A finite number > 0."""
        return self.number(path, value, lo=0.0, unit=unit, lo_open=True)

    def integer(self, path: str, value: Any, lo: int | None = None, hi: int | None = None
                ) -> int | None:
        """An integer (not a bool) within ``[lo, hi]``."""
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            self.fail(path, value, "expected an integer")
            return None
        v = int(value)
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            rng = f"in [{lo}, {hi}]" if lo is not None and hi is not None else \
                f">= {lo}" if lo is not None else f"<= {hi}"
            self.fail(path, value, f"must be {rng}")
            return None
        return v

    def vec2(self, path: str, value: Any, bound: float | None = None, unit: str = "",
             why: str = "") -> tuple[float, float] | None:
        """A pair ``[x, y]`` (a list, tuple or 1-D array) of finite numbers, each ``|.| <= bound``."""
        if isinstance(value, np.ndarray) and value.ndim == 1:
            value = value.tolist()
        if not is_list(value) or len(value) != 2:
            self.fail(path, value, "expected [x, y]")
            return None
        lo = None if bound is None else -bound
        out = [self.number(f"{path}[{k}]", value[k], lo, bound, unit, why=why) for k in range(2)]
        if out[0] is None or out[1] is None:
            return None
        return (out[0], out[1])

    def boolean(self, path: str, value: Any) -> bool | None:
        """``value`` if it is a bool, else an error recorded and ``None``."""
        if not isinstance(value, bool):
            self.fail(path, value, "expected true or false")
            return None
        return value

    def choice(self, path: str, value: Any, options: Sequence[str]) -> str | None:
        """``value`` if it is one of ``options``, else an error recorded and ``None``."""
        if not isinstance(value, str) or value not in options:
            self.fail(path, value, f"expected one of {', '.join(map(repr, options))}")
            return None
        return value

    def mapping(self, path: str, value: Any, what: str = "an object") -> Mapping[str, Any] | None:
        """``value`` if it is a mapping (a JSON object), else an error recorded and ``None``."""
        if not isinstance(value, Mapping):
            self.fail(path, value, f"expected {what}")
            return None
        return value

    def sequence(self, path: str, value: Any, max_len: int, what: str = "a list",
                 non_empty: bool = False, why: str = "limits") -> Sequence[Any] | None:
        """``value`` if it is a list of at most ``max_len`` items (non-empty if asked), else an error
        recorded and ``None``."""
        if not is_list(value):
            self.fail(path, value, f"expected {what}")
            return None
        if non_empty and len(value) == 0:
            self.fail(path, [], "the list is empty")
            return None
        if len(value) > max_len:
            self.fail(path, f"<{len(value)} items>", f"at most {max_len} items ({why})")
            return None
        return value

    def required(self, path: str, obj: Mapping[str, Any], keys: Iterable[str]) -> bool:
        """Record every key of ``keys`` missing from ``obj``; True if none is."""
        missing = [k for k in keys if k not in obj]
        for k in missing:
            self.fail(f"{path}.{k}" if path else k, None, "missing")
        return not missing


def is_list(value: Any) -> bool:
    """A sequence other than a string or bytes (a JSON array once loaded)."""
    return isinstance(value, Sequence) and not isinstance(value, (str, bytes, bytearray))


# --- the functions the parameter dataclasses use (one error each, or all of one object) ------


def positive_fields(obj: Any, units: Mapping[str, str], prefix: str = "") -> None:
    """Check that every attribute of ``obj`` named in ``units`` (name -> unit) is a finite
    number > 0; one ScenarioError names every bad ``prefix + name``. For parameter dataclasses."""
    c = Checker(prefix)
    for name, unit in units.items():
        c.positive(name, getattr(obj, name), unit)
    c.done()


# --- JSON ---------------------------------------------------------------------------------


def json_depth_exceeds(value: Any, limit: int) -> bool:
    """True if ``value`` nests objects/lists deeper than ``limit`` (iterative: no recursion)."""
    stack = [(value, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, Mapping):
            children: Iterable[Any] = v.values()
        elif is_list(v):
            children = v
        else:
            continue
        if d > limit:
            return True
        stack.extend((c, d + 1) for c in children)
    return False


def read_json(path: Path, field: str = "scenario", limits: Limits = LIMITS) -> Any:
    """The JSON value of the file at ``path``; any problem (missing, not a regular file, too
    large, unreadable, not UTF-8, invalid JSON, nested too deep) is a ScenarioError naming the
    path."""
    name = str(path)
    text = read_text(path, field, limits.max_file_bytes, "scenario file")
    try:
        raw = json.loads(text)
    except RecursionError:
        raise ScenarioError(field, name, f"nested deeper than {limits.max_json_depth} levels") from None
    except json.JSONDecodeError as exc:
        raise ScenarioError(field, name, f"invalid JSON: {exc.msg} at line {exc.lineno} "
                            f"column {exc.colno}") from None
    except ValueError as exc:  # e.g. an integer literal beyond Python's digit limit
        raise ScenarioError(field, name, f"invalid JSON: {exc}") from None
    if json_depth_exceeds(raw, limits.max_json_depth):
        raise ScenarioError(field, name, f"nested deeper than {limits.max_json_depth} levels")
    return raw


def show_list(values: Sequence[Any]) -> str:
    """``values`` as a comma-separated list of their reprs, for messages."""
    return ", ".join(repr(v) for v in values)


def check_option_types(planner: str, options: Mapping[str, Any]) -> None:
    """Types of a planner's constructor options: ``solver`` a name (or None), every other one
    a finite real number. One ScenarioError names every bad ``planner.option``."""
    c = Checker(f"{planner}.")
    for key, value in options.items():
        if not isinstance(key, str):
            c.fail(str(key), value, "option names are strings")
        elif key == "solver":
            if value is not None and not isinstance(value, str):
                c.fail(key, value, "expected a solver name")
        else:
            c.number(key, value)
    c.done()
