"""One family of exceptions: every error mpcpush raises derives from :class:`MpcpushError`."""

from __future__ import annotations

import reprlib
from collections.abc import Sequence
from typing import Any, NamedTuple

_repr = reprlib.Repr()
_repr.maxstring = 240  # file paths are values: keep them whole
_repr.maxother = 60
_repr.maxlong = 40
_repr.maxlist = _repr.maxtuple = _repr.maxdict = 4
_repr.maxlevel = 3


def show(value: Any) -> str:
    """``repr(value)`` shortened to one line: huge integers, deep or long lists and strings
    over 240 characters are elided with ``...``."""
    try:
        text = _repr.repr(value)
    except Exception:  # a value whose repr fails still gets named
        text = f"<{type(value).__name__}>"
    return " ".join(text.split())


class MpcpushError(Exception):
    """Base class of every error raised by mpcpush."""


class FieldError(NamedTuple):
    """One bad input: its dotted path, the value given, and why it is refused."""

    field: str
    value: Any
    reason: str

    def __str__(self) -> str:
        return f"{self.field}={show(self.value)}: {' '.join(str(self.reason).split())}"


class ScenarioError(MpcpushError, ValueError):
    """An input (scenario field, option, argument) is invalid.

    One ScenarioError reports every error found in one input, on one line:
    ``a.b=V: reason; c[2].x=W: reason``.

    Attributes:
        field: dotted name of the (first) bad field, e.g. ``"timing.single_support"``.
        value: the value that was given. reason: why it is refused.
        errors: every :class:`FieldError` of the input, the first one first.
    """

    def __init__(self, field: str, value: Any, reason: str,
                 more: Sequence[FieldError] = ()) -> None:
        self.field = field
        self.value = value
        self.reason = reason
        self.errors: tuple[FieldError, ...] = (FieldError(field, value, reason), *more)
        super().__init__("; ".join(str(e) for e in self.errors))

    @classmethod
    def of(cls, errors: Sequence[FieldError]) -> ScenarioError:
        """One ScenarioError carrying ``errors`` (non-empty)."""
        first, *rest = errors
        return cls(first.field, first.value, first.reason, rest)


class PlannerNotFound(MpcpushError, KeyError):
    """An unknown planner name, or a planner whose optional dependency is missing."""

    def __init__(self, name: str, known: list[str], hint: str = "") -> None:
        self.name = name
        self.known = known
        msg = f"unknown planner {name!r}; known planners: {', '.join(known)}"
        if hint:
            msg = f"planner {name!r} is not available: {hint}"
        super().__init__(msg)

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class SolverError(MpcpushError, RuntimeError):
    """A solve failed: singular or ill-conditioned system, infeasible or failed QP.

    Attributes:
        solver: name of the planner or QP solver that failed.
        problem: the data of the failed solve (matrices, vectors), for inspection.
    """

    def __init__(self, solver: str, reason: str, problem: Any = None) -> None:
        self.solver = solver
        self.reason = reason
        self.problem = problem
        super().__init__(f"{solver}: {reason}")


class ModelError(MpcpushError, ValueError):
    """An invalid robot or scene model, or a request the model cannot serve (a missing frame,
    body, sensor or joint); the message names the bad value."""


class ControlError(MpcpushError, ValueError):
    """A controller or whole-body component got an invalid parameter or reference; the message
    names the bad value and its unit."""


class ChannelError(MpcpushError, KeyError):
    """A log channel that is not logged, or not described in ``mpcpush.loop.log.CHANNELS``."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])
